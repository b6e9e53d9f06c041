//! From simulation and renderer to an animation: the frame loop, resuming an interrupted run,
//! sharing the frames among the tasks of a job array, GIF assembly, and the scenes shipped inside
//! the binary.

pub mod defaults;
mod error;
pub mod frame_loop;
pub mod frames;
pub mod gif;
pub mod join;
pub mod out_dir;
pub mod resume;
pub mod shard;
pub mod shipped;

pub use error::AnimError;
