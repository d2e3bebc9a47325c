//! `ogm info MESH [--json]`: what a mesh file holds — canvas, meshes, grids, points,
//! patches, bounding boxes, the colour range, folded patches, the file's bytes, and the
//! bytes of the same meshes in each encoding ogm writes.

use std::path::PathBuf;

use ogm_mesh::{Artwork, GradientMesh};

use crate::CliError;

/// Arguments of `ogm info`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  ogm vectorize photo.png -o photo.ogm.json\n  ogm info photo.ogm.json --json"
)]
pub(crate) struct Args {
    /// The mesh file (*.ogm, *.ogm.json, or an SVG with mesh gradients).
    mesh: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// One mesh's facts.
struct Facts {
    cols: usize,
    rows: usize,
    points: usize,
    lo: [f64; 2],
    hi: [f64; 2],
    color_lo: [f64; 3],
    color_hi: [f64; 3],
    folded: usize,
}

/// The encodings whose sizes are reported, by name (`.ogm` at the default quality,
/// PDF/EPS/SVG at the default colour tolerance).
const ENCODINGS: &[(&str, crate::export::Format)] = &[
    ("ogm", crate::export::Format::Ogm),
    ("ogm_json", crate::export::Format::Json),
    ("pdf", crate::export::Format::Pdf),
    ("eps", crate::export::Format::Eps),
    ("svg", crate::export::Format::Svg),
];

/// Samples per patch side of the fold check (`det ∂m/∂(u,v) ≤ 0` at some sample).
const FOLD_SAMPLES: usize = 8;

fn facts(mesh: &GradientMesh) -> Facts {
    let (lo, hi) = mesh.bounds();
    let (mut color_lo, mut color_hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for q in mesh.points() {
        for c in 0..3 {
            color_lo[c] = color_lo[c].min(q.color[c]);
            color_hi[c] = color_hi[c].max(q.color[c]);
        }
    }
    let mut folded = 0;
    for r in 0..mesh.rows() {
        for c in 0..mesh.cols() {
            let g = mesh.patch_geometry(c, r);
            let n = FOLD_SAMPLES;
            let folds = (0..n * n).any(|k| {
                let (u, v) = (
                    ((k % n) as f64 + 0.5) / n as f64,
                    ((k / n) as f64 + 0.5) / n as f64,
                );
                g.deriv_u(u, v).perp_dot(g.deriv_v(u, v)) <= 0.0
            });
            folded += usize::from(folds);
        }
    }
    Facts {
        cols: mesh.cols(),
        rows: mesh.rows(),
        points: mesh.points().len(),
        lo: lo.to_array(),
        hi: hi.to_array(),
        color_lo,
        color_hi,
        folded,
    }
}

pub(crate) fn run(args: Args) -> Result<(), CliError> {
    let bytes = std::fs::metadata(&args.mesh)
        .map_err(|e| CliError(format!("{}: {e}", args.mesh.display())))?
        .len();
    let named = |e: ogm_io::IoError| crate::read_error(&args.mesh, e);
    let art: Artwork = if crate::export::is_svg_input(&args.mesh) {
        ogm_io::read_svg(&args.mesh).map_err(named)?.artwork
    } else {
        ogm_io::read_artwork(&args.mesh).map_err(named)?
    };
    let all: Vec<Facts> = art.meshes.iter().map(facts).collect();
    // The bytes of the same artwork in every encoding ogm writes, at the default settings.
    let split = crate::export::split_options(crate::export::default_tolerance())?;
    let quality = crate::export::Quality::Level(ogm_io::Quantization::DEFAULT_QUALITY);
    let mut encodings = Vec::new();
    for (name, format) in ENCODINGS {
        let (bytes, _) = crate::export::encode(&art, *format, &split, quality)
            .map_err(|e| CliError(format!("{}: as {name}: {}", args.mesh.display(), e.msg)))?;
        let svgz = (*format == crate::export::Format::Svg).then(|| ogm_io::to_svgz(&bytes).len());
        encodings.push((*name, bytes.len()));
        encodings.extend(svgz.map(|n| ("svgz", n)));
    }
    let points: usize = all.iter().map(|f| f.points).sum();
    let patches = art.patch_count();
    if args.json {
        let meshes: Vec<String> = all
            .iter()
            .map(|f| {
                format!(
                    "{{\"cols\":{},\"rows\":{},\"points\":{},\"bounds\":[[{},{}],[{},{}]],\"colors\":[[{:.4},{:.4},{:.4}],[{:.4},{:.4},{:.4}]],\"folded_patches\":{}}}",
                    f.cols, f.rows, f.points, f.lo[0], f.lo[1], f.hi[0], f.hi[1],
                    f.color_lo[0], f.color_lo[1], f.color_lo[2],
                    f.color_hi[0], f.color_hi[1], f.color_hi[2], f.folded
                )
            })
            .collect();
        let enc: Vec<String> = encodings
            .iter()
            .map(|(n, b)| format!("\"{n}\":{b}"))
            .collect();
        say!(
            "{{\"width\":{},\"height\":{},\"bytes\":{bytes},\"points\":{points},\"patches\":{patches},\"bytes_per_point\":{:.2},\"encodings\":{{{}}},\"meshes\":[{}]}}",
            art.width,
            art.height,
            bytes as f64 / points.max(1) as f64,
            enc.join(","),
            meshes.join(",")
        );
        return Ok(());
    }
    say!(
        "{}: {}x{} canvas, {} mesh(es), {points} points, {patches} patches, {bytes} bytes ({:.1} per point)",
        args.mesh.display(),
        art.width,
        art.height,
        art.meshes.len(),
        bytes as f64 / points.max(1) as f64
    );
    let enc: Vec<String> = encodings
        .iter()
        .map(|(n, b)| {
            format!(
                "{n} {b} ({:.1} per point)",
                *b as f64 / points.max(1) as f64
            )
        })
        .collect();
    say!("bytes per encoding: {}", enc.join(", "));
    for (k, f) in all.iter().enumerate() {
        say!(
            "mesh {}: {}x{} patches, {} points, bounds ({:.1}, {:.1})–({:.1}, {:.1}), colours {:.3}–{:.3} / {:.3}–{:.3} / {:.3}–{:.3}, {} folded patch(es)",
            k + 1,
            f.cols,
            f.rows,
            f.points,
            f.lo[0],
            f.lo[1],
            f.hi[0],
            f.hi[1],
            f.color_lo[0],
            f.color_hi[0],
            f.color_lo[1],
            f.color_hi[1],
            f.color_lo[2],
            f.color_hi[2],
            f.folded
        );
    }
    Ok(())
}
