//! Guide files: the example fixtures parse to the same guidance; malformed files fail with
//! messages naming the element.

use glam::DVec2;
use ogm_io::{guides_from_str, guides_from_str_over, read_guides, IoError};
use ogm_mesh::raster::{Image, Mask};
use ogm_mesh::{initial_object_with, InitOptions, LineKind};

fn fixture(name: &str) -> String {
    let p = format!(
        "{}/../../fixtures/guides/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

fn err(text: &str) -> String {
    match guides_from_str(text) {
        Err(
            e @ (IoError::Guides { .. }
            | IoError::Attribute { .. }
            | IoError::Xml(_)
            | IoError::Json { .. }
            | IoError::Mesh { .. }),
        ) => e.to_string(),
        other => panic!("expected a guides error, got {other:?}"),
    }
}

#[test]
fn example_svg_and_json_say_the_same() {
    let svg = guides_from_str(&fixture("apple.guides.svg")).unwrap();
    let json = guides_from_str(&fixture("apple.guides.json")).unwrap();
    assert_eq!(svg.corners, json.corners);
    assert_eq!(svg.corners.unwrap()[0], DVec2::new(70.0, 118.0));
    // The group's translate(10 0) moved the click.
    assert_eq!(svg.clicks.len(), 1);
    assert_eq!(svg.clicks[0].at, DVec2::new(355.0, 255.0));
    assert_eq!(svg.clicks[0].kind, LineKind::UV);
    assert_eq!(svg.clicks, json.clicks);
    assert_eq!((svg.u_lines.len(), svg.v_lines.len()), (1, 0));
    assert_eq!(svg.u_lines[0].start(), DVec2::new(90.0, 300.0));
    assert_eq!(svg.u_lines[0].end(), json.u_lines[0].end());
}

#[test]
fn guides_drawn_over_a_placed_photo_are_mapped_onto_its_pixels() {
    // An A4-style document in millimetres, the 400x300 px photo placed at 100 x 75 mm from
    // (20, 30) mm (15 mm in a group translated by 5): the corners are drawn at the photo's corners
    // inset by a tenth, the click at its centre.
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="210mm" height="297mm" viewBox="0 0 210 297">
      <g transform="translate(5 0)">
        <image x="15" y="30" width="100" height="75" href="photo.png"/>
        <circle class="corner" cx="25" cy="37.5" r="1"/>
        <circle class="corner" cx="105" cy="37.5" r="1"/>
        <circle class="corner" cx="105" cy="97.5" r="1"/>
        <circle class="corner" cx="25" cy="97.5" r="1"/>
        <circle class="uvline" cx="65" cy="67.5" r="1"/>
      </g>
    </svg>"#;
    let g = guides_from_str_over(svg, 400, 300).unwrap();
    let want = [(40.0, 30.0), (360.0, 30.0), (360.0, 270.0), (40.0, 270.0)];
    for (got, (x, y)) in g.corners.unwrap().iter().zip(want) {
        assert!(got.distance(DVec2::new(x, y)) < 1e-9, "{got}");
    }
    assert!(g.clicks[0].at.distance(DVec2::new(200.0, 150.0)) < 1e-9);
    // Without the image's size, user units are pixels, as before.
    let plain = guides_from_str(svg).unwrap();
    assert_eq!(plain.corners.unwrap()[0], DVec2::new(30.0, 37.5));
    // An image of another aspect ratio is not the photo: no mapping.
    let other = guides_from_str_over(svg, 400, 400).unwrap();
    assert_eq!(other.corners, plain.corners);
    // The example fixture's image is the photo at its pixel size: the same guides.
    let apple = fixture("apple.guides.svg");
    assert_eq!(
        guides_from_str_over(&apple, 512, 512).unwrap(),
        guides_from_str(&apple).unwrap()
    );
}

#[test]
fn malformed_svg_errors_name_the_element() {
    let wrap = |body: &str| format!("<svg xmlns=\"http://www.w3.org/2000/svg\">\n{body}\n</svg>");
    let m = err(&wrap(r#"<circle id="c7" class="corners" cx="1" cy="2"/>"#));
    assert!(
        m.contains("<circle id=\"c7\"> (line 2)") && m.contains("corners"),
        "{m}"
    );
    let m = err(&wrap(r#"<circle class="corner" cx="abc" cy="2"/>"#));
    assert!(
        m.contains("<circle> (line 2)") && m.contains("cx=\"abc\""),
        "{m}"
    );
    let m = err(&wrap(r#"<path id="p" class="u" d="M 0 0 L 5"/>"#));
    assert!(
        m.contains("<path id=\"p\">") && m.contains("path data"),
        "{m}"
    );
    let m = err(&wrap(r#"<path id="q" class="v"/>"#));
    assert!(m.contains("<path id=\"q\">") && m.contains("no d"), "{m}");
    let m = err(&wrap(
        r#"<g transform="spin(3)"><circle id="k" class="uline" cx="1" cy="1"/></g>"#,
    ));
    assert!(
        m.contains("<circle id=\"k\">") && m.contains("transform"),
        "{m}"
    );
    let m = err(&wrap(
        r#"<path id="b" class="boundary" d="M 0 0 L 9 0 Z M 1 1 L 2 2 Z"/>"#,
    ));
    assert!(
        m.contains("<path id=\"b\">") && m.contains("one closed sub-path"),
        "{m}"
    );
    let m = err(&wrap(r#"<circle class="corner" cx="1" cy="1"/>"#));
    assert!(m.contains("1 corners given, need exactly 4"), "{m}");
    let m = err("<svg><circle");
    assert!(m.contains("not well-formed"), "{m}");
    let m = err("<html/>");
    assert!(m.contains("not <svg>"), "{m}");
}

#[test]
fn malformed_json_errors_name_the_field() {
    let m = err(r#"{"corner": [[1, 2]]}"#);
    assert!(m.contains("unknown field `corner`"), "{m}");
    let m = err(r#"{"clicks": [{"at": [1, 2], "lines": "w"}]}"#);
    assert!(m.starts_with("clicks[0].lines: unknown variant `w`"), "{m}");
    let m = err(r#"{"corners": [[1, 2], [3, 4]]}"#);
    assert!(m.contains("2 corners given"), "{m}");
    let m = err(r#"{"u_lines": [[[1, 2]]]}"#);
    assert!(m.starts_with("u_lines[0]: needs at least 2 points"), "{m}");
    let m = err(r#"{"corners": [[1, 2], [3, 4]]"#);
    assert!(m.starts_with("not valid JSON: EOF"), "{m}");
    let m = err(r#"{"boundary": [[0, 0], [1, 0], [2, 0]]}"#);
    assert!(m.contains("encloses no area"), "{m}");
}

#[test]
fn file_errors_name_the_file_and_the_format() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("g.json");
    std::fs::write(&json, r#"{"clicks": [{"at": [1, 2, 3], "lines": "u"}]}"#).unwrap();
    let m = read_guides(&json).unwrap_err().to_string();
    assert!(
        m.starts_with(&format!(
            "{}: clicks[0].at: expected 2 numbers, found 3",
            json.display()
        )),
        "{m}"
    );
    assert!(!m.contains("XML"), "{m}");
    let svg = dir.path().join("g.svg");
    std::fs::write(&svg, "<svg><circle").unwrap();
    let m = read_guides(&svg).unwrap_err().to_string();
    assert!(
        m.starts_with(&format!("{}: not well-formed XML", svg.display())),
        "{m}"
    );
    let missing = dir.path().join("none.svg");
    let m = read_guides(&missing).unwrap_err().to_string();
    assert!(m.starts_with(&missing.display().to_string()), "{m}");
    assert_eq!(
        read_guides(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../fixtures/guides/apple.guides.svg")
        )
        .unwrap(),
        guides_from_str(&fixture("apple.guides.svg")).unwrap()
    );
}

#[test]
fn a_guide_boundary_replaces_the_mask() {
    let img = Image::new(100, 100, 3);
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg">
      <path class="boundary" id="blob" d="M 20 20 L 80 20 L 80 80 L 20 80 Z"/>
    </svg>"#;
    let g = guides_from_str(svg).unwrap();
    let init = initial_object_with(&img, None, &g, &InitOptions::default()).unwrap();
    // The square's corners become the patch's corners.
    let want = [(20.0, 20.0), (80.0, 20.0), (20.0, 80.0), (80.0, 80.0)];
    for (c, w) in init.object.boundary.corners().iter().zip(want) {
        assert!(c.distance(DVec2::new(w.0, w.1)) < 2.5, "{c:?} vs {w:?}");
    }
    assert_eq!(init.mask.as_ref().unwrap().count(), 60 * 60);
    // And a mask together with a boundary is refused.
    let m = Mask::filled(100, 100, true);
    assert!(initial_object_with(&img, Some(&m), &g, &InitOptions::default()).is_err());
}
