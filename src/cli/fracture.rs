//! `icefall fracture`: not implemented yet.

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`icefall fracture` is not implemented yet")
}
