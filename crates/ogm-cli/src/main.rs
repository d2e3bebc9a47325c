//! The `ogm` command: vectorize an image into a gradient mesh, render a mesh file.

mod compare;
mod export;
mod info;
mod output;
mod render;
mod vectorize;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Whether two paths name the same file (by canonical path when both exist).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// ogm: optimized gradient meshes.
#[derive(Parser, Debug)]
#[command(
    name = "ogm",
    version,
    about = "Turn raster images into editable gradient meshes, and render them"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Vectorize an image (the bundled sample photo when none is given) into a gradient mesh.
    Vectorize(Box<vectorize::Args>),
    /// Render a mesh file to PNG.
    Render(render::Args),
    /// Export a mesh file as PDF, EPS, SVG, .ogm or .ogm.json (or read an SVG mesh gradient
    /// back).
    Export(export::Args),
    /// Measure a render against its image (E_px, RMSE, PSNR, MAE; docs/metrics.md).
    Compare(compare::Args),
    /// Describe a mesh file: meshes, grids, points, bounds, colours, folds, bytes.
    Info(info::Args),
}

/// A failure to report: one line on stderr, exit status 2.
#[derive(Debug)]
pub(crate) struct CliError(pub(crate) String);

impl<E: std::fmt::Display> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError(e.to_string())
    }
}

#[allow(clippy::print_stderr)]
fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind::{
                DisplayHelp, DisplayHelpOnMissingArgumentOrSubcommand, DisplayVersion,
            };
            if matches!(
                e.kind(),
                DisplayHelp | DisplayVersion | DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            // clap's message, first line only (it starts with "error: ").
            let msg = e.to_string();
            eprintln!(
                "{}",
                msg.lines().next().unwrap_or("error: invalid arguments")
            );
            return ExitCode::from(2);
        }
    };
    output::handle_interrupts();
    let result = match cli.command {
        Command::Vectorize(a) => vectorize::run(*a),
        Command::Render(a) => render::run(a),
        Command::Export(a) => export::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Info(a) => info::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError(msg)) => {
            eprintln!("error: {}", msg.lines().next().unwrap_or("failed"));
            ExitCode::from(2)
        }
    }
}
