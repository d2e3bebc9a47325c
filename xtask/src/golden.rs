//! Golden-image regression: render fixture meshes and compare with committed references.
//!
//! Each case is a mesh file in `fixtures/meshes/` and a scale; its reference is
//! `fixtures/golden/<case>.png`. A pixel differs when any channel is off by more than
//! [`TOLERANCE`] levels; a case fails when more than [`MAX_DIFFERING`] of its pixels
//! differ, and then writes `target/golden/<case>-diff.png` (expected | difference ×8 |
//! actual). A missing reference is a failure. `--bless` rewrites every reference and then
//! fails on purpose, so that a bless is never mistaken for a pass.

use std::path::Path;

use ogm_mesh::{samples, Artwork};
use ogm_raster::Image;

/// Largest per-channel difference (8-bit levels) that still counts as equal.
const TOLERANCE: u8 = 2;
/// Largest fraction of differing pixels a passing case may have.
const MAX_DIFFERING: f64 = 0.001;

/// The golden cases: (name, mesh fixture, scale).
const CASES: &[(&str, &str, f64)] = &[
    ("curved-x1", "curved-4x3.ogm.json", 1.0),
    ("curved-x8", "curved-4x3.ogm.json", 8.0),
    ("fold-x2", "fold.ogm.json", 2.0),
    ("inserted-x1", "inserted.ogm.json", 1.0),
];

/// The sample meshes behind the cases, written by `cargo xtask fixtures`.
fn fixtures() -> Vec<(&'static str, Artwork)> {
    let mut inserted = samples::uneven(64.0);
    inserted
        .insert_u_line(1, 0.4)
        .expect("valid column and parameter");
    inserted
        .insert_v_line(2, 0.7)
        .expect("valid row and parameter");
    vec![
        (
            "curved-4x3.ogm.json",
            Artwork::single(40, 40, samples::curved(4, 3, 40.0)),
        ),
        (
            "fold.ogm.json",
            Artwork::single(64, 64, samples::folded(64.0)),
        ),
        ("inserted.ogm.json", Artwork::single(64, 64, inserted)),
    ]
}

pub(crate) fn write_fixtures(root: &Path) -> Result<(), String> {
    let dir = root.join("fixtures/meshes");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for (name, art) in fixtures() {
        ogm_io::write_json(dir.join(name), &art).map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[allow(clippy::print_stdout)]
pub(crate) fn run(root: &Path, bless: bool) -> Result<(), String> {
    let golden = root.join("fixtures/golden");
    let out = root.join("target/golden");
    std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
    if bless {
        std::fs::create_dir_all(&golden).map_err(|e| e.to_string())?;
    }
    let mut failures = Vec::new();
    for &(name, mesh, scale) in CASES {
        let art = ogm_io::read_json(root.join("fixtures/meshes").join(mesh))
            .map_err(|e| format!("{mesh}: {e}"))?;
        let actual = art.render_at_scale(scale).map_err(|e| e.to_string())?;
        let reference = golden.join(format!("{name}.png"));
        if bless {
            ogm_io::write_png(&reference, &actual).map_err(|e| e.to_string())?;
            println!("blessed {name}");
            continue;
        }
        let expected = match Image::load(&reference) {
            Ok(img) => img,
            Err(e) => {
                println!("FAIL {name}: no reference ({e}); run `cargo xtask golden --bless`");
                failures.push(name);
                continue;
            }
        };
        match compare(&expected, &actual) {
            Ok((differing, worst)) => {
                println!("ok   {name}: {differing} pixels over tolerance, max diff {worst}")
            }
            Err(msg) => {
                let diff = out.join(format!("{name}-diff.png"));
                if expected.width() == actual.width() && expected.height() == actual.height() {
                    ogm_io::write_png(&diff, &three_panel(&expected, &actual))
                        .map_err(|e| e.to_string())?;
                }
                println!("FAIL {name}: {msg} (see {})", diff.display());
                failures.push(name);
            }
        }
    }
    if bless {
        return Err(format!(
            "blessed {} references; review them, commit, and re-run without --bless",
            CASES.len()
        ));
    }
    if failures.is_empty() {
        println!("golden: {} cases passed", CASES.len());
        Ok(())
    } else {
        Err(format!(
            "golden: {} of {} cases failed: {}",
            failures.len(),
            CASES.len(),
            failures.join(", ")
        ))
    }
}

/// 8-bit premultiplied RGBA of an image (grey and RGB expanded): the colour of a fully
/// transparent pixel is not part of the picture and must not count.
fn rgba8(img: &Image) -> Vec<u8> {
    let q = img.to_u8();
    let straight: Vec<u8> = match img.channels() {
        4 => q,
        3 => q
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        1 => q.iter().flat_map(|&g| [g, g, g, 255]).collect(),
        n => q
            .chunks_exact(n)
            .flat_map(|p| [p[0], p[1], p[2], p[3]])
            .collect(),
    };
    straight
        .chunks_exact(4)
        .flat_map(|p| {
            let a = p[3] as u32;
            let pre = |c: u8| ((c as u32 * a + 127) / 255) as u8;
            [pre(p[0]), pre(p[1]), pre(p[2]), p[3]]
        })
        .collect()
}

/// `(pixels over tolerance, largest channel difference)`, or why the case fails.
fn compare(expected: &Image, actual: &Image) -> Result<(usize, u8), String> {
    if (expected.width(), expected.height()) != (actual.width(), actual.height()) {
        return Err(format!(
            "size {}x{} differs from the reference's {}x{}",
            actual.width(),
            actual.height(),
            expected.width(),
            expected.height()
        ));
    }
    let (e, a) = (rgba8(expected), rgba8(actual));
    let (mut differing, mut worst) = (0usize, 0u8);
    for (pe, pa) in e.chunks_exact(4).zip(a.chunks_exact(4)) {
        let d = pe
            .iter()
            .zip(pa)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        worst = worst.max(d);
        if d > TOLERANCE {
            differing += 1;
        }
    }
    let limit = (MAX_DIFFERING * (e.len() / 4) as f64).floor() as usize;
    if differing > limit {
        Err(format!("{differing} pixels differ by more than {TOLERANCE} levels (limit {limit}), max diff {worst}"))
    } else {
        Ok((differing, worst))
    }
}

/// expected | |difference|×8 | actual, side by side, over opaque black.
fn three_panel(expected: &Image, actual: &Image) -> Image {
    let (w, h) = (expected.width(), expected.height());
    let (e, a) = (rgba8(expected), rgba8(actual));
    let mut out = Image::new(3 * w, h, 4);
    for y in 0..h {
        for x in 0..w {
            let k = (y * w + x) * 4;
            for c in 0..4 {
                let (ev, av) = (e[k + c] as f32 / 255.0, a[k + c] as f32 / 255.0);
                let d = if c == 3 {
                    1.0
                } else {
                    ((ev - av).abs() * 8.0).min(1.0)
                };
                out.pixel_mut(x, y)[c] = ev;
                out.pixel_mut(w + x, y)[c] = d;
                out.pixel_mut(2 * w + x, y)[c] = av;
            }
        }
    }
    out
}
