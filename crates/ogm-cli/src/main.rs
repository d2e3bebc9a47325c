//! The `ogm` command: vectorize images into gradient meshes, render, export, compare,
//! describe and interpolate mesh files. Exit status: 0 success, 1 a failure during the
//! work, 2 bad input or usage, 130 interrupted.

/// `println!` that never panics: standard output closed early (`ogm info X | head -1`) is
/// not a failure of the work, so what is left to say is dropped and the work goes on (the
/// files still written, the exit status the work's); `println!` panics there.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::say_line(format_args!($($arg)*))
    };
}

/// One line on standard output for [`say!`]: a pipe closed early is ignored, another
/// write error (a full disk under `> file`) said once on stderr.
fn say_line(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    use std::sync::atomic::{AtomicBool, Ordering};
    static SAID: AtomicBool = AtomicBool::new(false);
    let mut out = std::io::stdout().lock();
    match out.write_fmt(line).and_then(|()| out.write_all(b"\n")) {
        Err(e)
            if e.kind() != std::io::ErrorKind::BrokenPipe
                && !SAID.swap(true, Ordering::Relaxed) =>
        {
            let _ = writeln!(
                std::io::stderr(),
                "error: cannot write to standard output: {e}"
            );
        }
        _ => {}
    }
}

mod compare;
mod export;
mod info;
mod interpolate;
mod output;
mod progress;
mod render;
mod report;
mod vectorize;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// An error reading `path`, the file named once (`ogm_io::IoError::in_file`: an OS error
/// names it already; `nonexist.ogm: nonexist.ogm: No such file` before).
fn read_error(path: &std::path::Path, e: ogm_io::IoError) -> CliError {
    CliError(e.in_file(path).to_string())
}

/// Whether two paths name the same file: by canonical path, a file that does not exist yet
/// by its directory's canonical path and its name (`./x.png` and `../out/x.png` from `out`
/// are one file).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    let resolved = |p: &std::path::Path| {
        p.canonicalize().ok().or_else(|| {
            let name = p.file_name()?;
            let dir = match p.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => std::path::Path::new("."),
            };
            Some(dir.canonicalize().ok()?.join(name))
        })
    };
    match (resolved(a), resolved(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// ogm: optimized gradient meshes.
#[derive(Parser, Debug)]
#[command(
    name = "ogm",
    version,
    about = "Turn raster images into editable gradient meshes, and render them",
    after_help = "Exit status: 0 success, 1 a failure during the work, 2 bad input or usage, 130 interrupted.\n\nExample:\n  ogm vectorize photo.jpg --report photo.html\n      fit a mesh; photo.ogm.json, photo.ogm.png and a report to open in a browser"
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
    /// Interpolate two meshes of the same topology into frames (PNG, meshes, animated PNG).
    Interpolate(interpolate::Args),
}

/// The most worker threads `--threads` takes.
const MAX_THREADS: usize = 1024;

/// Sets the worker threads of the whole run (rayon's global pool), if asked.
pub(crate) fn set_threads(threads: Option<usize>) -> Result<(), CliError> {
    // The environment's count too: RAYON_NUM_THREADS=100000 hung as --threads did.
    let from_env = || {
        std::env::var("RAYON_NUM_THREADS")
            .ok()
            .and_then(|v| v.trim().parse::<usize>().ok())
            .filter(|&n| n > MAX_THREADS)
    };
    match threads {
        None => match from_env() {
            Some(n) => Err(CliError(format!(
                "RAYON_NUM_THREADS={n}: at most {MAX_THREADS}"
            ))),
            None => Ok(()),
        },
        Some(0) => Err(CliError("--threads 0: must be at least 1".into())),
        // Each thread takes a stack; 100,000 of them exhausted the memory and hung.
        Some(n) if n > MAX_THREADS => {
            Err(CliError(format!("--threads {n}: at most {MAX_THREADS}")))
        }
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| CliError::work(format!("--threads {n}: {e}"))),
    }
}

/// Exit status of a failure during the work (a fit that failed, an output that could not be
/// written).
pub(crate) const EXIT_WORK: u8 = 1;
/// Exit status of bad input or usage (unreadable or invalid files, options out of range,
/// unknown flags).
pub(crate) const EXIT_INPUT: u8 = 2;

/// A failure to report: one line on stderr and an exit status, [`EXIT_INPUT`] unless made
/// with [`CliError::work`].
#[derive(Debug)]
pub(crate) struct CliError {
    /// What went wrong (its first line is printed after `error: `).
    pub(crate) msg: String,
    /// The exit status.
    pub(crate) code: u8,
}

/// A bad-input failure (exit status [`EXIT_INPUT`]); a function named like the type so that
/// `CliError(message)` reads as it did when the type was a one-field tuple struct.
#[allow(non_snake_case)]
pub(crate) fn CliError(msg: String) -> CliError {
    CliError {
        msg,
        code: EXIT_INPUT,
    }
}

impl CliError {
    /// A failure during the work (exit status [`EXIT_WORK`]).
    pub(crate) fn work(msg: impl Into<String>) -> Self {
        CliError {
            msg: msg.into(),
            code: EXIT_WORK,
        }
    }

    /// The same message as a failure during the work.
    pub(crate) fn into_work(self) -> Self {
        CliError::work(self.msg)
    }

    /// A library error of the pipeline, classed: a fit or construction that failed on
    /// acceptable input is a failure during the work; everything else (options, masks,
    /// objects too small for the grid, guides, sizes) is bad input.
    pub(crate) fn from_mesh(e: &ogm_mesh::MeshError) -> Self {
        let msg = e.to_string();
        if mesh_error_is_work(e) {
            CliError::work(msg)
        } else {
            CliError(msg)
        }
    }
}

/// Whether a library error is a failure during the work ([`CliError::from_mesh`]).
pub(crate) fn mesh_error_is_work(e: &ogm_mesh::MeshError) -> bool {
    use ogm_mesh::MeshError as M;
    match e {
        M::InObject { source, .. } => mesh_error_is_work(source),
        M::BadStart { .. } | M::Solve(_) | M::Geometry(_) | M::Raster(_) => true,
        _ => false,
    }
}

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
            // clap's message, its first paragraph on one line (it starts with "error: "; a
            // missing argument's names are on the lines after the first).
            let msg = e.to_string();
            let first: Vec<&str> = msg
                .lines()
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            match first.is_empty() {
                true => eprintln!("error: invalid arguments"),
                false => eprintln!("{}", first.join(" ")),
            }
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
        Command::Interpolate(a) => interpolate::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.msg.lines().next().unwrap_or("failed"));
            ExitCode::from(e.code)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ogm_mesh::{MeshError, StartProblem};

    #[test]
    fn library_errors_are_classed_as_work_or_input() {
        let work = MeshError::BadStart {
            level: 0,
            problem: StartProblem::BorderOrder,
        };
        let input = MeshError::Object("too small".into());
        assert_eq!(CliError::from_mesh(&work).code, EXIT_WORK);
        assert_eq!(CliError::from_mesh(&input).code, EXIT_INPUT);
        let nested = |source| MeshError::InObject {
            object: 1,
            from: None,
            source: Box::new(source),
        };
        assert_eq!(CliError::from_mesh(&nested(work)).code, EXIT_WORK);
        assert_eq!(CliError::from_mesh(&nested(input)).code, EXIT_INPUT);
        assert_eq!(CliError("x".into()).code, EXIT_INPUT);
        assert_eq!(CliError("x".into()).into_work().code, EXIT_WORK);
    }
}
