//! The binary `*.ogm` format: the quantisation loss on fitted fixture meshes stays within
//! the bound it was chosen for, `.ogm.json → .ogm → .ogm.json → .ogm` is stable, and every
//! corrupt, truncated or forged file is a one-line error, never a panic.

use std::ops::ControlFlow;
use std::path::PathBuf;

use ogm_io::{
    coarsest_within, from_ogm_bytes, mean_level_difference, to_ogm, LossBound, Quantization,
};
use ogm_mesh::pipeline::{vectorize, Objects, VectorizeOptions};
use ogm_mesh::{metrics, samples, Artwork, Guides};
use ogm_raster::{Image, Mask};

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The bound the default steps were chosen for: decoded render within a mean of 0.25
/// levels of the unquantised render on the object, PSNR on the object at most 0.1 dB lower.
#[test]
fn default_steps_keep_fitted_fixture_meshes_within_the_bound() {
    let cases = [
        (
            "fixtures/coffee.png",
            Some("fixtures/masks/coffee_mask.png"),
        ),
        ("fixtures/crops/coffee_crema.png", None),
        (
            "fixtures/guides/apple.png",
            Some("fixtures/guides/apple_mask.png"),
        ),
    ];
    for (photo, mask) in cases {
        let image = Image::load(root().join(photo)).unwrap();
        let mask = match mask {
            Some(m) => Mask::load_for(root().join(m), &image).unwrap(),
            None => Mask::filled(image.width(), image.height(), true),
        };
        let masks = [mask.clone()];
        let objects = if mask.data().iter().all(|&m| m) {
            Objects::Frame
        } else {
            Objects::Masks(&masks)
        };
        let art = vectorize(
            &image,
            objects,
            &Guides::default(),
            &VectorizeOptions::default(),
            |_| ControlFlow::Continue(()),
        )
        .unwrap()
        .artwork;
        let bytes = to_ogm(&art, &Quantization::DEFAULT).unwrap();
        let back = from_ogm_bytes(&bytes).unwrap();
        let (r0, r1) = (
            art.render_at_scale(1.0).unwrap(),
            back.render_at_scale(1.0).unwrap(),
        );
        let psnr = |r: &Image| metrics::compare(&image, r, Some(mask.data())).unwrap().psnr;
        let mean = mean_level_difference(&r0, &r1, mask.data());
        let loss = psnr(&r0) - psnr(&r1);
        assert!(mean <= 0.25, "{photo}: mean difference {mean:.3} levels");
        assert!(loss <= 0.1, "{photo}: PSNR loss {loss:.3} dB");
        // The steps chosen per file keep the same bound, measured here on their own, and
        // give no larger a file; on the smooth crop, which has room, a smaller one
        // (measured: 825 against 1005 bytes).
        let bound = LossBound {
            photo: Some((&image, 0.1)),
            object: Some(mask.data()),
            ..LossBound::default()
        };
        let chosen = coarsest_within(&art, &bound).unwrap();
        assert!(chosen.within && !chosen.exact, "{photo}");
        let r2 = from_ogm_bytes(&chosen.bytes)
            .unwrap()
            .render_at_scale(1.0)
            .unwrap();
        let mean2 = mean_level_difference(&r0, &r2, mask.data());
        let loss2 = psnr(&r0) - psnr(&r2);
        assert!(
            mean2 <= 0.25,
            "{photo}: chosen steps: mean {mean2:.3} levels"
        );
        assert!(
            loss2 <= 0.1,
            "{photo}: chosen steps: PSNR loss {loss2:.3} dB"
        );
        assert!(
            (mean2 - chosen.mean_levels).abs() < 1e-9,
            "{photo}: as measured"
        );
        assert!(chosen.bytes.len() <= bytes.len(), "{photo}");
        if photo.contains("crema") {
            let (a, b) = (chosen.bytes.len(), bytes.len());
            assert!(10 * a < 9 * b, "{photo}: {a} against {b} bytes");
        }
        // Far smaller than the JSON (about 400 bytes a point).
        let per_point = bytes.len() as f64 / art.point_count() as f64;
        assert!(per_point < 25.0, "{photo}: {per_point:.1} bytes a point");
        // A coarser level is smaller.
        let coarse = to_ogm(&art, &Quantization::at_quality(3).unwrap()).unwrap();
        assert!(coarse.len() < bytes.len(), "{photo}");
    }
}

/// Meshes with and without twists, several meshes, the fixtures.
fn artworks() -> Vec<(String, Artwork)> {
    let mut v = Vec::new();
    for entry in std::fs::read_dir(root().join("fixtures/meshes")).unwrap() {
        let p = entry.unwrap().path();
        if p.to_string_lossy().ends_with(".ogm.json") {
            v.push((p.display().to_string(), ogm_io::read_json(&p).unwrap()));
        }
    }
    let mut inserted = samples::curved(3, 2, 64.0);
    inserted.insert_u_line(1, 0.3).unwrap();
    inserted.insert_v_line(0, 0.6).unwrap();
    assert!(inserted.points().iter().any(|p| p.m_uv.length() > 1.0));
    let mut two = Artwork::single(64, 48, samples::curved(2, 2, 48.0));
    two.meshes.push(inserted.clone());
    v.push(("inserted".into(), Artwork::single(64, 64, inserted)));
    v.push(("two meshes".into(), two));
    v
}

#[test]
fn chosen_steps_are_stable_on_the_second_trip_and_never_lose_twice() {
    for (name, art) in artworks() {
        let first = coarsest_within(&art, &LossBound::default()).unwrap();
        assert!(first.within, "{name}");
        // A decoded file lies on its steps: encoded again on them, no search, same bytes.
        let json = ogm_io::to_json_string(&from_ogm_bytes(&first.bytes).unwrap());
        let again = coarsest_within(
            &ogm_io::from_json_str(&json).unwrap(),
            &LossBound::default(),
        )
        .unwrap();
        assert!(again.exact, "{name}");
        assert_eq!(again.bytes, first.bytes, "{name}");
        assert_eq!(again.quantization, first.quantization, "{name}");
    }
}

/// A uniform photo is drawn exactly (infinite PSNR): quantisation that the 8-bit render
/// cannot show must not count as an infinite loss and make the search refine every step.
#[test]
fn a_uniform_photo_drawn_exactly_keeps_the_default_steps_or_coarser() {
    let mut image = Image::new(64, 48, 3);
    for v in image.data_mut() {
        *v = 128.0 / 255.0;
    }
    let art = vectorize(
        &image,
        Objects::Frame,
        &Guides::default(),
        &VectorizeOptions::default(),
        |_| ControlFlow::Continue(()),
    )
    .unwrap()
    .artwork;
    let bound = LossBound {
        photo: Some((&image, 0.1)),
        ..LossBound::default()
    };
    let chosen = coarsest_within(&art, &bound).unwrap();
    assert!(chosen.within, "{chosen:?}");
    let e = |q: Quantization| [q.position, q.tangent, q.alpha, q.color, q.color_derivative];
    let (c, d) = (e(chosen.quantization), e(Quantization::DEFAULT));
    assert!(
        c.iter().zip(d).all(|(&c, d)| c >= d),
        "{c:?} finer than {d:?}"
    );
    let default = to_ogm(&art, &Quantization::DEFAULT).unwrap();
    assert!(chosen.bytes.len() <= default.len());
}

/// The search's trials are rendered small first (`search_pixels`); whatever they choose,
/// the file kept is within the bound at the canvas's scale, where its choice is measured
/// once, and searched again if it is not (a thumbnail of 64 pixels measures nothing
/// faithfully).
#[test]
fn a_quick_search_keeps_the_bound_at_full_scale() {
    let image = Image::load(root().join("fixtures/coffee.png")).unwrap();
    let cases = [
        (
            "fixtures/meshes/fitted-coffee-16x16.ogm.json",
            Mask::load_for(root().join("fixtures/masks/coffee_mask.png"), &image).unwrap(),
        ),
        (
            "fixtures/meshes/fitted-coffee-frame-16x16.ogm.json",
            Mask::filled(image.width(), image.height(), true),
        ),
    ];
    for (mesh, mask) in cases {
        let art = ogm_io::read_json(root().join(mesh)).unwrap();
        let r0 = art.render_at_scale(1.0).unwrap();
        let psnr = |r: &Image| metrics::compare(&image, r, Some(mask.data())).unwrap().psnr;
        let default = to_ogm(&art, &Quantization::DEFAULT).unwrap();
        let mut sizes = Vec::new();
        for search_pixels in [64, 2_000, LossBound::DEFAULT_SEARCH_PIXELS, usize::MAX] {
            let bound = LossBound {
                photo: Some((&image, 0.1)),
                object: Some(mask.data()),
                search_pixels,
                ..LossBound::default()
            };
            let chosen = coarsest_within(&art, &bound).unwrap();
            let at = format!("{mesh}, {search_pixels} px");
            assert!(chosen.within && !chosen.exact, "{at}: {chosen:?}");
            let r1 = from_ogm_bytes(&chosen.bytes)
                .unwrap()
                .render_at_scale(1.0)
                .unwrap();
            let mean = mean_level_difference(&r0, &r1, mask.data());
            let loss = psnr(&r0) - psnr(&r1);
            assert!(mean <= 0.25, "{at}: mean {mean:.3} levels");
            assert!(loss <= 0.1, "{at}: PSNR loss {loss:.3} dB");
            assert!(
                (mean - chosen.mean_levels).abs() < 1e-9,
                "{at}: as measured"
            );
            assert!(chosen.bytes.len() <= default.len(), "{at}");
            sizes.push(chosen.bytes.len());
        }
        // The quick judge saves renders, not bytes: at its default size the file is within
        // 3 % of the one the full search alone chooses (measured: the same bytes on both
        // meshes; the frame mesh 4,496 against 4,408 bytes with a 2,000-pixel quick judge).
        let (quick, alone) = (sizes[2] as f64, sizes[3] as f64);
        assert!(
            quick <= 1.03 * alone,
            "{mesh}: {quick} bytes against {alone}"
        );
    }
}

/// A canvas over `max_pixels` is measured at a reduced scale; the steps chosen there keep
/// the bound at full scale too (measured here on every pixel). An object no pixel of which
/// survives, and a canvas wider than the renderer's largest side, still give a file.
#[test]
fn a_reduced_measure_keeps_the_bound_at_full_scale() {
    let image = Image::load(root().join("fixtures/coffee.png")).unwrap();
    let mask = Mask::load_for(root().join("fixtures/masks/coffee_mask.png"), &image).unwrap();
    let art =
        ogm_io::read_json(root().join("fixtures/meshes/fitted-coffee-16x16.ogm.json")).unwrap();
    let bound = LossBound {
        photo: Some((&image, 0.1)),
        object: Some(mask.data()),
        max_pixels: 30_000,
        ..LossBound::default()
    };
    let chosen = coarsest_within(&art, &bound).unwrap();
    assert!(chosen.within && !chosen.exact, "{chosen:?}");
    let r0 = art.render_at_scale(1.0).unwrap();
    let r1 = from_ogm_bytes(&chosen.bytes)
        .unwrap()
        .render_at_scale(1.0)
        .unwrap();
    let mean = mean_level_difference(&r0, &r1, mask.data());
    let psnr = |r: &Image| metrics::compare(&image, r, Some(mask.data())).unwrap().psnr;
    assert!(mean <= 0.25, "mean {mean:.3} at full scale");
    assert!(psnr(&r0) - psnr(&r1) <= 0.1, "PSNR loss at full scale");
    let empty = vec![false; 600 * 400];
    let none = LossBound {
        object: Some(&empty),
        ..LossBound::default()
    };
    let chosen = coarsest_within(&art, &none).unwrap();
    assert_eq!(chosen.quantization, Quantization::DEFAULT);
    let wide = Artwork::single(40_000, 4, samples::curved(2, 1, 3.0));
    assert!(coarsest_within(&wide, &LossBound::default()).is_ok());
    let (photo, all) = (Image::new(40_000, 4, 3), vec![true; 40_000 * 4]);
    let with_photo = LossBound {
        photo: Some((&photo, 0.1)),
        object: Some(&all),
        ..LossBound::default()
    };
    assert!(coarsest_within(&wide, &with_photo).is_ok());
}

#[test]
fn a_tighter_bound_refines_the_steps_and_a_wrong_photo_is_an_error() {
    let art =
        ogm_io::read_json(root().join("fixtures/meshes/fitted-coffee-16x16.ogm.json")).unwrap();
    let tight = LossBound {
        mean_levels: 0.05,
        ..LossBound::default()
    };
    let chosen = coarsest_within(&art, &tight).unwrap();
    assert!(chosen.within && chosen.mean_levels <= 0.05, "{chosen:?}");
    let d = Quantization::DEFAULT;
    assert!(chosen.quantization.position < d.position || chosen.quantization.color < d.color);
    let default = to_ogm(&art, &d).unwrap();
    assert!(chosen.bytes.len() > default.len());
    let small = Image::new(10, 10, 3);
    let wrong = LossBound {
        photo: Some((&small, 0.1)),
        ..LossBound::default()
    };
    let err = coarsest_within(&art, &wrong).unwrap_err().to_string();
    assert!(err.contains("is not the canvas's 600x400"), "{err}");
    let flags = vec![true; 7];
    let wrong = LossBound {
        object: Some(&flags),
        ..LossBound::default()
    };
    let err = coarsest_within(&art, &wrong).unwrap_err().to_string();
    assert!(err.contains("7 flags for a 600x400 canvas"), "{err}");
}

#[test]
fn json_to_ogm_and_back_is_stable_on_the_second_trip() {
    for (name, art) in artworks() {
        let b1 = to_ogm(&art, &Quantization::DEFAULT).unwrap();
        let j1 = ogm_io::to_json_string(&from_ogm_bytes(&b1).unwrap());
        let b2 = to_ogm(&ogm_io::from_json_str(&j1).unwrap(), &Quantization::DEFAULT).unwrap();
        assert_eq!(b1, b2, "{name}: the second trip changed the .ogm");
        let j2 = ogm_io::to_json_string(&from_ogm_bytes(&b2).unwrap());
        assert_eq!(j1, j2, "{name}: the second trip changed the .ogm.json");
        let back = from_ogm_bytes(&b1).unwrap();
        assert_eq!((back.width, back.height), (art.width, art.height), "{name}");
        assert_eq!(back.meshes.len(), art.meshes.len(), "{name}");
        for (m, n) in art.meshes.iter().zip(&back.meshes) {
            assert_eq!((m.cols(), m.rows()), (n.cols(), n.rows()), "{name}");
            for (p, q) in m.points().iter().zip(n.points()) {
                assert!((p.pos - q.pos).abs().max_element() <= 1.0 / 16.0 + 1e-9);
                assert!((p.color - q.color).abs().max_element() <= 1.0 / 1024.0 + 1e-9);
                assert!((p.m_uv - q.m_uv).abs().max_element() <= 1.0 / 8.0 + 1e-9);
            }
        }
        // Every quality level round-trips its own grid.
        for level in 1..=Quantization::MAX_QUALITY {
            let q = Quantization::at_quality(level).unwrap();
            let b = to_ogm(&art, &q).unwrap();
            assert_eq!(to_ogm(&from_ogm_bytes(&b).unwrap(), &q).unwrap(), b);
        }
    }
}

fn small_file() -> Vec<u8> {
    let mut mesh = samples::curved(2, 2, 32.0);
    mesh.insert_u_line(0, 0.5).unwrap();
    to_ogm(&Artwork::single(32, 32, mesh), &Quantization::DEFAULT).unwrap()
}

fn message(bytes: &[u8]) -> Option<String> {
    match from_ogm_bytes(bytes) {
        Ok(_) => None,
        Err(e) => {
            let m = e.to_string();
            assert_eq!(m.lines().count(), 1, "one line: {m:?}");
            Some(m)
        }
    }
}

#[test]
fn every_truncation_is_an_error() {
    let file = small_file();
    assert!(file.len() > 60);
    for n in 0..file.len() {
        let m = message(&file[..n]).unwrap_or_else(|| panic!("{n} bytes read as a mesh"));
        assert!(
            m.starts_with("header")
                || m.starts_with("meshes")
                || m.contains("truncated")
                || m.starts_with("payload"),
            "{n} bytes: {m}"
        );
    }
    assert!(message(&file).is_none());
    let mut longer = file.clone();
    longer.push(0);
    assert!(message(&longer).unwrap().contains("payload"));
}

#[test]
fn random_byte_flips_never_panic() {
    let file = small_file();
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut refused = 0;
    for _ in 0..3000 {
        let mut f = file.clone();
        for _ in 0..=(next() % 3) {
            let at = (next() % f.len() as u64) as usize;
            f[at] ^= 1 << (next() % 8);
        }
        refused += usize::from(message(&f).is_some());
    }
    // The payload's checksum catches almost every flip that the header checks do not.
    assert!(refused > 2900, "{refused} of 3000 refused");
}

#[test]
fn forged_headers_are_named_before_allocating() {
    const HEADER: usize = 34;
    let file = small_file();
    let with = |at: usize, b: &[u8]| {
        let mut f = file.clone();
        f[at..at + b.len()].copy_from_slice(b);
        message(&f).unwrap()
    };
    assert_eq!(
        message(b"{\"format\":\"ogm\"}").unwrap(),
        "header: not an .ogm file (starts with [7b 22 66 6f], not 89 4f 47 4d)"
    );
    assert_eq!(
        with(4, &3u16.to_le_bytes()),
        "version: version 3 is not supported (this build reads versions 1 and 2)"
    );
    assert_eq!(
        with(6, &0u32.to_le_bytes()),
        "width: 0 is not within 1 … 1048576"
    );
    assert_eq!(
        with(14, &[100]),
        "quantization.position: step exponent 100 is not within -30 … 8"
    );
    assert_eq!(
        with(22, &u32::MAX.to_le_bytes()),
        "meshes: 4294967295 meshes are more than the 65536 accepted"
    );
    assert!(with(22, &60000u32.to_le_bytes()).starts_with("meshes: truncated"));
    assert_eq!(
        with(34, &5000u16.to_le_bytes()),
        "meshes[0].cols: 5000 is not within 1 … 4096"
    );
    assert!(with(26, &u32::MAX.to_le_bytes()).contains("numbers, the meshes have"));
    // 3000 meshes of 4096×4096 patches: refused by the point limit before inflating.
    let mut many = file[..HEADER].to_vec();
    many[22..26].copy_from_slice(&3000u32.to_le_bytes());
    for _ in 0..3000 {
        many.extend_from_slice(&[0, 16, 0, 16, 0]);
    }
    assert_eq!(
        message(&many).unwrap(),
        "meshes[0]: more than the 8388608 points accepted in a file"
    );
    assert!(with(30, &7u32.to_le_bytes()).contains("packed bytes"));
    assert!(with(38, &[4]).contains("unknown flags"));
    let n = file.len();
    assert!(with(n - 2, &[0, 0]).starts_with("payload: corrupt"));
}
