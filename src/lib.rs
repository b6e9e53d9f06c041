//! icefall: a pre-fractured object exported from Blender, simulated falling and shattering, and
//! path traced frame by frame.
//!
//! The pipeline runs one way (see `DESIGN.md`-style notes in the README):
//! [`scene`] reads the `.dae`, [`sim`] moves the pieces, [`render`] path traces poses,
//! [`anim`] joins them into frames and a GIF. [`ice`] makes ice-specific geometry
//! (bubbles, Voronoi fracture, melting shapes); [`report`] measures the numerics.

pub mod anim;
pub mod cli;
pub mod ice;
pub mod output;
pub mod render;
pub mod report;
pub mod scene;
pub mod sim;
