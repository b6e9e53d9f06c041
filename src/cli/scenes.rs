//! `icefall scenes`: lists the scenes shipped inside the binary (usable by name from any folder).

use crate::anim::shipped::{SHIPPED, ShippedScene};

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    if SHIPPED.is_empty() {
        println!("this build ships no scenes");
        return Ok(());
    }
    let file_names = |s: &ShippedScene| match s.glb {
        Some(_) => format!("{}.dae, .glb", s.name),
        None => format!("{}.dae", s.name),
    };
    let width = SHIPPED.iter().map(|s| file_names(s).len()).max().unwrap_or(0);
    for s in SHIPPED {
        println!("{:width$}  {}", file_names(s), s.about);
    }
    println!(
        "\nUse one by name from any folder: icefall sim {}.dae --frames 60",
        SHIPPED[0].name
    );
    Ok(())
}
