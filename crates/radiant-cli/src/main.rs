//! The `radiant` command-line tool.
//!
//! ```text
//! radiant inspect [SCENE]     describe a scene: entities, lights, materials, triangles, bounds
//! ```
//!
//! Without a SCENE, commands use the showcase embedded in the binary. Errors go to stderr with
//! the file, line, column and field, and the exit status is non-zero; no input makes the tool
//! panic.

mod inspect;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "radiant",
    version,
    about = "radiant: describe and render scenes with the classic techniques of realistic rendering",
    long_about = "radiant: describe and render scenes with the classic techniques of realistic \
                  rendering.\n\nEvery command takes an optional SCENE, a TOML scene file (see \
                  assets/scenes/showcase.toml for the format). Without one it uses the showcase \
                  scene built into the binary."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Describe a scene: its camera, lights, materials, and each entity's shading model,
    /// triangle count and world-space bounds.
    ///
    /// The file is parsed and validated exactly as a renderer would load it, so `inspect` is
    /// also the quickest way to check a scene file: a bad file prints the error (file, line,
    /// column, field, and a suggestion for a misspelt name) and exits with status 1.
    Inspect {
        /// The scene file (.toml). Default: the embedded showcase.
        scene: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect { scene } => inspect::run(scene.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
