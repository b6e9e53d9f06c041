//! `icefall scenes`: not implemented yet.

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`icefall scenes` is not implemented yet")
}
