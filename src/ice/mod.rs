//! Ice-specific geometry: the things that make a block of glass look like ice.
//!
//! - [`bubbles`]: air bubbles scattered by overlaid isotropic normal distributions (a dense white
//!   core and a sparse spread), each checked to lie inside its piece and clear of every surface.
//! - [`fracture`]: Voronoi pre-fracture of a closed mesh into cells that tile it exactly.
//! - [`shapes`]: parameterised ice shapes (a half-melted cube).
//! - [`stage`]: a Cornell box (walls, area light, camera) framing an object, for scenes that have none.
//!
//! The building blocks are [`point_in_mesh`] (generalised winding number and point-to-triangle
//! distance), [`clip`] (a closed mesh cut by a plane and capped), [`measure`] (volume and centroid)
//! and [`crate::scene::icosphere`] (the proxy mesh a bubble carries for Blender).

pub mod bubbles;
pub mod clip;
pub mod fracture;
pub mod measure;
pub mod point_in_mesh;
pub mod shapes;
pub mod stage;

/// What can go wrong when making ice geometry from user input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IceError {
    /// A parameter out of its range; the message names it and the value.
    #[error("{0}")]
    BadArgument(String),
    /// A mesh that must be closed (watertight, consistently oriented) is not.
    #[error(
        "node `{node}`: mesh `{geometry}` is not closed (every edge must join exactly two consistently oriented triangles)"
    )]
    OpenMesh { node: String, geometry: String },
    /// The scene holds no node that the operation can work on.
    #[error("{0}")]
    NoTarget(String),
    /// Cutting a mesh failed (a degenerate, self-intersecting or non-manifold input).
    #[error("clipping failed: {0}")]
    Clip(String),
}

impl IceError {
    /// The error with its message prefixed by the node it concerns, for the helpers that work on a
    /// bare mesh and cannot name it themselves.
    pub(crate) fn in_node(self, node: &str) -> IceError {
        match self {
            IceError::BadArgument(m) => IceError::BadArgument(format!("node `{node}`: {m}")),
            IceError::Clip(m) => IceError::Clip(format!("node `{node}`: {m}")),
            other => other,
        }
    }
}
