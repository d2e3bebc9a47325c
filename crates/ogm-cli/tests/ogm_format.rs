//! The binary `*.ogm` form through the command: `vectorize -o X.ogm`, `render X.ogm`,
//! `export` between `.ogm` and `.ogm.json` (stable on the second trip), `--quality`, and
//! one-line errors for corrupt, truncated and wrong-version files.

mod support;

use std::process::Output;
use support::{ogm, stderr};

const MESH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/meshes/curved-4x3.ogm.json"
);

/// A failure: exit status 2 and one line on stderr, `error: …`; returns the line.
fn clean_failure(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(o));
    let err = stderr(o);
    assert_eq!(err.lines().count(), 1, "one line: {err:?}");
    assert!(err.starts_with("error: "), "{err:?}");
    assert!(!err.contains("panicked"), "{err:?}");
    err
}

#[test]
fn vectorize_writes_ogm_and_render_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    let o = ogm(
        dir.path(),
        &["vectorize", "--frame", "-o", "c.ogm", "--png", "c.png"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(dir.path().join("c.ogm")).unwrap();
    assert_eq!(&bytes[..4], &ogm_io::OGM_MAGIC);
    assert!(bytes.len() < 3000, "{} bytes", bytes.len());
    let art = ogm_io::read_ogm(dir.path().join("c.ogm")).unwrap();
    assert_eq!((art.width, art.height, art.point_count()), (600, 400, 121));
    let o = ogm(dir.path(), &["render", "c.ogm", "-o", "r.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let png = ogm_raster::Image::load(dir.path().join("r.png")).unwrap();
    assert_eq!((png.width(), png.height()), (600, 400));
}

#[test]
fn a_fixed_quality_says_what_the_file_it_wrote_draws() {
    // The summary and the PNG are the unquantised mesh's; at --quality 1 the file draws
    // worse, and the run says how much: the figures `compare` gives for its render.
    let dir = tempfile::tempdir().unwrap();
    let o = ogm(
        dir.path(),
        &[
            "vectorize",
            "--frame",
            "-o",
            "q.ogm",
            "--png",
            "q.png",
            "--quality",
            "1",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let said: f64 = out
        .split("at --quality 1 renders at PSNR ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no figure for the file: {out}"));
    let summary: f64 = out
        .split(" PSNR ")
        .last()
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(said < summary, "{said} against {summary}");
    let o = ogm(dir.path(), &["render", "q.ogm", "-o", "r.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bundled = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/coffee.png");
    let o = ogm(dir.path(), &["compare", bundled, "r.png", "--json"]);
    let json = String::from_utf8(o.stdout).unwrap();
    let psnr: f64 = json
        .split("\"psnr\":")
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((psnr - said).abs() < 0.006, "{psnr} against {said}");
}

#[test]
fn export_converts_both_ways_and_the_second_trip_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = ogm(dir.path(), args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    run(&["export", MESH, "-o", "a.ogm"]);
    run(&["export", "a.ogm", "-o", "b.ogm.json"]);
    run(&["export", "b.ogm.json", "-o", "c.ogm"]);
    run(&["export", "c.ogm", "-o", "d.ogm.json"]);
    let read = |n: &str| std::fs::read(dir.path().join(n)).unwrap();
    assert_eq!(read("a.ogm"), read("c.ogm"));
    assert_eq!(read("b.ogm.json"), read("d.ogm.json"));
    run(&["export", "a.ogm", "-o", "a.svg"]);
    run(&["export", MESH, "-o", "q3.ogm", "--quality", "3"]);
    assert!(read("q3.ogm").len() < read("a.ogm").len());
}

#[test]
fn bad_ogm_files_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let o = ogm(dir.path(), &["export", MESH, "-o", "good.ogm"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let good = std::fs::read(dir.path().join("good.ogm")).unwrap();
    let w = |name: &str, b: &[u8]| std::fs::write(dir.path().join(name), b).unwrap();
    w("truncated.ogm", &good[..good.len() - 5]);
    w("header.ogm", &good[..20]);
    let mut v = good.clone();
    v[4] = 9;
    w("version.ogm", &v);
    w("magic.ogm", b"{\"format\":\"ogm\",\"version\":1}");
    let mut c = good.clone();
    let n = c.len();
    c[n - 3] ^= 0xff;
    w("corrupt.ogm", &c);
    let cases = [
        ("truncated.ogm", "truncated.ogm: payload: the header states"),
        (
            "header.ogm",
            "header.ogm: header: truncated: 20 bytes, the header alone is 34",
        ),
        (
            "version.ogm",
            "version.ogm: version: version 9 is not supported (this build reads versions 1 and 2)",
        ),
        (
            "magic.ogm",
            "magic.ogm: header: not an .ogm file (starts with [7b 22 66 6f], not 89 4f 47 4d)",
        ),
        ("corrupt.ogm", "corrupt.ogm: payload: corrupt"),
        ("missing.ogm", "missing.ogm"),
    ];
    for (file, want) in cases {
        for args in [
            vec!["render", file, "-o", "out.png"],
            vec!["export", file, "-o", "out.ogm.json"],
        ] {
            let err = clean_failure(&ogm(dir.path(), &args));
            assert!(
                err.starts_with(&format!("error: {want}")),
                "{args:?}: {err}"
            );
            assert!(!dir.path().join(args[3]).exists(), "{args:?} left a file");
        }
    }
    let err = clean_failure(&ogm(
        dir.path(),
        &["export", MESH, "-o", "x.ogm", "--quality", "0"],
    ));
    assert_eq!(
        err,
        "error: invalid value '0' for '--quality <QUALITY>': expected auto or a level within 1 … 12, got '0'\n"
    );
    let err = clean_failure(&ogm(
        dir.path(),
        &["vectorize", "-o", "x.ogm", "--quality", "13"],
    ));
    assert_eq!(
        err,
        "error: invalid value '13' for '--quality <QUALITY>': expected auto or a level within 1 … 12, got '13'\n"
    );
}
