//! What a run writes: the trajectory CSV (streamed, one row per piece per frame) and the summary.

use std::io::{self, Write};

use super::world::{Impact, World};

/// The trajectory CSV header.
pub const HEADER: &str = "frame,time,piece,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz";

/// Writes trajectory rows as the frames come; it keeps nothing but the writer, so a run of
/// 100,000 frames needs no more memory than one of 10.
pub struct TrajectoryWriter<W: Write> {
    out: W,
}

impl<W: Write> TrajectoryWriter<W> {
    /// Starts the CSV (writes the header).
    pub fn new(mut out: W) -> io::Result<Self> {
        writeln!(out, "{HEADER}")?;
        Ok(TrajectoryWriter { out })
    }

    /// One row per piece: frame, time, piece name, world centre of mass, rotation from the loaded
    /// pose (w, x, y, z), velocity and angular velocity (world). Numbers are Rust's shortest
    /// round-trip form, so the same run gives the same bytes.
    pub fn write_frame(&mut self, world: &World) -> io::Result<()> {
        let (frame, time) = (world.frame(), world.time());
        for body in world.bodies() {
            let (x, q, v, w) = (
                body.position(),
                body.orientation(),
                body.velocity(),
                body.angular_velocity(),
            );
            writeln!(
                self.out,
                "{frame},{time},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                csv_field(&body.name),
                x.x,
                x.y,
                x.z,
                q.w,
                q.x,
                q.y,
                q.z,
                v.x,
                v.y,
                v.z,
                w.x,
                w.y,
                w.z
            )?;
        }
        Ok(())
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

/// A CSV field, quoted when it holds a comma, quote or line break (RFC 4180).
fn csv_field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// The summary JSON of a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    pub integrator: &'static str,
    pub dt: f64,
    pub substeps: u32,
    pub fps: f64,
    pub frames: u64,
    pub floor_z: f64,
    pub impact: Option<Impact>,
    pub pieces: Vec<PieceSummary>,
    /// Problems that did not stop the run.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// A piece's constants: mass (kg), volume (m³), loaded centre of mass and inertia about it
/// (world axes, kg·m²).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PieceSummary {
    pub name: String,
    pub mass: f64,
    pub volume: f64,
    pub com: [f64; 3],
    pub inertia: [[f64; 3]; 3],
}

impl Summary {
    pub fn of(world: &World) -> Summary {
        let p = world.params();
        Summary {
            integrator: p.integrator.name(),
            dt: world.dt(),
            substeps: p.substeps,
            fps: p.fps,
            frames: world.frame(),
            floor_z: world.floor_z(),
            impact: world.impact(),
            pieces: world
                .bodies()
                .iter()
                .map(|b| PieceSummary {
                    name: b.name.clone(),
                    mass: b.mass,
                    volume: b.volume,
                    com: b.com0.to_array(),
                    // Rows of the symmetric tensor.
                    inertia: b.inertia0.transpose().to_cols_array_2d(),
                })
                .collect(),
            warnings: world.warnings().to_vec(),
        }
    }
}
