//! Bad, odd and extreme input through the real `ogm` binary, table-driven: every case
//! exits with its status and a one-line message that says what is wrong, never panics,
//! leaves no file behind (no partial output, no temporary file) and keeps the outputs a
//! previous run wrote. Ordinary but awkward inputs (grey, 16-bit, palette, uniform, specks)
//! must succeed.

mod support;

use std::path::Path;
use std::process::Command;
use support::ogm;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// CRC-32 (ISO-HDLC) of PNG chunks.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

fn png(w: usize, h: usize, channels: usize, f: impl Fn(usize, usize, usize) -> u8) -> Vec<u8> {
    let mut data = Vec::with_capacity(w * h * channels);
    for y in 0..h {
        for x in 0..w {
            for c in 0..channels {
                data.push(f(x, y, c));
            }
        }
    }
    ogm_raster::encode_png_u8(w, h, channels, &data).unwrap()
}

/// A PNG whose header claims `w × h` pixels (and whose data is a 1×1 image's).
fn forged_png(w: u32, h: u32) -> Vec<u8> {
    let mut bytes = png(1, 1, 3, |_, _, _| 0);
    // Signature (8), IHDR length (4), "IHDR" (4), width, height at 16..24, CRC at 29..33.
    bytes[16..20].copy_from_slice(&w.to_be_bytes());
    bytes[20..24].copy_from_slice(&h.to_be_bytes());
    let crc = crc32(&bytes[12..29]);
    bytes[29..33].copy_from_slice(&crc.to_be_bytes());
    bytes
}

fn jpeg(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        image::Rgb([(x * 3 + y) as u8, (x ^ y) as u8, (x * y) as u8])
    });
    let mut out = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut out),
        image::ImageFormat::Jpeg,
    )
    .unwrap();
    out
}

fn rect(x0: usize, x1: usize, y0: usize, y1: usize) -> impl Fn(usize, usize, usize) -> u8 {
    move |x, y, _| {
        if (x0..x1).contains(&x) && (y0..y1).contains(&y) {
            255
        } else {
            0
        }
    }
}

/// The files every case starts from, in a fresh directory.
fn set_up(dir: &Path) {
    let w = |name: &str, bytes: &[u8]| std::fs::write(dir.join(name), bytes).unwrap();
    let ramp = png(60, 40, 3, |x, y, c| (x * 4 + y * 2 + c * 30) as u8);
    w("img.png", &ramp);
    w("truncated.png", &ramp[..ramp.len() / 2]);
    w("tiny.png", &png(1, 1, 3, |_, _, _| 9));
    w("strip.png", &png(1, 50, 3, |_, y, _| y as u8));
    w("three.png", &png(3, 3, 3, |x, _, _| x as u8 * 80));
    w("huge.png", &forged_png(100_000, 100_000));
    w("zero.png", &forged_png(0, 40));
    w("text.png", b"not a png at all");
    w("empty.png", b"");
    let j = jpeg(160, 120);
    w("photo.jpg", &j);
    w("truncated.jpg", &j[..j.len() * 2 / 3]);
    w("mask.png", &png(60, 40, 1, rect(10, 50, 5, 35)));
    w("small_mask.png", &png(30, 20, 1, rect(5, 25, 5, 15)));
    w("empty_mask.png", &png(60, 40, 1, |_, _, _| 0));
    w("speck_mask.png", &png(60, 40, 1, rect(3, 5, 3, 5)));
    w("thin_mask.png", &png(60, 40, 1, rect(2, 58, 20, 21)));
    // Noise: 280 one-pixel specks 3 px apart; a photo's gradient as labels: a label a pixel.
    let every_third = |x: usize, y: usize, _| if x % 3 == 0 && y % 3 == 0 { 255 } else { 0 };
    w("noise_mask.png", &png(60, 40, 1, every_third));
    w(
        "pixel_labels.png",
        &png(60, 40, 3, |x, y, c| [4 * x as u8, 6 * y as u8, 9][c]),
    );
    w("zero_labels.png", &png(60, 40, 1, |_, _, _| 0));
    w("small_labels.png", &png(30, 20, 1, rect(5, 25, 5, 15)));
    w("not_xml.svg", b"<svg><circle");
    w(
        "bad_class.svg",
        br#"<svg xmlns="http://www.w3.org/2000/svg"><circle id="c7" class="corners" cx="1" cy="2" r="1"/></svg>"#,
    );
    w(
        "bad_number.svg",
        br#"<svg xmlns="http://www.w3.org/2000/svg"><circle class="corner" cx="zero" cy="2" r="1"/></svg>"#,
    );
    w("bad.guides.json", br#"{"clicks": 5}"#);
    w("syntax.guides.json", br#"{"corners": [[1, 2],"#);
    w(
        "boundary.guides.json",
        br#"{"boundary": [[10, 5], [50, 5], [50, 35], [10, 35]]}"#,
    );
    w(
        "huge_boundary.guides.json",
        br#"{"boundary": [[-100, -100], [1000, -100], [1000, 1000], [-100, 1000]]}"#,
    );
    w(
        "three_corners.guides.json",
        br#"{"corners": [[1, 2], [3, 4], [5, 6]]}"#,
    );
    let mesh = std::fs::read(format!("{ROOT}/fixtures/meshes/curved-4x3.ogm.json")).unwrap();
    w("mesh.ogm.json", &mesh);
    let fold = std::fs::read(format!("{ROOT}/fixtures/meshes/fold.ogm.json")).unwrap();
    w("fold.ogm.json", &fold);
    w("version.ogm.json", br#"{"format":"ogm","version":7}"#);
    w("format.ogm.json", br#"{"format":"png","version":1}"#);
    w("garbage.ogm.json", b"{\"format\":\"ogm\", 12");
    w("array.ogm.json", b"[1, 2, 3]");
    let text = String::from_utf8(mesh).unwrap();
    w(
        "overflow.ogm.json",
        text.replacen("\"pos\":[1.6,1.6]", "\"pos\":[1e999,1.6]", 1)
            .as_bytes(),
    );
    w(
        "far.ogm.json",
        text.replacen("\"pos\":[1.6,1.6]", "\"pos\":[1e300,1.6]", 1)
            .as_bytes(),
    );
    w(
        "big_canvas.ogm.json",
        text.replacen("\"width\":40", "\"width\":4000000000", 1)
            .as_bytes(),
    );
    w(
        "cycle.svg",
        br##"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="10" height="10">
<defs><meshgradient id="a" gradientUnits="userSpaceOnUse" xlink:href="#b"/>
<meshgradient id="b" gradientUnits="userSpaceOnUse" xlink:href="#a"/></defs>
<rect width="10" height="10" fill="url(#a)"/></svg>"##,
    );
    w(
        "not_mesh.svg",
        b"<svg xmlns=\"http://www.w3.org/2000/svg\"><rect/></svg>",
    );
    // Binary meshes: a good one, and broken ones.
    let art = ogm_io::from_json_str(&text).unwrap();
    let good = ogm_io::to_ogm(&art, &ogm_io::Quantization::DEFAULT).unwrap();
    w("mesh.ogm", &good);
    w("cut.ogm", &good[..good.len() - 5]);
    w("short.ogm", &good[..20]);
    let mut v3 = good.clone();
    v3[4] = 3;
    w("v3.ogm", &v3);
    w("json_inside.ogm", text.as_bytes());
    let mut flipped = good.clone();
    let last = flipped.len() - 3;
    flipped[last] ^= 0x5A;
    w("flipped.ogm", &flipped);
    w("empty.ogm", b"");
    // What an earlier run wrote: must survive every failure.
    w("keep.ogm.json", b"KEEP");
    w("keep.png", b"KEEP");
    std::fs::create_dir(dir.join("adir")).unwrap();
}

/// Every file name in `dir` with its bytes, sorted.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let bytes = if e.path().is_file() {
                std::fs::read(e.path()).unwrap()
            } else {
                Vec::new()
            };
            (e.file_name().to_string_lossy().into_owned(), bytes)
        })
        .collect();
    v.sort();
    v
}

/// `(arguments, expected text in the one-line message)`; every case exits with status 2
/// (bad input or usage; a failure during the work is 1, tested in `cli.rs`).
/// `K` stands for the outputs of an earlier run that must be kept.
const CASES: &[(&[&str], &str)] = &[
    // Images that cannot be read.
    (
        &["vectorize", "missing.png", "-o", "keep.ogm.json"],
        "missing.png",
    ),
    (
        &["vectorize", "text.png", "-o", "keep.ogm.json"],
        "cannot read image",
    ),
    (
        &["vectorize", "empty.png", "-o", "keep.ogm.json"],
        "cannot read image",
    ),
    (
        &["vectorize", "truncated.png", "-o", "keep.ogm.json"],
        "truncated.png",
    ),
    (
        &["vectorize", "truncated.jpg", "-o", "keep.ogm.json"],
        "JPEG is truncated",
    ),
    (
        &["vectorize", "huge.png", "-o", "keep.ogm.json"],
        "100000x100000 (10000.0 megapixels)",
    ),
    (
        &["vectorize", "zero.png", "-o", "keep.ogm.json"],
        "zero.png",
    ),
    (
        &["vectorize", "img.png", "--max-pixels", "2000"],
        "more than the limit of 2000 pixels",
    ),
    (&["vectorize", "adir", "-o", "keep.ogm.json"], "adir"),
    // Images too small for the grid.
    (
        &[
            "vectorize",
            "tiny.png",
            "-o",
            "keep.ogm.json",
            "--png",
            "keep.png",
        ],
        "1x1 px: a patch needs at least 2 px",
    ),
    (
        &["vectorize", "strip.png", "-o", "keep.ogm.json"],
        "1x50 px: a patch needs at least 2 px",
    ),
    (
        &["vectorize", "three.png", "--grid", "1000x1000"],
        "fit's limit",
    ),
    (
        &["vectorize", "img.png", "--frame", "--grid", "40x10"],
        "60x40 px, too small for 40x10 patches",
    ),
    // Malformed grids and numbers.
    (
        &["vectorize", "img.png", "--grid", "0x3"],
        "positive W and H",
    ),
    (
        &["vectorize", "img.png", "--grid", "ten"],
        "not of the form WxH",
    ),
    (
        &["vectorize", "img.png", "--grid", "10"],
        "not of the form WxH",
    ),
    (
        &["vectorize", "img.png", "--grid", "-3x3"],
        "'-3x3' is not of the form WxH",
    ),
    (
        &["vectorize", "img.png", "--grid", "99999999999999999999x2"],
        "positive W and H",
    ),
    (
        &["vectorize", "img.png", "--grid", "1001x2"],
        "--grid cols 1001: must be 1 to 1000",
    ),
    (
        &["vectorize", "img.png", "--grid", "300x200"],
        "fit's limit of 10201",
    ),
    (
        &["vectorize", "img.png", "--work-pixels", "100"],
        "--work-pixels 100: must be at least 4096 (64 x 64)",
    ),
    (
        &["vectorize", "img.png", "--lambda", "-1"],
        "--lambda -1: must be a finite number >= 0",
    ),
    (&["vectorize", "img.png", "--lambda", "nan"], "--lambda NaN"),
    (&["vectorize", "img.png", "--lambda", "inf"], "--lambda inf"),
    (&["vectorize", "img.png", "--beta", "-5"], "--beta -5"),
    (
        &["vectorize", "img.png", "--outline", "-1"],
        "--outline -1: must be a finite number >= 0",
    ),
    (
        &["vectorize", "img.png", "--iterations", "-1"],
        "--iterations",
    ),
    (
        &["vectorize", "img.png", "--iterations", "1001"],
        "--iterations 1001: must be 0 to 1000",
    ),
    (
        &["vectorize", "img.png", "--levels", "0"],
        "--levels 0: must be 1 to 8",
    ),
    (&["vectorize", "img.png", "--levels", "9"], "--levels 9"),
    (
        &["vectorize", "img.png", "--tolerance", "0"],
        "--tolerance 0",
    ),
    (
        &["vectorize", "img.png", "--tolerance", "nan"],
        "--tolerance NaN",
    ),
    (
        &["vectorize", "img.png", "--corners", "1,2,3"],
        "has 3 numbers, need 8",
    ),
    (
        &["vectorize", "img.png", "--corners", "a,b,c,d,e,f,g,h"],
        "not a list of numbers",
    ),
    (
        &["vectorize", "img.png", "--max-pixels", "lots"],
        "--max-pixels",
    ),
    (&["vectorize", "img.png", "--frobnicate"], "--frobnicate"),
    // Masks and label images.
    (
        &["vectorize", "img.png", "--mask", "missing_mask.png"],
        "missing_mask.png",
    ),
    (&["vectorize", "img.png", "--mask", "text.png"], "text.png"),
    (
        &["vectorize", "img.png", "--mask", "small_mask.png"],
        "mask is 30x20 pixels but the image is 60x40",
    ),
    (
        &["vectorize", "img.png", "--mask", "empty_mask.png"],
        "empty_mask.png: the mask is empty",
    ),
    (
        &["vectorize", "img.png", "--mask", "speck_mask.png"],
        "the object has 4 px, fewer than the minimum of 16",
    ),
    (
        &[
            "vectorize",
            "img.png",
            "--mask",
            "speck_mask.png",
            "--grid",
            "10x10",
        ],
        "fewer than the 400 px a 10x10 grid",
    ),
    (
        &[
            "vectorize",
            "img.png",
            "--mask",
            "thin_mask.png",
            "--grid",
            "2x2",
        ],
        "too thin",
    ),
    (
        &["vectorize", "img.png", "--mask", "noise_mask.png"],
        "the object is 280 separate specks of at most 1 px (280 px in all), each fewer than \
         the minimum of 16 px",
    ),
    (
        &["vectorize", "img.png", "--labels", "pixel_labels.png"],
        "the 2400 objects are 2400 separate specks of at most 1 px (2400 px in all)",
    ),
    (
        &["vectorize", "img.png", "--max-bytes", "900", "-o", "m.ogm.json"],
        "--max-bytes 900 keeps the .ogm file within 900 bytes; name -o X.ogm",
    ),
    (&["vectorize", "img.png", "--max-bytes", "0"], "--max-bytes 0: must be at least 1"),
    (
        &["vectorize", "img.png", "--frame", "--max-bytes", "50"],
        "--max-bytes 50: the smallest artwork made is a",
    ),
    (
        &["vectorize", "img.png", "--labels", "zero_labels.png"],
        "no non-zero label",
    ),
    (
        &["vectorize", "img.png", "--labels", "small_labels.png"],
        "the label image is 30x20, the image 60x40",
    ),
    (
        &[
            "vectorize",
            "img.png",
            "--mask",
            "mask.png",
            "--corners",
            "30,20,30,20,30,20,30,20",
        ],
        "not four distinct points in order around the boundary; give four corners spread",
    ),
    (
        &["vectorize", "img.png", "--labels", "photo.jpg"],
        "photo.jpg: a JPEG label image: its compression adds colours",
    ),
    (
        &[
            "vectorize",
            "img.png",
            "--labels",
            "mask.png",
            "--mask",
            "mask.png",
        ],
        "cannot be used with",
    ),
    (
        &["vectorize", "img.png", "--frame", "--refit-background"],
        "cannot be used with",
    ),
    // Outputs.
    (
        &["vectorize", "img.png", "-o", "nodir/out.ogm.json"],
        "the directory nodir does not exist",
    ),
    (
        &["vectorize", "img.png", "--png", "nodir/out.png"],
        "the directory nodir does not exist",
    ),
    (
        &[
            "vectorize",
            "img.png",
            "-o",
            "keep.ogm.json",
            "--png",
            "keep.png",
            "--svg",
            "nodir/o.svg",
        ],
        "nodir",
    ),
    (
        &["vectorize", "img.png", "-o", "img.png"],
        "refusing to overwrite the input img.png",
    ),
    (
        &[
            "vectorize",
            "img.png",
            "--mask",
            "mask.png",
            "--png",
            "mask.png",
        ],
        "refusing to overwrite the input mask.png",
    ),
    (
        &[
            "vectorize",
            "img.png",
            "-o",
            "keep.png",
            "--png",
            "keep.png",
        ],
        "two outputs would be the same file",
    ),
    (
        // The same file spelled two ways (the second does not exist yet either).
        &[
            "vectorize",
            "img.png",
            "-o",
            "./dup.ogm.json",
            "--report",
            "adir/../dup.ogm.json",
        ],
        "two outputs would be the same file",
    ),
    (
        &["vectorize", "img.png", "-o", "adir"],
        "adir: is a directory",
    ),
    // Guides.
    (
        &["vectorize", "img.png", "--guides", "missing.svg"],
        "missing.svg",
    ),
    (
        &["vectorize", "img.png", "--guides", "not_xml.svg"],
        "not_xml.svg",
    ),
    (
        &["vectorize", "img.png", "--guides", "bad_class.svg"],
        "class \"corners\" is none of corner",
    ),
    (
        &["vectorize", "img.png", "--guides", "bad_number.svg"],
        "cx",
    ),
    (
        &["vectorize", "img.png", "--guides", "bad.guides.json"],
        "clicks",
    ),
    (
        &["vectorize", "img.png", "--guides", "syntax.guides.json"],
        "syntax.guides.json",
    ),
    (
        &[
            "vectorize",
            "img.png",
            "--guides",
            "three_corners.guides.json",
        ],
        "corners",
    ),
    (
        &[
            "vectorize",
            "img.png",
            "--guides",
            "boundary.guides.json",
            "--mask",
            "mask.png",
        ],
        "either masks or a guide boundary",
    ),
    (
        &["vectorize", "img.png", "--guides", "huge_boundary.guides.json"],
        "is outside the",
    ),
    (
        &["vectorize", "img.png", "--corners", "1,1,50,1,50,30,1,30"],
        "corners need an object",
    ),
    // Rendering.
    (
        &["render", "mesh.ogm.json", "-o", "poster.jpg"],
        "poster.jpg: ogm render writes PNG; name the file .png",
    ),
    (
        &["render", "img.png", "-o", "keep.png"],
        "error: img.png: a PNG image, not a mesh file",
    ),
    (
        &["vectorize", "img.png", "-o", "out.pdf"],
        "out.pdf: -o names the mesh file, .ogm.json (any .json) or .ogm",
    ),
    (
        &["vectorize", "img.png", "--svg", "out.pdf"],
        "out.pdf: --svg writes SVG; name the file .svg",
    ),
    (
        &["render", "missing.ogm.json", "-o", "keep.png"],
        // The file named once (it was "missing.ogm.json: missing.ogm.json: No such …").
        "error: missing.ogm.json: No such file",
    ),
    (
        &["render", "garbage.ogm.json", "-o", "keep.png"],
        "garbage.ogm.json",
    ),
    (
        &["render", "array.ogm.json", "-o", "keep.png"],
        "array.ogm.json",
    ),
    (
        &["render", "version.ogm.json", "-o", "keep.png"],
        "version 7 is not supported",
    ),
    (
        &["render", "format.ogm.json", "-o", "keep.png"],
        "expected \"ogm\"",
    ),
    (
        &["render", "overflow.ogm.json", "-o", "keep.png"],
        "overflow.ogm.json",
    ),
    (
        &["render", "big_canvas.ogm.json", "-o", "keep.png"],
        "width",
    ),
    (
        &[
            "render",
            "mesh.ogm.json",
            "-o",
            "keep.png",
            "--size",
            "0x10",
        ],
        "positive W and H",
    ),
    (
        &[
            "render",
            "mesh.ogm.json",
            "-o",
            "keep.png",
            "--size",
            "40000x40000",
        ],
        "40000x40000",
    ),
    (
        &["render", "mesh.ogm.json", "-o", "keep.png", "--scale", "-1"],
        "--scale -1 must be a positive number",
    ),
    (
        &[
            "render",
            "mesh.ogm.json",
            "-o",
            "keep.png",
            "--scale",
            "1e10",
        ],
        "pixels",
    ),
    (
        &["render", "mesh.ogm.json", "-o", "nodir/r.png"],
        "the directory nodir does not exist",
    ),
    (
        &["render", "mesh.ogm.json", "-o", "mesh.ogm.json"],
        "refusing to overwrite the input",
    ),
    // Exporting.
    (
        &["export", "far.ogm.json", "-o", "out.eps"],
        "meshes[0].points[0].pos: 1e300 is not a finite coordinate",
    ),
    (
        &["export", "far.ogm.json", "-o", "out.pdf"],
        "is not a finite coordinate",
    ),
    (
        &["export", "far.ogm.json", "-o", "out.svg"],
        "is not a finite coordinate",
    ),
    (
        &["render", "far.ogm.json", "-o", "out.png"],
        "far.ogm.json: meshes[0].points[0].pos: 1e300 is not a finite coordinate",
    ),
    (
        &["export", "mesh.ogm.json", "-o", "out.bmp"],
        "unknown output format",
    ),
    (
        &["export", "mesh.ogm.json", "-o", "out.svg", "--max-bytes", "900"],
        "--max-bytes 900 limits a .ogm output; out.svg is not one",
    ),
    (
        &["export", "mesh.ogm.json", "-o", "out.ogm", "--max-bytes", "20"],
        "even at --quality 1; fewer points are needed",
    ),
    (
        &["export", "missing.ogm.json", "-o", "out.pdf"],
        // The file named once (it was "missing.ogm.json: missing.ogm.json: No such …").
        "error: missing.ogm.json: No such file",
    ),
    (
        &["export", "not_xml.svg", "-o", "out.ogm.json"],
        "not_xml.svg",
    ),
    (
        &["export", "not_mesh.svg", "-o", "out.ogm.json"],
        "not_mesh.svg",
    ),
    (
        &["export", "mesh.ogm.json", "-o", "mesh.ogm.json"],
        "refusing to overwrite the input",
    ),
    (
        &[
            "export",
            "mesh.ogm.json",
            "-o",
            "out.pdf",
            "--tolerance",
            "-2",
        ],
        "--tolerance -2",
    ),
    (
        &["export", "mesh.ogm.json", "-o", "nodir/out.pdf"],
        "the directory nodir does not exist",
    ),
    (
        &["export", "cycle.svg", "-o", "out.ogm.json"],
        "meshgradient#a: its href chain #a → #b → #a is a cycle",
    ),
    // Binary meshes.
    (
        &["render", "cut.ogm", "-o", "keep.png"],
        "truncated or extended",
    ),
    (
        &["render", "short.ogm", "-o", "keep.png"],
        "the header alone is 34",
    ),
    (
        &["render", "v3.ogm", "-o", "keep.png"],
        "version 3 is not supported",
    ),
    (
        &["render", "json_inside.ogm", "-o", "keep.png"],
        "not an .ogm file",
    ),
    (
        &["export", "flipped.ogm", "-o", "out.ogm.json"],
        "flipped.ogm: payload",
    ),
    (&["export", "empty.ogm", "-o", "out.ogm.json"], "empty file"),
    (&["info", "cut.ogm"], "truncated or extended"),
    (
        &["export", "mesh.ogm", "-o", "out.ogm", "--quality", "13"],
        "invalid value '13' for '--quality <QUALITY>'",
    ),
    (
        &["vectorize", "img.png", "-o", "out.ogm", "--quality", "0"],
        "invalid value '0' for '--quality <QUALITY>'",
    ),
    // Batches, threads.
    (
        &["vectorize", "img.png", "photo.jpg", "-o", "keep.ogm.json"],
        "-o names one image's file; a batch of 2 images",
    ),
    (
        &["vectorize", "img.png", "photo.jpg", "--mask", "mask.png"],
        "--mask names one image's file",
    ),
    (
        &["vectorize", "img.png", "--out-dir", "nodir"],
        "--out-dir nodir: the directory does not exist",
    ),
    (
        &["vectorize", "img.png", "--out-dir", "img.png"],
        "--out-dir img.png: not a directory",
    ),
    (
        &["vectorize", "img.png", "--threads", "0"],
        "--threads 0: must be at least 1",
    ),
    (
        &["vectorize", "img.png", "--threads", "100000"],
        "--threads 100000: at most 1024",
    ),
    (
        &["vectorize", "img.png", "--quiet", "--verbose"],
        "cannot be used with",
    ),
    (
        // The missing argument is named on the same line.
        &["render", "mesh.ogm"],
        "the following required arguments were not provided: --output <OUTPUT>",
    ),
    (
        &["vectorize", "img.png", "--report", "nodir/r.html"],
        "the directory nodir does not exist",
    ),
    // Interpolation.
    (
        &["interpolate", "mesh.ogm.json", "fold.ogm.json", "--frames", "3", "-o", "f%d.png"],
        "mesh.ogm.json and fold.ogm.json cannot be interpolated: mesh 1 is 4x3 patches in the first, 1x1 in the second",
    ),
    (
        &["interpolate", "mesh.ogm.json", "mesh.ogm.json", "--frames", "1", "-o", "f%d.png"],
        "--frames 1: must be 2 to 10000",
    ),
    (
        &["interpolate", "mesh.ogm.json", "mesh.ogm.json", "--frames", "3", "-o", "f.png"],
        "-o f.png: the name needs a frame number",
    ),
    (
        &["interpolate", "mesh.ogm.json", "mesh.ogm.json", "--frames", "3"],
        "nothing to write",
    ),
    (
        &["interpolate", "mesh.ogm.json", "mesh.ogm.json", "--frames", "3", "--mesh-out", "m%d.png"],
        "must end in .ogm or .ogm.json",
    ),
    (
        &["interpolate", "mesh.ogm.json", "garbage.ogm.json", "--frames", "3", "-o", "f%d.png"],
        "garbage.ogm.json",
    ),
    (
        &["interpolate", "mesh.ogm.json", "mesh.ogm.json", "--frames", "3", "--apng", "a.png", "--fps", "0"],
        "--fps 0: must be 1 to 1000",
    ),
    (
        &["interpolate", "mesh.ogm.json", "mesh.ogm.json", "--frames", "3", "--apng", "mesh.ogm.json"],
        "refusing to overwrite the input",
    ),
    // The command line itself.
    (&["frobnicate"], "frobnicate"),
];

#[test]
fn bad_input_fails_with_a_clear_line_and_leaves_files_as_they_were() {
    assert!(CASES.len() >= 50, "{} cases", CASES.len());
    let mut failures = Vec::new();
    for (args, want) in CASES {
        let dir = tempfile::tempdir().unwrap();
        set_up(dir.path());
        let before = snapshot(dir.path());
        let o = ogm(dir.path(), args);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        let problem = if o.status.code() != Some(2) {
            Some(format!("exit {:?}", o.status.code()))
        } else if err.contains("panicked") {
            Some("panicked".into())
        } else if err.lines().count() != 1 || !err.starts_with("error: ") {
            Some("not one line starting 'error: '".into())
        } else if !err.contains(want) {
            Some(format!("message lacks {want:?}"))
        } else if snapshot(dir.path()) != before {
            Some("files changed".into())
        } else {
            None
        };
        if let Some(p) = problem {
            failures.push(format!("{args:?}: {p}: {}", err.trim_end()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn ordinary_but_awkward_images_vectorize() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let w = |name: &str, bytes: &[u8]| std::fs::write(d.join(name), bytes).unwrap();
    let shade = |x: usize, y: usize| (40 + x * 2 + y) as u8;
    w("grey.png", &png(80, 60, 1, |x, y, _| shade(x, y)));
    image::GrayAlphaImage::from_fn(80, 60, |x, y| {
        image::LumaA([shade(x as usize, y as usize), 255])
    })
    .save(d.join("grey_alpha.png"))
    .unwrap();
    w("black.png", &png(80, 60, 3, |_, _, _| 0));
    w("white.png", &png(80, 60, 3, |_, _, _| 255));
    w(
        "cutout.png",
        &png(80, 60, 4, |x, y, c| match c {
            3 if (10..70).contains(&x) && (8..52).contains(&y) => 255,
            3 => 0,
            _ => shade(x, y),
        }),
    );
    // A mask drawn the wrong way round: black object on white.
    w(
        "inverted_mask.png",
        &png(80, 60, 1, |x, y, _| {
            if (20..60).contains(&x) && (15..45).contains(&y) {
                0
            } else {
                255
            }
        }),
    );
    // The cut-out with an opaque speck in a corner: its warning names the alpha channel
    // (it said "mask 1", a mask nobody gave).
    w(
        "cutout_speck.png",
        &png(80, 60, 4, |x, y, c| match c {
            3 if (10..70).contains(&x) && (8..52).contains(&y) => 255,
            3 if x < 2 && y < 2 => 255,
            3 => 0,
            _ => shade(x, y),
        }),
    );
    // A screenshot with rounded corners: 3 px of each corner transparent. Specks, not a
    // cut-out: the photo is cut into regions over a background mesh.
    let corner = |x: usize, y: usize| {
        let (cx, cy) = (x.min(79 - x), y.min(59 - y));
        cx + cy < 2
    };
    w(
        "rounded.png",
        &png(80, 60, 4, |x, y, c| match c {
            3 if corner(x, y) => 0,
            3 => 255,
            _ => shade(x, y),
        }),
    );
    let mut sixteen = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(80, 60);
    for (x, y, p) in sixteen.enumerate_pixels_mut() {
        p.0 = [u16::from(shade(x as usize, y as usize)) * 257];
    }
    sixteen.save(d.join("grey16.png")).unwrap();
    let rgb = image::RgbImage::from_fn(80, 60, |x, y| {
        image::Rgb([shade(x as usize, y as usize), 90, 30])
    });
    image::DynamicImage::ImageRgb8(rgb.clone())
        .to_luma8()
        .save(d.join("grey.jpg"))
        .unwrap();
    rgb.save(d.join("photo.jpg")).unwrap();
    // Formats other than PNG and JPEG.
    for name in ["photo.webp", "photo.tif", "photo.bmp", "photo.gif"] {
        rgb.save(d.join(name)).unwrap();
    }
    // A dark object's cut-out as the mask (its shape in the alpha channel, its pixels
    // black), and a mask painted in pure red: both are the rectangle.
    image::RgbaImage::from_fn(80, 60, |x, y| {
        let inside = (20..60).contains(&x) && (10..50).contains(&y);
        image::Rgba([0, 0, 0, if inside { 255 } else { 0 }])
    })
    .save(d.join("dark_cutout_mask.png"))
    .unwrap();
    image::RgbImage::from_fn(80, 60, |x, y| {
        let inside = (20..60).contains(&x) && (10..50).contains(&y);
        image::Rgb([if inside { 255 } else { 0 }, 0, 0])
    })
    .save(d.join("red_mask.png"))
    .unwrap();
    // An object too small for the default 10x10 grid (a 12x12 square): a grid it carries.
    w(
        "small_square_mask.png",
        &png(80, 60, 1, |x, y, _| {
            if (30..42).contains(&x) && (20..32).contains(&y) {
                255
            } else {
                0
            }
        }),
    );
    // A mask with a speck, and a label image with a stray pixel: dropped with a warning.
    w(
        "speck_mask.png",
        &png(80, 60, 1, |x, y, _| {
            if (20..60).contains(&x) && (10..50).contains(&y)
                || (x, y) == (2, 2)
                || (x, y) == (3, 2)
            {
                255
            } else {
                0
            }
        }),
    );
    // Two objects and a speck: the speck's warning names its label, no object.
    w(
        "labels2.png",
        &png(80, 60, 1, |x, y, _| {
            if (5..35).contains(&x) && (10..50).contains(&y) {
                5
            } else if (45..75).contains(&x) && (10..50).contains(&y) {
                7
            } else if (38..41).contains(&x) && (2..5).contains(&y) {
                3
            } else {
                0
            }
        }),
    );
    w(
        "labels.png",
        &png(80, 60, 1, |x, y, _| {
            if (20..60).contains(&x) && (10..50).contains(&y) {
                5
            } else if (69..72).contains(&x) && (2..5).contains(&y) {
                // A flat 3x3 speck (a lone pixel of another label is a blended edge's, given
                // to the label around it).
                3
            } else {
                0
            }
        }),
    );
    let runs: &[(&[&str], &str)] = &[
        (&["vectorize", "grey.png", "--grid", "4x4"], ""),
        (&["vectorize", "grey_alpha.png", "--grid", "4x4"], ""),
        (&["vectorize", "grey16.png", "--grid", "4x4"], ""),
        (&["vectorize", "grey.jpg", "--grid", "4x4"], ""),
        (&["vectorize", "photo.jpg", "--grid", "4x4"], ""),
        (&["vectorize", "black.png"], ""),
        (&["vectorize", "white.png", "--grid", "4x4"], ""),
        (
            &["vectorize", "cutout.png", "--grid", "4x4"],
            "on 2640 pixels",
        ),
        (
            &[
                "vectorize",
                "grey.png",
                "--mask",
                "inverted_mask.png",
                "--grid",
                "4x4",
            ],
            "inverted_mask.png: the object is all but a hole (it covers 75 % of the image",
        ),
        (
            &["vectorize", "cutout_speck.png", "--grid", "4x4"],
            "warning: the alpha channel: dropped 1 part(s)",
        ),
        (
            &["vectorize", "rounded.png", "--grid", "4x4"],
            "background mesh",
        ),
        (&["vectorize", "photo.webp", "--grid", "4x4"], ""),
        (&["vectorize", "photo.tif", "--grid", "4x4"], ""),
        (&["vectorize", "photo.bmp", "--grid", "4x4"], ""),
        (&["vectorize", "photo.gif", "--grid", "4x4"], ""),
        (
            &["vectorize", "photo.jpg", "--mask", "dark_cutout_mask.png"],
            "on 1600 pixels",
        ),
        (
            &["vectorize", "photo.jpg", "--mask", "red_mask.png"],
            "on 1600 pixels",
        ),
        (
            &["vectorize", "grey.png", "--mask", "small_square_mask.png"],
            "too small for a 10x10 grid: meshed with 6x6",
        ),
        (
            &[
                "vectorize",
                "grey.png",
                "--mask",
                "speck_mask.png",
                "--grid",
                "4x4",
            ],
            "mask 1: dropped 1 part(s)",
        ),
        (
            &[
                "vectorize",
                "grey.png",
                "--labels",
                "labels.png",
                "--grid",
                "4x4",
            ],
            "label 3: dropped 1 part(s)",
        ),
        (
            &[
                "vectorize",
                "grey.png",
                "--labels",
                "labels2.png",
                "--grid",
                "4x4",
            ],
            "warning: label 3: dropped 1 part(s)",
        ),
    ];
    // Each run succeeds and says `expected` (a warning, or part of the summary).
    for (args, expected) in runs {
        let o = ogm(d, args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{args:?}: {err}");
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("PSNR"), "{args:?}: {out}");
        assert!(
            err.contains(expected) || out.contains(expected),
            "{args:?}: {err} {out}"
        );
    }
    // A photo above the work size is cut and fitted at it, and the mesh keeps its size.
    let o = ogm(
        d,
        &[
            "vectorize",
            "photo.jpg",
            "--work-pixels",
            "4096",
            "-o",
            "w.ogm.json",
        ],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && out.contains(", at 74x55)"), "{out}");
    let mesh = std::fs::read_to_string(d.join("w.ogm.json")).unwrap();
    assert!(
        mesh.contains("\"width\":80,\"height\":60"),
        "{}",
        &mesh[..80]
    );
    // Uniform images come out exact, as the background alone ("1 mesh", not "1 meshes").
    let o = ogm(d, &["vectorize", "black.png"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("E_px 0.00"), "{out}");
    assert!(
        out.contains("black: 1 mesh: 10x10 background mesh, 0 region meshes"),
        "{out}"
    );
}

#[cfg(unix)]
#[test]
fn an_interrupt_removes_temporary_files_and_keeps_the_old_output() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(
        format!("{ROOT}/fixtures/meshes/curved-4x3.ogm.json"),
        d.join("mesh.ogm.json"),
    )
    .unwrap();
    std::fs::write(d.join("big.png"), b"OLD").unwrap();
    // A render large enough to be caught while its PNG streams into a temporary file.
    let child = Command::new(env!("CARGO_BIN_EXE_ogm"))
        .current_dir(d)
        .args([
            "render",
            "mesh.ogm.json",
            "-o",
            "big.png",
            "--size",
            "12000x12000",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Bytes in temporary files (`None`: there is none).
    let temporary = || {
        std::fs::read_dir(d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .map(|e| e.metadata().map_or(0, |m| m.len()))
            .max()
    };
    let start = Instant::now();
    // Wait for the PNG to be well under way (not the output check's empty probe).
    while temporary().unwrap_or(0) < 200_000 && start.elapsed() < Duration::from_secs(300) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(
        temporary().unwrap_or(0) >= 200_000,
        "the render never started writing"
    );
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
    assert_eq!(temporary(), None, "temporary files left behind");
    assert_eq!(std::fs::read(d.join("big.png")).unwrap(), b"OLD");
}

#[test]
fn standard_output_closed_early_is_no_panic_and_the_work_is_done() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(
        format!("{ROOT}/fixtures/meshes/curved-4x3.ogm.json"),
        d.join("mesh.ogm.json"),
    )
    .unwrap();
    // `ogm info mesh | head -0`: the pipe's reader is gone before ogm says anything.
    for args in [
        &["info", "mesh.ogm.json"][..],
        &["export", "mesh.ogm.json", "-o", "mesh.svgz"],
    ] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = Command::new(env!("CARGO_BIN_EXE_ogm"))
            .current_dir(d)
            .args(args)
            .stdout(writer)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {:?} {err}", out.status);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(d.join("mesh.svgz").exists(), "the export was written");
}
