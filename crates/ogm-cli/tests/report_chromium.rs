//! The `--report` page opens and renders in a real browser: headless Chromium takes a
//! screenshot of it, and the screenshot must show the pictures (a page whose images failed
//! to decode shows text and the mesh lines, about 2,000 colours; the photo, its
//! reconstruction and the heat map bring about 25,000 on the crema crop). Needs `chromium`
//! on PATH; without it the test says so and passes, unless `OGM_REQUIRE_CHROMIUM=1` (CI
//! sets it, `.ci/run` installs Chromium).

mod support;

use std::collections::HashSet;
use std::process::Command;
use support::{ogm, stderr};

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser"].into_iter().find(|c| {
        Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

#[test]
#[allow(clippy::print_stderr)] // says that it skipped
fn the_report_renders_in_headless_chromium() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var("OGM_REQUIRE_CHROMIUM").is_err(),
            "OGM_REQUIRE_CHROMIUM is set but chromium is not on PATH"
        );
        eprintln!("skipped: chromium is not on PATH");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/crops/coffee_crema.png"
        ),
        d.join("in.png"),
    )
    .unwrap();
    let o = ogm(
        d,
        &[
            "vectorize",
            "in.png",
            "--grid",
            "6x3",
            "--report",
            "r.html",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let shot = d.join("shot.png");
    let o = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--window-size=1200,1600",
        ])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", d.join("r.html").display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&shot).expect("a screenshot").to_rgb8();
    assert_eq!(img.dimensions(), (1200, 1600));
    let colours: HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(
        colours.len() > 8000,
        "{} colours: the images did not render",
        colours.len()
    );
    // The heat map's darkest colour and the crema's orange are on the page.
    let near = |c: [u8; 3], p: [u8; 3]| c.iter().zip(p).all(|(a, b)| a.abs_diff(b) <= 12);
    assert!(colours.iter().any(|&c| near(c, [0, 0, 5])), "no heat map");
    assert!(
        colours.iter().any(|&c| near(c, [230, 140, 60])),
        "no crema-coloured pixel"
    );
}
