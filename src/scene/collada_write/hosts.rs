//! Which scene node a light or the camera belongs to.
//!
//! The scene keeps lights and the camera apart from the node tree, but a file read from Blender
//! also has their nodes (`Area`, `Camera`: empties in `Scene::nodes`). Writing a light inside the
//! node it was read from keeps the tree exactly as read; writing it in a node of its own would
//! add a node on every round trip. A node hosts a light when it has the light's name, instances
//! no geometry, and its world transform, with the scale taken out, is the light's.

use glam::{DMat4, DVec3};

use crate::scene::Scene;

/// Tolerance on the host's rigid frame against the light's (both came from the same matrix).
const SAME_FRAME: f64 = 1e-9;

pub struct Hosts {
    /// Per light, the node to write it in.
    pub light: Vec<Option<usize>>,
    pub camera: Option<usize>,
}

impl Hosts {
    pub fn new(scene: &Scene) -> Hosts {
        let host = |name: &str, world: &DMat4| {
            scene.nodes.iter().position(|n| {
                n.instance.is_none() && n.name == name && rigid(&n.world).is_some_and(|r| close(&r, world))
            })
        };
        Hosts {
            light: scene.lights.iter().map(|l| host(&l.name, &l.world)).collect(),
            camera: scene.camera.as_ref().and_then(|c| host(&c.name, &c.world)),
        }
    }
}

/// The transform with its scale removed: same origin and −Z direction, +Y made orthogonal to it.
fn rigid(m: &DMat4) -> Option<DMat4> {
    let z = m.transform_vector3(DVec3::Z).try_normalize()?;
    let y_raw = m.transform_vector3(DVec3::Y);
    let y = (y_raw - z * y_raw.dot(z)).try_normalize()?;
    Some(DMat4::from_cols(
        y.cross(z).extend(0.0),
        y.extend(0.0),
        z.extend(0.0),
        m.w_axis,
    ))
}

fn close(a: &DMat4, b: &DMat4) -> bool {
    let scale = 1.0 + a.w_axis.truncate().length().max(b.w_axis.truncate().length());
    a.to_cols_array()
        .iter()
        .zip(b.to_cols_array())
        .all(|(x, y)| (x - y).abs() <= SAME_FRAME * scale)
}
