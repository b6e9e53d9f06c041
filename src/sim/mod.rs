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
//!
//! The pipeline, one file per stage: [`pieces`] picks the piece nodes, [`mass_properties`] gives
//! each its volume, centre and inertia, [`floor`] finds the floor, [`body`] holds a rigid body's
//! state, [`integrator`] and [`rotation`] advance it in free flight ([`flight`]: many turns at
//! once), [`impact`] applies the burst, [`contact`] resolves the floor, [`pipeline`] makes the pieces collide with each other
//! (broad phase, narrow phase, islands, solve, integrate, sleep), [`world`] steps them all,
//! [`trajectory`] and [`run`] write the results.
//!
//! For measurements (error against run time, stability): build
//! `World::from_scene(&scene, &SimParams { integrator, fps, substeps, .. })`, set a state by hand
//! with `world.bodies_mut()[i].set_velocity(v, ω)` if wanted, advance with [`World::step`] (one
//! dt) or [`World::step_frame`], and read each [`Body`]'s `position`, `orientation`, `velocity`,
//! `angular_velocity`, `angular_momentum`, `kinetic_energy`, and [`World::energy`].
//! [`integrator::step`] is the bare translational stepper for any force x'' = a(x, v).

pub mod body;
pub mod contact;
mod flight;
pub mod floor;
pub mod impact;
pub mod integrator;
pub mod mass_properties;
pub mod pieces;
pub mod pipeline;
pub mod rotation;
pub mod run;
pub mod trajectory;
pub mod world;

pub use body::Body;
pub use pipeline::polytope::NarrowPhase;
pub use pipeline::solver::Sweeps;
pub use world::{Impact, World};

/// How the translational motion is advanced in free flight (rotation always uses the
/// energy-conserving scheme of [`rotation`]; contact steps use the impulse scheme of [`contact`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// x ← x + dt·v, then v ← v + dt·a (the seed's; first order).
    ExplicitEuler,
    /// v ← v + dt·a, then x ← x + dt·v (symplectic; first order).
    SemiImplicitEuler,
    /// Classical fourth-order Runge–Kutta.
    Rk4,
}

impl Integrator {
    pub fn name(self) -> &'static str {
        match self {
            Integrator::ExplicitEuler => "explicit-euler",
            Integrator::SemiImplicitEuler => "semi-implicit-euler",
            Integrator::Rk4 => "rk4",
        }
    }
}

/// Everything the simulation is told. `Default` gives the CLI defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct SimParams {
    /// Frames per second of the output.
    pub fps: f64,
    /// Steps per frame: dt = 1 / (fps · substeps).
    pub substeps: u32,
    pub integrator: Integrator,
    /// Magnitude of gravity (m/s²), along −Z.
    pub gravity: f64,
    /// Initial downward speed (m/s).
    pub v0: f64,
    /// Impact is declared when the object's centre of mass is this far above the floor (m).
    pub impact_height: f64,
    /// Coefficient of restitution: rebound speed / impact speed, in [0, 1).
    pub restitution: f64,
    /// Coulomb friction coefficient of the floor.
    pub friction: f64,
    /// Outward burst speed of the outermost piece at impact (m/s).
    pub burst: f64,
    /// Spin given to each piece at impact (rad/s).
    pub spin: f64,
    /// Floor height; `None` finds it from the static scenery (else 0).
    pub floor: Option<f64>,
    /// Density of the pieces (kg/m³); ice is 917.
    pub density: f64,
    /// Seed of the burst and spin jitter.
    pub seed: u64,
    /// Glob over node names selecting the pieces (default: every node with a closed mesh).
    pub pieces: Option<String>,
    /// Glob over node names that stay static even if closed.
    pub statics: Option<String>,
    /// Whether the pieces collide with each other after the impact ([`pipeline`]); without,
    /// they meet the floor only.
    pub piece_contacts: bool,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            fps: 24.0,
            substeps: 10,
            integrator: Integrator::ExplicitEuler,
            gravity: 9.81,
            v0: 0.0,
            impact_height: 1.0,
            restitution: 0.4,
            friction: 0.5,
            burst: 1.5,
            spin: 4.0,
            floor: None,
            density: 917.0,
            seed: 0,
            pieces: None,
            statics: None,
            piece_contacts: true,
        }
    }
}

impl SimParams {
    /// The step length.
    pub fn dt(&self) -> f64 {
        1.0 / (self.fps * f64::from(self.substeps))
    }

    /// Checks every value; the error names the parameter and the value.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |name: &'static str, value: f64, expected: &'static str| {
            Err(SimError::BadParameter {
                name,
                value: value.to_string(),
                expected,
            })
        };
        let finite = |name, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                bad(name, v, "a finite number")
            }
        };
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return bad("fps", self.fps, "a finite number > 0");
        }
        if self.substeps == 0 {
            return bad("substeps", 0.0, "at least 1 (dt = 1/(fps·substeps) must be > 0)");
        }
        let dt = self.dt();
        if !(dt.is_finite() && dt > 0.0) {
            return bad("dt", dt, "a finite number > 0");
        }
        if !(self.gravity.is_finite() && self.gravity >= 0.0) {
            return bad(
                "gravity",
                self.gravity,
                "a finite number ≥ 0 (it points along −Z)",
            );
        }
        finite("v0", self.v0)?;
        if !(self.impact_height.is_finite() && self.impact_height >= 0.0) {
            return bad("impact-height", self.impact_height, "a finite number ≥ 0");
        }
        if !(self.restitution >= 0.0 && self.restitution < 1.0) {
            return bad("restitution", self.restitution, "in [0, 1)");
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", self.friction, "a finite number ≥ 0");
        }
        if !(self.burst.is_finite() && self.burst >= 0.0) {
            return bad("burst", self.burst, "a finite number ≥ 0");
        }
        if !(self.spin.is_finite() && self.spin >= 0.0) {
            return bad("spin", self.spin, "a finite number ≥ 0");
        }
        if let Some(z) = self.floor {
            finite("floor", z)?;
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return bad("density", self.density, "a finite number > 0");
        }
        for (name, glob) in [("pieces", &self.pieces), ("static", &self.statics)] {
            if let Some(g) = glob {
                pieces::compile_glob(name, g)?;
            }
        }
        Ok(())
    }
}

/// Why a simulation could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("--{name} = {value}: expected {expected}")]
    BadParameter {
        name: &'static str,
        value: String,
        expected: &'static str,
    },
    #[error("--{name} {glob:?}: not a valid glob: {message}")]
    BadGlob {
        name: &'static str,
        glob: String,
        message: String,
    },
    #[error("{0}")]
    NoPieces(String),
    #[error("node {node:?} was selected as a piece but {problem}")]
    BadPiece { node: String, problem: String },
}
