//! `ogm compare IMAGE RENDER.png [--mask M.png] [--json]`: the image-space error measures of
//! `docs/metrics.md` between an image and a render of it, on the whole frame or a mask and
//! on that mask eroded by 2 px.

use std::path::PathBuf;

use ogm_mesh::metrics::{compare, Metrics};
use ogm_raster::{Image, Mask};

use crate::CliError;

/// Arguments of `ogm compare`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  ogm vectorize photo.png --mask m.png -o photo.ogm.json --png photo.ogm.png\n  ogm compare photo.png photo.ogm.png --mask m.png"
)]
pub(crate) struct Args {
    /// The source image (PNG, JPEG, WebP, TIFF, BMP or GIF; alpha is composited over
    /// black).
    image: PathBuf,
    /// The render to judge, the same size (alpha is composited over black).
    render: PathBuf,
    /// Compare only where this mask is on (>= 128: white on black, or opaque on
    /// transparent); default the whole frame.
    #[arg(long)]
    mask: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

fn json_of(m: &Metrics) -> String {
    format!(
        "{{\"pixels\":{},\"e_px\":{:.4},\"rmse\":{:.4},\"psnr\":{},\"mae\":[{:.4},{:.4},{:.4}]}}",
        m.pixels,
        m.e_px,
        m.rmse,
        if m.psnr.is_finite() {
            format!("{:.4}", m.psnr)
        } else {
            "null".into()
        },
        m.mae[0],
        m.mae[1],
        m.mae[2]
    )
}

/// `image` composited over black (`c·α`), RGB; an image without alpha as it is.
fn over_black(image: Image) -> Image {
    if image.channels() != 4 {
        return image;
    }
    let data = image
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0] * p[3], p[1] * p[3], p[2] * p[3]])
        .collect();
    Image::try_from_vec(image.width(), image.height(), 3, data).unwrap_or(image)
}

pub(crate) fn run(args: Args) -> Result<(), CliError> {
    let named = |p: &PathBuf, e: &dyn std::fmt::Display| {
        let (msg, name) = (e.to_string(), p.display().to_string());
        CliError(if msg.contains(&name) {
            msg
        } else {
            format!("{name}: {msg}")
        })
    };
    let image = Image::load(&args.image).map_err(|e| named(&args.image, &e))?;
    let render = Image::load(&args.render).map_err(|e| named(&args.render, &e))?;
    if (render.width(), render.height()) != (image.width(), image.height()) {
        return Err(CliError(format!(
            "{}: the render is {}x{}, the image {}x{}",
            args.render.display(),
            render.width(),
            render.height(),
            image.width(),
            image.height()
        )));
    }
    // An image with alpha is seen over black, as the render is: `compare X.png X.png` of
    // a cut-out gave 7 dB, the transparent pixels' colours against black.
    let image = over_black(image);
    // Grey renders compare as RGB.
    let render = if render.channels() < 3 {
        render.to_rgb()
    } else {
        render
    };
    let mask = match &args.mask {
        Some(p) => Mask::load_for(p, &image).map_err(|e| named(p, &e))?,
        None => Mask::filled(image.width(), image.height(), true),
    };
    let eroded = mask.erode(2.0);
    let whole = compare(&image, &render, Some(mask.data()))?;
    let inner = compare(&image, &render, Some(eroded.data())).ok();
    if args.json {
        say!(
            "{{\"mask\":{},\"eroded\":{}}}",
            json_of(&whole),
            inner.as_ref().map_or("null".into(), json_of)
        );
        return Ok(());
    }
    let what = if args.mask.is_some() { "mask" } else { "frame" };
    say!("| pixels | E_px | RMSE | PSNR dB | MAE R / G / B |");
    say!("|---|---|---|---|---|");
    let rows = [
        (what.to_string(), Some(whole)),
        (format!("{what} eroded 2 px"), inner),
    ];
    for (name, m) in rows {
        match m {
            Some(m) => say!(
                "| {name}: {} | {:.2} | {:.2} | {:.2} | {:.2} / {:.2} / {:.2} |",
                m.pixels,
                m.e_px,
                m.rmse,
                m.psnr,
                m.mae[0],
                m.mae[1],
                m.mae[2]
            ),
            None => say!("| {name}: 0 | – | – | – | – |"),
        }
    }
    Ok(())
}
