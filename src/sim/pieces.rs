//! Which scene nodes are rigid pieces, and their solids in world coordinates.
//!
//! By default a piece is every node whose geometry is a closed triangle mesh; open meshes (walls,
//! planes) are static scenery. `--pieces GLOB` selects pieces by node name instead (then a selected
//! node that is not a closed mesh of non-zero volume is an error naming it); `--static GLOB`
//! keeps matching nodes static. Sphere children of a piece are air bubbles: they move with it and
//! their volume is taken out of its mass.

use glam::{DMat3, DVec3};
use globset::{Glob, GlobMatcher};

use super::SimError;
use super::mass_properties::MassProperties;
use crate::scene::{Scene, Shape, TriMesh};

/// A piece's solid, in world coordinates as loaded.
#[derive(Debug, Clone)]
pub struct PieceSolid {
    pub node: usize,
    pub name: String,
    /// Unit-density mass properties of the ice (bubbles removed), world axes.
    pub props: MassProperties,
    /// The distinct mesh vertices in world coordinates (the floor touches these).
    pub vertices: Vec<DVec3>,
}

pub(crate) fn compile_glob(name: &'static str, glob: &str) -> Result<GlobMatcher, SimError> {
    Glob::new(glob)
        .map(|g| g.compile_matcher())
        .map_err(|e| SimError::BadGlob {
            name,
            glob: glob.to_string(),
            message: e.kind().to_string(),
        })
}

fn mesh_of(scene: &Scene, node: usize) -> Option<&TriMesh> {
    let inst = scene.nodes[node].instance.as_ref()?;
    match &scene.geometries.get(inst.geometry)?.shape {
        Shape::Mesh(m) => Some(m),
        Shape::Sphere { .. } => None,
    }
}

/// The piece node indices, in scene order.
pub fn select(scene: &Scene, pieces: Option<&str>, statics: Option<&str>) -> Result<Vec<usize>, SimError> {
    let pieces = pieces.map(|g| compile_glob("pieces", g)).transpose()?;
    let statics = statics.map(|g| compile_glob("static", g)).transpose()?;
    let mut out = Vec::new();
    for (i, node) in scene.nodes.iter().enumerate() {
        if statics.as_ref().is_some_and(|s| s.is_match(&node.name)) {
            continue;
        }
        let chosen = match &pieces {
            Some(p) => p.is_match(&node.name) && node.instance.is_some(),
            None => mesh_of(scene, i).is_some_and(TriMesh::is_closed),
        };
        if chosen {
            out.push(i);
        }
    }
    if out.is_empty() {
        return Err(SimError::NoPieces(match &pieces {
            Some(p) => format!(
                "no node with geometry matches --pieces {:?} (outside --static)",
                p.glob().glob()
            ),
            None => "no node has a closed mesh, so there is nothing to simulate \
                     (select pieces with --pieces GLOB)"
                .into(),
        }));
    }
    Ok(out)
}

/// The solid of piece `node`: mesh in world coordinates, inverted meshes flipped (with a warning
/// pushed onto `warnings`), sphere children (bubbles) subtracted.
pub fn solid(scene: &Scene, node: usize, warnings: &mut Vec<String>) -> Result<PieceSolid, SimError> {
    let n = &scene.nodes[node];
    let fail = |problem: &str| SimError::BadPiece {
        node: n.name.clone(),
        problem: problem.to_string(),
    };
    let mesh = mesh_of(scene, node).ok_or_else(|| fail("its geometry is not a triangle mesh"))?;
    if !mesh.is_closed() {
        return Err(fail(
            "its mesh is not closed (every edge must be shared by exactly two consistently oriented triangles)",
        ));
    }
    let world: Vec<DVec3> = mesh
        .positions
        .iter()
        .map(|&p| n.world.transform_point3(p))
        .collect();
    let mut props = MassProperties::of_mesh(&world, &mesh.triangles);
    let (lo, hi) = mesh.bounds(&n.world).unwrap_or((DVec3::ZERO, DVec3::ZERO));
    let size = (hi - lo).length();
    // A volume below 1e-9 of its bounding box's diagonal cubed is a flat (zero-volume) mesh.
    // (written so that a NaN volume fails too)
    if props.volume.is_nan() || props.volume.abs() <= 1e-9 * size.powi(3) {
        return Err(fail("its mesh encloses no volume"));
    }
    if props.volume < 0.0 {
        warnings.push(format!(
            "node {:?}: mesh is inside out (negative volume); using it flipped",
            n.name
        ));
        props = props.negated();
    }
    for bubble in bubbles(scene, node) {
        props = props.minus(&bubble);
    }
    if props.volume.is_nan() || props.volume <= 0.0 {
        return Err(fail("its air bubbles fill all of its volume"));
    }
    let mut used = vec![false; world.len()];
    mesh.triangles
        .iter()
        .flatten()
        .for_each(|&i| used[i as usize] = true);
    let vertices = world
        .iter()
        .zip(used)
        .filter_map(|(&p, u)| u.then_some(p))
        .collect();
    Ok(PieceSolid {
        node,
        name: n.name.clone(),
        props,
        vertices,
    })
}

/// Unit-density mass properties of the sphere descendants of `node` (air bubbles), in world
/// coordinates; a scaled sphere is an ellipsoid.
fn bubbles(scene: &Scene, node: usize) -> Vec<MassProperties> {
    let descends = |mut i: usize| {
        while let Some(p) = scene.nodes[i].parent {
            if p == node {
                return true;
            }
            i = p;
        }
        false
    };
    scene
        .nodes
        .iter()
        .enumerate()
        .skip(node + 1)
        .filter(|&(i, _)| descends(i))
        .filter_map(|(_, n)| {
            let inst = n.instance.as_ref()?;
            match scene.geometries.get(inst.geometry)?.shape {
                Shape::Sphere { radius, .. } => Some(MassProperties::of_ellipsoid(
                    n.world.transform_point3(DVec3::ZERO),
                    DMat3::from_mat4(n.world),
                    radius,
                )),
                Shape::Mesh(_) => None,
            }
        })
        .collect()
}

/// Makes piece names unique, in order: the first piece of a name keeps it, the later ones get
/// `name#2`, `name#3`, … (skipping any suffixed name already taken), so every trajectory row
/// names one piece.
pub fn make_names_unique<'a>(names: impl Iterator<Item = &'a mut String>) {
    let mut names: Vec<&mut String> = names.collect();
    let mut taken: std::collections::HashSet<String> = names.iter().map(|n| n.to_string()).collect();
    let mut seen = std::collections::HashSet::new();
    for name in &mut names {
        if seen.insert(name.to_string()) {
            continue;
        }
        let unique = (2..)
            .map(|k| format!("{name}#{k}"))
            .find(|n| !taken.contains(n))
            .expect("some suffix is free");
        taken.insert(unique.clone());
        **name = unique;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicate_names_get_numbered_suffixes() {
        let mut names: Vec<String> = ["a", "b", "a", "a#2", "a", "b"].map(String::from).to_vec();
        make_names_unique(names.iter_mut());
        assert_eq!(names, ["a", "b", "a#3", "a#2", "a#4", "b#2"]);
    }
}
