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
    // The photo has no mask: it is cut into regions over a background mesh.
    assert!(out.starts_with("coffee: "), "{out}");
    assert!(out.contains(" meshes: 10x10 background mesh, "), "{out}");
    assert!(
        out.contains("region meshes") && out.contains("PSNR"),
        "{out}"
    );
    assert_eq!(files_in(dir.path()), ["coffee.ogm.json", "coffee.ogm.png"]);
    let art = ogm_io::read_json(dir.path().join("coffee.ogm.json")).unwrap();
    assert_eq!((art.width, art.height), (600, 400));
    assert!(art.meshes.len() > 5, "{} meshes", art.meshes.len());
    // The summary's count is the file's.
    let said = format!("coffee: {} meshes: ", art.meshes.len());
    assert!(out.starts_with(&said), "{out}");
    let png = ogm_raster::Image::load(dir.path().join("coffee.ogm.png")).unwrap();
    assert_eq!((png.width(), png.height()), (600, 400));
    // --frame: today's single mesh over the whole frame.
    let dir = tempfile::tempdir().unwrap();
    let o = ogm(dir.path(), &["vectorize", "--frame"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.starts_with("coffee: 10x10 mesh (121 points)"), "{out}");
    assert!(out.contains("E_px") && out.contains("PSNR"), "{out}");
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
        &["vectorize", "--colors", "exact"],
        &["vectorize", "--colors", "free", "--free-colors"],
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

/// `ogm vectorize` of the bundled photo at a small work size (173x115, where it still has
/// region meshes and spots) in `d`, with `extra` options: the JSON written and the summary.
fn small_coffee(d: &Path, tag: &str, extra: &[&str]) -> (Vec<u8>, String) {
    if !d.join("in.png").exists() {
        std::fs::copy(
            concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/coffee.png"),
            d.join("in.png"),
        )
        .unwrap();
    }
    let out = format!("{tag}.ogm.json");
    let mut args = vec!["vectorize", "in.png", "--work-pixels", "20000", "-o", &out];
    args.extend(["--png", "p.png"]);
    args.extend(extra);
    let o = ogm(d, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8(o.stdout).unwrap();
    (std::fs::read(d.join(&out)).unwrap(), summary)
}

#[test]
fn colors_free_is_the_regions_default_and_sampled_changes_their_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let run = |tag: &str, colors: &[&str]| {
        let (bytes, summary) = small_coffee(dir.path(), tag, colors);
        assert!(!summary.contains(" 0 region meshes"), "{summary}");
        bytes
    };
    let default = run("a", &[]);
    // `--colors free` frees the regions' and spots' colours, as the default does, and
    // leaves the background the frame mesh.
    assert_eq!(default, run("b", &["--colors", "free"]));
    assert_eq!(default, run("c", &["--free-colors"]));
    assert_ne!(default, run("d", &["--colors", "sampled"]));
}

#[test]
fn refit_background_fits_the_background_again_and_draws_the_photo_no_worse() {
    let dir = tempfile::tempdir().unwrap();
    let run = |tag: &str, extra: &[&str]| {
        let (bytes, summary) = small_coffee(dir.path(), tag, extra);
        let psnr: f64 = summary
            .split("PSNR ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no PSNR in {summary}"));
        (bytes, psnr)
    };
    let (plain, plain_psnr) = run("a", &[]);
    let (refit, refit_psnr) = run("b", &["--refit-background"]);
    // The background mesh is fitted again (kept only where it lowers the error at the
    // work size), so the file changes and the photo is drawn no worse.
    assert_ne!(plain, refit);
    assert!(refit_psnr >= plain_psnr, "{refit_psnr} < {plain_psnr}");
}

#[test]
fn a_smooth_photo_says_its_region_meshes_were_dropped_or_not_fitted() {
    // Smooth colour waves: the segmentation finds regions, but the background alone draws
    // the photo (above 50 dB), so every region mesh is dropped — fitted and dropped, or not
    // fitted where the background's error could not pay for its points — and the summary
    // accounts for every region instead of "4 meshed" next to "0 region meshes".
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    image::RgbImage::from_fn(240, 180, |x, y| {
        let (x, y) = (x as f64, y as f64);
        let c = |v: f64| (v * 255.0) as u8;
        image::Rgb([
            c(0.5 + 0.3 * (x / 30.0).sin()),
            c(0.4 + 0.3 * (y / 25.0).cos()),
            c(0.5 + 0.2 * ((x + y) / 40.0).sin()),
        ])
    })
    .save(d.join("waves.png"))
    .unwrap();
    let o = ogm(d, &["vectorize", "waves.png", "-o", "w.ogm"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8(o.stdout).unwrap();
    assert!(summary.contains(" 0 region meshes ("), "{summary}");
    assert!(!summary.contains("meshed"), "{summary}");
    // "N masks large enough", "D of F fitted meshes dropped", "U left to the background
    // unfitted": every mask accounted for (each region here is one mesh). The numbers
    // just before a phrase (0 if it is not said).
    let before = |tail: &str| -> Vec<usize> {
        let Some(at) = summary.find(tail) else {
            return vec![0];
        };
        let head = &summary[..at];
        let words: Vec<&str> = head.rsplit(' ').take(3).collect();
        words.iter().filter_map(|w| w.parse().ok()).collect()
    };
    let masks = before(" masks large enough")[0];
    let (dropped, fitted) = match before(" fitted meshes dropped")[..] {
        [f, d] => (d, f),
        _ => (0, 0),
    };
    let unfitted = before(" left to the background unfitted")[0];
    assert!(masks > 0, "{summary}");
    assert_eq!(dropped, fitted, "{summary}");
    assert_eq!(fitted + unfitted, masks, "{summary}");
}

#[test]
fn the_same_bytes_on_every_run_and_thread_count() {
    let dir = crema_dir();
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
    // --threads sets the pool as RAYON_NUM_THREADS does.
    let o = Command::new(env!("CARGO_BIN_EXE_ogm"))
        .current_dir(dir.path())
        .args(["vectorize", "in.png", "--grid", "6x3", "--threads", "2"])
        .args(["-o", "t.ogm.json", "--png", "t.png"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        one[0],
        std::fs::read(dir.path().join("t.ogm.json")).unwrap()
    );
    assert_eq!(one, run("2", "c"), "two threads");
    assert_eq!(one, run("3", "d"), "three threads");
}

#[test]
fn every_export_of_a_vectorize_run_is_said_with_its_patches() {
    // The editable SVG was written without a word while the PDF was said: each export now
    // has its line, the SVG's with the artwork's patches, one SVG mesh patch each.
    let dir = crema_dir();
    let o = ogm(
        dir.path(),
        &[
            "vectorize",
            "in.png",
            "--grid",
            "6x3",
            "-o",
            "a.ogm.json",
            "--svg",
            "a.svg",
            "--pdf",
            "a.pdf",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let line = |name: &str| {
        out.lines()
            .find(|l| l.starts_with(&format!("wrote {name}: ")))
            .unwrap_or_else(|| panic!("no line for {name}: {out}"))
            .to_string()
    };
    let patches = |l: &str| {
        l.split_whitespace()
            .nth(2)
            .unwrap()
            .parse::<usize>()
            .unwrap()
    };
    let (svg, pdf) = (line("a.svg"), line("a.pdf"));
    assert!(
        svg.ends_with("patches, one SVG mesh patch each (editable)"),
        "{svg}"
    );
    assert!(pdf.contains("sub-patches"), "{pdf}");
    // Both count the artwork's patches (the 6x3 background and the spots').
    assert!(patches(&svg) >= 18, "{svg}");
    assert_eq!(patches(&svg), patches(&pdf), "{out}");
}

#[test]
fn compare_and_info_report_what_they_measure() {
    let dir = crema_dir();
    let d = dir.path();
    // An image against itself: no error at all.
    let o = ogm(d, &["compare", "in.png", "in.png", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.starts_with("{\"mask\":{\"pixels\":5040,\"e_px\":0.0000,\"rmse\":0.0000,\"psnr\":null"),
        "{out}"
    );
    // So is a cut-out (alpha 0, 128 and 255 over colours), both seen over black.
    let rgba: Vec<u8> = (0..40 * 30)
        .flat_map(|i| [(i % 251) as u8, 90, 200, [0, 128, 255][i % 3]])
        .collect();
    let cut = ogm_raster::encode_png_u8(40, 30, 4, &rgba).unwrap();
    std::fs::write(d.join("cut.png"), cut).unwrap();
    let o = ogm(d, &["compare", "cut.png", "cut.png", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("\"rmse\":0.0000,\"psnr\":null"), "{out}");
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
    // The 4x2 background first (a spot may follow it: docs/regions.md, Spots).
    assert!(
        json.contains("\"meshes\":[{\"cols\":4,\"rows\":2,\"points\":15,"),
        "{json}"
    );
    // With --spots 0, the background alone (the crop has no region to mesh).
    let o = ogm(
        d,
        &[
            "vectorize",
            "in.png",
            "--grid",
            "4x2",
            "--spots",
            "0",
            "-o",
            "n.ogm.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = ogm(d, &["info", "n.ogm.json", "--json"]);
    let alone = String::from_utf8(o.stdout).unwrap();
    assert!(alone.contains("\"points\":15,\"patches\":8"), "{alone}");
    // Bytes per encoding: the .ogm.json figure is the file's own size.
    let size = std::fs::metadata(d.join("m.ogm.json")).unwrap().len();
    assert!(json.contains(&format!("\"ogm_json\":{size},")), "{json}");
    for enc in ["\"ogm\":", "\"pdf\":", "\"eps\":", "\"svg\":"] {
        assert!(json.contains(enc), "{enc} in {json}");
    }
    // Bad input: one line, status 2.
    let o = ogm(d, &["compare", "in.png", "missing.png"]);
    assert_clean_failure(&o);
    let o = ogm(d, &["info", "missing.ogm.json"]);
    assert_clean_failure(&o);
}

const CREMA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/crops/coffee_crema.png"
);

/// A scratch directory holding the crema crop as `in.png`.
fn crema_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(CREMA, dir.path().join("in.png")).unwrap();
    dir
}
const CURVED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/meshes/curved-4x3.ogm.json"
);

#[test]
fn a_failure_during_the_work_exits_1_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(CURVED, d.join("m.ogm.json")).unwrap();
    // Passes the checks made before the work (the directory takes files) and fails when
    // the finished render is renamed into place: the name is longer than a file name may be.
    let long = format!("{}.png", "x".repeat(300));
    let o = ogm(d, &["render", "m.ogm.json", "-o", &long]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.starts_with("error: ") && err.lines().count() == 1,
        "{err}"
    );
    assert_eq!(files_in(d), ["m.ogm.json"]);
}

/// A scratch directory with `in/a.png` and `in/c.png` (the crema crop) and an empty `out/`.
fn batch_dirs() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("in")).unwrap();
    std::fs::create_dir(d.join("out")).unwrap();
    std::fs::copy(CREMA, d.join("in/a.png")).unwrap();
    std::fs::copy(CREMA, d.join("in/c.png")).unwrap();
    dir
}

#[test]
fn a_batch_says_which_images_it_skipped_as_formats_it_does_not_read() {
    let dir = batch_dirs();
    let d = dir.path();
    let heic = b"\0\0\0\x18ftypheic\0\0\0\0mif1heic";
    std::fs::write(d.join("in/phone.HEIC"), heic).unwrap();
    let o = ogm(
        d,
        &[
            "vectorize",
            "in",
            "--out-dir",
            "out",
            "--frame",
            "--grid",
            "2x2",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: in: 1 HEIC, AVIF, JPEG XL or PSD file(s) skipped"),
        "{}",
        stderr(&o)
    );
    // A directory of such files alone: the error says why it found no image.
    std::fs::create_dir(d.join("phone")).unwrap();
    std::fs::write(d.join("phone/a.heic"), heic).unwrap();
    let o = ogm(d, &["vectorize", "phone", "--out-dir", "out"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no image (PNG, JPEG, WebP, TIFF, BMP, GIF) in this directory; 1 HEIC"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_batch_names_images_of_the_same_stem_by_their_file_names() {
    // `a.png` and `a.bmp` would both write `a.ogm.json`: the batch names their outputs
    // after the whole file names, and `c.png` keeps its stem.
    let dir = batch_dirs();
    let d = dir.path();
    image::open(CREMA)
        .unwrap()
        .save(d.join("in/a.bmp"))
        .unwrap();
    let o = ogm(
        d,
        &[
            "vectorize",
            "in",
            "--frame",
            "--grid",
            "2x2",
            "--out-dir",
            "out",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files_in(&d.join("out")),
        [
            "a.bmp.ogm.json",
            "a.bmp.ogm.png",
            "a.png.ogm.json",
            "a.png.ogm.png",
            "c.ogm.json",
            "c.ogm.png"
        ]
    );
}

#[test]
fn a_batch_goes_on_past_a_bad_image_and_matches_single_runs() {
    let dir = batch_dirs();
    let d = dir.path();
    std::fs::write(d.join("in/b.png"), b"not a png").unwrap();
    std::fs::write(d.join("in/notes.txt"), b"not an image").unwrap();
    // ogm's own render from an earlier run into the same directory is not an input.
    std::fs::copy(CREMA, d.join("in/old.ogm.png")).unwrap();
    let o = ogm(
        d,
        &[
            "vectorize",
            "in",
            "--frame",
            "--grid",
            "4x2",
            "--out-dir",
            "out",
            "--threads",
            "2",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(
        lines[0].starts_with("error: cannot read image in/b.png: "),
        "{err}"
    );
    assert!(lines[1].contains("1 of 3 images failed: in/b.png"), "{err}");
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("\n| in/b.png | – |"), "{out}");
    assert!(out.contains("2 of 3 images vectorized"), "{out}");
    assert_eq!(out.matches("a: 4x2 mesh (15 points)").count(), 1, "{out}");
    assert_eq!(
        files_in(&d.join("out")),
        ["a.ogm.json", "a.ogm.png", "c.ogm.json", "c.ogm.png"]
    );
    // The same bytes as one image on its own.
    let o = ogm(
        d,
        &["vectorize", "in/a.png", "--frame", "--grid", "4x2", "-q"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty() && o.stderr.is_empty(), "--quiet");
    for f in ["a.ogm.json", "a.ogm.png"] {
        let single = std::fs::read(d.join(f)).unwrap();
        assert_eq!(single, std::fs::read(d.join("out").join(f)).unwrap(), "{f}");
        assert_eq!(
            single,
            std::fs::read(d.join("out").join(f.replace('a', "c"))).unwrap()
        );
    }
    // A batch names its outputs itself; two images of one name would collide.
    let o = ogm(
        d,
        &["vectorize", "in/a.png", "in/c.png", "-o", "x.ogm.json"],
    );
    assert_clean_failure(&o);
    assert!(
        stderr(&o).contains("-o names one image's file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn interpolate_writes_frames_meshes_and_an_animation() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(CURVED, d.join("a.ogm.json")).unwrap();
    let a = ogm_io::read_json(d.join("a.ogm.json")).unwrap();
    let mut b = a.clone();
    for p in b.meshes[0].points_mut() {
        p.pos.x += 2.0;
        p.color = ogm_mesh::geom::glam::DVec3::new(p.color.y, p.color.z, p.color.x);
    }
    ogm_io::write_json(d.join("b.ogm.json"), &b).unwrap();
    let o = ogm(
        d,
        &[
            "interpolate",
            "a.ogm.json",
            "b.ogm.json",
            "--frames",
            "3",
            "-o",
            "f-%d.png",
            "--mesh-out",
            "m-%02d.ogm.json",
            "--apng",
            "anim.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files_in(d),
        [
            "a.ogm.json",
            "anim.png",
            "b.ogm.json",
            "f-0.png",
            "f-1.png",
            "f-2.png",
            "m-00.ogm.json",
            "m-01.ogm.json",
            "m-02.ogm.json"
        ]
    );
    let m = |k: usize| ogm_io::read_json(d.join(format!("m-0{k}.ogm.json"))).unwrap();
    assert_eq!(m(0), a);
    assert_eq!(m(2), b);
    let mid = m(1);
    let (p, q, r) = (
        a.meshes[0].points()[5],
        b.meshes[0].points()[5],
        mid.meshes[0].points()[5],
    );
    assert!((r.pos - (p.pos + q.pos) / 2.0).length() < 1e-12);
    assert!((r.color - (p.color + q.color) / 2.0).length() < 1e-12);
    // The middle frame is the middle mesh rendered; the animation has 3 frames at 12 fps.
    let f1 = ogm_raster::Image::load(d.join("f-1.png")).unwrap();
    let want = mid.render_at_scale(1.0).unwrap();
    assert_eq!(f1.to_u8(), want.to_u8());
    let anim = std::fs::read(d.join("anim.png")).unwrap();
    let at = anim.windows(4).position(|w| w == b"acTL").expect("an APNG");
    assert_eq!(anim[at + 4..at + 8], 3u32.to_be_bytes(), "frames");
    assert_eq!(anim.windows(4).filter(|w| w == b"fcTL").count(), 3);
    // Keys of different topologies: one line, status 2, nothing written.
    let fold = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/meshes/fold.ogm.json"
    );
    let o = ogm(
        d,
        &[
            "interpolate",
            "a.ogm.json",
            fold,
            "--frames",
            "4",
            "-o",
            "g-%d.png",
        ],
    );
    assert_clean_failure(&o);
    assert!(
        stderr(&o).contains(
            "cannot be interpolated: mesh 1 is 4x3 patches in the first, 1x1 in the second"
        ),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("g-0.png").exists());
}

#[test]
fn the_report_is_one_self_contained_page() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(CREMA, d.join("in.png")).unwrap();
    let o = ogm(
        d,
        &["vectorize", "in.png", "--grid", "4x2", "--report", "r.html"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8(o.stdout).unwrap();
    let html = std::fs::read_to_string(d.join("r.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.ends_with("</html>\n"));
    // Input, reconstruction (each twice: with and without the mesh) and the heat map.
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 5);
    assert!(!html.contains("<script") && !html.contains("src=\"http"));
    for part in [
        "Energy per LM iteration",
        "class=\"edges\"",
        "Settings to reproduce",
        "--report r.html",
        "eroded 2 px",
    ] {
        assert!(html.contains(part), "{part}");
    }
    let psnr = summary
        .split("PSNR ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap();
    assert!(html.contains(&format!("PSNR {psnr} dB")), "{summary}");
}

/// The control points the summary line gives: `(N points)`.
fn summary_points(out: &str) -> usize {
    let at = out.find(" points)").expect("a point count");
    let from = out[..at].rfind('(').expect("an opening parenthesis") + 1;
    out[from..at].parse().expect("a number")
}

#[test]
fn max_bytes_keeps_the_ogm_file_within_it_and_says_how() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(CREMA, d.join("crema.png")).unwrap();
    // The default artwork's .ogm is about 1 KB: a budget of 2500 bytes draws it better,
    // one of 700 smaller; the mesh file is then crema.ogm.
    let mut psnr = Vec::new();
    for limit in [700, 2500] {
        let o = ogm(
            d,
            &["vectorize", "crema.png", "--max-bytes", &limit.to_string()],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let bytes = std::fs::read(d.join("crema.ogm")).unwrap();
        assert!(bytes.len() <= limit, "{limit}: {} bytes", bytes.len());
        assert!(
            bytes.len() * 10 >= limit * 8,
            "{limit}: {} bytes",
            bytes.len()
        );
        let err = stderr(&o);
        assert!(
            err.contains(&format!(
                "kept within --max-bytes {limit}: {} B",
                bytes.len()
            )),
            "{err}"
        );
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let at = out.find(" dB on").expect("a PSNR");
        let db: f64 = out[..at].rsplit(' ').next().unwrap().parse().unwrap();
        psnr.push(db);
    }
    assert!(psnr[1] > psnr[0] + 1.0, "{psnr:?}");
}

#[test]
fn a_photo_cut_into_regions_keeps_to_max_points_and_says_how_far_a_target_got() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(CREMA, d.join("crema.png")).unwrap();
    let o = ogm(d, &["vectorize", "crema.png", "--max-points", "60"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(summary_points(&out) <= 60, "{out}");
    assert!(stderr(&o).contains("for a budget of 60"), "{}", stderr(&o));
    // A target out of reach within the budget: the budget holds, the run succeeds, and it
    // says how far it got.
    let args = [
        "vectorize",
        "crema.png",
        "--target-psnr",
        "99",
        "--max-points",
        "120",
    ];
    let o = ogm(d, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(summary_points(&out) <= 120, "{out}");
    let err = stderr(&o);
    assert!(
        err.contains("target 99.00 dB not reached") && err.contains("stopped: point budget"),
        "{err}"
    );
}

#[test]
fn an_ordinary_masked_photo_has_no_warning_and_minor_ones_come_with_verbose() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let guides = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/guides/");
    for f in ["apple.png", "apple_mask.png"] {
        std::fs::copy(format!("{guides}{f}"), d.join(f)).unwrap();
    }
    // Its sides miss the 0.5 px tolerance by up to 0.4 px and its Coons patch folds over
    // 0.03 % of its parameters: nothing to act on, so said only with -v.
    let o = ogm(d, &["vectorize", "apple.png", "--mask", "apple_mask.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning:"), "{}", stderr(&o));
    let o = ogm(
        d,
        &["vectorize", "apple.png", "--mask", "apple_mask.png", "-v"],
    );
    let err = stderr(&o);
    assert!(
        err.contains("tolerance not met") && err.contains("(a sliver along the outline)"),
        "{err}"
    );
}

#[test]
fn export_max_bytes_picks_the_finest_quality_that_fits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mesh = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/meshes/fitted-coffee-16x16.ogm.json"
    );
    // The file at each level, to know the answer.
    let sizes: Vec<usize> = (1..=6)
        .map(|q| {
            let out = d.join(format!("q{q}.ogm"));
            let q = q.to_string();
            let args = ["export", mesh, "-o", out.to_str().unwrap(), "--quality", &q];
            assert!(ogm(d, &args).status.success());
            std::fs::metadata(&out).unwrap().len() as usize
        })
        .collect();
    assert!(sizes.windows(2).all(|w| w[0] < w[1]), "{sizes:?}");
    // A limit between levels 3 and 4 takes level 3, the finest that fits.
    let limit = (sizes[2] + sizes[3]) / 2;
    let o = ogm(
        d,
        &[
            "export",
            mesh,
            "-o",
            "m.ogm",
            "--max-bytes",
            &limit.to_string(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::metadata(d.join("m.ogm")).unwrap().len() as usize,
        sizes[2]
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("at --quality 3"));
}
