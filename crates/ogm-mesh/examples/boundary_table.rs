//! Boundary-fit table for `docs/init.md`: every mask in a folder (default the repository's
//! `fixtures/masks`) traced, split and fitted with the default options.
//!
//! `cargo run --release -p ogm-mesh --example boundary_table [DIR]`
#![allow(clippy::print_stdout)]

use std::time::Instant;

use ogm_mesh::raster::{Connectivity, Mask};
use ogm_mesh::{fit_boundary, trace_boundary, BoundaryOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/masks").into());
    let mut files: Vec<_> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    files.sort();
    let opts = BoundaryOptions::default();
    println!("| mask | size | parts | contour pts | segments (T/R/B/L) | max err (px) | mean err (px) | ms |");
    println!("|---|---|---|---|---|---|---|---|");
    for f in files {
        let m = Mask::load(&f)?;
        let parts = m.components(Connectivity::Eight).len();
        let t = Instant::now();
        let largest = m.fill_holes();
        let contour = trace_boundary(&largest, &opts.contour)?;
        let fit = fit_boundary(&contour, None, &opts)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let (max, mean) = fit.distance_to(&contour);
        let segs: Vec<String> = fit
            .sides
            .iter()
            .map(|s| s.spline.num_segments().to_string())
            .collect();
        println!(
            "| {} | {}x{} | {parts} | {} | {} = {} | {max:.3} | {mean:.3} | {ms:.1} |",
            f.file_name().unwrap().to_string_lossy(),
            m.width(),
            m.height(),
            contour.len(),
            fit.segment_count(),
            segs.join("/"),
        );
        if f.file_name().is_some_and(|n| n == "apple_mask.png") {
            println!("<!-- apple corners {:?} -->", fit.corners);
        }
    }
    Ok(())
}
