//! Golden-image regression: render fixture meshes and compare with committed references.
//!
//! Each case is an artwork and a scale; its reference is `fixtures/golden/<case>.png`. The
//! artwork is a mesh file in `fixtures/meshes/`, the interpolation of two of them
//! (`ogm_mesh::interpolate_artwork`, as `ogm interpolate` makes frames), or the fit of a
//! small fixture photo through the whole pipeline (`ogm_mesh::vectorize`: one object of
//! the frame, or several objects in paint order). A pixel differs when any channel is off by more than
//! [`TOLERANCE`] levels; a case fails when more than [`MAX_DIFFERING`] of its pixels
//! differ, and then writes `target/golden/<case>-diff.png` (expected | difference ×8 |
//! actual). A missing reference is a failure. `--bless` rewrites every reference and then
//! fails on purpose, so that a bless is never mistaken for a pass.

use std::ops::ControlFlow;
use std::path::Path;

use ogm_mesh::pipeline::{vectorize, Objects, VectorizeOptions};
use ogm_mesh::{samples, Artwork, Guides};
use ogm_raster::{Image, Mask};

/// Largest per-channel difference (8-bit levels) that still counts as equal.
const TOLERANCE: u8 = 2;
/// Largest fraction of differing pixels a passing case may have.
const MAX_DIFFERING: f64 = 0.001;

/// Where a case's artwork comes from.
enum Art {
    /// A mesh fixture.
    Mesh(&'static str),
    /// Two mesh fixtures of the same topology, interpolated at `t`.
    Between(&'static str, &'static str, f64),
    /// The crema crop (`fixtures/crops/coffee_crema.png`, 120×42) vectorized at this grid:
    /// the whole frame, or (`two = true`) a background with an ellipse cut out of it and the
    /// ellipse over it, two objects in paint order.
    Fitted { grid: (usize, usize), two: bool },
}

/// The golden cases: (name, artwork, scale).
const CASES: &[(&str, Art, f64)] = &[
    ("curved-x1", Art::Mesh("curved-4x3.ogm.json"), 1.0),
    ("curved-x8", Art::Mesh("curved-4x3.ogm.json"), 8.0),
    ("fold-x2", Art::Mesh("fold.ogm.json"), 2.0),
    ("inserted-x1", Art::Mesh("inserted.ogm.json"), 1.0),
    (
        "between-x4",
        Art::Between("curved-4x3.ogm.json", "curved-4x3-b.ogm.json", 0.5),
        4.0,
    ),
    (
        "crema-fitted-x1",
        Art::Fitted {
            grid: (6, 3),
            two: false,
        },
        1.0,
    ),
    (
        "crema-two-objects-x1",
        Art::Fitted {
            grid: (3, 2),
            two: true,
        },
        1.0,
    ),
];

/// The second key of the interpolation case: the curved sample with its points moved and
/// turned (a rotation by 10° about the centre plus a shear) and its colours' channels
/// rotated, on the same grid.
fn second_key() -> Artwork {
    let mut mesh = samples::curved(4, 3, 40.0);
    let (s, c) = 10f64.to_radians().sin_cos();
    let centre = glam::DVec2::splat(20.0);
    let turn = |v: glam::DVec2| glam::DVec2::new(c * v.x - s * v.y + 0.2 * v.y, s * v.x + c * v.y);
    for p in mesh.points_mut() {
        p.pos = centre + turn(p.pos - centre);
        p.m_u = turn(p.m_u);
        p.m_v = turn(p.m_v);
        let zxy = |v: glam::DVec3| glam::DVec3::new(v.z, v.x, v.y);
        p.color = zxy(p.color);
        p.c_u = zxy(p.c_u);
        p.c_v = zxy(p.c_v);
    }
    Artwork::single(40, 40, mesh)
}

/// The artwork of a case.
fn artwork(root: &Path, art: &Art) -> Result<Artwork, String> {
    let read = |mesh: &str| {
        ogm_io::read_json(root.join("fixtures/meshes").join(mesh))
            .map_err(|e| format!("{mesh}: {e}"))
    };
    match *art {
        Art::Mesh(m) => read(m),
        Art::Between(a, b, t) => {
            ogm_mesh::interpolate_artwork(&read(a)?, &read(b)?, t).map_err(|e| e.to_string())
        }
        Art::Fitted { grid, two } => {
            let image = Image::load(root.join("fixtures/crops/coffee_crema.png"))
                .map_err(|e| e.to_string())?;
            let (w, h) = (image.width(), image.height());
            let ellipse: Vec<bool> = (0..w * h)
                .map(|k| {
                    let (x, y) = ((k % w) as f64 + 0.5, (k / w) as f64 + 0.5);
                    ((x - 62.0) / 30.0).powi(2) + ((y - 21.0) / 15.0).powi(2) <= 1.0
                })
                .collect();
            let outside: Vec<bool> = ellipse.iter().map(|&b| !b).collect();
            let masks = [
                Mask::try_from_vec(w, h, outside).map_err(|e| e.to_string())?,
                Mask::try_from_vec(w, h, ellipse).map_err(|e| e.to_string())?,
            ];
            let mut options = VectorizeOptions::default();
            options.init.cols = grid.0;
            options.init.rows = grid.1;
            let objects = if two {
                Objects::Masks(&masks)
            } else {
                Objects::Frame
            };
            let result = vectorize(&image, objects, &Guides::default(), &options, |_| {
                ControlFlow::Continue(())
            })
            .map_err(|e| e.to_string())?;
            Ok(result.artwork)
        }
    }
}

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
        ("curved-4x3-b.ogm.json", second_key()),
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
    for (name, art, scale) in CASES {
        let (name, scale) = (*name, *scale);
        let art = artwork(root, art)?;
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
