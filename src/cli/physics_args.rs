//! The physics flags of `icefall sim` (and of any command that simulates), turned into
//! [`SimParams`] with every value checked.

use crate::sim::{Integrator, SimError, SimParams};

/// Physics of the fall, the burst and the floor.
#[derive(Debug, Clone, clap::Args)]
pub struct PhysicsArgs {
    /// Frames per second of the animation
    #[arg(long, default_value_t = 24.0, allow_negative_numbers = true)]
    pub fps: f64,
    /// Simulation steps per frame (dt = 1 / (fps · substeps))
    #[arg(long, default_value_t = 10, allow_negative_numbers = true)]
    pub substeps: i64,
    /// Step length in seconds instead of --substeps (rounded so that a frame holds a whole number of steps)
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Integrator of the translational motion in flight
    #[arg(long, value_enum, default_value_t = Integrator::ExplicitEuler)]
    pub integrator: Integrator,
    /// Gravity in m/s², pointing along −Z
    #[arg(long, default_value_t = 9.81, allow_negative_numbers = true)]
    pub gravity: f64,
    /// Initial downward speed in m/s
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub v0: f64,
    /// Impact when the object's centre of mass is this high above the floor (m)
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub impact_height: f64,
    /// Restitution: rebound speed / impact speed, in [0, 1)
    #[arg(long, default_value_t = 0.4, allow_negative_numbers = true)]
    pub restitution: f64,
    /// Coulomb friction coefficient of the floor
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub friction: f64,
    /// Outward burst speed of the outermost piece at impact (m/s)
    #[arg(long, default_value_t = 1.5, allow_negative_numbers = true)]
    pub burst: f64,
    /// Spin of each piece at impact (rad/s)
    #[arg(long, default_value_t = 4.0, allow_negative_numbers = true)]
    pub spin: f64,
    /// Floor height (m) [default: the highest static surface under the pieces, else 0]
    #[arg(long, allow_negative_numbers = true)]
    pub floor: Option<f64>,
    /// Density of the pieces in kg/m³ (ice: 917)
    #[arg(long, default_value_t = 917.0, allow_negative_numbers = true)]
    pub density: f64,
    /// Seed of the burst and spin jitter
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Glob over node names: the pieces [default: every node with a closed mesh]
    #[arg(long, value_name = "GLOB")]
    pub pieces: Option<String>,
    /// Glob over node names that stay static
    #[arg(long = "static", value_name = "GLOB")]
    pub statics: Option<String>,
    /// Whether the pieces collide with each other after the impact (off: they meet the floor only)
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub piece_contacts: OnOff,
}

/// A switch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

impl PhysicsArgs {
    /// The checked parameters; the error names the flag and the value.
    pub fn to_params(&self) -> Result<SimParams, SimError> {
        let bad = |name, value: String, expected| SimError::BadParameter {
            name,
            value,
            expected,
        };
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(bad("fps", self.fps.to_string(), "a finite number > 0"));
        }
        let substeps = match self.dt {
            Some(dt) if !(dt.is_finite() && dt > 0.0) => {
                return Err(bad("dt", dt.to_string(), "a finite number > 0"));
            }
            Some(dt) => (1.0 / (self.fps * dt)).round().clamp(1.0, f64::from(u32::MAX)) as u32,
            None => u32::try_from(self.substeps)
                .ok()
                .filter(|&n| n > 0)
                .ok_or_else(|| bad("substeps", self.substeps.to_string(), "a whole number ≥ 1"))?,
        };
        let params = SimParams {
            fps: self.fps,
            substeps,
            integrator: self.integrator,
            gravity: self.gravity,
            v0: self.v0,
            impact_height: self.impact_height,
            restitution: self.restitution,
            friction: self.friction,
            burst: self.burst,
            spin: self.spin,
            floor: self.floor,
            density: self.density,
            seed: self.seed,
            pieces: self.pieces.clone(),
            statics: self.statics.clone(),
            piece_contacts: self.piece_contacts == OnOff::On,
        };
        params.validate()?;
        if let Some(warning) = self.dt_rounding(&params) {
            eprintln!("warning: {warning}");
        }
        Ok(params)
    }

    /// A warning when `--dt` was rounded (by more than 1e-9 relative) to the step length of
    /// `params`.
    fn dt_rounding(&self, params: &SimParams) -> Option<String> {
        let asked = self.dt?;
        let dt = params.dt();
        ((dt - asked).abs() > 1e-9 * asked).then(|| {
            format!(
                "--dt {asked} rounded to {dt} s ({} step(s) per frame at --fps {})",
                params.substeps, params.fps
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        physics: PhysicsArgs,
    }

    fn parse(args: &[&str]) -> Result<SimParams, SimError> {
        let cli = Cli::try_parse_from(std::iter::once("t").chain(args.iter().copied())).unwrap();
        cli.physics.to_params()
    }

    #[test]
    fn defaults_are_sim_params_default() {
        assert_eq!(parse(&[]).unwrap(), SimParams::default());
    }

    #[test]
    fn dt_sets_the_substeps() {
        let p = parse(&["--dt", "0.001", "--fps", "25"]).unwrap();
        assert_eq!(p.substeps, 40);
    }

    #[test]
    fn a_rounded_dt_is_warned_about() {
        let cli = Cli::try_parse_from(["t", "--dt", "10"]).unwrap();
        let params = cli.physics.to_params().unwrap();
        let warning = cli.physics.dt_rounding(&params).unwrap();
        assert!(warning.starts_with("--dt 10 rounded to 0.041666"), "{warning}");
        let exact = Cli::try_parse_from(["t", "--dt", "0.001", "--fps", "25"]).unwrap();
        assert_eq!(
            exact.physics.dt_rounding(&exact.physics.to_params().unwrap()),
            None
        );
    }

    #[test]
    fn bad_values_name_the_flag() {
        for (args, flag) in [
            (&["--dt", "0"][..], "--dt"),
            (&["--substeps", "0"], "--substeps"),
            (&["--substeps", "-3"], "--substeps"),
            (&["--fps", "NaN"], "--fps"),
            (&["--restitution", "1"], "--restitution"),
            (&["--restitution", "-0.1"], "--restitution"),
            (&["--density", "0"], "--density"),
            (&["--density", "-917"], "--density"),
            (&["--gravity", "NaN"], "--gravity"),
            (&["--spin", "inf"], "--spin"),
            (&["--floor", "NaN"], "--floor"),
            (&["--pieces", "a[b"], "--pieces"),
        ] {
            let err = parse(args).unwrap_err().to_string();
            assert!(err.starts_with(flag), "{args:?}: {err}");
        }
    }
}
