//! `ogm export MESH -o OUT.{pdf,eps,svg,svgz,ogm,ogm.json} [--exact] [--tolerance T] [--min-size PX]
//! [--quality Q]`: write a mesh in the formats vector tools open (SVG: the mesh's own grid,
//! editable; `--exact`: subdivided, appearance-exact), or convert between ogm's two native
//! forms (or read an SVG mesh gradient back into ogm's format).

use std::path::{Path, PathBuf};

use ogm_io::{Quantization, SplitOptions, SplitReport};
use ogm_mesh::Artwork;

use crate::CliError;

/// Arguments of `ogm export`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  ogm vectorize photo.png --mask m.png -o photo.ogm.json\n  ogm export photo.ogm.json -o photo.svg\n      the mesh's own grid, to edit in Inkscape's mesh tool\n  ogm export photo.ogm.json -o photo.pdf\n      appearance-exact PDF (bilinear sub-patches within --tolerance levels)\n  ogm export photo.svg -o edited.ogm.json\n      an edited SVG read back into ogm's format"
)]
pub(crate) struct Args {
    /// The mesh file: *.ogm.json, *.ogm, or an SVG (or .svgz) with mesh gradients (e.g.
    /// saved by Inkscape).
    mesh: PathBuf,
    /// The file to write; its extension picks the format: .pdf, .eps, .svg (.svgz: the
    /// same, gzip-compressed), .ogm (compact binary) or .ogm.json.
    #[arg(short, long)]
    output: PathBuf,
    /// Largest colour error of the bilinear sub-patches, in 8-bit levels (PDF/EPS, and SVG
    /// with --exact).
    #[arg(long, default_value_t = default_tolerance(), allow_negative_numbers = true)]
    tolerance: f64,
    /// Smallest sub-patch worth splitting down to, in pixels (PDF/EPS, SVG with --exact); 0
    /// splits by colour alone.
    #[arg(long, default_value_t = SplitOptions::DEFAULT_MIN_SIZE, allow_negative_numbers = true)]
    min_size: f64,
    /// SVG: write the subdivided, appearance-exact mesh (many small patches, one gradient a
    /// mesh patch) instead of the editable one (one SVG mesh patch per mesh patch).
    #[arg(long)]
    exact: bool,
    /// Quantisation of a .ogm output: auto (the coarsest steps whose render stays within a
    /// mean of 0.25 levels of the unquantised one), or a level 1 … 12, each level down
    /// doubling every step (about one bit a number less, twice the error); see
    /// docs/format.md.
    #[arg(long, default_value_t = Quality::Auto, allow_negative_numbers = true)]
    quality: Quality,
    /// A .ogm output of at most this many bytes: the --quality steps if they fit, else the
    /// highest quantisation level below them whose file fits (each level down about one bit
    /// a number less).
    #[arg(long)]
    max_bytes: Option<usize>,
}

/// The output formats.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Format {
    Pdf,
    Eps,
    /// The editable SVG (the mesh's own grid).
    Svg,
    /// The subdivided, appearance-exact SVG.
    SvgExact,
    Json,
    Ogm,
}

/// The format named by a path's extension.
pub(crate) fn format_of(p: &Path) -> Result<Format, CliError> {
    let name = p.to_string_lossy().to_ascii_lowercase();
    match () {
        _ if name.ends_with(".pdf") => Ok(Format::Pdf),
        _ if name.ends_with(".eps") || name.ends_with(".ps") => Ok(Format::Eps),
        _ if name.ends_with(".svg") || name.ends_with(".svgz") => Ok(Format::Svg),
        _ if name.ends_with(".json") => Ok(Format::Json),
        _ if name.ends_with(".ogm") => Ok(Format::Ogm),
        _ => Err(CliError(format!(
            "{}: unknown output format (use .pdf, .eps (.ps), .svg, .svgz, .ogm or .ogm.json)",
            p.display()
        ))),
    }
}

/// `bytes` as written to `path`: gzip-compressed for a `.svgz` (`ogm_io::to_svgz`).
pub(crate) fn for_file(path: &Path, bytes: Vec<u8>) -> Vec<u8> {
    match ogm_io::is_svgz_path(path) {
        true => ogm_io::to_svgz(&bytes),
        false => bytes,
    }
}

/// Whether a mesh input is read as SVG (`.svg`, `.svgz`; `ogm_io::read_svg`).
pub(crate) fn is_svg_input(path: &Path) -> bool {
    let name = path.to_string_lossy().to_ascii_lowercase();
    name.ends_with(".svg") || name.ends_with(".svgz")
}

/// The default colour tolerance of the sub-patches, in 8-bit levels (ogm-io's).
pub(crate) fn default_tolerance() -> f64 {
    SplitOptions::default().tolerance * 255.0
}

/// Split options from a tolerance in levels.
pub(crate) fn split_options(levels: f64) -> Result<SplitOptions, CliError> {
    if !(levels.is_finite() && levels > 0.0) {
        return Err(CliError(format!(
            "--tolerance {levels} must be a positive number of levels"
        )));
    }
    Ok(SplitOptions {
        tolerance: levels / 255.0,
        ..SplitOptions::default()
    })
}

/// `--quality`: steps chosen per file within the render bound, or a fixed level.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Quality {
    /// The coarsest steps within [`ogm_io::LossBound`]'s default bound
    /// ([`ogm_io::coarsest_within`]).
    Auto,
    /// A quantisation level, 1 … 12 ([`Quantization::at_quality`]).
    Level(u8),
}

impl std::fmt::Display for Quality {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Quality::Auto => write!(f, "auto"),
            Quality::Level(q) => write!(f, "{q}"),
        }
    }
}

impl std::str::FromStr for Quality {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("auto") {
            return Ok(Quality::Auto);
        }
        match s.parse::<u8>() {
            Ok(q) if (1..=Quantization::MAX_QUALITY).contains(&q) => Ok(Quality::Level(q)),
            _ => Err(format!(
                "expected auto or a level within 1 … {}, got '{s}'",
                Quantization::MAX_QUALITY
            )),
        }
    }
}

/// The `.ogm` file of `art` at `quality`: for `auto`, the coarsest steps whose render stays
/// within the default bound of the unquantised one (and, given the `photo` it was fitted to
/// and the object's pixels on it, within 0.1 dB of its PSNR there). Returns the file and,
/// for `auto`, how the steps were chosen ([`Chose::Auto`]: the mean render difference in
/// levels and whether the bound holds; `None` when the mesh already lay on a file's steps
/// and was encoded without loss).
pub(crate) fn ogm_bytes(
    art: &Artwork,
    quality: Quality,
    photo: Option<(&ogm_raster::Image, Option<&[bool]>)>,
) -> Result<(Vec<u8>, Option<Chose>), CliError> {
    let work = |e: ogm_io::IoError| CliError::work(e.to_string());
    match quality {
        Quality::Level(q) => Ok((ogm_io::to_ogm(art, &quantization(q)?).map_err(work)?, None)),
        Quality::Auto => {
            let bound = ogm_io::LossBound {
                photo: photo.map(|(p, _)| (p, ogm_io::LossBound::DEFAULT_PSNR_LOSS)),
                object: photo.and_then(|(_, object)| object),
                ..ogm_io::LossBound::default()
            };
            let chosen = ogm_io::coarsest_within(art, &bound).map_err(work)?;
            let how = (!chosen.exact).then_some(Chose::Auto(chosen.mean_levels, chosen.within));
            Ok((chosen.bytes, how))
        }
    }
}

/// The `.ogm` steps of `--quality Q`.
pub(crate) fn quantization(q: u8) -> Result<Quantization, CliError> {
    Quantization::at_quality(q).map_err(|_| {
        CliError(format!(
            "--quality {q} must be a level within 1 … {}",
            Quantization::MAX_QUALITY
        ))
    })
}

/// `art` encoded in `format`, with the split report for the mesh formats.
pub(crate) fn encode(
    art: &Artwork,
    format: Format,
    opts: &SplitOptions,
    quality: Quality,
) -> Result<(Vec<u8>, Option<SplitReport>), CliError> {
    Ok(match format {
        Format::Pdf => {
            let (b, r) = ogm_io::to_pdf(art, opts);
            (b, Some(r))
        }
        Format::Eps => {
            let (b, r) = ogm_io::to_eps(art, opts);
            (b, Some(r))
        }
        Format::Svg => {
            let (b, _) = ogm_io::to_svg_editable(art, &ogm_io::EditableOptions::default());
            (b, None)
        }
        Format::SvgExact => {
            let (b, r) = ogm_io::to_svg(art, opts);
            (b, Some(r))
        }
        Format::Json => (ogm_io::to_json_string(art).into_bytes(), None),
        Format::Ogm => (ogm_bytes(art, quality, None)?.0, None),
    })
}

/// The `.ogm` bytes of `art` within `limit` bytes: at `quality` if they fit (`None`), else at
/// the highest quantisation level `q` below it whose file fits (`Some(q)`).
fn within_bytes(
    art: &Artwork,
    quality: Quality,
    limit: usize,
) -> Result<(Option<u8>, Vec<u8>), CliError> {
    let (bytes, _) = ogm_bytes(art, quality, None)?;
    if bytes.len() <= limit {
        return Ok((None, bytes));
    }
    let mut smallest = bytes.len();
    // Below the fixed level asked for; for auto, from the default level down.
    let below = match quality {
        Quality::Auto => Quantization::DEFAULT_QUALITY,
        Quality::Level(q) => q - 1,
    };
    for q in (1..=below).rev() {
        let bytes =
            ogm_io::to_ogm(art, &quantization(q)?).map_err(|e| CliError::work(e.to_string()))?;
        if bytes.len() <= limit {
            return Ok((Some(q), bytes));
        }
        smallest = smallest.min(bytes.len());
    }
    Err(CliError(format!(
        "--max-bytes {limit}: the mesh is {smallest} bytes even at --quality 1; fewer points \
         are needed (ogm vectorize --max-bytes)"
    )))
}

/// How a `.ogm` output's steps were chosen (the message `ogm export` prints).
pub(crate) enum Chose {
    /// `--quality auto`, at this mean render difference (levels), within the bound or not.
    Auto(f64, bool),
    /// `--max-bytes`: the `--quality` steps fit.
    Fits,
    /// `--max-bytes`: this level below `--quality`, the highest that fits.
    Level(u8),
}

/// One line describing a split.
pub(crate) fn describe(rep: &SplitReport) -> String {
    format!(
        "{} patches as {} sub-patches (k <= {}), colour error <= {:.3} levels{}",
        rep.patches,
        rep.subpatches,
        rep.max_k,
        rep.max_error * 255.0,
        if rep.over_tolerance > 0 {
            format!(
                " ({} patches over the tolerance, {} of them with sub-patches already at --min-size)",
                rep.over_tolerance, rep.size_limited
            )
        } else {
            String::new()
        }
    )
}

#[allow(clippy::print_stderr)]
pub(crate) fn run(args: Args) -> Result<(), CliError> {
    let mut opts = split_options(args.tolerance)?;
    if !(args.min_size.is_finite() && args.min_size >= 0.0) {
        return Err(CliError(format!(
            "--min-size {} must be a number of pixels, 0 or more",
            args.min_size
        )));
    }
    opts.min_size = args.min_size;
    if let Some(n) = args.max_bytes {
        if format_of(&args.output)? != Format::Ogm {
            return Err(CliError(format!(
                "--max-bytes {n} limits a .ogm output; {} is not one",
                args.output.display()
            )));
        }
    }
    let format = match format_of(&args.output)? {
        Format::Svg if args.exact => Format::SvgExact,
        f => f,
    };
    // Options the output does not take are said, not silently dropped.
    if args.exact && format != Format::SvgExact {
        eprintln!(
            "warning: --exact is for an SVG output; {} ignores it",
            args.output.display()
        );
    }
    if matches!(args.quality, Quality::Level(_)) && format != Format::Ogm {
        eprintln!(
            "warning: --quality is for a .ogm output; {} ignores it",
            args.output.display()
        );
    }
    crate::output::check(&[&args.mesh], &[&args.output])?;
    let art = if is_svg_input(&args.mesh) {
        let got = ogm_io::read_svg(&args.mesh).map_err(|e| crate::read_error(&args.mesh, e))?;
        say!(
            "{}: {} meshes, {} patches; as ogm meshes within {:.4} px and {:.2} levels",
            args.mesh.display(),
            got.report.meshes,
            got.report.patches,
            got.report.max_geometry_error,
            got.report.max_color_error * 255.0
        );
        got.artwork
    } else {
        ogm_io::read_artwork(&args.mesh).map_err(|e| crate::read_error(&args.mesh, e))?
    };
    ogm_io::validate(&art).map_err(|e| crate::read_error(&args.mesh, e))?;
    let (bytes, report, level) = match (args.max_bytes, format) {
        (None, Format::Ogm) => {
            let (bytes, how) = ogm_bytes(&art, args.quality, None)?;
            (bytes, None, how)
        }
        (None, _) => {
            let (bytes, report) = encode(&art, format, &opts, args.quality)?;
            (for_file(&args.output, bytes), report, None)
        }
        (Some(limit), _) => {
            let (q, bytes) = within_bytes(&art, args.quality, limit)?;
            (bytes, None, Some(q.map_or(Chose::Fits, Chose::Level)))
        }
    };
    let written = bytes.len();
    crate::output::write_all(&[(args.output.clone(), bytes)])?;
    match report {
        Some(rep) => say!("wrote {}: {}", args.output.display(), describe(&rep)),
        None if format == Format::Svg => say!(
            "wrote {}: {} patches, one SVG mesh patch each (editable; --exact for the subdivided SVG)",
            args.output.display(),
            art.patch_count()
        ),
        None => match level {
            Some(Chose::Level(q)) => say!(
                "wrote {}: {} bytes at --quality {q} (the highest below --quality {} within --max-bytes {})",
                args.output.display(),
                written,
                args.quality,
                args.max_bytes.unwrap_or(0)
            ),
            Some(Chose::Fits) => say!(
                "wrote {}: {} bytes at --quality {} (within --max-bytes {})",
                args.output.display(),
                written,
                args.quality,
                args.max_bytes.unwrap_or(0)
            ),
            Some(Chose::Auto(mean, true)) => say!(
                "wrote {}: {} bytes, steps chosen within {} levels of the unquantised render (mean difference {mean:.3})",
                args.output.display(),
                written,
                ogm_io::LossBound::DEFAULT_MEAN_LEVELS
            ),
            Some(Chose::Auto(mean, false)) => say!(
                "wrote {}: {} bytes at the finest steps tried (every step 2^{} of the default's), which still miss the render bound of {} levels (mean difference {mean:.3})",
                args.output.display(),
                written,
                -ogm_io::MAX_REFINE,
                ogm_io::LossBound::DEFAULT_MEAN_LEVELS
            ),
            None if format == Format::Ogm && args.quality == Quality::Auto => say!(
                "wrote {}: {} bytes, on the steps the mesh already lies on (no loss)",
                args.output.display(),
                written
            ),
            None => say!("wrote {}", args.output.display()),
        },
    }
    if let Some(rep) = report
        .filter(|r| format == Format::SvgExact && r.subpatches > ogm_io::EXACT_SVG_WARN_SUBPATCHES)
    {
        eprintln!(
            "warning: {} holds {} sub-patches, more than {} (Inkscape takes over 2 s to open it); a larger --tolerance or --min-size makes it smaller",
            args.output.display(),
            rep.subpatches,
            ogm_io::EXACT_SVG_WARN_SUBPATCHES
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Args as _;

    #[test]
    fn help_ends_with_a_worked_example() {
        let mut cmd = Args::augment_args(clap::Command::new("export"));
        let help = cmd.render_long_help().to_string();
        let tail = &help[help.rfind("Example:").expect("an example")..];
        // The example is last, and every line of it that runs ogm names a real subcommand.
        assert!(tail
            .trim_end()
            .ends_with("an edited SVG read back into ogm's format"));
        for line in tail.lines().filter(|l| l.trim_start().starts_with("ogm ")) {
            let sub = line.split_whitespace().nth(1).unwrap();
            assert!(["vectorize", "export"].contains(&sub), "{line}");
        }
        assert!(tail.contains("ogm export photo.ogm.json -o photo.svg"));
    }
}
