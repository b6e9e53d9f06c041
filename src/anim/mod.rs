//! From simulation and renderer to an animation: the frame loop, resuming an interrupted run,
//! GIF assembly, and the scenes shipped inside the binary.

pub mod defaults;
mod error;
pub mod frame_loop;
pub mod frames;
pub mod gif;
pub mod resume;
pub mod shipped;

pub use error::AnimError;
