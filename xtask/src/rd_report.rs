//! `cargo xtask rd-report [IMAGES_DIR]`: rate–distortion of uniform and adaptive meshes
//! (issue 15). For every fixture photo with its mask and every crop ([`size_cases`]):
//! the PSNR on the object of uniform grids 4×4…32×32 and of adaptive meshes at a few
//! point budgets (started from the automatic grid), against points and against `.ogm`
//! bytes ([`ogm_io::to_ogm`] at the default quantisation; the PSNR of the decoded mesh),
//! with the smallest JPEG of at least each uniform mesh's PSNR on the same byte axis.
//! Each budget is a uniform grid's point count: a table sets each adaptive mesh beside its
//! uniform twin (PSNR, and wall time as a multiple of the twin's, the issue's time target).
//! Then the issue's two targets: the points an adaptive run needs for the uniform 20×20
//! PSNR (`target_psnr`, at most 441 points), and whether `target_psnr` meets the uniform
//! 32×32 PSNR. Writes the plot `docs/images/rd-report.svg`. Times are printed, never
//! checked.

use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Instant;

use ogm_mesh::pipeline::{vectorize, AdaptiveOptions, Objects, VectorizeOptions};
use ogm_mesh::{metrics, Artwork, Guides};
use ogm_raster::{Image, Mask};

use crate::report::{matching_jpeg, size_cases};

/// The uniform grids of the curve.
const GRIDS: [usize; 6] = [4, 8, 12, 16, 20, 32];
/// The adaptive point budgets of the curve: the points of the uniform 8×8, 12×12, 16×16
/// and 20×20 grids, so that each has a uniform twin of as many points.
const BUDGETS: [usize; 4] = [81, 169, 289, 441];

/// One mesh of a curve.
struct Point {
    points: usize,
    psnr: f64,
    bytes: usize,
    decoded_psnr: f64,
    seconds: f64,
    note: String,
}

/// Vectorizes `image` (its object `mask`, or the frame) with `options`.
fn run(
    image: &Image,
    mask: &Mask,
    framed: bool,
    options: &VectorizeOptions,
) -> Result<Point, String> {
    let masks = [mask.clone()];
    let objects = if framed {
        Objects::Frame
    } else {
        Objects::Masks(&masks)
    };
    let t = Instant::now();
    let done = vectorize(image, objects, &Guides::default(), options, |_| {
        ControlFlow::Continue(())
    })
    .map_err(|e| e.to_string())?;
    let seconds = t.elapsed().as_secs_f64();
    let art: &Artwork = &done.artwork;
    let psnr_of = |a: &Artwork| -> Result<f64, String> {
        let r = a.render_at_scale(1.0).map_err(|e| e.to_string())?;
        Ok(metrics::compare(image, &r, Some(mask.data()))
            .map_err(|e| e.to_string())?
            .psnr)
    };
    let bytes = ogm_io::to_ogm(art, &ogm_io::Quantization::DEFAULT).map_err(|e| e.to_string())?;
    let back = ogm_io::from_ogm_bytes(&bytes).map_err(|e| e.to_string())?;
    let note = done
        .objects
        .iter()
        .filter_map(|o| o.adaptive.as_ref())
        .map(|a| a.stop.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    Ok(Point {
        points: art.point_count(),
        psnr: psnr_of(art)?,
        bytes: bytes.len(),
        decoded_psnr: psnr_of(&back)?,
        seconds,
        note,
    })
}

/// Options of a uniform `g`×`g` fit, or of an adaptive run from the automatic grid.
fn options(grid: Option<usize>, adaptive: Option<AdaptiveOptions>) -> VectorizeOptions {
    let mut o = VectorizeOptions::default();
    if let Some(g) = grid {
        (o.init.cols, o.init.rows) = (g, g);
    } else {
        o.init.patch_extent = Some(AdaptiveOptions::START_PATCH_EXTENT);
    }
    o.adaptive = adaptive;
    o
}

/// One case's curves: uniform, adaptive, JPEG `(bytes, PSNR)`.
struct Curves {
    name: String,
    uniform: Vec<Point>,
    adaptive: Vec<Point>,
    jpeg: Vec<(usize, f64)>,
}

#[allow(clippy::print_stdout)]
pub(crate) fn run_all(root: &Path, dir: &Path) -> Result<(), String> {
    let cases = size_cases(dir);
    if cases.is_empty() {
        return Err(format!(
            "no photos with masks or crops under {}",
            dir.display()
        ));
    }
    let start = Instant::now();
    let mut all = Vec::new();
    let mut targets = Vec::new();
    let mut twins = Vec::new();
    println!("| image | mesh | points | PSNR | .ogm bytes | decoded PSNR | JPEG of ≥ same PSNR | time | stop |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, path, mask_path) in &cases {
        let image = Image::load(path)
            .map_err(|e| format!("{name}: {e}"))?
            .to_rgb();
        let framed = mask_path.is_none();
        let mask = match mask_path {
            Some(m) => Mask::load_for(m, &image).map_err(|e| format!("{name}: {e}"))?,
            None => Mask::filled(image.width(), image.height(), true),
        };
        let mut c = Curves {
            name: name.clone(),
            uniform: Vec::new(),
            adaptive: Vec::new(),
            jpeg: Vec::new(),
        };
        let row = |what: &str, p: &Point, jpeg: &str| {
            println!(
                "| {name} | {what} | {} | {:.2} dB | {} B | {:.2} dB | {jpeg} | {:.1} s | {} |",
                p.points, p.psnr, p.bytes, p.decoded_psnr, p.seconds, p.note
            );
        };
        for g in GRIDS {
            // A grid too fine for the object (patches under 2 px) is left out.
            let p = match run(&image, &mask, framed, &options(Some(g), None)) {
                Err(e) if e.contains("too small") => continue,
                p => p?,
            };
            let jpeg = match matching_jpeg(&image, &mask, p.decoded_psnr) {
                Some((q, n, jp)) => {
                    c.jpeg.push((n, jp));
                    format!("{n} B (q {q})")
                }
                None => "none".into(),
            };
            row(&format!("uniform {g}×{g}"), &p, &jpeg);
            c.uniform.push(p);
        }
        for b in BUDGETS {
            let a = AdaptiveOptions {
                max_points: Some(b),
                ..AdaptiveOptions::DEFAULT
            };
            let p = run(&image, &mask, framed, &options(None, Some(a)))?;
            row(&format!("adaptive ≤ {b}"), &p, "");
            if let Some(u) = c.uniform.iter().find(|u| u.points == b) {
                twins.push((
                    name.clone(),
                    b,
                    u.psnr,
                    u.seconds,
                    p.points,
                    p.psnr,
                    p.seconds,
                ));
            }
            c.adaptive.push(p);
        }
        // The targets: the uniform 20×20 PSNR within its 441 points; the 32×32 PSNR.
        let u20 = c.uniform.iter().find(|p| p.points == 441).map(|p| p.psnr);
        let u32_ = c
            .uniform
            .iter()
            .find(|p| p.points == 33 * 33)
            .map(|p| p.psnr);
        for (label, t, most) in [("20×20", u20, 441), ("32×32", u32_, 33 * 33)] {
            let Some(t) = t else { continue };
            let a = AdaptiveOptions {
                target_psnr: Some(t),
                max_points: Some(most),
                ..AdaptiveOptions::DEFAULT
            };
            let p = run(&image, &mask, framed, &options(None, Some(a)))?;
            row(&format!("adaptive to {t:.2} dB (uniform {label})"), &p, "");
            targets.push((name.clone(), label, t, most, p));
        }
        c.uniform.sort_by_key(|p| p.points);
        c.adaptive.sort_by_key(|p| p.points);
        all.push(c);
    }
    println!();
    println!("| image | uniform grid | uniform PSNR | adaptive points | adaptive PSNR | Δ | time uniform / adaptive | ratio |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, b, up, us, ap, a, at) in &twins {
        let g = (*b as f64).sqrt() as usize - 1;
        println!(
            "| {name} | {g}×{g} ({b}) | {up:.2} dB | {ap} | {a:.2} dB | {:+.2} dB | {us:.1} s / {at:.1} s | {:.1}× |",
            a - up,
            at / us
        );
    }
    println!();
    println!("| image | target | uniform points | adaptive points | saved | adaptive PSNR | met |");
    println!("|---|---|---|---|---|---|---|");
    for (name, label, t, most, p) in &targets {
        let met = p.psnr >= *t;
        println!(
            "| {name} | {t:.2} dB (uniform {label}) | {most} | {} | {:.0} % | {:.2} dB | {} |",
            p.points,
            100.0 * (1.0 - p.points as f64 / *most as f64),
            p.psnr,
            if met { "yes" } else { "no" }
        );
    }
    let svg = plot(&all);
    let out = root.join("docs/images/rd-report.svg");
    std::fs::write(&out, svg).map_err(|e| format!("{}: {e}", out.display()))?;
    println!(
        "\nwrote {} in {:.0} s",
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The plot: one row a case, PSNR against points (left) and against bytes (right, log
/// scale), uniform (blue), adaptive (red), JPEG (grey).
fn plot(all: &[Curves]) -> String {
    let (pw, ph, m) = (360.0, 220.0, 50.0);
    let (w, h) = (2.0 * (pw + m) + m, all.len() as f64 * (ph + m + 20.0) + m);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    for (k, c) in all.iter().enumerate() {
        let y0 = m + k as f64 * (ph + m + 20.0);
        let psnrs = c
            .uniform
            .iter()
            .chain(&c.adaptive)
            .flat_map(|p| [p.psnr, p.decoded_psnr])
            .chain(c.jpeg.iter().map(|j| j.1));
        let (lo, hi) = psnrs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p), b.max(p))
        });
        let (lo, hi) = (lo.floor(), hi.ceil());
        let most_points = c
            .uniform
            .iter()
            .chain(&c.adaptive)
            .map(|p| p.points)
            .max()
            .unwrap_or(1) as f64;
        let bytes = c
            .uniform
            .iter()
            .chain(&c.adaptive)
            .map(|p| p.bytes)
            .chain(c.jpeg.iter().map(|j| j.0));
        let (blo, bhi) = bytes.fold((f64::INFINITY, 0.0f64), |(a, b), n| {
            (a.min(n as f64), b.max(n as f64))
        });
        let (blo, bhi) = (blo.log10().floor(), bhi.log10().ceil());
        for panel in 0..2 {
            let x0 = m + panel as f64 * (pw + m);
            let fx = |v: f64| match panel {
                0 => x0 + pw * v / most_points,
                _ => x0 + pw * (v.log10() - blo) / (bhi - blo),
            };
            let fy = |p: f64| y0 + ph * (1.0 - (p - lo) / (hi - lo));
            let _ = writeln!(
                s,
                r##"<rect x="{x0}" y="{y0}" width="{pw}" height="{ph}" fill="none" stroke="#888"/>"##
            );
            let title = match panel {
                0 => format!("{}: PSNR on the object vs points", c.name),
                _ => format!("{}: decoded PSNR vs .ogm / JPEG bytes (log)", c.name),
            };
            let _ = writeln!(s, r#"<text x="{x0}" y="{}">{title}</text>"#, y0 - 6.0);
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="end">{hi} dB</text><text x="{}" y="{}" text-anchor="end">{lo} dB</text>"#,
                x0 - 4.0,
                y0 + 10.0,
                x0 - 4.0,
                y0 + ph
            );
            let right = match panel {
                0 => format!("{most_points} points"),
                _ => format!("{:.0} B", 10f64.powf(bhi)),
            };
            let left = match panel {
                0 => "0".to_string(),
                _ => format!("{:.0} B", 10f64.powf(blo)),
            };
            let _ = writeln!(
                s,
                r#"<text x="{x0}" y="{}">{left}</text><text x="{}" y="{}" text-anchor="end">{right}</text>"#,
                y0 + ph + 14.0,
                x0 + pw,
                y0 + ph + 14.0
            );
            let mut line = |pts: Vec<(f64, f64)>, colour: &str| {
                let d: Vec<String> = pts
                    .iter()
                    .map(|&(x, y)| format!("{:.1},{:.1}", fx(x), fy(y)))
                    .collect();
                let _ = writeln!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.5"/>"#,
                    d.join(" ")
                );
                for &(x, y) in &pts {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{:.1}" cy="{:.1}" r="2.5" fill="{colour}"/>"#,
                        fx(x),
                        fy(y)
                    );
                }
            };
            let curve = |v: &[Point]| -> Vec<(f64, f64)> {
                v.iter()
                    .map(|p| match panel {
                        0 => (p.points as f64, p.psnr),
                        _ => (p.bytes as f64, p.decoded_psnr),
                    })
                    .collect()
            };
            line(curve(&c.uniform), "#1f5fbf");
            line(curve(&c.adaptive), "#c8321e");
            if panel == 1 {
                let mut j: Vec<(f64, f64)> = c.jpeg.iter().map(|&(n, p)| (n as f64, p)).collect();
                j.sort_by(|a, b| a.0.total_cmp(&b.0));
                line(j, "#777");
            }
        }
    }
    let _ = writeln!(
        s,
        r##"<text x="{m}" y="{}"><tspan fill="#1f5fbf">● uniform 4×4…32×32</tspan>  <tspan fill="#c8321e">● adaptive, ≤ 81…441 points</tspan>  <tspan fill="#777">● smallest JPEG of ≥ each uniform mesh's PSNR</tspan></text>"##,
        h - 12.0
    );
    s.push_str("</svg>\n");
    s
}
