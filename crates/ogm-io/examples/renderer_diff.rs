//! Where a PDF renderer's pixels differ from ogm's render of the same mesh: the PDF at the
//! given split options rendered by pdftoppm, mutool and Ghostscript (those installed), and by
//! an exact point-sampling render of the file's own sub-patches ("file": ogm's renderer on
//! each bilinear sub-patch in paint order, no anti-aliasing), each compared with ogm's render
//! on the pixels at least 2 px inside the mesh (as `tests/renderers.rs`), the mean split by
//! pixel class; `OUTDIR/<renderer>-diff.png` shows `8 · |diff|`.
//!
//! `cargo run --release -p ogm-io --example renderer_diff -- MESH OUTDIR [TOLERANCE MIN_SIZE]`
//!
//! `SHIFT=dx,dy` moves the mesh of ogm's reference render by `(dx, dy)` px (the renderer
//! then matches a reference sampled at `(x + ½ − dx, y + ½ − dy)`); `ONLY=mutool,gs` picks
//! renderers. The numbers in `docs/formats.md` (*Why folds disagree*) were measured with it.
#![allow(clippy::print_stdout)]

use std::error::Error;
use std::path::Path;
use std::process::Command;

use glam::DVec2;
use ogm_io::{MeshPatch, SplitOptions};
use ogm_mesh::{Artwork, GradientMesh, RenderOptions};
use ogm_raster::{Image, Mask};

type Rgb = [u8; 3];

/// An RGBA render over white, 8-bit.
fn over_white(img: &Image) -> Vec<Rgb> {
    let (w, h) = (img.width(), img.height());
    let mut out = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let p = img.pixel(x, y);
            let a = p[3].clamp(0.0, 1.0);
            let q = |c: f32| ((c.clamp(0.0, 1.0) * a + (1.0 - a)) * 255.0).round() as u8;
            out.push([q(p[0]), q(p[1]), q(p[2])]);
        }
    }
    out
}

fn load(path: &Path) -> Result<Vec<Rgb>, Box<dyn Error>> {
    let img = image::open(path)?.to_rgba8();
    Ok(img
        .pixels()
        .map(|p| {
            let a = p[3] as f64 / 255.0;
            let c = |v: u8| (v as f64 * a + 255.0 * (1.0 - a)).round() as u8;
            [c(p[0]), c(p[1]), c(p[2])]
        })
        .collect())
}

/// Per mesh patch that folds, the pixels its minority-sign Jacobian samples land in, and how
/// many patches reach each pixel (a dense `(u, v)` sampling).
fn fold_and_overlap(art: &Artwork) -> (Vec<bool>, Vec<u16>) {
    let (w, h) = (art.width as usize, art.height as usize);
    let mut fold = vec![false; w * h];
    let mut hits = vec![0u16; w * h];
    for m in &art.meshes {
        for r in 0..m.rows() {
            for c in 0..m.cols() {
                let g = m.patch_geometry(c, r);
                let n = 200;
                let mut seen = vec![false; w * h];
                let samples: Vec<(DVec2, f64)> = (0..(n + 1) * (n + 1))
                    .map(|k| {
                        (
                            (k % (n + 1)) as f64 / n as f64,
                            (k / (n + 1)) as f64 / n as f64,
                        )
                    })
                    .map(|(u, v)| (g.eval(u, v), g.deriv_u(u, v).perp_dot(g.deriv_v(u, v))))
                    .collect();
                let majority = samples.iter().filter(|s| s.1 > 0.0).count() * 2 > samples.len();
                for (p, d) in samples {
                    let (x, y) = (p.x.floor(), p.y.floor());
                    if x < 0.0 || y < 0.0 || x >= w as f64 || y >= h as f64 {
                        continue;
                    }
                    let k = y as usize * w + x as usize;
                    fold[k] |= (d > 0.0) != majority;
                    if !seen[k] {
                        seen[k] = true;
                        hits[k] += 1;
                    }
                }
            }
        }
    }
    (fold, hits)
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 && args.len() != 5 {
        return Err("usage: renderer_diff MESH OUTDIR [TOLERANCE MIN_SIZE]".into());
    }
    let art = ogm_io::read_artwork(&args[1])?;
    let out = Path::new(&args[2]);
    std::fs::create_dir_all(out)?;
    let mut opts = SplitOptions::default();
    if args.len() == 5 {
        opts.tolerance = args[3].parse::<f64>()? / 255.0;
        opts.min_size = args[4].parse()?;
    }
    let (w, h) = (art.width as usize, art.height as usize);
    let pdf = out.join("mesh.pdf");
    let rep = ogm_io::write_pdf(&pdf, &art, &opts)?;
    println!(
        "PDF {} bytes, {} sub-patches",
        std::fs::metadata(&pdf)?.len(),
        rep.subpatches
    );
    let mut reference = art.clone();
    if let Ok(v) = std::env::var("SHIFT") {
        let d: Vec<f64> = v.split(',').map(str::parse).collect::<Result<_, _>>()?;
        let d = DVec2::new(
            *d.first().ok_or("SHIFT=dx,dy")?,
            *d.get(1).ok_or("SHIFT=dx,dy")?,
        );
        for m in &mut reference.meshes {
            for q in m.points_mut() {
                q.pos += d;
            }
        }
    }
    let img = reference.render_at_scale(1.0)?;
    let want = over_white(&img);
    // Interior as in tests/renderers.rs: covered, 2 px from the outline and the frame.
    let covered: Vec<bool> = (0..w * h)
        .map(|k| img.pixel(k % w, k / w)[3] >= 0.999)
        .collect();
    let mask = Mask::try_from_vec(w, h, covered)?;
    let framed = Mask::from_fn(w, h, |x, y| {
        mask.get(x, y) && x >= 2 && y >= 2 && x + 2 < w && y + 2 < h
    });
    let interior = framed.erode(2.0);
    let deep = framed.erode(6.0);
    let (fold, hits) = fold_and_overlap(&art);
    let grad = |k: usize| -> f64 {
        let (x, y) = (k % w, k / w);
        if x == 0 || y == 0 || x + 1 >= w || y + 1 >= h {
            return 0.0;
        }
        (0..3)
            .map(|c| {
                let gx = (want[k + 1][c] as f64 - want[k - 1][c] as f64) / 2.0;
                let gy = (want[k + w][c] as f64 - want[k - w][c] as f64) / 2.0;
                gx.hypot(gy)
            })
            .fold(0.0, f64::max)
    };
    // The file's sub-patches rendered exactly (point samples, paint order).
    let (subs, _) = ogm_io::split_artwork(&art, &opts);
    let meshes: Vec<GradientMesh> = subs.iter().map(MeshPatch::to_mesh).collect();
    let ro = RenderOptions {
        antialias: false,
        ..RenderOptions::at_scale(w, h, 1.0)
    };
    let file_render = over_white(&ogm_mesh::render(&meshes, &ro)?);
    let p = |q: &Path| q.display().to_string();
    let renderers: [(&str, &str, Vec<String>); 4] = [
        (
            "pdftoppm",
            "pdftoppm",
            ["-png", "-r", "72", "-singlefile"]
                .map(String::from)
                .into_iter()
                .chain([p(&pdf), p(&out.join("pdftoppm"))])
                .collect(),
        ),
        (
            "mutool",
            "mutool",
            ["draw", "-q", "-r", "72", "-c", "rgb", "-o"]
                .map(String::from)
                .into_iter()
                .chain([p(&out.join("mutool.png")), p(&pdf), "1".into()])
                .collect(),
        ),
        (
            "gs",
            "gs",
            [
                "-q",
                "-dSAFER",
                "-dBATCH",
                "-dNOPAUSE",
                "-sDEVICE=png16m",
                "-r72",
            ]
            .map(String::from)
            .into_iter()
            .chain([format!("-sOutputFile={}", p(&out.join("gs.png"))), p(&pdf)])
            .collect(),
        ),
        ("file", "", Vec::new()),
    ];
    let only: Vec<String> = std::env::var("ONLY")
        .map(|s| s.split(',').map(String::from).collect())
        .unwrap_or_default();
    let classes = ["fold", "overlap", "steep>8/px", "edge<6px", "rest"];
    for (name, program, a) in renderers {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        let got = if program.is_empty() {
            file_render.clone()
        } else {
            match Command::new(program).args(&a).output() {
                Ok(o) if o.status.success() => load(&out.join(format!("{name}.png")))?,
                _ => {
                    println!("{name}: not run (not installed or failed)");
                    continue;
                }
            }
        };
        let (mut sum, mut cnt) = ([0.0f64; 5], [0usize; 5]);
        let mut diff = image::RgbImage::new(w as u32, h as u32);
        for k in (0..w * h).filter(|&k| interior.data()[k]) {
            let d = (0..3)
                .map(|c| got[k][c].abs_diff(want[k][c]) as f64)
                .sum::<f64>()
                / 3.0;
            let class = if fold[k] {
                0
            } else if hits[k] > 1 {
                1
            } else if grad(k) > 8.0 {
                2
            } else if !deep.data()[k] {
                3
            } else {
                4
            };
            sum[class] += d;
            cnt[class] += 1;
            let v = (d * 8.0).min(255.0) as u8;
            diff.put_pixel((k % w) as u32, (k / w) as u32, image::Rgb([v, v, v]));
        }
        diff.save(out.join(format!("{name}-diff.png")))?;
        let (total, n): (f64, usize) = (sum.iter().sum(), cnt.iter().sum());
        println!("{name}: mean {:.3} over {n} px", total / n as f64);
        for i in 0..5 {
            println!(
                "  {:11} {:7} px ({:5.1} %)  mean {:6.3}  share of the sum {:5.1} %",
                classes[i],
                cnt[i],
                100.0 * cnt[i] as f64 / n as f64,
                sum[i] / cnt[i].max(1) as f64,
                100.0 * sum[i] / total
            );
        }
    }
    Ok(())
}
