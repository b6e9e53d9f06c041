//! The path tracer (issue 4). CONTRACT (others build on these signatures):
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
//!
//! One concept per file: `camera` (Blender pinhole), `sampler` (Owen-scrambled Sobol), `ray`
//! (robust offsets), `accel` (an 8-wide BVH per mesh built with obvhs, our TLAS over instances,
//! watertight triangles), `sphere`, `lights`, `materials` (scene materials to BSDFs, inside/outside IOR),
//! `bsdf`, `integrator` (path tracing with NEE and MIS), `caustics` (light tracing of the caustics
//! through glass), `film`, `view` (linear film to display
//! colours: exposure and view transform), `renderer` (tiles on rayon).

pub mod accel;
pub mod bsdf;
pub mod camera;
pub mod caustics;
pub mod denoise;
pub mod features;
pub mod film;
pub mod frame;
pub mod guide;
pub mod integrator;
pub mod lights;
pub mod materials;
pub mod ray;
pub mod renderer;
pub mod sampler;
pub mod sphere;
pub mod view;

pub use film::Film;
pub use renderer::Renderer;
pub use view::{View, ViewTransform};

/// How to render one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Path vertices counted as Mitsuba's `path` integrator does: 1 = emitters seen directly,
    /// 2 = direct lighting, ...
    pub max_depth: u32,
    pub seed: u64,
    /// Firefly clamp: the largest channel value of the light one sample gathers after its first
    /// bounce (Cycles' "clamp indirect"). Biased (energy above it is lost); `None` (no clamp) for
    /// reference renders and comparisons with Mitsuba.
    pub clamp_indirect: Option<f32>,
    /// Worker threads; `None` uses rayon's default pool.
    pub threads: Option<usize>,
    /// Whether camera rays see the area lights themselves. Blender's default is no (a lamp's
    /// `visible_camera` is off): only their light and their images in mirrors and through glass
    /// show. Mitsuba shows them, so comparisons with it set this.
    pub show_lamps: bool,
    /// Light paths that trace caustics from the area lights through the glass (`caustics`), per
    /// camera sample: `spp` × this many per pixel, so both estimators' noise falls as 1/spp
    /// together. 0 leaves those paths to the path tracer alone. Either way the image is
    /// unbiased; light tracing renders the caustics on diffuse surfaces with far less noise.
    pub caustic_paths: f32,
    /// With light tracing on, learn from as many light paths again where the caustics come from
    /// and send the path tracer's diffuse vertices seen through the ice towards them (`guide`;
    /// unbiased).
    pub caustic_guide: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("the scene has no camera")]
    NoCamera,
    #[error("light '{0}': {1}")]
    Light(String, String),
    #[error("{0}")]
    Scene(String),
    #[error("{0}: unsupported output format (use .png or .exr)")]
    OutputFormat(String),
    #[error("{0}: cannot encode the image: {1}")]
    Encode(String, String),
    #[error("{0}: cannot write")]
    Write(String, #[source] std::io::Error),
}
