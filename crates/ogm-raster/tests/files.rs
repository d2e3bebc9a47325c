//! End-to-end file round trips: an image and its mask written as PNG files, loaded back,
//! size-checked, and pushed through the pipeline the fit uses (foreground colours,
//! gradient pyramid, contour).

use ogm_raster::{
    foreground_colors, ContourOptions, ForegroundOptions, GradientOptions, GradientPyramid, Image,
    Mask, PyramidOptions, RasterError,
};

/// A 40×30 RGBA picture: an opaque orange square on a transparent blue background, all
/// values exact 8-bit levels.
fn picture() -> Image {
    let mut img = Image::new(40, 30, 4);
    for y in 0..30 {
        for x in 0..40 {
            let inside = (10..30).contains(&x) && (8..24).contains(&y);
            let p: [u8; 4] = if inside {
                [230, 128, 26, 255]
            } else {
                [26, 51, 204, 0]
            };
            img.pixel_mut(x, y)
                .copy_from_slice(&p.map(|v| f32::from(v) / 255.0));
        }
    }
    img
}

#[test]
fn image_and_mask_files_load_and_check_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let img_path = dir.path().join("picture.png");
    let mask_path = dir.path().join("mask.png");
    let img = picture();
    img.save_png(&img_path).unwrap();
    Mask::from_alpha(&img)
        .unwrap()
        .to_image()
        .save_png(&mask_path)
        .unwrap();

    let loaded = Image::load(&img_path).unwrap();
    assert!(
        loaded == img,
        "8-bit values survive the file round trip exactly"
    );
    let from_alpha = Mask::from_alpha(&loaded).unwrap();
    let from_file = Mask::load_for(&mask_path, &loaded).unwrap();
    assert_eq!(from_alpha, from_file);
    assert_eq!(from_file.count(), 20 * 16);

    // a mask of another size is refused with both sizes in the message
    let small = dir.path().join("small.png");
    Mask::filled(8, 8, true)
        .to_image()
        .save_png(&small)
        .unwrap();
    let err = Mask::load_for(&small, &loaded).unwrap_err();
    assert!(matches!(err, RasterError::MaskSize { .. }));
    assert!(err.to_string().contains("8x8") && err.to_string().contains("40x30"));
    // a missing file names the path
    let err = Image::load(dir.path().join("missing.png")).unwrap_err();
    assert!(err.to_string().contains("missing.png"));
}

#[test]
fn pipeline_on_a_loaded_picture() {
    let img = picture();
    let mask = Mask::from_alpha(&img).unwrap();
    assert!(mask.holes().is_empty());
    let (fg, band) =
        foreground_colors(&img.to_rgb(), &mask, &ForegroundOptions::default()).unwrap();
    // just outside the square the foreground estimate is the square's colour
    assert!(band.get(9, 15) && !mask.get(9, 15));
    let p = fg.pixel(9, 15);
    assert!(
        (p[0] - 230.0 / 255.0).abs() < 1e-4 && (p[2] - 26.0 / 255.0).abs() < 1e-4,
        "{p:?}"
    );

    let pyr =
        GradientPyramid::new(&fg, &PyramidOptions::default(), &GradientOptions::default()).unwrap();
    assert_eq!(pyr.len(), 4);
    let c = mask.outer_contour(&ContourOptions::default()).unwrap();
    // straight sides on the pixel boundaries x = 10 and x = 30
    let area = c.signed_area();
    assert!((area - 320.0).abs() < 4.0, "{area}");
}

#[test]
fn palette_tiffs_load_as_their_colours() {
    // 24×16 px of seven palette colours (PIL, `fixtures/PROVENANCE.md`), uncompressed and
    // LZW: the `image` crate refuses palette TIFFs; the colours must be the PNG's exactly.
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/formats");
    let want = Image::load(fixtures.join("palette_rgb.png")).unwrap();
    assert_eq!((want.width(), want.height()), (24, 16));
    for name in ["palette.tif", "palette_lzw.tif"] {
        let got = Image::load(fixtures.join(name)).unwrap();
        assert_eq!((got.width(), got.height()), (24, 16), "{name}");
        for y in 0..16 {
            for x in 0..24 {
                assert_eq!(
                    &got.pixel(x, y)[..3],
                    &want.pixel(x, y)[..3],
                    "{name} ({x}, {y})"
                );
            }
        }
    }
}
