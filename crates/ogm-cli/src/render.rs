//! `ogm render MESH.ogm.json|MESH.ogm -o OUT.png [--scale S | --size WxH]`.

use std::path::PathBuf;

use ogm_mesh::{RenderOptions, Renderer};
use ogm_raster::{quantize_u8, PngRows};

use crate::CliError;

/// Arguments of `ogm render`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  ogm vectorize photo.png -o photo.ogm\n  ogm render photo.ogm -o poster.png --size 3840x2160\n      the mesh rendered at 4K (resolution-free: no pixels were stored)"
)]
pub(crate) struct Args {
    /// The mesh file (*.ogm.json or *.ogm).
    mesh: PathBuf,
    /// The PNG to write.
    #[arg(short, long)]
    output: PathBuf,
    /// Pixels per canvas unit (2 doubles the size); default 1.
    #[arg(long, conflicts_with = "size", allow_negative_numbers = true)]
    scale: Option<f64>,
    /// Output size, e.g. 1920x1080 (the canvas is stretched to fit).
    #[arg(long, value_parser = parse_size, allow_hyphen_values = true)]
    size: Option<(usize, usize)>,
}

/// Parses `WxH`.
pub(crate) fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not of the form WxH"))?;
    let n = |t: &str| {
        t.trim()
            .parse::<usize>()
            .ok()
            .filter(|&v| v > 0)
            .ok_or_else(|| format!("'{s}' is not of the form WxH with positive W and H"))
    };
    Ok((n(w)?, n(h)?))
}

/// Most pixels `ogm render` writes: the PNG is streamed in runs of rows, so memory stays
/// bounded (the tessellation grows with the size: about 150 MB at 16384×16384).
pub(crate) const MAX_RENDER_PIXELS: u64 = 1 << 30;

pub(crate) fn run(args: Args) -> Result<(), CliError> {
    crate::output::check(&[&args.mesh], &[&args.output])?;
    crate::output::check_extension(&args.output, "ogm render", "PNG", &["png"])?;
    let art = ogm_io::read_artwork(&args.mesh).map_err(|e| crate::read_error(&args.mesh, e))?;
    // As `export` and `info` do: a number out of range is the file's fault, said before the
    // render (a point at 1e300 was drawn, and the same file refused by every export).
    ogm_io::validate(&art).map_err(|e| crate::read_error(&args.mesh, e))?;
    let opts = match (args.scale, args.size) {
        (_, Some((w, h))) => RenderOptions::fit(art.width as f64, art.height as f64, w, h),
        (Some(s), None) if !(s.is_finite() && s > 0.0) => {
            return Err(CliError(format!("--scale {s} must be a positive number")))
        }
        (s, None) => {
            RenderOptions::at_scale(art.width as usize, art.height as usize, s.unwrap_or(1.0))
        }
    };
    let (w, h) = (opts.width, opts.height);
    if (w as u64).saturating_mul(h as u64) > MAX_RENDER_PIXELS {
        return Err(CliError(format!(
            "a {w}x{h} render is more than the limit of {MAX_RENDER_PIXELS} pixels"
        )));
    }
    let renderer = Renderer::new(&art.meshes, &opts)?;
    // A failed write (a full disk) names the file.
    let named = |e: ogm_raster::RasterError| CliError(format!("{}: {e}", args.output.display()));
    crate::output::write_with(&args.output, |out| {
        let mut png = PngRows::new(std::io::BufWriter::new(out), w, h, 4).map_err(named)?;
        // Runs of rows are rendered on one thread (itself using rayon's pool) while this one
        // compresses the run before: DEFLATE is serial and took as long as the render (a
        // 4000×3000 artwork, 4.0 → 3.0 s). One run waits, so memory stays a few runs.
        let step = 16 * Renderer::ROW_ALIGN;
        std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<u8>>(1);
            let renderer = &renderer;
            scope.spawn(move || {
                for y0 in (0..h).step_by(step) {
                    let rows: Vec<u8> = (renderer.render_rows(y0, y0 + step).iter())
                        .map(|&s| quantize_u8(s))
                        .collect();
                    // A closed channel: the writer failed and stopped reading.
                    if tx.send(rows).is_err() {
                        return;
                    }
                }
            });
            for rows in rx {
                png.write_rows(&rows).map_err(named)?;
            }
            Ok::<(), CliError>(())
        })?;
        png.finish().map_err(named)
    })
}
