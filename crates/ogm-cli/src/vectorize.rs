//! `ogm vectorize [IMAGE] [--mask MASK.png]... [--labels LABELS.png] [--guides G.svg|G.json]
//! [--corners X,Y,X,Y,X,Y,X,Y] [--no-fill-holes] [--grid CxR] [--iterations N] [--levels N]
//! [--lambda L] [--beta B] [--free-colors] [-v] [-o OUT.ogm.json] [--png OUT.png]
//! [--pdf OUT.pdf] [--eps OUT.eps] [--svg OUT.svg] [--tolerance LEVELS]`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use std::ops::ControlFlow;

use ogm_mesh::fit::{self, FitOptions};
use ogm_mesh::geom::glam::DVec2;
use ogm_mesh::{initial_objects, masks_from_labels, metrics, Artwork, Guides, InitOptions};
use ogm_raster::{Image, Mask};

use crate::{same_file, CliError};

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
    /// Patches, columns x rows.
    #[arg(long, default_value = "10x10", value_parser = crate::render::parse_size)]
    grid: (usize, usize),
    /// The mesh file to write (default: <image stem>.ogm.json in the current directory).
    #[arg(short, long)]
    output: Option<PathBuf>,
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
    #[arg(long, default_value_t = 10)]
    iterations: usize,
    /// Gaussian-pyramid levels of the coarse-to-fine fit, 1 to 8 (default: as many as keep
    /// the mesh's median patch at least 8 pixels across, see docs/fit.md).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=8))]
    levels: Option<u8>,
    /// Smoothness weight λ (paper Eq. 5).
    #[arg(long, default_value_t = 50.0)]
    lambda: f64,
    /// Weight β of the vector lines drawn in --guides (paper Eq. 6).
    #[arg(long, default_value_t = 20.0)]
    beta: f64,
    /// Print the fit's progress (one line per LM iteration) on stderr.
    #[arg(short, long)]
    verbose: bool,
    /// Fit point colours as unknowns instead of sampling them from the image.
    #[arg(long)]
    free_colors: bool,
    /// Colour tolerance of the PDF/EPS/SVG sub-patches, in 8-bit levels.
    #[arg(long, default_value_t = 1.0)]
    tolerance: f64,
}

#[allow(clippy::print_stdout, clippy::print_stderr)]
pub(crate) fn run(args: Args) -> Result<(), CliError> {
    let start = Instant::now();
    let (image, stem) = match &args.image {
        Some(p) => (Image::load(p)?, stem_of(p)?),
        None => (Image::decode(SAMPLE)?, SAMPLE_STEM.to_string()),
    };
    let (cols, rows) = args.grid;
    if cols > 1000 || rows > 1000 {
        return Err(CliError(format!(
            "--grid {cols}x{rows} is larger than 1000x1000"
        )));
    }
    let mut masks = Vec::new();
    for p in &args.mask {
        masks.push(
            Mask::load_for(p, &image).map_err(|e| CliError(format!("{}: {e}", p.display())))?,
        );
    }
    if let Some(p) = &args.labels {
        let labels = Image::load(p).map_err(|e| CliError(format!("{}: {e}", p.display())))?;
        if (labels.width(), labels.height()) != (image.width(), image.height()) {
            return Err(CliError(format!(
                "{}: the label image is {}x{}, the image {}x{}",
                p.display(),
                labels.width(),
                labels.height(),
                image.width(),
                image.height()
            )));
        }
        masks = masks_from_labels(&labels)
            .into_iter()
            .map(|(_, m)| m)
            .collect();
        if masks.is_empty() {
            return Err(CliError(format!("{}: no non-zero label", p.display())));
        }
    }
    let mut guides = match &args.guides {
        Some(p) => ogm_io::read_guides(p)?,
        None => Guides::default(),
    };
    if args.corners.is_some() {
        guides.corners = args.corners;
    }
    if masks.is_empty() && guides.boundary.is_none() && image.channels() == 4 {
        masks.push(Mask::from_alpha(&image)?);
    }
    let json = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.ogm.json")));
    let png = args
        .png
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.ogm.png")));
    let split = crate::export::split_options(args.tolerance)?;
    let exports: Vec<(&PathBuf, crate::export::Format)> = [
        (&args.pdf, crate::export::Format::Pdf),
        (&args.eps, crate::export::Format::Eps),
        (&args.svg, crate::export::Format::Svg),
    ]
    .into_iter()
    .filter_map(|(p, f)| p.as_ref().map(|p| (p, f)))
    .collect();
    for out in [&json, &png].into_iter().chain(exports.iter().map(|e| e.0)) {
        if let Some(input) = args
            .image
            .iter()
            .chain(args.mask.iter())
            .chain(args.labels.iter())
            .chain(args.guides.iter())
            .find(|i| same_file(i, out))
        {
            return Err(CliError(format!(
                "refusing to overwrite the input {}",
                input.display()
            )));
        }
    }
    if same_file(&json, &png) {
        return Err(CliError(
            "the mesh and the PNG would be the same file".into(),
        ));
    }

    if !(args.beta.is_finite() && args.beta >= 0.0) {
        return Err(CliError(format!(
            "--beta {} must be a non-negative number",
            args.beta
        )));
    }
    if !(args.lambda.is_finite() && args.lambda >= 0.0) {
        return Err(CliError(format!(
            "--lambda {} must be a non-negative number",
            args.lambda
        )));
    }
    let options = InitOptions {
        cols,
        rows,
        fill_holes: !args.no_fill_holes,
        ..InitOptions::default()
    };
    let inits = initial_objects(&image, &masks, &guides, &options)?;
    let fit_options = FitOptions {
        iterations: args.iterations,
        lambda: args.lambda,
        beta: args.beta,
        free_colors: args.free_colors,
        levels: args.levels.map(usize::from),
        ..FitOptions::default()
    };
    let verbose = args.verbose;
    let lines = fit::VectorLines::from_splines(&guides.u_lines, &guides.v_lines);
    let several = inits.len() > 1;
    let mut union: Option<Mask> = None;
    let mut meshes = Vec::with_capacity(inits.len());
    let mut iterations = 0usize;
    for (k, init) in inits.into_iter().enumerate() {
        for w in &init.warnings {
            if several {
                eprintln!("warning: object {}: {w}", k + 1);
            } else {
                eprintln!("warning: {w}");
            }
        }
        // Object pixels at the border mix with the background: fit (and take point
        // colours from) the foreground estimate there, as the paper does with coherent
        // matting. It is estimated again here, on the image as it is: the initial colours
        // came from an estimate on the image with the mask's holes inpainted, but the mesh
        // covers those holes and is judged on their real pixels (fitting the inpainted
        // ones costs `cherries` 10 dB).
        let target = match &init.mask {
            Some(m) => {
                ogm_raster::foreground_colors(
                    &image.to_rgb(),
                    m,
                    &ogm_raster::ForegroundOptions::default(),
                )?
                .0
            }
            None => image.to_rgb(),
        };
        let (fitted, _) =
            fit::fit_with_lines(&init.object, &target, None, &lines, &fit_options, |p| {
                if verbose {
                    let it = p.iteration;
                    let step = match (it.accepted, it.trial_cost) {
                        (true, _) => "accepted".to_string(),
                        (false, Some(t)) => format!("rejected (trial energy {t:.6e})"),
                        (false, None) => "rejected (trial mesh folds)".to_string(),
                    };
                    eprintln!(
                        "level {} iteration {}: energy {:.6e}, step {step}, damping {:.1e}",
                        p.level, it.iteration, it.cost, it.damping
                    );
                }
                iterations += 1;
                ControlFlow::Continue(())
            })?;
        if let Some(m) = &init.mask {
            union = Some(match union {
                Some(u) => u.or(m),
                None => m.clone(),
            });
        }
        meshes.push(fitted.mesh);
    }
    let art = Artwork {
        width: image.width() as u32,
        height: image.height() as u32,
        meshes,
    };
    let object = union;
    let rendered = art.render_at_scale(1.0)?;
    ogm_io::write_json(&json, &art)?;
    ogm_io::write_png(&png, &rendered)?;
    for (path, format) in &exports {
        if let Some(rep) = crate::export::write(&art, path, *format, &split)? {
            println!(
                "wrote {}: {}",
                path.display(),
                crate::export::describe(&rep)
            );
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    let m = metrics::compare(&image, &rendered, object.as_ref().map(|m| m.data()))?;
    let what = match art.meshes.len() {
        1 => format!("{cols}x{rows} mesh"),
        n => format!("{n} {cols}x{rows} meshes"),
    };
    println!(
        "{stem}: {what} ({} points), {iterations} LM iterations, {elapsed:.2} s; E_px {:.2}, PSNR {:.2} dB on {} pixels; wrote {} and {}",
        art.point_count(),
        m.e_px,
        m.psnr,
        m.pixels,
        json.display(),
        png.display()
    );
    Ok(())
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
