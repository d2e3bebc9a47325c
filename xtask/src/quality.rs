//! `cargo xtask quality [--bless]`: the fit's quality guard. Every fixture case (a photo
//! with or without its mask, guides, several objects, an adaptive run) is vectorized
//! through the whole pipeline (`ogm_mesh::vectorize`, as `ogm vectorize` does) and its PSNR
//! on the objects compared with the value recorded in `fixtures/quality/quality.json`. A
//! case fails when its PSNR is more than the recorded margin ([`MARGIN_DB`]) below the
//! record, or has no record. Times are printed beside the recorded ones, never judged (a
//! shared machine's times vary). `--bless` runs the cases and records what they give.
//!
//! The fit is deterministic (the same bytes for any thread count), so on one machine a
//! case gives the same PSNR every run; the margin absorbs the last-bit differences another
//! CPU's floating point may make.

use std::ops::ControlFlow;
use std::path::Path;
use std::time::Instant;

use ogm_mesh::pipeline::{vectorize, AdaptiveOptions, Objects, VectorizeOptions};
use ogm_mesh::Guides;
use ogm_raster::{Image, Mask};
use serde_json::{json, Value};

/// Largest drop of PSNR (dB) below the record that still passes.
pub(crate) const MARGIN_DB: f64 = 0.2;

/// The record, relative to the workspace root.
const RECORD: &str = "fixtures/quality/quality.json";

/// One case: a fixture image, its masks in paint order (none: the whole frame; a name
/// starting `!` is that mask inverted), a guide file, the grid, and the adaptive
/// refinement's point budget, if any.
pub(crate) struct Case {
    pub(crate) name: &'static str,
    pub(crate) image: &'static str,
    pub(crate) masks: &'static [&'static str],
    pub(crate) guides: Option<&'static str>,
    pub(crate) grid: (usize, usize),
    pub(crate) max_points: Option<usize>,
}

/// The cases, all from `fixtures/` (the whole run takes about 10 s in release on 2 shared cores).
pub(crate) const CASES: &[Case] = &[
    Case {
        name: "coffee-frame-10x10",
        image: "coffee.png",
        masks: &[],
        guides: None,
        grid: (10, 10),
        max_points: None,
    },
    Case {
        name: "coffee-mask-10x10",
        image: "coffee.png",
        masks: &["masks/coffee_mask.png"],
        guides: None,
        grid: (10, 10),
        max_points: None,
    },
    Case {
        name: "crema-frame-6x3",
        image: "crops/coffee_crema.png",
        masks: &[],
        guides: None,
        grid: (6, 3),
        max_points: None,
    },
    Case {
        name: "apple-mask-8x8",
        image: "guides/apple.png",
        masks: &["guides/apple_mask.png"],
        guides: None,
        grid: (8, 8),
        max_points: None,
    },
    Case {
        name: "apple-guides-8x8",
        image: "guides/apple.png",
        masks: &["guides/apple_mask.png"],
        guides: Some("guides/apple.guides.json"),
        grid: (8, 8),
        max_points: None,
    },
    Case {
        name: "synth-a-mask-4x4",
        image: "synthetic/synth_a.png",
        masks: &["synthetic/synth_a_mask.png"],
        guides: None,
        grid: (4, 4),
        max_points: None,
    },
    Case {
        name: "synth-b-mask-4x4",
        image: "synthetic/synth_b.png",
        masks: &["synthetic/synth_b_mask.png"],
        guides: None,
        grid: (4, 4),
        max_points: None,
    },
    Case {
        name: "coffee-background-and-cup-6x6",
        image: "coffee.png",
        masks: &["!masks/coffee_mask.png", "masks/coffee_mask.png"],
        guides: None,
        grid: (6, 6),
        max_points: None,
    },
    Case {
        name: "coffee-frame-adaptive-200",
        image: "coffee.png",
        masks: &[],
        guides: None,
        grid: (0, 0),
        max_points: Some(200),
    },
];

/// `mask` with object and background exchanged.
fn inverted(mask: &Mask) -> Mask {
    let data = mask.data().iter().map(|&b| !b).collect();
    Mask::try_from_vec(mask.width(), mask.height(), data).expect("the same size")
}

/// What a case gave.
pub(crate) struct Outcome {
    pub(crate) psnr: f64,
    pub(crate) points: usize,
    pub(crate) seconds: f64,
}

/// Vectorizes one case (options as `ogm vectorize` builds them) and measures it on the
/// objects' pixels.
pub(crate) fn run_case(root: &Path, case: &Case) -> Result<Outcome, String> {
    let e = |x: &dyn std::fmt::Display| format!("{}: {x}", case.name);
    let fixtures = root.join("fixtures");
    let start = Instant::now();
    let image = Image::load(fixtures.join(case.image)).map_err(|x| e(&x))?;
    let masks: Vec<Mask> = case
        .masks
        .iter()
        .map(|m| {
            let (name, invert) = match m.strip_prefix('!') {
                Some(n) => (n, true),
                None => (*m, false),
            };
            let mask = Mask::load_for(fixtures.join(name), &image).map_err(|x| e(&x))?;
            Ok(if invert { inverted(&mask) } else { mask })
        })
        .collect::<Result<_, String>>()?;
    let guides = match case.guides {
        Some(g) => ogm_io::read_guides(fixtures.join(g)).map_err(|x| e(&x))?,
        None => Guides::default(),
    };
    let mut options = VectorizeOptions::default();
    match case.max_points {
        Some(max) => {
            options.init.patch_extent = Some(AdaptiveOptions::START_PATCH_EXTENT);
            options.adaptive = Some(AdaptiveOptions {
                max_points: Some(max),
                ..AdaptiveOptions::DEFAULT
            });
        }
        None => {
            options.init.cols = case.grid.0;
            options.init.rows = case.grid.1;
        }
    }
    let objects = if masks.is_empty() {
        Objects::Auto
    } else {
        Objects::Masks(&masks)
    };
    let result = vectorize(&image, objects, &guides, &options, |_| {
        ControlFlow::Continue(())
    })
    .map_err(|x| e(&x))?;
    let rendered = result.artwork.render_at_scale(1.0).map_err(|x| e(&x))?;
    let m = result.metrics(&image, &rendered).map_err(|x| e(&x))?;
    Ok(Outcome {
        psnr: m.psnr,
        points: result.artwork.point_count(),
        seconds: start.elapsed().as_secs_f64(),
    })
}

#[allow(clippy::print_stdout)]
pub(crate) fn run(root: &Path, bless: bool) -> Result<(), String> {
    let path = root.join(RECORD);
    let record: Value = if bless {
        json!({})
    } else {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            format!(
                "{}: {e}; run `cargo xtask quality --bless` to record",
                path.display()
            )
        })?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?
    };
    let margin = record["margin_db"].as_f64().unwrap_or(MARGIN_DB);
    let start = Instant::now();
    println!("| case | points | PSNR dB | recorded | change | time s | recorded s | result |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut failures = Vec::new();
    let mut blessed = serde_json::Map::new();
    for case in CASES {
        let got = run_case(root, case)?;
        let was = &record["cases"][case.name];
        let (psnr0, secs0) = (was["psnr"].as_f64(), was["seconds"].as_f64());
        let verdict = match psnr0 {
            _ if bless => "recorded".to_string(),
            None => {
                failures.push(case.name);
                "FAIL: no record".to_string()
            }
            Some(p) if !got.psnr.is_finite() || got.psnr < p - margin => {
                failures.push(case.name);
                format!("FAIL: more than {margin} dB below the record")
            }
            Some(p) if got.psnr > p + margin => "ok, better (bless to record)".to_string(),
            Some(_) => "ok".to_string(),
        };
        println!(
            "| {} | {} | {:.3} | {} | {} | {:.2} | {} | {verdict} |",
            case.name,
            got.points,
            got.psnr,
            psnr0.map_or("–".into(), |p| format!("{p:.3}")),
            psnr0.map_or("–".into(), |p| format!("{:+.3}", got.psnr - p)),
            got.seconds,
            secs0.map_or("–".into(), |s| format!("{s:.2}")),
        );
        blessed.insert(
            case.name.to_string(),
            json!({
                "psnr": (got.psnr * 1e4).round() / 1e4,
                "points": got.points,
                "seconds": (got.seconds * 100.0).round() / 100.0,
            }),
        );
    }
    println!(
        "\n{} cases in {:.1} s (release build; times are informative, not judged)",
        CASES.len(),
        start.elapsed().as_secs_f64()
    );
    if bless {
        let doc = json!({
            "about": "cargo xtask quality: PSNR (dB, on the objects) of each fixture case; a case fails more than margin_db below. Times: seconds of one release run on the blessing machine, informative only. Rewrite with `cargo xtask quality --bless`.",
            "margin_db": MARGIN_DB,
            "cases": Value::Object(blessed),
        });
        std::fs::create_dir_all(path.parent().expect("a file in a directory"))
            .map_err(|e| e.to_string())?;
        let text = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())? + "\n";
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        println!("recorded {}; review and commit it", path.display());
        return Ok(());
    }
    if failures.is_empty() {
        println!("quality: {} cases passed", CASES.len());
        Ok(())
    } else {
        Err(format!(
            "quality: {} of {} cases dropped: {}",
            failures.len(),
            CASES.len(),
            failures.join(", ")
        ))
    }
}
