//! The `meshcolors` command: bake mesh colors from textured OBJ / glTF assets, inspect them,
//! render them and export them back to UV textures.
//!
//! Every failure is one line on stderr, `meshcolors: <file>: <cause>`, and a documented exit
//! code ([`fail::Exit`]): 0 success, 1 bad input, 2 usage error, 3 backend unavailable, 4 an
//! output cannot be written or `-o` is refused (see [`output`]); SIGINT, SIGTERM and SIGHUP
//! remove the temporary output files, then end the command as the signal would. Progress bars
//! appear only when stderr is a terminal.

mod args;
mod bake;
mod camera;
mod export;
mod fail;
mod info;
mod input;
mod output;
mod png;
mod progress;
mod render;

use std::process::ExitCode;

use clap::Parser;

use crate::args::{Cli, Command};
use crate::fail::Failure;
use crate::progress::Verbosity;

fn main() -> ExitCode {
    // Usage errors exit with clap's code 2 (and `--help` / `--version` with 0).
    let cli = Cli::parse();
    let v = Verbosity { quiet: cli.quiet };
    let done: Result<(), Failure> = match &cli.command {
        Command::Bake(a) => bake::run(a, v),
        Command::Info(a) => info::run(a),
        Command::Render(a) => render::run(a, v),
        Command::ExportTexture(a) => export::run(a, v),
    };
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("{f}");
            f.exit.into()
        }
    }
}
