//! What fuzzing the readers found (`fuzz/`, `docs/reliability.md`), one test per defect:
//! each input here once panicked, hung, was accepted with non-finite values, or gave an
//! error that was not one short line. (The fuzzer's own failing inputs are replayed from
//! `fuzz/regressions/` by `cargo test -p ogm-fuzz`.)

use std::time::{Duration, Instant};

use ogm_io::{from_json_str, from_svg_str, guides_from_str, IoError};

/// A one-patch mesh painted on a rect inside `<g transform="{transform}">`.
fn one_patch(transform: &str, first_stop: &str) -> String {
    format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="20" height="20">
<meshgradient id="m" x="1" y="1" gradientUnits="userSpaceOnUse"><meshrow><meshpatch>
<stop path="{first_stop}" stop-color="red"/><stop path="l 0,10" stop-color="blue"/>
<stop path="l -10,0" stop-color="lime"/><stop path="l 0,-10" stop-color="white"/>
</meshpatch></meshrow></meshgradient>
<g transform="{transform}"><rect fill="url(#m)"/></g></svg>"##
    )
}

/// The error's message, checked to be one line of reasonable length.
fn one_line(e: IoError) -> String {
    let msg = e.to_string();
    assert!(!msg.chars().any(char::is_control), "{msg:?}");
    assert!(msg.chars().count() <= 1000, "{} chars", msg.chars().count());
    msg
}

#[test]
fn the_control_input_imports() {
    // The inputs below differ from this one only where they are bad.
    let got = from_svg_str(&one_patch("translate(1,1)", "l 10,0")).unwrap();
    assert_eq!(got.artwork.meshes.len(), 1);
    assert!(got.report.max_geometry_error < 1e-9);
}

#[test]
fn huge_transforms_are_refused_not_imported_as_infinity() {
    // Was: accepted, "max_geometry_error: inf" (issue 12: "within inf px").
    for t in [
        "scale(1e200)",
        "matrix(1 0 0 -1e200 5 5)",
        "translate(1e300,0)",
    ] {
        let e = from_svg_str(&one_patch(t, "l 10,0")).unwrap_err();
        let msg = one_line(e);
        assert!(msg.contains("outside the accepted"), "{t}: {msg}");
    }
    // Finite, in range after the transform, but degenerate: a side of length 1e-300 next
    // to a normal one overflowed the conversion's tangent ratios.
    let tiny = one_patch("translate(0,0)", "c 1e-300,0 1e-300,0 1e-300,0");
    match from_svg_str(&tiny) {
        Ok(got) => {
            assert!(got.artwork.meshes.iter().all(|m| m.is_finite()));
            assert!(got.report.max_geometry_error.is_finite());
        }
        Err(e) => {
            one_line(e);
        }
    }
}

#[test]
fn control_characters_in_errors_are_escaped() {
    // roxmltree quotes the offending character: a NUL or a vertical tab made the message
    // two lines or invisible.
    let msg = one_line(from_svg_str("<svg\u{0}/>").unwrap_err());
    assert!(msg.contains("\\u{0}"), "{msg}");
    let msg = one_line(from_svg_str("<svg a\u{b}='1'/>").unwrap_err());
    assert!(msg.starts_with("not well-formed XML"), "{msg}");
    // A character reference puts a newline into an attribute value that is quoted.
    let msg = one_line(from_svg_str(&one_patch("translate(1,1)", "l 10,0&#10;x")).unwrap_err());
    assert!(msg.contains("\\n"), "{msg}");
    let msg = one_line(
        guides_from_str("<svg><circle class='corner' cx='x&#10;1' cy='1'/></svg>").unwrap_err(),
    );
    assert!(msg.contains("cx"), "{msg}");
}

#[test]
fn errors_about_huge_values_stay_short() {
    // serde quotes an unknown field's name whole; the mutator made one of 40 kB.
    let field = "w".repeat(40_000);
    let msg = one_line(from_json_str(&format!("{{\"{field}\": 1}}")).unwrap_err());
    assert!(
        msg.contains("unknown field") && msg.contains(" … "),
        "{msg}"
    );
    assert!(
        msg.contains("line 1 column"),
        "the position survives: {msg}"
    );
    // An attribute value is quoted whole.
    let stop = format!("l 10,0 {}", "[".repeat(50_000));
    let msg = one_line(from_svg_str(&one_patch("translate(1,1)", &stop)).unwrap_err());
    assert!(msg.contains("stop[0]: path=\"l 10,0 [[["), "{msg}");
    let class = "x".repeat(50_000);
    let msg =
        one_line(guides_from_str(&format!("<svg><circle class='{class}'/></svg>")).unwrap_err());
    assert!(msg.contains("is none of corner"), "{msg}");
    let id = "i".repeat(50_000);
    let msg = one_line(guides_from_str(&format!("<svg><circle id='{id}'/></svg>")).unwrap_err());
    assert!(msg.contains("<circle id=\"iii"), "{msg}");
}

/// A guide SVG with four corners and `extra` inside `<g transform="{transform}">`.
fn guides_svg(transform: &str, extra: &str) -> String {
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="100"><g transform="{transform}">
<circle class="corner" cx="10" cy="10"/><circle class="corner" cx="190" cy="10"/>
<circle class="corner" cx="190" cy="90"/><circle class="corner" cx="10" cy="90"/>
{extra}</g></svg>"#
    )
}

#[test]
fn far_guides_are_refused() {
    let boundary =
        r#"<path class="boundary" d="M 10 10 L 190 10 C 200 50 200 50 190 90 L 10 90 Z"/>"#;
    assert!(guides_from_str(&guides_svg("translate(5,5)", boundary)).is_ok());
    // Was: a panic ("capacity overflow") flattening the boundary at 0.1 px.
    let msg =
        one_line(guides_from_str(&guides_svg("matrix(1 0 0 -1e200 5 5)", boundary)).unwrap_err());
    assert!(msg.contains("outside the accepted"), "{msg}");
    // Was: 24 s converting the arc to cubics.
    let arc =
        r#"<path class="v" d="M 100 10 A 30 20 0 0 1 120 99999999999999999999999999999999"/>"#;
    let t = Instant::now();
    let msg = one_line(guides_from_str(&guides_svg("translate(0,0)", arc)).unwrap_err());
    assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
    assert!(
        msg.contains("path data") && msg.contains("outside"),
        "{msg}"
    );
    // The JSON form keeps the same range.
    let msg =
        one_line(guides_from_str(r#"{"clicks": [{"at": [1e300, 0], "lines": "u"}]}"#).unwrap_err());
    assert!(msg.contains("clicks") && msg.contains("outside"), "{msg}");
}

#[test]
fn many_guide_elements_read_in_linear_time() {
    // Was: each element's name (with its line number) counted lines from the start of the
    // file: 1.6 MB of circles took over 2 s. 40 000 lines now take milliseconds.
    let clicks = "<circle class=\"uline\" cx=\"50\" cy=\"50\"/>\n".repeat(40_000);
    let text = guides_svg("translate(0,0)", &clicks);
    let t = Instant::now();
    let g = guides_from_str(&text).unwrap();
    assert_eq!(g.clicks.len(), 40_000);
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    // Line numbers in messages are still right, after many elements.
    let bad = format!("{clicks}<circle id=\"last\" class=\"uline\" cx=\"x\" cy=\"1\"/>");
    let msg = one_line(guides_from_str(&guides_svg("translate(0,0)", &bad)).unwrap_err());
    assert!(msg.contains("<circle id=\"last\"> (line 40004)"), "{msg}");
}

#[test]
fn many_painted_elements_are_read_in_linear_time() {
    // Was: every painted element searched the whole document for its gradient (and every
    // `href` for its target): 20 000 elements took 3.5 s in a release build.
    let rects = "<rect style=\"fill:url(#nothing)\"/>\n".repeat(20_000);
    let text = one_patch("translate(0,0)", "l 10,0").replace("</svg>", &format!("{rects}</svg>"));
    let t = Instant::now();
    let got = from_svg_str(&text).unwrap();
    assert_eq!(got.artwork.meshes.len(), 1);
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    // The first element with an id wins, as before: a later duplicate id is not followed.
    let dup = one_patch("translate(0,0)", "l 10,0")
        .replace(
            "<meshgradient id=\"m\"",
            "<meshgradient id=\"m\" href=\"#d\"",
        )
        .replace(" x=\"1\"", "")
        .replace(
            "</svg>",
            "<g id=\"d\" x=\"5\"/><meshgradient id=\"d\" x=\"7\"/></svg>",
        );
    let got = from_svg_str(&dup).unwrap();
    assert_eq!(got.artwork.meshes[0].point(0, 0).pos.x, 5.0);
}

#[test]
fn deep_nesting_is_refused_quickly() {
    // Was: every element's ancestors were walked: 100 000 nested <g> around one rect took
    // 36 s to import, around guide circles over a minute.
    let n = 100_000;
    let deep = format!(
        "<svg width=\"10\" height=\"10\">{}<rect/>{}</svg>",
        "<g>".repeat(n),
        "</g>".repeat(n)
    );
    let t = Instant::now();
    let msg = one_line(from_svg_str(&deep).unwrap_err());
    assert!(msg.contains("nest more than 256 deep"), "{msg}");
    let guides = format!(
        "<svg>{}{}</svg>",
        "<g><circle class=\"uline\" cx=\"1\" cy=\"1\"/>".repeat(n),
        "</g>".repeat(n)
    );
    let msg = one_line(guides_from_str(&guides).unwrap_err());
    assert!(msg.contains("nest more than 256 deep"), "{msg}");
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    // 256 levels (svg, 253 g, defs, rect) are still read, and <defs> content is still
    // not painted.
    let ok = one_patch("translate(0,0)", "l 10,0").replace(
        "<g transform=\"translate(0,0)\"><rect fill=\"url(#m)\"/></g>",
        &format!(
            "{}<rect fill=\"url(#m)\"/><defs><rect fill=\"url(#m)\"/></defs>{}",
            "<g>".repeat(253),
            "</g>".repeat(253)
        ),
    );
    assert_eq!(from_svg_str(&ok).unwrap().artwork.meshes.len(), 1);
}
