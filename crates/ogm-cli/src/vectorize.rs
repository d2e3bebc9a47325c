//! `ogm vectorize [IMAGE|DIR]... [--mask MASK.png]... [--labels LABELS.png] [--guides G.svg|G.json]
//! [--corners X,Y,X,Y,X,Y,X,Y] [--no-fill-holes] [--grid CxR] [--iterations N] [--levels N]
//! [--lambda L] [--beta B] [--free-colors] [-v|-q] [--threads N] [--out-dir DIR]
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
use ogm_mesh::pipeline::{vectorize, AdaptiveOptions, Event, Objects, VectorizeOptions};
use ogm_mesh::{Artwork, Detail, MeshError, ObjectSource, RegionOptions};
use ogm_mesh::{Guides, InitOptions};
use ogm_raster::{Image, LoadOptions, Mask};

use crate::export::Format;
use crate::progress::{JobProgress, Progress};
use crate::CliError;

/// The bundled sample photo (`fixtures/coffee.png`, CC0; see `fixtures/PROVENANCE.md`).
const SAMPLE: &[u8] = include_bytes!("../../../fixtures/coffee.png");
const SAMPLE_STEM: &str = "coffee";

/// Arguments of `ogm vectorize`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  ogm vectorize photo.jpg --grid 12x12 --report photo.html
      fit a 12x12 mesh; write photo.ogm.json, photo.ogm.png and a visual report
  ogm vectorize photos/ --out-dir meshes/ --threads 2
      vectorize every PNG and JPEG of photos/ into meshes/, a summary table at the end")]
pub(crate) struct Args {
    /// Images (PNG or JPEG) or directories of them; the bundled sample photo when omitted.
    /// More than one image, or a directory, is a batch (outputs in --out-dir).
    images: Vec<PathBuf>,
    /// Object mask (PNG, grey >= 128 = object), same size as the image. Repeat for
    /// several objects: later masks paint over earlier ones; each separate part of a mask
    /// gets its own mesh.
    #[arg(long)]
    mask: Vec<PathBuf>,
    /// Label image (PNG): one mesh per non-zero label, in increasing label order.
    #[arg(long, conflicts_with = "mask")]
    labels: Option<PathBuf>,
    /// Guide file (SVG or JSON): corners, mesh-line clicks, vector lines, boundary
    /// (see docs/init.md).
    #[arg(long)]
    guides: Option<PathBuf>,
    /// The four boundary corners, `x,y,x,y,x,y,x,y` in pixels (overrides the guides').
    #[arg(long, value_parser = parse_corners, allow_hyphen_values = true)]
    corners: Option<[DVec2; 4]>,
    /// Refuse masks with holes instead of filling them (with a warning).
    #[arg(long)]
    no_fill_holes: bool,
    /// Keep one mesh per object even where its Coons patch folds (by default such an
    /// object is split into parts, one mesh each; see docs/init.md).
    #[arg(long)]
    no_split: bool,
    /// Without a mask, labels or alpha: how finely the photo is cut into regions, one mesh
    /// each over a background mesh (low, medium, high; see docs/regions.md).
    #[arg(long, value_parser = parse_detail, default_value = "medium", conflicts_with_all = ["mask", "labels", "frame"])]
    detail: Detail,
    /// Fit one mesh to the whole frame (or the alpha channel's object) instead of cutting
    /// the photo into regions.
    #[arg(long, conflicts_with_all = ["mask", "labels"])]
    frame: bool,
    /// Patches, columns x rows [default: 10x10; with --target-psnr or --max-points, a
    /// coarse grid from each object's size, refined; for a photo cut into regions, the
    /// background mesh's grid]
    #[arg(long, value_parser = parse_grid, allow_hyphen_values = true)]
    grid: Option<Grid>,
    /// The mesh file to write (default: <image stem>.ogm.json in the current directory);
    /// a name ending in .ogm writes the compact binary form.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Quantisation level of a .ogm output, 1 … 12: each level down doubles every step
    /// (about one bit a number less, twice the error); see docs/format.md.
    #[arg(long, default_value_t = ogm_io::Quantization::DEFAULT_QUALITY, allow_negative_numbers = true)]
    quality: u8,
    /// The rendered PNG to write (default: <image stem>.ogm.png in the current directory).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Also write the mesh as PDF (type-7 mesh shading).
    #[arg(long)]
    pdf: Option<PathBuf>,
    /// Also write the mesh as EPS (LanguageLevel 3 shfill).
    #[arg(long)]
    eps: Option<PathBuf>,
    /// Also write the mesh as SVG 2 mesh gradients (Inkscape).
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Most Levenberg–Marquardt iterations per pyramid level (0: the initial mesh, unfitted).
    #[arg(long, default_value_t = FitOptions::DEFAULT.iterations, allow_negative_numbers = true)]
    iterations: usize,
    /// Gaussian-pyramid levels of the coarse-to-fine fit, 1 to 8 (default: as many as keep
    /// the mesh's median patch at least 8 pixels across, see docs/fit.md).
    #[arg(long)]
    levels: Option<usize>,
    /// Smoothness weight λ (paper Eq. 5).
    #[arg(long, default_value_t = FitOptions::DEFAULT.lambda, allow_negative_numbers = true)]
    lambda: f64,
    /// Weight β of the vector lines drawn in --guides (paper Eq. 6).
    #[arg(long, default_value_t = FitOptions::DEFAULT.beta, allow_negative_numbers = true)]
    beta: f64,
    /// Refine adaptively after the fit: insert mesh lines where the error is largest until
    /// the PSNR on the objects reaches this many dB (see docs/fit.md, Adaptive meshes).
    #[arg(long, allow_negative_numbers = true)]
    target_psnr: Option<f64>,
    /// Refine adaptively, up to this many control points per object.
    #[arg(long)]
    max_points: Option<usize>,
    /// Print the fit's progress (one line per LM iteration) on stderr.
    #[arg(short, long)]
    verbose: bool,
    /// Print only errors: no progress, warnings or summary.
    #[arg(short, long, conflicts_with = "verbose")]
    quiet: bool,
    /// Worker threads (default: one per core); the outputs are the same for any count.
    #[arg(long)]
    threads: Option<usize>,
    /// Directory of the outputs named after each image (default: the current directory).
    #[arg(long)]
    out_dir: Option<PathBuf>,
    /// Also write a self-contained HTML report: input, reconstruction, mesh overlay, error
    /// heat map, metrics, energy per LM iteration, warnings and the settings.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Fit point colours as unknowns instead of sampling them from the image.
    #[arg(long)]
    free_colors: bool,
    /// Refuse images (and masks, label images) of more pixels than this, checked from the
    /// file's header before decoding.
    #[arg(long, default_value_t = LoadOptions::DEFAULT_MAX_PIXELS)]
    max_pixels: u64,
    /// Colour tolerance of the PDF/EPS/SVG sub-patches, in 8-bit levels.
    #[arg(long, default_value_t = crate::export::default_tolerance(), allow_negative_numbers = true)]
    tolerance: f64,
}

/// A grid of patches, `COLSxROWS`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Grid((usize, usize));

impl fmt::Display for Grid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{}", self.0 .0, self.0 .1)
    }
}

fn parse_grid(s: &str) -> Result<Grid, String> {
    crate::render::parse_size(s).map(Grid)
}

/// Everything one image's work needs besides the image: checked once for the whole run.
struct Settings {
    options: VectorizeOptions,
    split: ogm_io::SplitOptions,
    quant: ogm_io::Quantization,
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
    png: PathBuf,
}

impl Done {
    fn summary(&self) -> String {
        format!(
            "{}: {} ({} points), {} LM iterations, {:.2} s; E_px {:.2}, PSNR {:.2} dB on {} pixels; wrote {} and {}",
            self.stem,
            self.what,
            self.points,
            self.iterations,
            self.seconds,
            self.metrics.e_px,
            self.metrics.psnr,
            self.metrics.pixels,
            self.mesh.display(),
            self.png.display()
        )
    }
}

/// Image files in a directory (PNG and JPEG by extension), sorted by name.
fn images_in(dir: &Path) -> Result<Vec<PathBuf>, CliError> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| CliError(format!("{}: {e}", dir.display())))?;
    let mut found = Vec::new();
    for e in entries {
        let path = e
            .map_err(|e| CliError(format!("{}: {e}", dir.display())))?
            .path();
        let ext = path
            .extension()
            .and_then(|x| x.to_str())
            .map(str::to_ascii_lowercase);
        if path.is_file() && matches!(ext.as_deref(), Some("png" | "jpg" | "jpeg")) {
            found.push(path);
        }
    }
    if found.is_empty() {
        return Err(CliError(format!(
            "{}: no PNG or JPEG image in this directory",
            dir.display()
        )));
    }
    found.sort();
    Ok(found)
}

#[allow(clippy::print_stdout, clippy::print_stderr)]
pub(crate) fn run(args: Args) -> Result<(), CliError> {
    // Everything that can be checked before the work is: the options, the outputs.
    let mut options = VectorizeOptions::default();
    let grid = args.grid.unwrap_or(Grid(InitOptions::DEFAULT_GRID));
    options.init.cols = grid.0 .0;
    options.init.rows = grid.0 .1;
    options.init.fill_holes = !args.no_fill_holes;
    options.init.split = !args.no_split;
    options.fit = FitOptions {
        iterations: args.iterations,
        lambda: args.lambda,
        beta: args.beta,
        free_colors: args.free_colors,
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
    let regions = match args.frame {
        true => None,
        false => {
            let mut r = args.detail.options();
            if let Some(g) = args.grid {
                r.background = g.0;
            }
            Some(r)
        }
    };
    crate::set_threads(args.threads)?;
    let settings = Settings {
        options,
        split: crate::export::split_options(args.tolerance)?,
        quant: crate::export::quantization(args.quality)?,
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
                files.extend(images_in(p)?);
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
        files
            .into_iter()
            .map(|p| {
                let stem = stem_of(&p)?;
                Ok(Job {
                    mesh: in_dir(format!("{stem}.ogm.json")),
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
                .unwrap_or_else(|| in_dir(format!("{stem}.ogm.json"))),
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

    let progress = Progress::new(!settings.quiet && !settings.verbose, jobs.len());
    if !batch {
        let done = vectorize_job(&jobs[0], &settings, &progress);
        progress.finish();
        let done = done?;
        if !settings.quiet {
            println!("{}", done.summary());
        }
        return Ok(());
    }
    let results: Vec<Result<Done, CliError>> = jobs
        .par_iter()
        .map(|job| {
            let r = vectorize_job(job, &settings, &progress);
            progress.suspend(|| match &r {
                Ok(done) if !settings.quiet => println!("{}", done.summary()),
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
        println!("{}", batch_table(&jobs, &results));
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
#[allow(clippy::print_stdout, clippy::print_stderr)]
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
                println!("{n}");
            }
        });
    }
    Ok(done)
}

/// What one image's work made: its summary, the lines for stdout (exports written), its
/// warnings and the other lines for stderr (the adaptive refinement's).
type Made = (Done, Vec<String>, Vec<String>, Vec<String>);

/// The LM energy of every iteration, per object: `(level, iteration, energy, accepted)`.
pub(crate) type Trace = Vec<Vec<(usize, usize, f64, bool)>>;

#[allow(clippy::print_stderr)]
fn vectorize_image(
    job: &Job,
    s: &Settings,
    bar: &JobProgress<'_>,
    start: Instant,
) -> Result<Made, CliError> {
    let limits = LoadOptions {
        max_pixels: s.max_pixels,
    };
    let image = match &job.source {
        Source::File(p) => Image::load_with(p, &limits)?,
        Source::Sample => Image::decode(SAMPLE)?,
    };
    let mut masks = Vec::new();
    for p in &s.masks {
        masks.push(Mask::load_for(p, &image).map_err(|e| named(p, e))?);
    }
    let labels = match &s.labels {
        Some(p) => Some(Image::load_with(p, &limits).map_err(|e| named(p, e))?),
        None => None,
    };
    let mut guides = match &s.guides {
        Some(p) => ogm_io::read_guides(p)?,
        None => Guides::default(),
    };
    if s.corners.is_some() {
        guides.corners = s.corners;
    }
    let objects = match (&labels, masks.is_empty()) {
        (Some(l), _) => Objects::Labels(l),
        (None, false) => Objects::Masks(&masks),
        (None, true) => match &s.regions {
            Some(r) if !places_objects(&guides) && !has_cutout(&image) => Objects::Regions(r),
            _ => Objects::Auto,
        },
    };
    bar.stage("building the initial meshes");
    let verbose = s.verbose;
    let trace: Mutex<Trace> = Mutex::new(Vec::new());
    let result = vectorize(&image, objects, &guides, &s.options, |event| {
        bar.event(&event);
        if let Event::Iteration { object, progress } = event {
            if let Ok(mut t) = trace.lock() {
                if t.len() <= object {
                    t.resize(object + 1, Vec::new());
                }
                let it = progress.iteration;
                t[object].push((progress.level, it.iteration, it.cost, it.accepted));
            }
        }
        if let (
            true,
            Event::Refined {
                object,
                step,
                points,
                psnr,
            },
        ) = (verbose, event)
        {
            eprintln!(
                "object {} refinement step {step}: {points} points, PSNR {psnr:.2} dB",
                object + 1
            );
        }
        if let (true, Event::Iteration { object, progress }) = (verbose, event) {
            let it = progress.iteration;
            let step = match (it.accepted, it.trial_cost) {
                (true, _) => "accepted".to_string(),
                (false, Some(t)) => format!("rejected (trial energy {t:.6e})"),
                (false, None) => "rejected (trial mesh folds)".to_string(),
            };
            eprintln!(
                "object {} level {} iteration {}: energy {:.6e}, step {step}, damping {:.1e}",
                object + 1,
                progress.level,
                it.iteration,
                it.cost,
                it.damping
            );
        }
        ControlFlow::Continue(())
    })
    .map_err(|e| mask_error(e, &s.masks))?;
    bar.stage("rendering and writing");
    let several = result.objects.len() > 1;
    let mut warnings = Vec::new();
    // A photo cut into regions: the regions' own warnings (a slight fold, a border
    // followed) are the method's business, not the user's; the background's are kept.
    let warned = match result.regions {
        Some(_) => 1,
        None => result.objects.len(),
    };
    for (k, o) in result.objects.iter().enumerate().take(warned) {
        for w in &o.warnings {
            warnings.push(if several {
                format!("object {}: {w}", k + 1)
            } else {
                w.to_string()
            });
        }
    }
    let art = &result.artwork;
    // The fit made these numbers: a failure from here on is one of the work.
    let work = |e: &dyn fmt::Display| CliError::work(e.to_string());
    ogm_io::validate(art).map_err(|e| work(&e))?;
    let coverage = result.coverage.as_ref().map(Mask::data);
    let (rgba, m) = render_and_compare(art, &image, coverage).map_err(CliError::into_work)?;
    let (w, h) = (art.width as usize, art.height as usize);
    let rendered = ogm_raster::encode_png_u8(w, h, 4, &rgba).map_err(|e| work(&e))?;
    // All bytes are made before the first file is written.
    let mesh_bytes = if ogm_io::is_ogm_path(&job.mesh) {
        ogm_io::to_ogm(art, &s.quant).map_err(|e| work(&e))?
    } else {
        ogm_io::to_json_string(art).into_bytes()
    };
    let mut files: Vec<(PathBuf, Vec<u8>)> =
        vec![(job.mesh.clone(), mesh_bytes), (job.png.clone(), rendered)];
    let mut notes = Vec::new();
    for (path, format) in &job.exports {
        let (bytes, rep) =
            crate::export::encode(art, *format, &s.split, &s.quant).map_err(CliError::into_work)?;
        if let Some(rep) = rep {
            notes.push(format!(
                "wrote {}: {}",
                path.display(),
                crate::export::describe(&rep)
            ));
        }
        files.push((path.clone(), bytes));
    }
    let trace = trace.into_inner().unwrap_or_default();
    if let Some(path) = &job.report {
        let html = crate::report::html(&crate::report::Input {
            name: &job.stem,
            image: &image,
            rgba: &rgba,
            result: &result,
            metrics: &m,
            trace: &trace,
            warnings: &warnings,
            command: &s.command,
            options: &s.options,
            seconds: start.elapsed().as_secs_f64(),
        })
        .map_err(CliError::into_work)?;
        files.push((path.clone(), html.into_bytes()));
        notes.push(format!("wrote {}", path.display()));
    }
    crate::output::write_all(&files)?;
    let mut said = Vec::new();
    for (k, o) in result.objects.iter().enumerate() {
        if let Some(a) = &o.adaptive {
            let who = if several {
                format!("object {}: ", k + 1)
            } else {
                String::new()
            };
            // A target not reached is said with how far it got.
            let short = match s.options.adaptive.and_then(|x| x.target_psnr) {
                Some(t) if a.psnr.1 < t => format!(
                    "; target {t:.2} dB not reached: {:.2} dB at {} points, {:.2} dB short",
                    a.psnr.1,
                    o.points,
                    t - a.psnr.1
                ),
                _ => String::new(),
            };
            said.push(format!(
                "{who}refined from {}x{} to {}x{} in {} steps ({} + {} lines), {:.2} -> {:.2} dB; stopped: {}{short}",
                a.start.0, a.start.1, o.grid.0, o.grid.1, a.steps, a.lines.0, a.lines.1, a.psnr.0, a.psnr.1, a.stop
            ));
        }
    }
    let what = match (&result.regions, &result.objects[..]) {
        (Some(r), [bg, ..]) => format!(
            "{}x{} background mesh and {} region meshes ({} regions found, {} meshed{})",
            bg.grid.0,
            bg.grid.1,
            r.kept,
            r.segments,
            r.candidates,
            r.work_size
                .map(|(w, h)| format!(", at {w}x{h}"))
                .unwrap_or_default()
        ),
        (_, objects) => match objects {
            [o] => format!("{}x{} mesh", o.grid.0, o.grid.1),
            [o, rest @ ..] if rest.iter().all(|r| r.grid == o.grid) => {
                format!("{} {}x{} meshes", result.objects.len(), o.grid.0, o.grid.1)
            }
            all => format!("{} meshes", all.len()),
        },
    };
    let splits = result
        .objects
        .iter()
        .filter(|o| o.part.as_ref().is_some_and(|p| p.index == 0))
        .count();
    let what = match splits {
        0 => what,
        1 => format!("{what}, one object split into parts that do not fold"),
        n => format!("{what}, {n} objects split into parts that do not fold"),
    };
    let done = Done {
        stem: job.stem.clone(),
        what,
        points: art.point_count(),
        iterations: result.iterations(),
        seconds: start.elapsed().as_secs_f64(),
        metrics: m,
        mesh: job.mesh.clone(),
        png: job.png.clone(),
    };
    Ok((done, notes, warnings, said))
}

/// Whether there are guides: they are drawn on one object (the frame, or a boundary), so
/// the photo is not cut into regions.
fn places_objects(g: &Guides) -> bool {
    *g != Guides::default()
}

/// Whether the image's alpha channel cuts an object out (some pixel is not opaque).
fn has_cutout(image: &Image) -> bool {
    image.channels() == 4 && Mask::from_alpha(image).is_ok_and(|m| m.count() < m.data().len())
}

/// A `--detail` value.
fn parse_detail(s: &str) -> Result<Detail, String> {
    Detail::from_name(s).ok_or_else(|| format!("expected low, medium or high, got '{s}'"))
}

/// The artwork rendered at scale 1 as 8-bit RGBA, and its error against `image` on
/// `coverage`: rendered in runs of rows, so that no float copy of the whole render is held
/// (a 48-megapixel photo's would take 768 MB).
fn render_and_compare(
    art: &Artwork,
    image: &Image,
    coverage: Option<&[bool]>,
) -> Result<(Vec<u8>, Metrics), CliError> {
    let (w, h) = (art.width as usize, art.height as usize);
    let mut rgba = Vec::with_capacity(w * h * 4);
    let m = compare_render(&art.meshes, image, coverage, |rows| {
        rgba.extend(rows.iter().map(|&s| ogm_raster::quantize_u8(s)));
    })?;
    Ok((rgba, m))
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

/// A library error about the `k`-th `--mask` named by its file.
fn mask_error(e: MeshError, masks: &[PathBuf]) -> CliError {
    let file = |s: &ObjectSource| match s {
        ObjectSource::Mask(k) => masks.get(*k).map(|p| p.display().to_string()),
        ObjectSource::Label(_) | ObjectSource::Region(_) => None,
    };
    match &e {
        MeshError::EmptyMask { mask } => match file(mask) {
            Some(f) => CliError(format!("{f}: the mask is empty (no pixel of grey >= 128)")),
            None => CliError::from_mesh(&e),
        },
        MeshError::InObject {
            object,
            from: Some(from),
            source,
        } => match file(from) {
            Some(f) => CliError {
                msg: format!("object {} ({f}): {source}", object + 1),
                code: CliError::from_mesh(source).code,
            },
            None => CliError::from_mesh(&e),
        },
        _ => CliError::from_mesh(&e),
    }
}

/// An invalid option named by its flag rather than its library field.
fn flag_error(e: ogm_mesh::MeshError) -> CliError {
    match e {
        ogm_mesh::MeshError::InvalidOption {
            name,
            value,
            expected,
        } => {
            let flag = match name {
                "init.cols" | "init.rows" => "--grid",
                "fit.iterations" => "--iterations",
                "fit.lambda" => "--lambda",
                "fit.beta" => "--beta",
                "fit.levels" => "--levels",
                "adaptive.target_psnr" => "--target-psnr",
                "adaptive.max_points" => "--max-points",
                other => other,
            };
            let what = if flag == "--grid" {
                format!("{} {value}", &name[5..])
            } else {
                value
            };
            CliError(format!("{flag} {what}: {expected}"))
        }
        e => CliError::from(e),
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

/// Parses `x,y,x,y,x,y,x,y` (four corners, pixels).
fn parse_corners(s: &str) -> Result<[DVec2; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("'{s}' is not a list of numbers x,y,x,y,x,y,x,y"))?;
    if v.len() != 8 {
        return Err(format!(
            "'{s}' has {} numbers, need 8 (four corners x,y)",
            v.len()
        ));
    }
    Ok([0, 1, 2, 3].map(|k| DVec2::new(v[2 * k], v[2 * k + 1])))
}
