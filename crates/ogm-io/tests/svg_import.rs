//! Reading SVG mesh gradients: round trips through the writer, a file saved by Inkscape,
//! hand-written meshes with a planted answer, and clear errors for malformed input.

mod common;

use glam::{DVec2, DVec3};
use ogm_io::{from_svg_str, read_svg, to_svg, IoError, SplitOptions};
use ogm_mesh::{samples, Artwork};

/// Mean absolute difference (levels) between two renders over pixels both cover fully.
fn mean_render_diff(a: &Artwork, b: &Artwork) -> f64 {
    let (x, y) = (
        a.render_at_scale(1.0).unwrap(),
        b.render_at_scale(1.0).unwrap(),
    );
    let (mut sum, mut n) = (0.0, 0usize);
    for py in 0..x.height() {
        for px in 0..x.width() {
            let (p, q) = (x.pixel(px, py), y.pixel(px, py));
            if p[3] >= 0.999 && q[3] >= 0.999 {
                for c in 0..3 {
                    sum += (p[c] - q[c]).abs() as f64 * 255.0;
                }
                n += 3;
            }
        }
    }
    assert!(n > 3000, "renders barely overlap");
    sum / n as f64
}

#[test]
fn written_svg_reads_back_close_to_the_mesh() {
    let art = Artwork::single(256, 256, samples::curved(3, 3, 256.0));
    let (svg, split) = to_svg(&art, &SplitOptions::default());
    let back = from_svg_str(std::str::from_utf8(&svg).unwrap()).unwrap();
    let r = back.report;
    // The exact SVG writes one mesh gradient a mesh patch (issue 14: fold order).
    assert_eq!((r.meshes, r.patches), (art.patch_count(), split.subpatches));
    assert_eq!((back.artwork.width, back.artwork.height), (256, 256));
    // Geometry: up to the 1 decimal the exact SVG writes (every control point within half a
    // step, 0.05 px, in x and y: √2 · 0.05 px), and where a sub-patch's interior points lie
    // within the writer's Coons tolerance (0.05 px, `shading::COONS_TOLERANCE`, as for PDF's
    // type-6 patches) of the Coons interior they are left out (no `tensor`) and the reader
    // derives them from the rounded boundary, whose formula's weights sum to 3 in absolute
    // value (3 half-steps in x and y); interior points move the surface by at most (3/4)²
    // of their error. Measured 0.062 px (0.009 px at 2 decimals).
    let half = 0.05 * std::f64::consts::SQRT_2;
    assert!(
        r.max_geometry_error < half + 0.75 * 0.75 * (0.05 + 3.0 * half),
        "{r:?}"
    );
    // Colour: within two 8-bit levels of the bilinear sub-patches.
    assert!(r.max_color_error < 2.0 / 255.0, "{r:?}");
    let d = mean_render_diff(&art, &back.artwork);
    assert!(d < 0.5, "mean render difference {d}");
}

#[test]
fn a_compressed_svg_is_written_by_its_name_and_read_by_its_content() {
    let dir = tempfile::tempdir().unwrap();
    let art = Artwork::single(256, 256, samples::curved(3, 3, 256.0));
    let opts = ogm_io::EditableOptions::default();
    let (plain, z) = (dir.path().join("m.svg"), dir.path().join("m.svgz"));
    ogm_io::write_svg_editable(&plain, &art, &opts).unwrap();
    ogm_io::write_svg_editable(&z, &art, &opts).unwrap();
    let (plain_bytes, z_bytes) = (std::fs::read(&plain).unwrap(), std::fs::read(&z).unwrap());
    assert!(ogm_io::is_gzip(&z_bytes) && !ogm_io::is_gzip(&plain_bytes));
    assert!(
        z_bytes.len() * 3 < plain_bytes.len(),
        "{} of {}",
        z_bytes.len(),
        plain_bytes.len()
    );
    // The same mesh back, from the .svgz and from gzip under a .svg name.
    let want = read_svg(&plain).unwrap().artwork;
    assert_eq!(read_svg(&z).unwrap().artwork, want);
    let renamed = dir.path().join("renamed.svg");
    std::fs::write(&renamed, &z_bytes).unwrap();
    assert_eq!(read_svg(&renamed).unwrap().artwork, want);
    // A truncated one is a clear error.
    std::fs::write(&renamed, &z_bytes[..z_bytes.len() / 2]).unwrap();
    let e = read_svg(&renamed).expect_err("truncated");
    assert!(e.to_string().contains("corrupt compressed SVG"), "{e}");
}

#[test]
fn a_file_saved_by_inkscape_reads() {
    // fixtures/meshes/inkscape-1.2.2-saved.svg: `write_svg` of samples::curved(2, 1, 64)
    // at tolerance 0.05, opened and saved by Inkscape 1.2.2 (ids, namespaces, its mesh
    // polyfill script); see fixtures/meshes/inkscape-1.2.2-saved.md.
    let path = common::root().join("fixtures/meshes/inkscape-1.2.2-saved.svg");
    let got = read_svg(&path).unwrap();
    assert_eq!((got.artwork.width, got.artwork.height), (64, 32));
    let art = Artwork::single(64, 32, samples::curved(2, 1, 64.0));
    assert_eq!(got.report.meshes, 1);
    assert!(got.report.max_geometry_error < 5e-3, "{:?}", got.report);
    let d = mean_render_diff(&art, &got.artwork);
    // The file holds bilinear sub-patches at a loose tolerance (0.05 = 12.75 levels).
    assert!(d < 4.0, "mean render difference {d}");
    let corner = got.artwork.meshes[0].point(0, 0);
    assert!((corner.pos - art.meshes[0].point(0, 0).pos).length() < 1e-3);
}

/// A 2x1 mesh of straight-sided patches, hand-written the way a person edits XML: styles,
/// short colours, `l`/`L`/`C` paths, a transformed group, an href chain.
const HAND: &str = r##"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="100" height="50">
<defs>
  <meshgradient id="rows" x="0" y="0" gradientUnits="userSpaceOnUse">
    <meshrow>
      <meshpatch>
        <stop path="l 40,0" style="stop-color:#f00;stop-opacity:1"/>
        <stop path="L 40,40" stop-color="#00ff00"/>
        <stop path="c -13.333,0 -26.667,0 -40,0" stop-color="rgb(0,0,255)"/>
        <stop path="l 0,-40" stop-color="black"/>
      </meshpatch>
      <meshpatch>
        <stop path="l 40,0" stop-color="#123456"/>
        <stop path="C 80,13.333 80,26.667 80,40" stop-color="white"/>
        <stop path="l -40,0" stop-color="#808080"/>
      </meshpatch>
    </meshrow>
  </meshgradient>
  <meshgradient id="used" xlink:href="#rows"/>
</defs>
<g transform="translate(10,5)"><rect width="80" height="40" style="fill:url(#used);stroke:none"/></g>
</svg>"##;

#[test]
fn hand_written_mesh_has_the_planted_corners() {
    let got = from_svg_str(HAND).unwrap();
    let m = &got.artwork.meshes[0];
    assert_eq!((m.cols(), m.rows()), (2, 1));
    let want = [
        ((0, 0), (10.0, 5.0), [1.0, 0.0, 0.0]),
        ((1, 0), (50.0, 5.0), [0.0, 1.0, 0.0]), // the shared top stop's colour is ignored
        ((2, 0), (90.0, 5.0), [1.0, 1.0, 1.0]),
        ((0, 1), (10.0, 45.0), [0.0, 0.0, 0.0]),
        ((1, 1), (50.0, 45.0), [0.0, 0.0, 1.0]),
        ((2, 1), (90.0, 45.0), [128.0 / 255.0; 3]),
    ];
    for ((i, j), pos, col) in want {
        let q = m.point(i, j);
        assert!(
            (q.pos - DVec2::from(pos)).length() < 1e-9,
            "({i},{j}) at {}",
            q.pos
        );
        assert!(
            (q.color - DVec3::from(col)).length() < 1e-9,
            "({i},{j}) {}",
            q.color
        );
    }
    // Straight sides of a rectangle: geometry exact; the middle column's u-differences
    // disagree between the two patches, so colour is approximate, and reported.
    // (The file's handles are written to 3 decimals: -13.333 for -40/3.)
    assert!(got.report.max_geometry_error < 1e-4, "{:?}", got.report);
    assert!(got.report.max_color_error > 0.01);
    assert!(got.report.max_color_error < 0.5);
    // A single bilinear patch is represented exactly.
    let one = HAND.replace(
        r##"      <meshpatch>
        <stop path="l 40,0" stop-color="#123456"/>
        <stop path="C 80,13.333 80,26.667 80,40" stop-color="white"/>
        <stop path="l -40,0" stop-color="#808080"/>
      </meshpatch>
"##,
        "",
    );
    let got = from_svg_str(&one).unwrap();
    assert_eq!(got.artwork.meshes[0].cols(), 1);
    assert!(got.report.max_color_error < 1e-12, "{:?}", got.report);
}

fn err(text: &str) -> String {
    match from_svg_str(text) {
        Err(e @ (IoError::Svg { .. } | IoError::Attribute { .. } | IoError::Xml(_))) => {
            e.to_string()
        }
        other => panic!("expected an SVG error, got {other:?}"),
    }
}

#[test]
fn malformed_input_gets_a_clear_error() {
    assert!(err("<svg").starts_with("not well-formed XML"));
    assert!(
        err(r##"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"/>"##)
            .contains("no element is painted with a <meshgradient>")
    );
    let e = err(&HAND.replace(r##"<stop path="l -40,0" stop-color="#808080"/>"##, ""));
    assert!(
        e.contains("meshrow[0] meshpatch[1]") && e.contains("has 2 stops"),
        "{e}"
    );
    let e = err(&HAND.replace("L 40,40", "Q 40,40 40,40"));
    assert!(e.contains("stop[1]") && e.contains("not supported"), "{e}");
    let e = err(&HAND.replace("L 40,40", "Q 40,40"));
    assert!(
        e.contains("stop[1]: path=\"Q 40,40\" is not path data"),
        "{e}"
    );
    let e = err(&HAND.replace("L 40,40", "L 40,40 L 50,50"));
    assert!(e.contains("stop[1]") && e.contains("2 segments"), "{e}");
    // hsl() is a CSS colour (svgtypes reads it); a made-up function is not.
    let e = err(&HAND.replace("rgb(0,0,255)", "hsv(0,0,0)"));
    assert!(e.contains("stop[2]") && e.contains("not a colour"), "{e}");
    let e = err(&HAND.replace(r##" gradientUnits="userSpaceOnUse""##, ""));
    assert!(e.contains("objectBoundingBox"), "{e}");
    let e = err(&HAND.replace("translate(10,5)", "translate(10,5"));
    assert!(
        e.contains("g: transform=\"translate(10,5\" is not a transform list"),
        "{e}"
    );
    let e = err(&HAND.replace(r##"x="0" y="0""##, r##"x="zero" y="0""##));
    assert!(
        e.contains("meshgradient#used: x=\"zero\" is not a number"),
        "{e}"
    );
}
