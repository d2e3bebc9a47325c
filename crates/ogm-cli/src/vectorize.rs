//! `ogm vectorize [IMAGE] [--mask MASK.png]... [--labels LABELS.png] [--guides G.svg|G.json]
//! [--corners X,Y,X,Y,X,Y,X,Y] [--no-fill-holes] [--grid CxR] [--iterations N] [--levels N]
//! [--lambda L] [--beta B] [--free-colors] [-v] [-o OUT.ogm.json|OUT.ogm] [--quality Q] [--png OUT.png]
//! [--pdf OUT.pdf] [--eps OUT.eps] [--svg OUT.svg] [--tolerance LEVELS]`.

use std::fmt;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use ogm_mesh::fit::FitOptions;
use ogm_mesh::geom::glam::DVec2;
use ogm_mesh::metrics::{compare_render, Metrics};
use ogm_mesh::pipeline::{vectorize, AdaptiveOptions, Event, Objects, VectorizeOptions};
use ogm_mesh::{Artwork, MeshError, ObjectSource};
use ogm_mesh::{Guides, InitOptions};
use ogm_raster::{Image, LoadOptions, Mask};

use crate::export::Format;
use crate::CliError;

/// The bundled sample photo (`fixtures/coffee.png`, CC0; see `fixtures/PROVENANCE.md`).
const SAMPLE: &[u8] = include_bytes!("../../../fixtures/coffee.png");
const SAMPLE_STEM: &str = "coffee";

/// Arguments of `ogm vectorize`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// The image (PNG or JPEG); the bundled sample photo when omitted.
    image: Option<PathBuf>,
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
    /// Patches, columns x rows [default: 10x10; with --target-psnr or --max-points, a
    /// coarse grid from each object's size, refined]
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

#[allow(clippy::print_stdout, clippy::print_stderr)]
pub(crate) fn run(args: Args) -> Result<(), CliError> {
    let start = Instant::now();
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
    let split = crate::export::split_options(args.tolerance)?;
    let quant = crate::export::quantization(args.quality)?;
    let stem = match &args.image {
        Some(p) => stem_of(p)?,
        None => SAMPLE_STEM.to_string(),
    };
    let json = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.ogm.json")));
    let png = args
        .png
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.ogm.png")));
    let exports: Vec<(PathBuf, Format)> = [
        (&args.pdf, Format::Pdf),
        (&args.eps, Format::Eps),
        (&args.svg, Format::Svg),
    ]
    .into_iter()
    .filter_map(|(p, f)| p.clone().map(|p| (p, f)))
    .collect();
    let inputs: Vec<&PathBuf> = args
        .image
        .iter()
        .chain(args.mask.iter())
        .chain(args.labels.iter())
        .chain(args.guides.iter())
        .collect();
    let outputs: Vec<&PathBuf> = [&json, &png]
        .into_iter()
        .chain(exports.iter().map(|e| &e.0))
        .collect();
    crate::output::check(&inputs, &outputs)?;

    let limits = LoadOptions {
        max_pixels: args.max_pixels,
    };
    let image = match &args.image {
        Some(p) => Image::load_with(p, &limits)?,
        None => Image::decode(SAMPLE)?,
    };
    let mut masks = Vec::new();
    for p in &args.mask {
        masks.push(Mask::load_for(p, &image).map_err(|e| named(p, e))?);
    }
    let labels = match &args.labels {
        Some(p) => Some(Image::load_with(p, &limits).map_err(|e| named(p, e))?),
        None => None,
    };
    let mut guides = match &args.guides {
        Some(p) => ogm_io::read_guides(p)?,
        None => Guides::default(),
    };
    if args.corners.is_some() {
        guides.corners = args.corners;
    }
    let objects = match (&labels, masks.is_empty()) {
        (Some(l), _) => Objects::Labels(l),
        (None, false) => Objects::Masks(&masks),
        (None, true) => Objects::Auto,
    };
    let verbose = args.verbose;
    let result = vectorize(&image, objects, &guides, &options, |event| {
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
    .map_err(|e| mask_error(e, &args.mask))?;
    let several = result.objects.len() > 1;
    for (k, o) in result.objects.iter().enumerate() {
        for w in &o.warnings {
            if several {
                eprintln!("warning: object {}: {w}", k + 1);
            } else {
                eprintln!("warning: {w}");
            }
        }
    }
    let art = &result.artwork;
    ogm_io::validate(art)?;
    let coverage = result.coverage.as_ref().map(Mask::data);
    let (rendered, m) = render_and_compare(art, &image, coverage)?;
    // All bytes are made before the first file is written.
    let mesh_bytes = if ogm_io::is_ogm_path(&json) {
        ogm_io::to_ogm(art, &quant)?
    } else {
        ogm_io::to_json_string(art).into_bytes()
    };
    let mut files: Vec<(PathBuf, Vec<u8>)> =
        vec![(json.clone(), mesh_bytes), (png.clone(), rendered)];
    let mut notes = Vec::new();
    for (path, format) in &exports {
        let (bytes, rep) = crate::export::encode(art, *format, &split, &quant)?;
        if let Some(rep) = rep {
            notes.push(format!(
                "wrote {}: {}",
                path.display(),
                crate::export::describe(&rep)
            ));
        }
        files.push((path.clone(), bytes));
    }
    crate::output::write_all(&files)?;
    for n in notes {
        println!("{n}");
    }
    let elapsed = start.elapsed().as_secs_f64();
    let what = match &result.objects[..] {
        [o] => format!("{}x{} mesh", o.grid.0, o.grid.1),
        [o, rest @ ..] if rest.iter().all(|r| r.grid == o.grid) => {
            format!("{} {}x{} meshes", result.objects.len(), o.grid.0, o.grid.1)
        }
        all => format!("{} meshes", all.len()),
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
    for (k, o) in result.objects.iter().enumerate() {
        if let Some(a) = &o.adaptive {
            let who = if several {
                format!("object {}: ", k + 1)
            } else {
                String::new()
            };
            eprintln!(
                "{who}refined from {}x{} to {}x{} in {} steps ({} + {} lines), {:.2} -> {:.2} dB; stopped: {}",
                a.start.0, a.start.1, o.grid.0, o.grid.1, a.steps, a.lines.0, a.lines.1, a.psnr.0, a.psnr.1, a.stop
            );
        }
    }
    println!(
        "{stem}: {what} ({} points), {} LM iterations, {elapsed:.2} s; E_px {:.2}, PSNR {:.2} dB on {} pixels; wrote {} and {}",
        art.point_count(),
        result.iterations(),
        m.e_px,
        m.psnr,
        m.pixels,
        json.display(),
        png.display()
    );
    Ok(())
}

/// The artwork rendered at scale 1 as an 8-bit RGBA PNG, and its error against `image`
/// on `coverage`: rendered in runs of rows, so that no float copy of the whole render is
/// held (a 48-megapixel photo's would take 768 MB).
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
    let png = ogm_raster::encode_png_u8(w, h, 4, &rgba)?;
    Ok((png, m))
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
        ObjectSource::Label(_) => None,
    };
    match &e {
        MeshError::EmptyMask { mask } => match file(mask) {
            Some(f) => CliError(format!("{f}: the mask is empty (no pixel of grey >= 128)")),
            None => CliError::from(e),
        },
        MeshError::InObject {
            object,
            from: Some(from),
            source,
        } => match file(from) {
            Some(f) => CliError(format!("object {} ({f}): {source}", object + 1)),
            None => CliError::from(e),
        },
        _ => CliError::from(e),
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
