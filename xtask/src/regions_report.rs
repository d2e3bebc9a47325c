//! `cargo xtask regions-report [IMAGES_DIR] [--detail low|medium|high]... [--spots N]
//! [--runs N]` (`--spots`: the most spots at every level, instead of the level's):
//! whole-photo vectorization (no mask) on every photo of a folder, beside the single frame
//! mesh, the smallest JPEG of the same PSNR and — when `vtracer` and `resvg` are on the
//! PATH — VTracer at its defaults, rendered by resvg at the photo's size. Runs of ogm and
//! VTracer alternate per photo, `--runs` times each (default 3), and the time columns are
//! the medians (the machine's speed drifts by tens of percent within minutes). Prints a
//! Markdown table (docs/regions.md).

use std::ops::ControlFlow;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use ogm_mesh::pipeline::{vectorize, Objects, VectorizeOptions};
use ogm_mesh::raster::{Image, Mask};
use ogm_mesh::{metrics, Detail, Guides};

use crate::report::{matching_jpeg, pngs};
use crate::size_report::deflated;

/// One whole-photo run: PSNR on the frame, `.ogm` bytes, gzipped JSON bytes, seconds,
/// meshes, points, regions found.
struct Run {
    psnr: f64,
    ogm: usize,
    json_gz: usize,
    seconds: f64,
    meshes: usize,
    points: usize,
    segments: usize,
}

/// The seconds of one `vectorize` call on `image`, and its result.
fn timed(
    image: &Image,
    objects: Objects<'_>,
) -> Result<(ogm_mesh::pipeline::Vectorization, f64), String> {
    let options = VectorizeOptions::default();
    let start = Instant::now();
    let v = vectorize(image, objects, &Guides::default(), &options, |_| {
        ControlFlow::Continue(())
    })
    .map_err(|e| e.to_string())?;
    Ok((v, start.elapsed().as_secs_f64()))
}

fn run_ogm(image: &Image, objects: Objects<'_>) -> Result<Run, String> {
    let (v, seconds) = timed(image, objects)?;
    let rendered = v.artwork.render_at_scale(1.0).map_err(|e| e.to_string())?;
    let psnr = metrics::compare(&image.to_rgb(), &rendered, None)
        .map_err(|e| e.to_string())?
        .psnr;
    // The file `ogm vectorize -o X.ogm` writes: steps chosen within the render bound on the
    // photo and the artwork's coverage (the search is not in `seconds`).
    let rgb = image.to_rgb();
    let bound = ogm_io::LossBound {
        photo: Some((&rgb, ogm_io::LossBound::DEFAULT_PSNR_LOSS)),
        object: v.coverage.as_ref().map(|m| m.data()),
        ..ogm_io::LossBound::default()
    };
    let ogm = ogm_io::coarsest_within(&v.artwork, &bound)
        .map_err(|e| e.to_string())?
        .bytes
        .len();
    let json_gz = deflated(ogm_io::to_json_string(&v.artwork).as_bytes());
    Ok(Run {
        psnr,
        ogm,
        json_gz,
        seconds,
        meshes: v.artwork.meshes.len(),
        points: v.artwork.point_count(),
        segments: v.regions.map_or(0, |r| r.segments),
    })
}

/// VTracer at its defaults on `path`: PSNR of resvg's render, gzipped SVG bytes, seconds;
/// `None` when the tools are missing.
fn run_vtracer(path: &Path, image: &Image, dir: &Path) -> Option<(f64, usize, f64)> {
    let svg = dir.join("vtracer.svg");
    let png = dir.join("vtracer.png");
    let start = Instant::now();
    let ok = Command::new("vtracer")
        .arg("--input")
        .arg(path)
        .arg("--output")
        .arg(&svg)
        .output()
        .ok()?
        .status
        .success();
    let seconds = start.elapsed().as_secs_f64();
    if !ok {
        return None;
    }
    let rendered = Command::new("resvg")
        .arg("-w")
        .arg(image.width().to_string())
        .arg("-h")
        .arg(image.height().to_string())
        .arg(&svg)
        .arg(&png)
        .output()
        .ok()?
        .status
        .success();
    if !rendered {
        return None;
    }
    let back = Image::load(&png).ok()?;
    let psnr = metrics::compare(&image.to_rgb(), &back.to_rgb(), None)
        .ok()?
        .psnr;
    let bytes = deflated(&std::fs::read(&svg).ok()?);
    Some((psnr, bytes, seconds))
}

/// The median of `t` (not empty).
fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    if t.len() % 2 == 1 {
        t[t.len() / 2]
    } else {
        (t[t.len() / 2 - 1] + t[t.len() / 2]) / 2.0
    }
}

#[allow(clippy::print_stdout)]
pub(crate) fn run_all(
    dir: &Path,
    details: &[Detail],
    spots: Option<usize>,
    runs: usize,
) -> Result<(), String> {
    let photos = pngs(dir);
    if photos.is_empty() {
        return Err(format!("{}: no photos", dir.display()));
    }
    let scratch = std::env::temp_dir().join(format!("ogm-regions-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).map_err(|e| e.to_string())?;
    println!(
        "| photo | run | regions | meshes | points | PSNR | .ogm | JSON gz | time | JPEG same PSNR |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let kb = |b: usize| format!("{:.1} KB", b as f64 / 1000.0);
    // Per detail level, (ours, VTracer's) for every photo where VTracer ran after it:
    // (PSNR, bytes, seconds) each.
    type Pair = ((f64, usize, f64), (f64, usize, f64));
    let mut against: Vec<Vec<Pair>> = vec![Vec::new(); details.len()];
    for path in &photos {
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("?");
        let image = Image::load(path).map_err(|e| e.to_string())?;
        let all = Mask::filled(image.width(), image.height(), true);
        let jpeg = |psnr: f64| match matching_jpeg(&image, &all, psnr) {
            Some((q, n, _)) => format!("{} (q {q})", kb(n)),
            None => "–".into(),
        };
        let frame = run_ogm(&image, Objects::Frame)?;
        println!(
            "| {name} | frame 10×10 | – | 1 | {} | {:.2} dB | {} | {} | {:.2} s | {} |",
            frame.points,
            frame.psnr,
            kb(frame.ogm),
            kb(frame.json_gz),
            frame.seconds,
            jpeg(frame.psnr)
        );
        for (k, &d) in details.iter().enumerate() {
            let mut options = d.options();
            if let Some(n) = spots {
                options.max_spots = n;
            }
            let mut r = run_ogm(&image, Objects::Regions(&options))?;
            // VTracer right after each of ogm's runs; the times are the medians.
            let mut vt = run_vtracer(path, &image, &scratch);
            let (mut ours, mut theirs) = (vec![r.seconds], Vec::new());
            theirs.extend(vt.map(|v| v.2));
            for _ in 1..runs {
                ours.push(timed(&image, Objects::Regions(&options))?.1);
                theirs.extend(run_vtracer(path, &image, &scratch).map(|v| v.2));
            }
            r.seconds = median(ours);
            if let Some(v) = &mut vt {
                v.2 = median(theirs);
            }
            println!(
                "| {name} | regions, {} | {} | {} | {} | {:.2} dB | {} | {} | {:.2} s | {} |",
                d.name(),
                r.segments,
                r.meshes,
                r.points,
                r.psnr,
                kb(r.ogm),
                kb(r.json_gz),
                r.seconds,
                jpeg(r.psnr)
            );
            if let Some((psnr, bytes, seconds)) = vt {
                println!(
                    "| {name} | VTracer default | – | – | – | {psnr:.2} dB | – | {} (SVG) | {seconds:.2} s | {} |",
                    kb(bytes),
                    jpeg(psnr)
                );
                against[k].push(((r.psnr, r.ogm, r.seconds), (psnr, bytes, seconds)));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    println!();
    for (d, pairs) in details.iter().zip(&against) {
        if pairs.is_empty() {
            continue;
        }
        let n = pairs.len();
        let psnr = pairs.iter().filter(|(o, v)| o.0 >= v.0).count();
        let bytes = pairs.iter().filter(|(o, v)| 10 * o.1 <= v.1).count();
        let ours = median(pairs.iter().map(|p| p.0 .2).collect());
        let theirs = median(pairs.iter().map(|p| p.1 .2).collect());
        println!(
            "{}: PSNR ≥ VTracer default's on {psnr} of {n} photos; .ogm ≤ 1/10 of its deflated SVG on {bytes} of {n}; median time {ours:.2} s against {theirs:.2} s ({:.1}×)",
            d.name(),
            ours / theirs
        );
    }
    Ok(())
}
