//! Initial mesh of a masked photo drawn over it, at half size (the picture in
//! `docs/init.md`).
//!
//! `cargo run --release -p ogm-io --example init_overlay -- IMAGE MASK OUT.png [CxR] [GUIDES]`
//!
//! (In ogm-io because it reads a guide file, [`ogm_io::read_guides`].)
#![allow(clippy::print_stdout)]

use ogm_mesh::raster::{Image, Mask};
use ogm_mesh::{initial_object_with, overlay, Guides, InitOptions, OverlayOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 4 {
        return Err("usage: init_overlay IMAGE MASK OUT.png [CxR] [GUIDES]".into());
    }
    let image = Image::load(&a[1])?;
    let mask = Mask::load_for(&a[2], &image)?;
    let (cols, rows) = match a.get(4) {
        Some(s) => {
            let (c, r) = s.split_once('x').ok_or("grid is CxR")?;
            (c.parse()?, r.parse()?)
        }
        None => (8, 8),
    };
    let guides = match a.get(5) {
        Some(p) => ogm_io::read_guides(p)?,
        None => Guides::default(),
    };
    let opts = InitOptions {
        cols,
        rows,
        ..InitOptions::default()
    };
    let init = initial_object_with(&image, Some(&mask), &guides, &opts)?;
    for w in &init.warnings {
        println!("warning: {w}");
    }
    if let Some(fit) = &init.fit {
        println!(
            "corners {:?}, {} segments",
            fit.corners,
            fit.segment_count()
        );
    }
    let out = overlay(&image, &[init.object.mesh], &OverlayOptions::default());
    // Written at half size (2×2 box filter) to keep the docs light.
    let (w, h) = (out.width() / 2, out.height() / 2);
    let mut small = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let s: f32 = [(0, 0), (1, 0), (0, 1), (1, 1)]
                    .iter()
                    .map(|&(dx, dy)| out.pixel(2 * x + dx, 2 * y + dy)[c])
                    .sum();
                small.pixel_mut(x, y)[c] = 0.25 * s;
            }
        }
    }
    small.save_png(&a[3])?;
    Ok(())
}
