//! `ogm interpolate A B --frames N [-o FRAME-%03d.png] [--mesh-out MESH-%03d.ogm.json]
//! [--apng OUT.png] [--fps F] [--bounce] [--scale S | --size WxH] [--quality Q]`: the
//! in-between frames of two key meshes of the same topology, as the paper animates key
//! frames (Fig. 9): frame `k` of `N` is the mesh `(1 − t)·A + t·B` with `t = k/(N − 1)`
//! (`ogm_mesh::interpolate_artwork`; every number of every control point interpolated
//! linearly), rendered to PNG, written as a mesh, or gathered into one animated PNG.

use std::path::{Path, PathBuf};

use ogm_mesh::{interpolate_artwork, Artwork, RenderOptions};
use rayon::prelude::*;

use crate::CliError;

/// Arguments of `ogm interpolate`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Frames are numbered from 0: frame 0 is A, frame N-1 is B.

Example (two photos of one size, each vectorized as one frame mesh of the same grid, have
the same topology; cut into regions, their regions differ):
  ogm vectorize day.jpg --frame --grid 8x8 -o a.ogm.json
  ogm vectorize dusk.jpg --frame --grid 8x8 -o b.ogm.json
  ogm interpolate a.ogm.json b.ogm.json --frames 24 -o frame-%03d.png --apng anim.png --bounce
      24 PNG frames frame-000.png ... frame-023.png, and anim.png, which a browser plays"
)]
pub(crate) struct Args {
    /// The first key mesh (*.ogm.json or *.ogm), frame 0.
    a: PathBuf,
    /// The second key mesh, the last frame; the same canvas, meshes and grids as A.
    b: PathBuf,
    /// Frames in all, both keys included (at least 2).
    #[arg(long, allow_negative_numbers = true)]
    frames: i64,
    /// The PNG frames to write: a pattern with one printf-style frame number, `%d` or
    /// `%0Nd` (`%%` for a percent sign), e.g. frame-%03d.png.
    #[arg(short, long)]
    output: Option<String>,
    /// The frames' meshes to write, a pattern as for -o; a name ending in .ogm writes the
    /// compact binary form, .ogm.json the readable one.
    #[arg(long)]
    mesh_out: Option<String>,
    /// One animated PNG of all frames (APNG: browsers and most image viewers play it),
    /// looping forever.
    #[arg(long)]
    apng: Option<PathBuf>,
    /// Frames per second of the animated PNG.
    #[arg(long, default_value_t = 12, allow_negative_numbers = true)]
    fps: i64,
    /// Play the animated PNG forth and back (A → B → A) instead of A → B, jump, A → B.
    #[arg(long)]
    bounce: bool,
    /// Pixels per canvas unit of the rendered frames; default 1.
    #[arg(long, conflicts_with = "size", allow_negative_numbers = true)]
    scale: Option<f64>,
    /// Size of the rendered frames, e.g. 640x480 (the canvas is stretched to fit).
    #[arg(long, value_parser = crate::render::parse_size, allow_hyphen_values = true)]
    size: Option<(usize, usize)>,
    /// Quantisation of .ogm mesh outputs: auto (each frame at the coarsest steps whose
    /// render stays within a mean of 0.25 levels of the unquantised one), or a level
    /// 1 … 12 (docs/format.md).
    #[arg(long, default_value_t = crate::export::Quality::Auto, allow_negative_numbers = true)]
    quality: crate::export::Quality,
    /// Worker threads (default: one per core); the outputs are the same for any count.
    #[arg(long)]
    threads: Option<usize>,
}

/// Most frames one call makes.
pub(crate) const MAX_FRAMES: i64 = 10_000;
/// Most bytes of raw frames held for an animated PNG (every frame is held until written).
const MAX_ANIMATION_BYTES: u64 = 2 << 30;

/// A file-name pattern with one frame number.
#[derive(Debug)]
pub(crate) struct Pattern {
    before: String,
    width: usize,
    after: String,
}

impl Pattern {
    /// Parses `name` with exactly one `%d` / `%0Nd` (and `%%` for `%`).
    pub(crate) fn parse(flag: &str, name: &str) -> Result<Self, CliError> {
        let bad = |why: &str| CliError(format!("{flag} {name}: {why}"));
        let (mut before, mut after) = (String::new(), String::new());
        let mut width = None;
        let mut chars = name.chars().peekable();
        while let Some(c) = chars.next() {
            let out = if width.is_some() {
                &mut after
            } else {
                &mut before
            };
            if c != '%' {
                out.push(c);
                continue;
            }
            if chars.peek() == Some(&'%') {
                chars.next();
                out.push('%');
                continue;
            }
            let mut digits = String::new();
            while let Some(d) = chars.peek().filter(|d| d.is_ascii_digit()) {
                digits.push(*d);
                chars.next();
            }
            if chars.next() != Some('d') {
                return Err(bad("a % must start %d or %0Nd (or be %%)"));
            }
            if width.is_some() {
                return Err(bad("more than one frame number (%d)"));
            }
            let w: usize = if digits.is_empty() {
                0
            } else {
                digits
                    .parse()
                    .ok()
                    .filter(|&w| w <= 12)
                    .ok_or_else(|| bad("the width of %0Nd is at most 12"))?
            };
            width = Some(w);
        }
        match width {
            Some(width) => Ok(Pattern {
                before,
                width,
                after,
            }),
            None => Err(bad(
                "the name needs a frame number, e.g. frame-%03d.png, or every frame would be the same file",
            )),
        }
    }

    /// The name of frame `k`.
    pub(crate) fn name(&self, k: usize) -> PathBuf {
        PathBuf::from(format!(
            "{}{k:0w$}{}",
            self.before,
            self.after,
            w = self.width
        ))
    }
}

fn read(path: &Path) -> Result<Artwork, CliError> {
    let art = ogm_io::read_artwork(path).map_err(|e| crate::read_error(path, e))?;
    ogm_io::validate(&art).map_err(|e| crate::read_error(path, e))?;
    Ok(art)
}

/// What one frame makes: its mesh file, its PNG file, its pixels for the animation.
#[derive(Default)]
struct Frame {
    mesh: Option<(PathBuf, Vec<u8>)>,
    png: Option<(PathBuf, Vec<u8>)>,
    rgba: Option<Vec<u8>>,
}

pub(crate) fn run(args: Args) -> Result<(), CliError> {
    if !(2..=MAX_FRAMES).contains(&args.frames) {
        return Err(CliError(format!(
            "--frames {}: must be 2 to {MAX_FRAMES} (both keys count)",
            args.frames
        )));
    }
    let n = args.frames as usize;
    if !(1..=1000).contains(&args.fps) {
        return Err(CliError(format!("--fps {}: must be 1 to 1000", args.fps)));
    }
    if args.output.is_none() && args.mesh_out.is_none() && args.apng.is_none() {
        return Err(CliError(
            "nothing to write: give -o FRAME-%03d.png, --mesh-out MESH-%03d.ogm.json or --apng OUT.png".into(),
        ));
    }
    crate::set_threads(args.threads)?;
    let frames_png = args
        .output
        .as_deref()
        .map(|p| Pattern::parse("-o", p))
        .transpose()?;
    let frames_mesh = args
        .mesh_out
        .as_deref()
        .map(|p| Pattern::parse("--mesh-out", p))
        .transpose()?;
    if let Some(p) = &frames_mesh {
        let name = p.name(0).to_string_lossy().to_ascii_lowercase();
        if !(name.ends_with(".ogm") || name.ends_with(".json")) {
            return Err(CliError(format!(
                "--mesh-out {}: the name must end in .ogm or .ogm.json",
                args.mesh_out.as_deref().unwrap_or("")
            )));
        }
    }
    let mut outputs: Vec<PathBuf> = Vec::new();
    for k in 0..n {
        outputs.extend(frames_png.iter().map(|p| p.name(k)));
        outputs.extend(frames_mesh.iter().map(|p| p.name(k)));
    }
    outputs.extend(args.apng.iter().cloned());
    let out_refs: Vec<&PathBuf> = outputs.iter().collect();
    crate::output::check(&[&args.a, &args.b], &out_refs)?;
    if let Some(p) = &args.apng {
        crate::output::check_extension(p, "--apng", "an animated PNG", &["png", "apng"])?;
    }
    if let Some(p) = frames_png.iter().map(|p| p.name(0)).next() {
        crate::output::check_extension(&p, "-o", "PNG frames", &["png"])?;
    }

    let (a, b) = (read(&args.a)?, read(&args.b)?);
    ogm_mesh::check_topology(&a, &b).map_err(|e| {
        CliError(format!(
            "{} and {} cannot be interpolated: {e} (the keys need the same canvas, meshes and \
             grids: vectorize both with --frame and one --grid, or with the same masks)",
            args.a.display(),
            args.b.display()
        ))
    })?;
    let opts = match (args.scale, args.size) {
        (_, Some((w, h))) => RenderOptions::fit(a.width as f64, a.height as f64, w, h),
        (Some(s), None) if !(s.is_finite() && s > 0.0) => {
            return Err(CliError(format!("--scale {s} must be a positive number")))
        }
        (s, None) => RenderOptions::at_scale(a.width as usize, a.height as usize, s.unwrap_or(1.0)),
    };
    let (w, h) = (opts.width, opts.height);
    let rendering = frames_png.is_some() || args.apng.is_some();
    if rendering && (w as u64).saturating_mul(h as u64) > crate::render::MAX_RENDER_PIXELS {
        return Err(CliError(format!(
            "a {w}x{h} render is more than the limit of {} pixels",
            crate::render::MAX_RENDER_PIXELS
        )));
    }
    let raw = (w as u64) * (h as u64) * 4 * n as u64;
    if args.apng.is_some() && raw > MAX_ANIMATION_BYTES {
        return Err(CliError(format!(
            "--apng: {n} frames of {w}x{h} px are {:.1} GB of pixels, more than the limit of {:.1} GB: fewer frames or a smaller --size",
            raw as f64 / 1e9,
            MAX_ANIMATION_BYTES as f64 / 1e9
        )));
    }

    // Every byte is made before the first file is written. The frames are made in parallel
    // (a PNG's DEFLATE is serial: 24 frames at 1280x720 took 2.8–2.9 s on two cores, now
    // 1.8 s), and taken in order, the first failure first: the same bytes.
    let frame = |k: usize| -> Result<Frame, CliError> {
        let t = k as f64 / (n - 1) as f64;
        let art = interpolate_artwork(&a, &b, t).map_err(|e| CliError::work(e.to_string()))?;
        let mut made = Frame::default();
        if let Some(p) = &frames_mesh {
            let path = p.name(k);
            let bytes = if ogm_io::is_ogm_path(&path) {
                crate::export::ogm_bytes(&art, args.quality, None)?.0
            } else {
                ogm_io::to_json_string(&art).into_bytes()
            };
            made.mesh = Some((path, bytes));
        }
        if rendering {
            let rgba = ogm_mesh::render(&art.meshes, &opts)
                .map_err(|e| CliError::work(e.to_string()))?
                .to_u8();
            if let Some(p) = &frames_png {
                let png = ogm_raster::encode_png_u8(w, h, 4, &rgba)
                    .map_err(|e| CliError::work(e.to_string()))?;
                made.png = Some((p.name(k), png));
            }
            if args.apng.is_some() {
                made.rgba = Some(rgba);
            }
        }
        Ok(made)
    };
    let made: Vec<Result<Frame, CliError>> = (0..n).into_par_iter().map(frame).collect();
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    let mut animation: Vec<Vec<u8>> = Vec::new();
    for f in made {
        let f = f?;
        files.extend(f.mesh);
        files.extend(f.png);
        animation.extend(f.rgba);
    }
    if let Some(path) = &args.apng {
        if args.bounce && n > 2 {
            let back: Vec<Vec<u8>> = animation[1..n - 1].iter().rev().cloned().collect();
            animation.extend(back);
        }
        let bytes = apng(w, h, &animation, args.fps as u16)?;
        files.push((path.clone(), bytes));
    }
    crate::output::write_all(&files)?;
    let mut wrote = Vec::new();
    if let (Some(p), Some(o)) = (&frames_png, &args.output) {
        let _ = p;
        wrote.push(format!("{n} frames {o}"));
    }
    if let Some(o) = &args.mesh_out {
        wrote.push(format!("{n} meshes {o}"));
    }
    if let Some(p) = &args.apng {
        wrote.push(format!(
            "{} ({} frames at {} fps{})",
            p.display(),
            animation.len(),
            args.fps,
            if args.bounce { ", forth and back" } else { "" }
        ));
    }
    say!(
        "{} -> {}: {n} frames of {}x{} patches in {} mesh(es), {w}x{h} px; wrote {}",
        args.a.display(),
        args.b.display(),
        a.meshes.first().map_or(0, |m| m.cols()),
        a.meshes.first().map_or(0, |m| m.rows()),
        a.meshes.len(),
        wrote.join(", ")
    );
    Ok(())
}

/// An animated PNG (APNG) of 8-bit RGBA frames, each shown `1/fps` s, looping forever; the
/// first frame is also the still image that viewers without APNG show.
pub(crate) fn apng(w: usize, h: usize, frames: &[Vec<u8>], fps: u16) -> Result<Vec<u8>, CliError> {
    let err = |e: png::EncodingError| CliError::work(format!("animated PNG: {e}"));
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_animated(frames.len() as u32, 0).map_err(err)?;
        enc.set_frame_delay(1, fps).map_err(err)?;
        let mut writer = enc.write_header().map_err(err)?;
        for f in frames {
            writer.write_image_data(f).map_err(err)?;
        }
        writer.finish().map_err(err)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_number_frames_and_refuse_what_would_collide() {
        let p = Pattern::parse("-o", "out/frame-%03d.png").unwrap();
        assert_eq!(p.name(7), PathBuf::from("out/frame-007.png"));
        assert_eq!(p.name(1234), PathBuf::from("out/frame-1234.png"));
        let p = Pattern::parse("-o", "100%%-%d.png").unwrap();
        assert_eq!(p.name(3), PathBuf::from("100%-3.png"));
        for bad in ["frame.png", "a%d%d.png", "a%s.png", "a%099d.png"] {
            assert!(Pattern::parse("-o", bad).is_err(), "{bad}");
        }
    }
}
