//! `cargo xtask fit-report [IMAGES_DIR]`: the fit's quality and speed table over sample
//! photos (issue 6), `fixtures/` by default. For every photo with a mask (`photos/X.png` or
//! `X.png`, with `masks/X_mask.png`) and
//! every crop (`crops/*.png`, full frame), at grids 10×10 and 20×20, it prints E_px and PSNR
//! on the object (and on the object eroded by 2 px) for: the initial mesh, the fitted mesh,
//! and a smooth baseline with as many vertices (the image box-averaged onto the mesh's
//! `(cols+1) × (rows+1)` vertex grid, then upsampled with Catmull-Rom bicubic), plus the
//! fit's wall time (image decoded to mesh written, release build) and LM iterations, and
//! the PSNR and fit time with free colours (`--free-colors`).

use std::ops::ControlFlow;
use std::path::Path;
use std::time::Instant;

use ogm_mesh::fit::{fit, FitOptions};
use ogm_mesh::pipeline::{vectorize, Objects, Vectorization, VectorizeOptions};
use ogm_mesh::{initial_object, metrics, Artwork, Guides};
use ogm_raster::{foreground_colors, ForegroundOptions, Image, Mask};

/// The smooth baseline: box average onto a `gw × gh` grid, Catmull-Rom back up.
fn baseline(img: &Image, gw: usize, gh: usize) -> Image {
    let rgb = img.to_rgb();
    let (w, h) = (rgb.width(), rgb.height());
    let mut small = image::Rgb32FImage::new(gw as u32, gh as u32);
    for j in 0..gh {
        for i in 0..gw {
            let (x0, x1) = (i * w / gw, ((i + 1) * w / gw).max(i * w / gw + 1));
            let (y0, y1) = (j * h / gh, ((j + 1) * h / gh).max(j * h / gh + 1));
            let mut s = [0.0f32; 3];
            for y in y0..y1.min(h) {
                for x in x0..x1.min(w) {
                    for c in 0..3 {
                        s[c] += rgb.pixel(x, y)[c];
                    }
                }
            }
            let n = ((x1.min(w) - x0) * (y1.min(h) - y0)) as f32;
            small.put_pixel(i as u32, j as u32, image::Rgb(s.map(|v| v / n)));
        }
    }
    let up = image::imageops::resize(
        &small,
        w as u32,
        h as u32,
        image::imageops::FilterType::CatmullRom,
    );
    Image::try_from_vec(w, h, 3, up.into_raw()).expect("sizes match")
}

struct Row {
    name: String,
    grid: usize,
    initial: (metrics::Metrics, metrics::Metrics),
    fitted: (metrics::Metrics, metrics::Metrics),
    base: (metrics::Metrics, metrics::Metrics),
    /// The fit with free colours (`--free-colors`): object PSNR, fit time.
    free: (f64, f64),
    seconds: f64,
    iterations: usize,
}

fn run_one(name: &str, path: &Path, mask: Option<&Path>, grid: usize) -> Result<Row, String> {
    let e = |x: &dyn std::fmt::Display| format!("{name}: {x}");
    let start = Instant::now();
    let image = Image::load(path).map_err(|x| e(&x))?;
    let mask = match mask {
        Some(m) => Some(Mask::load_for(m, &image).map_err(|x| e(&x))?),
        None => None,
    };
    let masks: Vec<Mask> = mask.iter().cloned().collect();
    let objects = match mask {
        Some(_) => Objects::Masks(&masks),
        None => Objects::Frame,
    };
    let mut options = VectorizeOptions::default();
    options.init.cols = grid;
    options.init.rows = grid;
    let run = |options: &VectorizeOptions| {
        vectorize(&image, objects, &Guides::default(), options, |_| {
            ControlFlow::Continue(())
        })
        .map_err(|x| e(&x))
    };
    let fitted = run(&options)?;
    let iterations = fitted.iterations();
    let (w, h) = (image.width() as u32, image.height() as u32);
    let art = &fitted.artwork;
    let out = std::env::temp_dir().join(format!("ogm-report-{name}-{grid}.ogm.json"));
    ogm_io::write_json(&out, art).map_err(|x| e(&x))?;
    let seconds = start.elapsed().as_secs_f64();
    let initial = {
        let mut o = options.clone();
        o.fit.iterations = 0;
        run(&o)?
    };
    options.fit.free_colors = true;
    let free_start = Instant::now();
    let free = run(&options)?;
    let free_seconds = free_start.elapsed().as_secs_f64();
    let full = Mask::filled(image.width(), image.height(), true);
    let m = mask.unwrap_or(full);
    let eroded = m.erode(2.0);
    let score = |img: &Image| -> Result<(metrics::Metrics, metrics::Metrics), String> {
        Ok((
            metrics::compare(&image, img, Some(m.data())).map_err(|x| e(&x))?,
            metrics::compare(&image, img, Some(eroded.data())).map_err(|x| e(&x))?,
        ))
    };
    let render = |v: &Vectorization| {
        Artwork::single(w, h, v.artwork.meshes[0].clone())
            .render_at_scale(1.0)
            .map_err(|x| e(&x))
    };
    Ok(Row {
        name: name.to_string(),
        grid,
        initial: score(&render(&initial)?)?,
        fitted: score(&render(&fitted)?)?,
        base: score(&baseline(&image, grid + 1, grid + 1))?,
        free: (score(&render(&free)?)?.0.psnr, free_seconds),
        seconds,
        iterations,
    })
}

#[allow(clippy::print_stdout)]
pub(crate) fn run(dir: &Path) -> Result<(), String> {
    let mut cases: Vec<(String, std::path::PathBuf, Option<std::path::PathBuf>)> = Vec::new();
    let list = |sub: &str| -> Vec<std::path::PathBuf> {
        let mut v: Vec<_> = std::fs::read_dir(dir.join(sub))
            .map(|r| {
                r.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "png"))
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    // Photos: `photos/*.png`, and `*.png` at the top (the layout of `fixtures/`).
    for photo in list("photos").into_iter().chain(list("")) {
        let stem = photo.file_stem().unwrap().to_string_lossy().into_owned();
        let mask = dir.join("masks").join(format!("{stem}_mask.png"));
        if mask.exists() {
            cases.push((stem, photo, Some(mask)));
        }
    }
    for crop in list("crops") {
        cases.push((
            crop.file_stem().unwrap().to_string_lossy().into_owned(),
            crop,
            None,
        ));
    }
    if cases.is_empty() {
        return Err(format!(
            "no photos with masks or crops under {}",
            dir.display()
        ));
    }
    println!("| image | grid | initial E_px / PSNR | fitted E_px / PSNR | baseline E_px / PSNR | fitted, eroded 2 px | fitted − baseline PSNR | time s | LM its | free colours: PSNR / fit s |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut wins = 0;
    let mut total = 0;
    for (name, path, mask) in &cases {
        for grid in [10, 20] {
            let r = run_one(name, path, mask.as_deref(), grid)?;
            let d = r.fitted.0.psnr - r.base.0.psnr;
            total += 1;
            if r.fitted.0.psnr > r.base.0.psnr && r.fitted.0.psnr > r.initial.0.psnr {
                wins += 1;
            }
            println!(
                "| {} | {g}×{g} | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} / {:.2} | {:+.2} dB | {:.2} | {} | {:.2} / {:.2} |",
                r.name,
                r.initial.0.e_px,
                r.initial.0.psnr,
                r.fitted.0.e_px,
                r.fitted.0.psnr,
                r.base.0.e_px,
                r.base.0.psnr,
                r.fitted.1.e_px,
                r.fitted.1.psnr,
                d,
                r.seconds,
                r.iterations,
                r.free.0,
                r.free.1,
                g = r.grid
            );
        }
    }
    println!(
        "\nfitted beats both initial and baseline (PSNR on the object) in {wins} of {total} cases"
    );
    Ok(())
}

/// A deterministic standard normal sample stream (xorshift64* + Box–Muller).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// Fits a synthetic scene from its true boundary; `(error vs clean, error vs target)` on the
/// mask eroded by 2 px, for the given options and target image.
fn fit_scene(
    root: &Path,
    clean: &Image,
    target: &Image,
    opts: &FitOptions,
) -> Result<(metrics::Metrics, metrics::Metrics), String> {
    let dir = root.join("fixtures/synthetic");
    let mask = Mask::load_for(dir.join("synth_a_mask.png"), clean).map_err(|e| e.to_string())?;
    let (coons, cols, rows) =
        ogm_io::read_scene_boundary(dir.join("synth_a.scene.json")).map_err(|e| e.to_string())?;
    let (fg, _) = foreground_colors(target, &mask, &ForegroundOptions::default())
        .map_err(|e| e.to_string())?;
    let sample = |p: glam::DVec2| {
        let mut s = [0.0f32; 3];
        fg.sample_bilinear(p.x, p.y, &mut s);
        glam::DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64)
    };
    let mesh =
        ogm_mesh::GradientMesh::even(&coons, cols, rows, sample).map_err(|e| e.to_string())?;
    let us = (0..=cols).map(|i| i as f64 / cols as f64).collect();
    let vs = (0..=rows).map(|j| j as f64 / rows as f64).collect();
    let initial = ogm_mesh::MeshObject::new(mesh, coons, us, vs);
    let (fitted, _) =
        fit(&initial, &fg, None, opts, |_| ControlFlow::Continue(())).map_err(|e| e.to_string())?;
    let render = Artwork::single(clean.width() as u32, clean.height() as u32, fitted.mesh)
        .render_at_scale(1.0)
        .map_err(|e| e.to_string())?;
    let eroded = mask.erode(2.0);
    Ok((
        metrics::compare(clean, &render, Some(eroded.data())).map_err(|e| e.to_string())?,
        metrics::compare(target, &render, Some(eroded.data())).map_err(|e| e.to_string())?,
    ))
}

/// Ablations on the ground-truth scene: smoothness on/off on a noisy copy (the paper's
/// Fig. 5), and free vs sampled colours.
#[allow(clippy::print_stdout)]
pub(crate) fn ablation(root: &Path) -> Result<(), String> {
    let clean = Image::load(root.join("fixtures/synthetic/synth_a.png"))
        .map_err(|e| e.to_string())?
        .to_rgb();
    let mut noisy = clean.clone();
    let mut noise = Noise(0x9E37_79B9_7F4A_7C15);
    for v in noisy.data_mut() {
        *v = (*v + (12.0 / 255.0) * noise.normal() as f32).clamp(0.0, 1.0);
    }
    println!("\nAblations on synth_a (4×4 patches from its true boundary, 512×512), errors on the mask eroded by 2 px:\n");
    println!("| target | λ | colours | E_px / PSNR vs clean | E_px / PSNR vs target |");
    println!("|---|---|---|---|---|");
    for (name, target) in [("clean", &clean), ("noisy (σ = 12 levels)", &noisy)] {
        for (lambda, free) in [(50.0, false), (0.0, false), (50.0, true)] {
            let opts = FitOptions {
                lambda,
                free_colors: free,
                ..FitOptions::default()
            };
            let (c, t) = fit_scene(root, &clean, target, &opts)?;
            println!(
                "| {name} | {lambda} | {} | {:.2} / {:.2} | {:.2} / {:.2} |",
                if free { "free" } else { "sampled" },
                c.e_px,
                c.psnr,
                t.e_px,
                t.psnr
            );
        }
    }
    Ok(())
}

/// The smallest baseline JPEG (quality 1–100, `image`'s encoder) whose PSNR on `mask` is at
/// least `psnr`: `(quality, bytes, its PSNR)`, or `None` if even quality 100 falls short.
pub(crate) fn matching_jpeg(img: &Image, mask: &Mask, psnr: f64) -> Option<(u8, usize, f64)> {
    let rgb = img.to_rgb();
    let bytes: Vec<u8> = rgb.to_u8();
    let (w, h) = (rgb.width() as u32, rgb.height() as u32);
    let at = |q: u8| -> (usize, f64) {
        let mut out = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, q)
            .encode(&bytes, w, h, image::ExtendedColorType::Rgb8)
            .expect("in memory");
        let back = Image::decode(&out).expect("our own JPEG decodes");
        (
            out.len(),
            metrics::compare(&rgb, &back, Some(mask.data()))
                .expect("same size")
                .psnr,
        )
    };
    lowest_quality(1, at, psnr)
}

/// The lowest encoder quality in `from..=100` whose PSNR (`at(q).1`, rising with `q`) is at
/// least `psnr`, by bisection: `(quality, bytes, its PSNR)`, or `None` if 100 falls short.
pub(crate) fn lowest_quality(
    from: u8,
    at: impl Fn(u8) -> (usize, f64),
    psnr: f64,
) -> Option<(u8, usize, f64)> {
    let (mut lo, mut hi) = (from, 100u8);
    if at(hi).1 < psnr {
        return None;
    }
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if at(mid).1 >= psnr {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    let (n, p) = at(lo);
    Some((lo, n, p))
}

/// The `*.png` files in `dir` that are not masks (`*_mask.png`), sorted; none if it is
/// missing.
pub(crate) fn pngs(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .filter(|p| !p.to_string_lossy().ends_with("_mask.png"))
        .collect();
    v.sort();
    v
}

/// One size-report case: name, image, mask (`None`: the whole frame).
pub(crate) type Case = (String, std::path::PathBuf, Option<std::path::PathBuf>);

/// The size-report cases under `dir`: every photo with a mask (`photos/X.png` or `X.png`
/// with `masks/X_mask.png`; `guides/X.png` with `guides/X_mask.png`), every crop
/// (`crops/*.png`, whole frame).
pub(crate) fn size_cases(dir: &Path) -> Vec<Case> {
    let list = |sub: &str| pngs(&dir.join(sub));
    let mut cases = Vec::new();
    for (sub, masks) in [("photos", "masks"), ("", "masks"), ("guides", "guides")] {
        for photo in list(sub) {
            let stem = photo.file_stem().unwrap().to_string_lossy().into_owned();
            let mask = dir.join(masks).join(format!("{stem}_mask.png"));
            if mask.exists() {
                cases.push((stem, photo, Some(mask)));
            }
        }
    }
    for crop in list("crops") {
        let stem = crop.file_stem().unwrap().to_string_lossy().into_owned();
        cases.push((stem, crop, None));
    }
    cases
}

/// The curved-edge scene of the vector-line ablation: a 160×160 image split by a sharp
/// (4×4 supersampled) edge `x = 80 + 18·sin(y/25)` between two ramps, and that curve as a
/// `v` line.
fn edge_scene() -> (Image, ogm_mesh::fit::VectorLines) {
    let (w, h) = (160usize, 160usize);
    let edge = |y: f64| 80.0 + 18.0 * (y / 25.0).sin();
    let mut img = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
            let mut left = 0.0;
            for sy in 0..4 {
                for sx in 0..4 {
                    let (px, py) = (
                        x as f64 + (sx as f64 + 0.5) / 4.0,
                        y as f64 + (sy as f64 + 0.5) / 4.0,
                    );
                    if px < edge(py) {
                        left += 1.0 / 16.0;
                    }
                }
            }
            let warm = [0.85 - 0.002 * fy, 0.35 + 0.001 * fx, 0.15];
            let cool = [0.15, 0.30 + 0.002 * fy, 0.80 - 0.001 * fx];
            for c in 0..3 {
                img.pixel_mut(x, y)[c] = (left * warm[c] + (1.0 - left) * cool[c]) as f32;
            }
        }
    }
    let line: Vec<glam::DVec2> = (0..=32)
        .map(|k| glam::DVec2::new(edge(k as f64 * 5.0), k as f64 * 5.0))
        .collect();
    (
        img,
        ogm_mesh::fit::VectorLines::from_polylines(&[], &[line]),
    )
}

/// The smooth-ridge scene: a dark Gaussian ridge (σ = 5 px) along
/// `y = 80 + 25·sin(x/30)` on light ramps, 160×160, and that curve as a `u` line.
fn ridge_scene() -> (Image, ogm_mesh::fit::VectorLines) {
    let (w, h) = (160usize, 160usize);
    let centre = |x: f64| 80.0 + 25.0 * (x / 30.0).sin();
    let mut img = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
            let d = fy - centre(fx);
            let ridge = (-d * d / (2.0 * 25.0)).exp();
            let base = [0.9 - 0.002 * fy, 0.8 - 0.001 * fy, 0.6 + 0.001 * fx];
            let dark = [0.25, 0.1, 0.35];
            for c in 0..3 {
                img.pixel_mut(x, y)[c] = (base[c] * (1.0 - ridge) + dark[c] * ridge) as f32;
            }
        }
    }
    let line: Vec<glam::DVec2> = (0..=32)
        .map(|k| glam::DVec2::new(k as f64 * 5.0, centre(k as f64 * 5.0)))
        .collect();
    (
        img,
        ogm_mesh::fit::VectorLines::from_polylines(&[line], &[]),
    )
}

/// The vector-line ablation (the paper's Fig. 6): each scene fitted full frame with a 4×4
/// mesh, without the line and with it at several β.
#[allow(clippy::print_stdout)]
pub(crate) fn line_ablation() -> Result<(), String> {
    println!("\nVector lines (Fig. 6): 160×160 scenes, 4×4 mesh, whole frame, one line along the feature:\n");
    println!("| scene | vector line | β | E_px / PSNR |");
    println!("|---|---|---|---|");
    for (scene, (img, lines)) in [
        ("sharp curved edge", edge_scene()),
        ("smooth curved ridge", ridge_scene()),
    ] {
        let object = initial_object(&img, None, 4, 4).map_err(|e| e.to_string())?;
        for (name, beta, l) in [
            ("none", 0.0, ogm_mesh::fit::VectorLines::none()),
            ("along the feature", 2.0, lines.clone()),
            ("along the feature", 20.0, lines.clone()),
            ("along the feature", 200.0, lines),
        ] {
            let opts = FitOptions {
                beta,
                ..FitOptions::default()
            };
            let (fitted, _) = ogm_mesh::fit::fit_with_lines(&object, &img, None, &l, &opts, |_| {
                ControlFlow::Continue(())
            })
            .map_err(|e| e.to_string())?;
            let render = Artwork::single(img.width() as u32, img.height() as u32, fitted.mesh)
                .render_at_scale(1.0)
                .map_err(|e| e.to_string())?;
            let m = metrics::compare(&img, &render, None).map_err(|e| e.to_string())?;
            println!(
                "| {scene} | {name} | {beta} | {:.2} / {:.2} |",
                m.e_px, m.psnr
            );
        }
    }
    Ok(())
}
