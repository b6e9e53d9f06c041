//! `icefall bubbles IN.dae -o OUT.dae --cloud … --radius MIN..MAX`: air bubbles inside the pieces.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use glam::DVec3;

use crate::ice::bubbles::{BubbleOptions, Cloud, CloudMean, RadiusRange, add_bubbles, closed_mesh_nodes};
use crate::scene::collada_write;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene whose pieces get bubbles (.dae)
    pub input: PathBuf,
    /// Where to write the scene with bubbles (.dae); never the input
    #[arg(short, long)]
    pub output: PathBuf,
    /// A normal distribution of centres: COUNT,MX,MY,MZ,SIGMA or COUNT,center,SIGMA (mean at the
    /// pieces' centre of mass); metres, world space. Repeat to overlay a dense core and a sparse spread
    #[arg(long, required = true, value_name = "SPEC", allow_hyphen_values = true)]
    pub cloud: Vec<String>,
    /// Radii: normal with mean (MIN+MAX)/2 and sigma (MAX−MIN)/4, truncated to MIN..MAX (metres)
    #[arg(long, value_name = "MIN..MAX", allow_hyphen_values = true)]
    pub radius: String,
    /// Keep bubbles from touching each other
    #[arg(long)]
    pub no_overlap: bool,
    /// Seed of every random draw
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Draws per bubble before it is given up (a rejected candidate is redrawn)
    #[arg(long, default_value_t = 100, allow_negative_numbers = true)]
    pub attempts: i64,
    /// Only pieces whose node name matches this glob (default: every node with a closed mesh)
    #[arg(long, value_name = "GLOB")]
    pub nodes: Option<String>,
    /// Material overrides (TOML); default: IN.materials.toml beside the input, when present
    #[arg(long, value_name = "FILE")]
    pub materials: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let options = BubbleOptions {
        clouds: args
            .cloud
            .iter()
            .map(|s| parse_cloud(s))
            .collect::<anyhow::Result<_>>()?,
        radius: parse_radius(&args.radius)?,
        seed: args.seed,
        no_overlap: args.no_overlap,
        attempts: u32::try_from(args.attempts)
            .ok()
            .filter(|&a| a > 0)
            .with_context(|| format!("--attempts must be a positive integer, got {}", args.attempts))?,
    };
    refuse_to_overwrite(&args.input, &args.output)?;
    let mut scene = super::load::scene(&args.input, args.materials.as_deref())?;
    let mut pieces = closed_mesh_nodes(&scene);
    if let Some(pattern) = &args.nodes {
        let glob = globset::Glob::new(pattern)
            .with_context(|| format!("--nodes `{pattern}`"))?
            .compile_matcher();
        pieces.retain(|&i| glob.is_match(&scene.nodes[i].name));
        if pieces.is_empty() {
            bail!(
                "--nodes `{pattern}`: no node with a closed mesh in {} matches",
                args.input.display()
            );
        }
    }
    let reports =
        add_bubbles(&mut scene, &pieces, &options).with_context(|| args.input.display().to_string())?;
    collada_write::write_file(&scene, &args.output)
        .with_context(|| format!("writing {}", args.output.display()))?;
    for (k, r) in reports.iter().enumerate() {
        let note = if r.kept < r.requested {
            " (the volume could not hold them all)"
        } else {
            ""
        };
        println!(
            "cloud {}: kept {} of {} bubbles{note}",
            k + 1,
            r.kept,
            r.requested
        );
    }
    println!("wrote {} ({} pieces)", args.output.display(), pieces.len());
    Ok(())
}

/// An input is never overwritten.
pub(crate) fn refuse_to_overwrite(input: &Path, output: &Path) -> anyhow::Result<()> {
    let same = match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        bail!(
            "the output {} is the input: write to another file",
            output.display()
        );
    }
    Ok(())
}

/// Most bubbles one cloud may ask for. Each bubble is written with a 20-triangle proxy mesh for
/// Blender (about 4 KB of COLLADA), so 100,000 bubbles already make a file of about 400 MB.
const MAX_CLOUD_COUNT: usize = 100_000;

fn parse_cloud(spec: &str) -> anyhow::Result<Cloud> {
    let context = || format!("--cloud `{spec}` (expected COUNT,MX,MY,MZ,SIGMA or COUNT,center,SIGMA)");
    let parts: Vec<&str> = spec.split(',').map(str::trim).collect();
    let number = |s: &str, what: &str| -> anyhow::Result<f64> {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .with_context(|| format!("{what} `{s}` is not a number"))
            .with_context(context)
    };
    let count = parts[0]
        .parse::<i64>()
        .ok()
        .and_then(|c| usize::try_from(c).ok())
        .with_context(|| format!("COUNT `{}` must be a non-negative integer", parts[0]))
        .with_context(context)?;
    if count > MAX_CLOUD_COUNT {
        return Err(anyhow::anyhow!(
            "COUNT {count} is more than {MAX_CLOUD_COUNT} bubbles (each is written as a node with a proxy mesh)"
        ))
        .with_context(context);
    }
    let (mean, sigma) = match parts.as_slice() {
        [_, c, s] if c.eq_ignore_ascii_case("center") || c.eq_ignore_ascii_case("centre") => {
            (CloudMean::CentreOfMass, number(s, "SIGMA")?)
        }
        [_, x, y, z, s] => (
            CloudMean::Point(DVec3::new(number(x, "MX")?, number(y, "MY")?, number(z, "MZ")?)),
            number(s, "SIGMA")?,
        ),
        _ => return Err(anyhow::anyhow!("wrong number of fields")).with_context(context),
    };
    if sigma < 0.0 {
        return Err(anyhow::anyhow!("SIGMA {sigma} is negative")).with_context(context);
    }
    Ok(Cloud { count, mean, sigma })
}

fn parse_radius(spec: &str) -> anyhow::Result<RadiusRange> {
    let context = || format!("--radius `{spec}` (expected MIN..MAX in metres, e.g. 0.0005..0.002)");
    let (min, max) = spec
        .split_once("..")
        .context("missing `..`")
        .with_context(context)?;
    let parse = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let (Some(min), Some(max)) = (parse(min), parse(max)) else {
        return Err(anyhow::anyhow!("MIN and MAX must be numbers")).with_context(context);
    };
    if min <= 0.0 || max <= 0.0 {
        return Err(anyhow::anyhow!("radii must be positive")).with_context(context);
    }
    if min > max {
        return Err(anyhow::anyhow!("MIN {min} is larger than MAX {max}")).with_context(context);
    }
    Ok(RadiusRange { min, max })
}
