//! The path tracer (issue 4). CONTRACT (others build on these signatures; the owner fills them in):
//!
//! ```ignore
//! pub struct RenderSettings { pub width: u32, pub height: u32, pub spp: u32, pub max_depth: u32,
//!     pub seed: u64, pub threads: Option<usize> }
//! pub struct Renderer { .. }
//! impl Renderer {
//!     /// Builds one BLAS per mesh geometry (once) and the TLAS from the nodes' world transforms.
//!     pub fn new(scene: &Scene) -> Result<Renderer, RenderError>;
//!     /// New world transform for every scene node (same order as `scene.nodes`); rebuilds the TLAS only.
//!     pub fn set_node_transforms(&mut self, world: &[glam::DMat4]);
//!     /// `progress` is called with the number of samples finished so far (from any thread).
//!     pub fn render(&self, settings: &RenderSettings, progress: &(dyn Fn(u64) + Sync)) -> Film;
//! }
//! pub struct Film { pub width: u32, pub height: u32, pub pixels: Vec<[f32; 3]> } // linear RGB, row-major, top row first
//! impl Film { pub fn to_srgb8(&self) -> image::RgbImage; pub fn save(&self, path: &Path) -> Result<..> } // .png / .exr
//! ```

pub mod bsdf;
