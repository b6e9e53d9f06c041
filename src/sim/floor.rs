//! The floor: the highest static surface under the pieces, else z = 0.
//!
//! A static mesh counts when its world bounding box covers the pieces' footprint (their xy bounds);
//! its height is where a vertical line through the footprint centre meets its triangles, taking the
//! highest hit that is not above the pieces' lowest point. The floor is then an infinite plane at
//! that height (pieces never reach the edge of a floor that covers them).

use glam::{DVec2, DVec3};

use crate::scene::{Scene, Shape};

/// The floor height for pieces spanning `lo..hi` (world bounds), from the static nodes
/// (every mesh node that is not a piece).
pub fn find(scene: &Scene, piece_nodes: &[usize], lo: DVec3, hi: DVec3) -> f64 {
    let centre = DVec2::new(lo.x + hi.x, lo.y + hi.y) * 0.5;
    // A surface touching the pieces' lowest point still counts as under them.
    let ceiling = lo.z + 1e-9 * (hi - lo).length().max(1.0);
    let mut best: Option<f64> = None;
    for (i, node) in scene.nodes.iter().enumerate() {
        if piece_nodes.contains(&i) {
            continue;
        }
        let Some(inst) = &node.instance else { continue };
        let Some(Shape::Mesh(mesh)) = scene.geometries.get(inst.geometry).map(|g| &g.shape) else {
            continue;
        };
        let Some((mlo, mhi)) = mesh.bounds(&node.world) else {
            continue;
        };
        if mlo.x > lo.x || mlo.y > lo.y || mhi.x < hi.x || mhi.y < hi.y {
            continue;
        }
        for t in &mesh.triangles {
            let p = t.map(|k| node.world.transform_point3(mesh.positions[k as usize]));
            if let Some(z) = vertical_hit(p, centre).filter(|&z| z <= ceiling) {
                best = Some(best.map_or(z, |b: f64| b.max(z)));
            }
        }
    }
    best.unwrap_or(0.0)
}

/// Height at which the vertical line through `c` crosses triangle `p`, if it does.
fn vertical_hit(p: [DVec3; 3], c: DVec2) -> Option<f64> {
    let (a, b, d) = (p[0].truncate(), p[1].truncate(), p[2].truncate());
    let area = (b - a).perp_dot(d - a);
    if area.abs() < 1e-300 {
        return None; // a vertical triangle (a wall) has no height under a point
    }
    let w1 = (c - a).perp_dot(d - a) / area;
    let w2 = (b - a).perp_dot(c - a) / area;
    let w0 = 1.0 - w1 - w2;
    let tol = -1e-12;
    (w0 >= tol && w1 >= tol && w2 >= tol).then(|| w0 * p[0].z + w1 * p[1].z + w2 * p[2].z)
}
