//! The `icefall` command line: parsing and dispatch only; the library does the work.

use clap::{Parser, Subcommand};
use icefall::cli;

#[derive(Parser)]
#[command(
    name = "icefall",
    version,
    about = "Pre-fractured ice from Blender, simulated falling and shattering, path traced"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print what was loaded from a scene (`--json` for tools and tests)
    Info(cli::info::Args),
    /// Simulate the pieces falling and bursting, render every frame and write the GIF
    Sim(cli::sim::Args),
    /// Path trace one frame of a scene to PNG or EXR
    Render(cli::render::Args),
    /// Scatter air bubbles inside the pieces of a scene
    Bubbles(cli::bubbles::Args),
    /// Voronoi pre-fracture of a closed mesh (or a cube) into pieces
    Fracture(cli::fracture::Args),
    /// Generate an ice shape (e.g. a melting cube) as a closed mesh
    Shape(cli::shape::Args),
    /// List the scenes shipped inside the binary
    Scenes(cli::scenes::Args),
    /// Assemble rendered frames into a looping GIF
    Gif(cli::gif::Args),
    /// Error against run time and stability of the integrators and the renderer
    Report(cli::report::Args),
}

fn main() {
    let cli = Cli::parse();
    // Ctrl-C, and SIGTERM (what a scheduler sends on a time limit or pre-emption) or SIGHUP:
    // delete the temporaries of files not yet finished (finished ones are kept, and a rerun of
    // `sim` resumes from them), then exit as a shell expects of an interrupt.
    let interrupted = ctrlc::set_handler(|| {
        let _unfinished = icefall::output::remove_unfinished();
        eprintln!("\ninterrupted: finished files are kept, unfinished ones removed");
        std::process::exit(130);
    });
    if let Err(err) = interrupted {
        eprintln!("warning: Ctrl-C will not clean up temporary files ({err})");
    }
    let result = match cli.command {
        Command::Info(a) => cli::info::run(a),
        Command::Sim(a) => cli::sim::run(a),
        Command::Render(a) => cli::render::run(a),
        Command::Bubbles(a) => cli::bubbles::run(a),
        Command::Fracture(a) => cli::fracture::run(a),
        Command::Shape(a) => cli::shape::run(a),
        Command::Scenes(a) => cli::scenes::run(a),
        Command::Gif(a) => cli::gif::run(a),
        Command::Report(a) => cli::report::run(a),
    };
    if let Err(err) = result {
        // One line: the innermost cause carries the file:line:col, outer contexts say what was being done.
        eprintln!("error: {err:#}");
        std::process::exit(1);
    }
}
