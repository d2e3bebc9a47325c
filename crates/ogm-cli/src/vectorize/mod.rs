//! `ogm vectorize [IMAGE|DIR]... [--mask MASK.png]... [--labels LABELS.png] [--guides G.svg|G.json]
//! [--corners X,Y,X,Y,X,Y,X,Y] [--no-fill-holes] [--grid CxR] [--iterations N] [--levels N]
//! [--lambda L] [--beta B] [--outline MU] [--colors free|sampled] [-v|-q] [--threads N] [--out-dir DIR]
//! [-o OUT.ogm.json|OUT.ogm] [--quality Q] [--png OUT.png] [--pdf OUT.pdf] [--eps OUT.eps]
//! [--svg OUT.svg] [--report OUT.html] [--tolerance LEVELS]`.
//!
//! One image (or none: the bundled sample photo) writes the outputs named by the flags;
//! several images, or a directory of them, are a batch: each image's mesh and render go to
//! `--out-dir` named after it, images are vectorized in parallel, each gets one summary line
//! and the batch a final table; an image that fails says why and the others go on (the
//! exit status is then that of the failures, 2 for bad input, 1 for a failure of the work).

use std::fmt;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;

use ogm_mesh::fit::FitOptions;
use ogm_mesh::geom::glam::DVec2;
use ogm_mesh::metrics::{compare_render, Metrics};
use ogm_mesh::pipeline::{
    vectorize, vectorize_within_size, AdaptiveOptions, Event, Objects, RegionReport,
    SizeRefinement, StopReason, VectorizeOptions,
};
use ogm_mesh::{Artwork, Detail, MeshError, ObjectSource, RegionOptions};
use ogm_mesh::{Guides, InitOptions, InitWarning};
use ogm_raster::{Image, LoadOptions, Mask};

use crate::export::Format;
use crate::progress::{JobProgress, Progress};
use crate::CliError;

mod args;
mod image;
mod warnings;

pub(crate) use self::args::Args;
use self::args::{Colors, Grid};
pub(crate) use self::image::Trace;
use self::image::{flag_error, vectorize_image};

/// The bundled sample photo (`fixtures/coffee.png`, CC0; see `fixtures/PROVENANCE.md`).
const SAMPLE: &[u8] = include_bytes!("../../../../fixtures/coffee.png");
const SAMPLE_STEM: &str = "coffee";

/// Everything one image's work needs besides the image: checked once for the whole run.
struct Settings {
    options: VectorizeOptions,
    split: ogm_io::SplitOptions,
    quality: crate::export::Quality,
    /// `--max-bytes`: the `.ogm` file's most bytes.
    max_bytes: Option<usize>,
    verbose: bool,
    quiet: bool,
    max_pixels: u64,
    masks: Vec<PathBuf>,
    labels: Option<PathBuf>,
    guides: Option<PathBuf>,
    corners: Option<[DVec2; 4]>,
    /// How a photo without mask, labels or alpha is cut into regions; `None` with
    /// `--frame`.
    regions: Option<RegionOptions>,
    /// The command line, for the report's "settings to reproduce".
    command: String,
}

/// Where an image comes from.
enum Source {
    /// The bundled sample photo.
    Sample,
    /// A file.
    File(PathBuf),
}

/// One image's work: its source and its outputs.
struct Job {
    source: Source,
    /// What it is called in messages and outputs.
    stem: String,
    mesh: PathBuf,
    png: PathBuf,
    exports: Vec<(PathBuf, Format)>,
    report: Option<PathBuf>,
}

/// What one image's work made, for its summary line and the batch table.
pub(crate) struct Done {
    stem: String,
    what: String,
    points: usize,
    iterations: usize,
    seconds: f64,
    metrics: Metrics,
    mesh: PathBuf,
    /// The mesh file's bytes.
    mesh_size: usize,
    png: PathBuf,
}

impl Done {
    fn summary(&self) -> String {
        format!(
            "{}: {} ({} points), {} LM iterations, {:.2} s; E_px {:.2}, PSNR {:.2} dB on {} pixels; wrote {} ({} bytes) and {}",
            self.stem,
            self.what,
            self.points,
            self.iterations,
            self.seconds,
            self.metrics.e_px,
            self.metrics.psnr,
            self.metrics.pixels,
            self.mesh.display(),
            self.mesh_size,
            self.png.display()
        )
    }
}

/// File extensions a directory batch picks up (lower case).
const IMAGE_EXTENSIONS: &[&str] = &["png", "jpg", "jpeg", "webp", "tif", "tiff", "bmp", "gif"];

/// Image extensions a directory batch does not read but says it skipped (a phone's HEIC).
const UNREAD_EXTENSIONS: &[&str] = &["heic", "heif", "avif", "jxl", "psd"];

/// Image files in a directory (by extension: PNG, JPEG, WebP, TIFF, BMP, GIF; not ogm's own
/// renders, `*.ogm.png`), sorted by name, and what to say of the images skipped as
/// formats ogm does not read ([`UNREAD_EXTENSIONS`]).
fn images_in(dir: &Path) -> Result<(Vec<PathBuf>, Option<String>), CliError> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| CliError(format!("{}: {e}", dir.display())))?;
    let mut found = Vec::new();
    let mut unread = 0;
    for e in entries {
        let path = e
            .map_err(|e| CliError(format!("{}: {e}", dir.display())))?
            .path();
        let ext = path
            .extension()
            .and_then(|x| x.to_str())
            .map(str::to_ascii_lowercase);
        let render = path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.to_ascii_lowercase().ends_with(".ogm.png"));
        if path.is_file()
            && !render
            && ext
                .as_deref()
                .is_some_and(|x| IMAGE_EXTENSIONS.contains(&x))
        {
            found.push(path);
        } else if path.is_file()
            && ext
                .as_deref()
                .is_some_and(|x| UNREAD_EXTENSIONS.contains(&x))
        {
            unread += 1;
        }
    }
    let skipped = match unread {
        0 => String::new(),
        n => format!(
            "{n} HEIC, AVIF, JPEG XL or PSD file(s) skipped (ogm does not read them: convert \
             them to PNG or JPEG)"
        ),
    };
    if found.is_empty() {
        return Err(CliError(format!(
            "{}: no image (PNG, JPEG, WebP, TIFF, BMP, GIF) in this directory{}",
            dir.display(),
            if skipped.is_empty() {
                String::new()
            } else {
                format!("; {skipped}")
            }
        )));
    }
    found.sort();
    let skipped = (!skipped.is_empty()).then(|| format!("{}: {skipped}", dir.display()));
    Ok((found, skipped))
}

#[allow(clippy::print_stderr)]
pub(crate) fn run(args: Args) -> Result<(), CliError> {
    // Everything that can be checked before the work is: the options, the outputs.
    let mut options = VectorizeOptions::default();
    let grid = args.grid.unwrap_or(Grid(InitOptions::DEFAULT_GRID));
    options.init.cols = grid.0 .0;
    options.init.rows = grid.0 .1;
    // The default grid is a most: an object too small for it gets a grid it carries.
    options.init.reduce_grid = args.grid.is_none();
    options.init.fill_holes = !args.no_fill_holes;
    options.init.split = !args.no_split;
    options.fit = FitOptions {
        iterations: args.iterations,
        lambda: args.lambda,
        beta: args.beta,
        outline: args.outline,
        free_colors: args.free_colors || args.colors == Some(Colors::Free),
        levels: args.levels,
        ..options.fit
    };
    if args.target_psnr.is_some() || args.max_points.is_some() {
        if args.grid.is_none() {
            options.init.patch_extent = Some(AdaptiveOptions::START_PATCH_EXTENT);
        }
        options.adaptive = Some(AdaptiveOptions {
            target_psnr: args.target_psnr,
            max_points: args.max_points,
            ..AdaptiveOptions::DEFAULT
        });
    }
    options.validate().map_err(flag_error)?;
    if args.max_bytes == Some(0) {
        return Err(CliError("--max-bytes 0: must be at least 1".into()));
    }
    // A size budget is the compact file's: the mesh is written as `.ogm`.
    let mesh_ext = match args.max_bytes {
        Some(_) => "ogm",
        None => "ogm.json",
    };
    let regions = match args.frame {
        true => None,
        false => {
            let mut r = args.detail.options();
            if let Some(g) = args.grid {
                r.background = g.0;
                r.background_takes_region = false;
            }
            r.work_pixels = args.work_pixels;
            r.free_colors = args.colors != Some(Colors::Sampled);
            r.refit_background = args.refit_background;
            if let Some(n) = args.spots {
                r.max_spots = n;
            }
            r.validate().map_err(flag_error)?;
            Some(r)
        }
    };
    crate::set_threads(args.threads)?;
    let settings = Settings {
        options,
        split: crate::export::split_options(args.tolerance)?,
        quality: args.quality,
        max_bytes: args.max_bytes,
        verbose: args.verbose,
        quiet: args.quiet,
        max_pixels: args.max_pixels,
        masks: args.mask.clone(),
        labels: args.labels.clone(),
        guides: args.guides.clone(),
        corners: args.corners,
        regions,
        command: command_line(),
    };
    if let Some(d) = &args.out_dir {
        if !d.exists() {
            return Err(CliError(format!(
                "--out-dir {}: the directory does not exist (outputs never create directories)",
                d.display()
            )));
        }
        if !d.is_dir() {
            return Err(CliError(format!(
                "--out-dir {}: not a directory",
                d.display()
            )));
        }
    }
    let in_dir = |name: String| match &args.out_dir {
        Some(d) => d.join(name),
        None => PathBuf::from(name),
    };
    let batch = args.images.len() > 1 || args.images.iter().any(|p| p.is_dir());
    let jobs: Vec<Job> = if batch {
        let mut files = Vec::new();
        for p in &args.images {
            if p.is_dir() {
                let (found, skipped) = images_in(p)?;
                files.extend(found);
                if let Some(s) = skipped.filter(|_| !args.quiet) {
                    eprintln!("warning: {s}");
                }
            } else {
                files.push(p.clone());
            }
        }
        let one_image = [
            (args.output.is_some(), "-o"),
            (args.png.is_some(), "--png"),
            (args.pdf.is_some(), "--pdf"),
            (args.eps.is_some(), "--eps"),
            (args.svg.is_some(), "--svg"),
            (args.report.is_some(), "--report"),
            (!args.mask.is_empty(), "--mask"),
            (args.labels.is_some(), "--labels"),
            (args.guides.is_some(), "--guides"),
            (args.corners.is_some(), "--corners"),
        ];
        if let Some((_, flag)) = one_image.iter().find(|(given, _)| *given) {
            return Err(CliError(format!(
                "{flag} names one image's file; a batch of {} images writes <stem>.ogm.json and <stem>.ogm.png in --out-dir",
                files.len()
            )));
        }
        // Images of the same stem (`apple.jpg`, `apple.png`) are named by their whole
        // file names instead, so that their outputs differ.
        let stems = files
            .iter()
            .map(|p| stem_of(p))
            .collect::<Result<Vec<_>, _>>()?;
        let mut count: std::collections::HashMap<&str, usize> = Default::default();
        for s in &stems {
            *count.entry(s.as_str()).or_default() += 1;
        }
        let shared = |s: &String| count[s.as_str()] > 1;
        let names: Vec<String> = files
            .iter()
            .zip(&stems)
            .map(
                |(p, s)| match (shared(s), p.file_name().and_then(|n| n.to_str())) {
                    (true, Some(name)) => name.to_string(),
                    _ => s.clone(),
                },
            )
            .collect();
        files
            .into_iter()
            .zip(names)
            .map(|(p, stem)| {
                Ok(Job {
                    mesh: in_dir(format!("{stem}.{mesh_ext}")),
                    png: in_dir(format!("{stem}.ogm.png")),
                    source: Source::File(p),
                    stem,
                    exports: Vec::new(),
                    report: None,
                })
            })
            .collect::<Result<_, CliError>>()?
    } else {
        let (source, stem) = match args.images.first() {
            Some(p) => (Source::File(p.clone()), stem_of(p)?),
            None => (Source::Sample, SAMPLE_STEM.to_string()),
        };
        vec![Job {
            mesh: args
                .output
                .clone()
                .unwrap_or_else(|| in_dir(format!("{stem}.{mesh_ext}"))),
            png: args
                .png
                .clone()
                .unwrap_or_else(|| in_dir(format!("{stem}.ogm.png"))),
            exports: [
                (&args.pdf, Format::Pdf),
                (&args.eps, Format::Eps),
                (&args.svg, Format::Svg),
            ]
            .into_iter()
            .filter_map(|(p, f)| p.clone().map(|p| (p, f)))
            .collect(),
            report: args.report.clone(),
            source,
            stem,
        }]
    };
    let inputs: Vec<&PathBuf> = jobs
        .iter()
        .filter_map(|j| match &j.source {
            Source::File(p) => Some(p),
            Source::Sample => None,
        })
        .chain(args.mask.iter())
        .chain(args.labels.iter())
        .chain(args.guides.iter())
        .collect();
    let outputs: Vec<&PathBuf> = jobs
        .iter()
        .flat_map(|j| {
            [&j.mesh, &j.png]
                .into_iter()
                .chain(j.exports.iter().map(|e| &e.0))
                .chain(j.report.iter())
        })
        .collect();
    crate::output::check(&inputs, &outputs)?;
    if let (Some(p), Some(n)) = (&args.output, args.max_bytes) {
        if !ogm_io::is_ogm_path(p) {
            return Err(CliError(format!(
                "{}: --max-bytes {n} keeps the .ogm file within {n} bytes; name -o X.ogm",
                p.display()
            )));
        }
    }
    if let Some(p) = &args.output {
        let name = p.to_string_lossy().to_ascii_lowercase();
        if !(name.ends_with(".json") || name.ends_with(".ogm")) {
            return Err(CliError(format!(
                "{}: -o names the mesh file, .ogm.json (any .json) or .ogm (--png, --pdf, --eps \
                 and --svg write the other formats)",
                p.display()
            )));
        }
    }
    for (path, flag, format, ext) in [
        (&args.png, "--png", "PNG", &["png"][..]),
        (&args.pdf, "--pdf", "PDF", &["pdf"][..]),
        (&args.eps, "--eps", "EPS", &["eps", "ps"][..]),
        (&args.svg, "--svg", "SVG", &["svg", "svgz"][..]),
    ] {
        if let Some(p) = path {
            crate::output::check_extension(p, flag, format, ext)?;
        }
    }

    let progress = Progress::new(!settings.quiet && !settings.verbose, jobs.len());
    if !batch {
        let done = vectorize_job(&jobs[0], &settings, &progress);
        progress.finish();
        let done = done?;
        if !settings.quiet {
            say!("{}", done.summary());
        }
        return Ok(());
    }
    let results: Vec<Result<Done, CliError>> = jobs
        .par_iter()
        .map(|job| {
            let r = vectorize_job(job, &settings, &progress);
            progress.suspend(|| match &r {
                Ok(done) if !settings.quiet => say!("{}", done.summary()),
                Ok(_) => {}
                Err(e) => eprintln!(
                    "error: {}",
                    named(&job_path(job), &e.msg)
                        .msg
                        .lines()
                        .next()
                        .unwrap_or("")
                ),
            });
            r
        })
        .collect();
    progress.finish();
    if !settings.quiet {
        say!("{}", batch_table(&jobs, &results));
    }
    let failed: Vec<&Job> = jobs
        .iter()
        .zip(&results)
        .filter(|(_, r)| r.is_err())
        .map(|(j, _)| j)
        .collect();
    if failed.is_empty() {
        return Ok(());
    }
    let code = results
        .iter()
        .filter_map(|r| r.as_ref().err().map(|e| e.code))
        .max()
        .unwrap_or(crate::EXIT_WORK);
    Err(CliError {
        msg: format!(
            "{} of {} images failed: {}",
            failed.len(),
            jobs.len(),
            failed
                .iter()
                .map(|j| job_path(j).display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        code,
    })
}

/// The image file of a job (the sample's name for the bundled photo).
fn job_path(job: &Job) -> PathBuf {
    match &job.source {
        Source::File(p) => p.clone(),
        Source::Sample => PathBuf::from(format!("{SAMPLE_STEM}.png")),
    }
}

/// The batch's final table (Markdown), in the order the images were given.
fn batch_table(jobs: &[Job], results: &[Result<Done, CliError>]) -> String {
    let mut t = String::from("| image | mesh | points | PSNR dB | E_px | time s | result |\n|---|---|---|---|---|---|---|");
    let (mut ok, mut seconds) = (0, 0.0);
    for (job, r) in jobs.iter().zip(results) {
        let name = job_path(job).display().to_string();
        t.push('\n');
        match r {
            Ok(d) => {
                ok += 1;
                seconds += d.seconds;
                t.push_str(&format!(
                    "| {name} | {} | {} | {:.2} | {:.2} | {:.2} | wrote {} |",
                    d.what,
                    d.points,
                    d.metrics.psnr,
                    d.metrics.e_px,
                    d.seconds,
                    d.mesh.display()
                ));
            }
            Err(e) => t.push_str(&format!(
                "| {name} | – | – | – | – | – | failed (exit {}): {} |",
                e.code,
                e.msg.lines().next().unwrap_or("").replace('|', "\\|")
            )),
        }
    }
    t.push_str(&format!(
        "\n{ok} of {} images vectorized, {seconds:.2} s of work",
        jobs.len()
    ));
    t
}

/// The command line as typed (the program as `ogm`, arguments with spaces quoted), for the
/// report.
fn command_line() -> String {
    std::iter::once("ogm".to_string())
        .chain(std::env::args().skip(1))
        .map(|a| {
            if a.is_empty() || a.contains(|c: char| c.is_whitespace() || "'\"$\\".contains(c)) {
                format!("'{}'", a.replace('\'', "'\\''"))
            } else {
                a
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Vectorizes one image and writes its outputs.
#[allow(clippy::print_stderr)]
fn vectorize_job(job: &Job, s: &Settings, progress: &Progress) -> Result<Done, CliError> {
    let start = Instant::now();
    let bar = progress.job(&job.stem);
    let result = vectorize_image(job, s, &bar, start);
    bar.finish();
    let (done, notes, warnings, said) = result?;
    if !s.quiet {
        let who = match progress.batch() {
            true => format!("{}: ", job_path(job).display()),
            false => String::new(),
        };
        progress.suspend(|| {
            for w in &warnings {
                eprintln!("warning: {who}{w}");
            }
            for n in &said {
                eprintln!("{who}{n}");
            }
            for n in &notes {
                say!("{n}");
            }
        });
    }
    Ok(done)
}

/// An error about the file `path`.
fn named(path: &Path, e: impl std::fmt::Display) -> CliError {
    let (msg, name) = (e.to_string(), path.display().to_string());
    if msg.contains(&name) {
        CliError(msg)
    } else {
        CliError(format!("{name}: {msg}"))
    }
}

fn stem_of(p: &Path) -> Result<String, CliError> {
    p.file_stem()
        .and_then(|s| s.to_str())
        .map(|s| s.to_string())
        .ok_or_else(|| {
            CliError(format!(
                "{}: cannot name outputs after this file",
                p.display()
            ))
        })
}
