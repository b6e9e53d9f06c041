//! The scene as read from a COLLADA file: geometry, a node tree with world transforms, materials,
//! lights and a camera, all in Blender's convention (Z up, metres).
//!
//! Data flows one way: `collada_read` builds a [`Scene`], the simulation reads it to build rigid
//! bodies, the renderer reads it plus per-frame poses, and `collada_write` writes it back.

pub mod collada_read;
pub mod collada_write;
pub mod error;
pub mod overrides;
mod types;

pub use error::SceneError;
pub use types::*;
