//! Rigid-body simulation of the pieces (issue 3). CONTRACT (others build on these signatures;
//! the owner of this module fills them in and may add, but not change them without telling):
//!
//! ```ignore
//! pub struct SimParams { pub fps: f64, pub substeps: u32, pub integrator: Integrator, pub gravity: f64,
//!     pub v0: f64, pub impact_height: f64, pub restitution: f64, pub friction: f64, pub burst: f64,
//!     pub spin: f64, pub floor: Option<f64>, pub density: f64, pub seed: u64,
//!     pub pieces: Option<String>, pub statics: Option<String> }   // + Default = the CLI defaults
//! pub enum Integrator { ExplicitEuler, SemiImplicitEuler, Rk4 }
//! pub struct World { .. }
//! impl World {
//!     pub fn from_scene(scene: &Scene, params: &SimParams) -> Result<World, SimError>;
//!     pub fn step_frame(&mut self);                 // one frame = `substeps` steps
//!     pub fn frame(&self) -> u64;  pub fn time(&self) -> f64;  pub fn floor_z(&self) -> f64;
//!     pub fn piece_nodes(&self) -> &[usize];        // scene node index of each piece
//!     pub fn deltas(&self) -> Vec<(usize, glam::DMat4)>; // (node, loaded-world → current-world), for
//!                                                   // Scene::posed_world_transforms
//! }
//! ```
