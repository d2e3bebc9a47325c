//! The `ogm` command end to end: outputs, summary line, exit codes, no half-written files.

mod support;

use std::path::Path;
use std::process::{Command, Output};
use support::{ogm, stderr};

/// A failure: exit status 2 and exactly one line on stderr, starting `error: `.
fn assert_clean_failure(o: &Output) {
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(o));
    let err = stderr(o);
    assert_eq!(err.lines().count(), 1, "one line: {err:?}");
    assert!(err.starts_with("error: "), "{err:?}");
    assert!(!err.contains("panicked"), "{err:?}");
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn vectorize_without_arguments_uses_the_bundled_sample() {
    let dir = tempfile::tempdir().unwrap();
    let o = ogm(dir.path(), &["vectorize"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert_eq!(out.lines().count(), 1, "one summary line: {out:?}");
    assert!(out.starts_with("coffee: 10x10 mesh (121 points)"), "{out}");
    assert!(out.contains("E_px") && out.contains("PSNR"), "{out}");
    assert_eq!(files_in(dir.path()), ["coffee.ogm.json", "coffee.ogm.png"]);
    let art = ogm_io::read_json(dir.path().join("coffee.ogm.json")).unwrap();
    assert_eq!((art.width, art.height, art.meshes.len()), (600, 400, 1));
    let png = ogm_raster::Image::load(dir.path().join("coffee.ogm.png")).unwrap();
    assert_eq!((png.width(), png.height()), (600, 400));
}

#[test]
fn vectorize_and_render_named_files() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("in.png");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/coffee.png"),
        &src,
    )
    .unwrap();
    let o = ogm(
        dir.path(),
        &[
            "vectorize",
            "in.png",
            "--grid",
            "4x3",
            "-o",
            "m.ogm.json",
            "--png",
            "r.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let art = ogm_io::read_json(dir.path().join("m.ogm.json")).unwrap();
    assert_eq!((art.meshes[0].cols(), art.meshes[0].rows()), (4, 3));
    let o = ogm(
        dir.path(),
        &["render", "m.ogm.json", "-o", "x2.png", "--scale", "2"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = ogm_raster::Image::load(dir.path().join("x2.png")).unwrap();
    assert_eq!((img.width(), img.height()), (1200, 800));
    let o = ogm(
        dir.path(),
        &["render", "m.ogm.json", "-o", "s.png", "--size", "300x100"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = ogm_raster::Image::load(dir.path().join("s.png")).unwrap();
    assert_eq!((img.width(), img.height()), (300, 100));
}

#[test]
fn bad_input_fails_cleanly_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("broken.png"), b"not a png").unwrap();
    std::fs::write(
        dir.path().join("bad.ogm.json"),
        br#"{"format":"ogm","version":7}"#,
    )
    .unwrap();
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/golden/fold-x2.png"
        ),
        dir.path().join("small.png"),
    )
    .unwrap();
    let before = files_in(dir.path());
    for args in [
        &["vectorize", "missing.png"][..],
        &["vectorize", "broken.png"],
        &["vectorize", "--grid", "0x3"],
        &["vectorize", "--grid", "ten"],
        &["vectorize", "--mask", "small.png"],
        &["vectorize", "small.png", "-o", "small.png"],
        &["render", "bad.ogm.json", "-o", "out.png"],
        &["render", "missing.ogm.json", "-o", "out.png"],
        &["render", "bad.ogm.json", "-o", "out.png", "--scale", "-1"],
        &["frobnicate"],
    ] {
        let o = ogm(dir.path(), args);
        assert_clean_failure(&o);
        assert_eq!(files_in(dir.path()), before, "{args:?} left files behind");
    }
    let o = ogm(dir.path(), &["render", "bad.ogm.json", "-o", "out.png"]);
    assert!(stderr(&o).contains("version"), "{}", stderr(&o));
}

#[test]
fn the_same_bytes_on_every_run_and_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/crops/coffee_crema.png"
        ),
        dir.path().join("in.png"),
    )
    .unwrap();
    let run = |threads: &str, tag: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_ogm"))
            .current_dir(dir.path())
            .env("RAYON_NUM_THREADS", threads)
            .args(["vectorize", "in.png", "--grid", "6x3"])
            .args(["-o", &format!("{tag}.ogm.json")])
            .args([
                "--png",
                &format!("{tag}.png"),
                "--pdf",
                &format!("{tag}.pdf"),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        ["ogm.json", "png", "pdf"]
            .map(|ext| std::fs::read(dir.path().join(format!("{tag}.{ext}"))).unwrap())
    };
    let one = run("1", "a");
    assert_eq!(one, run("1", "b"), "a second run");
    assert_eq!(one, run("2", "c"), "two threads");
    assert_eq!(one, run("3", "d"), "three threads");
}

#[test]
fn compare_and_info_report_what_they_measure() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let crop = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/crops/coffee_crema.png"
    );
    std::fs::copy(crop, d.join("in.png")).unwrap();
    // An image against itself: no error at all.
    let o = ogm(d, &["compare", "in.png", "in.png", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.starts_with("{\"mask\":{\"pixels\":5040,\"e_px\":0.0000,\"rmse\":0.0000,\"psnr\":null"),
        "{out}"
    );
    // A fit against its source: the figures of the summary line.
    let o = ogm(
        d,
        &[
            "vectorize",
            "in.png",
            "--grid",
            "4x2",
            "-o",
            "m.ogm.json",
            "--png",
            "r.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8(o.stdout).unwrap();
    let o = ogm(d, &["compare", "in.png", "r.png"]);
    let table = String::from_utf8(o.stdout).unwrap();
    let psnr = summary
        .split("PSNR ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap();
    assert!(table.contains(&format!("| {psnr} |")), "{summary}\n{table}");
    // info: the fixture with one folded patch.
    let fold = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/meshes/fold.ogm.json"
    );
    let o = ogm(d, &["info", fold]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("1 mesh(es), 4 points, 1 patches") && text.contains("1 folded patch(es)"),
        "{text}"
    );
    let o = ogm(d, &["info", "m.ogm.json", "--json"]);
    let json = String::from_utf8(o.stdout).unwrap();
    assert!(json.contains("\"points\":15,\"patches\":8"), "{json}");
    // Bad input: one line, status 2.
    let o = ogm(d, &["compare", "in.png", "missing.png"]);
    assert_clean_failure(&o);
    let o = ogm(d, &["info", "missing.ogm.json"]);
    assert_clean_failure(&o);
}
