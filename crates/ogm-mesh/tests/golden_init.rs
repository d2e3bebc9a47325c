//! Golden case "apple-init": the apple photo and its mask → the initial 8×8 mesh drawn over
//! the photo ([`ogm_mesh::overlay`]), reduced 2× (box filter) to keep the reference small,
//! compared with `fixtures/golden/apple-init.png`: a pixel differs when a channel is off by
//! more than 2 levels; at most 0.1 % may differ. `OGM_BLESS=1` rewrites the reference and
//! then fails on purpose, so a bless is never mistaken for a pass. On failure the actual
//! image is written to `target/golden/apple-init-actual.png`.

use ogm_mesh::raster::{Image, Mask};
use ogm_mesh::{initial_object, overlay, OverlayOptions};

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// 2×2 box reduction of an RGB image.
fn half(img: &Image) -> Image {
    let (w, h) = (img.width() / 2, img.height() / 2);
    let mut out = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let s = img.pixel(2 * x, 2 * y)[c]
                    + img.pixel(2 * x + 1, 2 * y)[c]
                    + img.pixel(2 * x, 2 * y + 1)[c]
                    + img.pixel(2 * x + 1, 2 * y + 1)[c];
                out.pixel_mut(x, y)[c] = 0.25 * s;
            }
        }
    }
    out
}

#[test]
fn apple_init_overlay_matches_the_golden_image() {
    let dir = root().join("fixtures/guides");
    let image = Image::load(dir.join("apple.png")).unwrap();
    let mask = Mask::load_for(dir.join("apple_mask.png"), &image).unwrap();
    let object = initial_object(&image, Some(&mask), 8, 8).unwrap();
    let actual = half(&overlay(&image, &[object.mesh], &OverlayOptions::default()));
    let reference = root().join("fixtures/golden/apple-init.png");
    if std::env::var_os("OGM_BLESS").is_some() {
        std::fs::create_dir_all(reference.parent().unwrap()).unwrap();
        actual.save_png(&reference).unwrap();
        panic!(
            "blessed {}; review it, commit, re-run without OGM_BLESS",
            reference.display()
        );
    }
    let expected = Image::load(&reference)
        .unwrap_or_else(|e| panic!("no reference ({e}); run with OGM_BLESS=1"))
        .to_rgb();
    assert_eq!(
        (expected.width(), expected.height()),
        (actual.width(), actual.height())
    );
    let (e, a) = (expected.to_u8(), actual.to_u8());
    let mut differing = 0;
    let mut worst = 0u8;
    for (pe, pa) in e.chunks_exact(3).zip(a.chunks_exact(3)) {
        let d = pe
            .iter()
            .zip(pa)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap();
        worst = worst.max(d);
        differing += usize::from(d > 2);
    }
    let limit = e.len() / 3 / 1000;
    if differing > limit {
        let out = root().join("target/golden");
        std::fs::create_dir_all(&out).unwrap();
        actual.save_png(out.join("apple-init-actual.png")).unwrap();
        panic!("{differing} pixels differ by more than 2 levels (limit {limit}, max {worst})");
    }
    // The overlay really drew lines: the reference is not the plain photo.
    let plain = half(&image.to_rgb()).to_u8();
    let changed = plain
        .iter()
        .zip(&e)
        .filter(|(p, q)| p.abs_diff(**q) > 20)
        .count();
    assert!(
        changed > 1000,
        "only {changed} samples differ from the plain photo"
    );
}
