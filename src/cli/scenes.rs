//! `icefall scenes`: lists the scenes shipped inside the binary (usable by name from any folder).

use crate::anim::shipped::SHIPPED;

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    if SHIPPED.is_empty() {
        println!("this build ships no scenes");
        return Ok(());
    }
    let width = SHIPPED.iter().map(|s| s.name.len() + 4).max().unwrap_or(0);
    for s in SHIPPED {
        println!("{:width$}  {}", format!("{}.dae", s.name), s.about);
    }
    println!(
        "\nUse one by name from any folder: icefall sim {}.dae --frames 60",
        SHIPPED[0].name
    );
    Ok(())
}
