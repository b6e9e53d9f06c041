//! One module per subcommand: its clap `Args` and a `run` that calls into the library.
//! `main.rs` only parses and dispatches; errors come back as `anyhow::Error` and are printed on
//! one line with exit code 1 (bad usage is clap's exit code 2).

pub mod bubbles;
pub mod fracture;
pub mod gif;
pub mod info;
pub mod load;
pub mod look_args;
pub mod physics_args;
pub mod render;
pub mod report;
pub mod scenes;
pub mod shape;
pub mod sim;
