//! The native format: exact round trips and strict, precise errors.

use glam::{DVec2, DVec3};
use ogm_io::{from_json_str, read_json, to_json_string, write_json, IoError};
use ogm_mesh::{samples, Artwork};
use proptest::prelude::*;

fn artwork() -> Artwork {
    let mut a = samples::curved(3, 2, 64.0);
    a.insert_u_line(1, 0.3).unwrap(); // twists become non-zero
    Artwork {
        width: 64,
        height: 48,
        meshes: vec![a, samples::folded(40.0)],
    }
}

#[test]
fn round_trip_is_exact() {
    let art = artwork();
    let text = to_json_string(&art);
    assert!(text.starts_with("{\"format\":\"ogm\",\"version\":1,"));
    assert_eq!(from_json_str(&text).unwrap(), art);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn any_finite_f64_round_trips(x in proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO, y in -1e300f64..1e300) {
        let mut art = artwork();
        let q = &mut art.meshes[0].points_mut()[3];
        q.pos = DVec2::new(x, y);
        q.c_u = DVec3::new(y, x, 1.0 / 3.0);
        let back = from_json_str(&to_json_string(&art)).unwrap();
        prop_assert_eq!(back.meshes[0].points()[3].pos.x.to_bits(), x.to_bits());
        prop_assert_eq!(back, art);
    }
}

fn error_of(text: &str) -> String {
    match from_json_str(text) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn errors_name_the_field() {
    let good = to_json_string(&artwork());
    let cases: Vec<(String, &str)> = vec![
        (
            good.replace("\"version\":1", "\"version\":2"),
            "version: version 2 is not supported",
        ),
        (
            good.replace("\"format\":\"ogm\"", "\"format\":\"svg\""),
            "format: expected \"ogm\"",
        ),
        (
            good.replace("\"width\":64", "\"width\":-64"),
            "width: expected a non-negative integer",
        ),
        (
            good.replace("\"width\":64", "\"width\":0"),
            "width: must be at least 1",
        ),
        (
            good.replacen("\"cols\":4", "\"cols\":5", 1),
            "meshes[0].points: a 5x2 mesh has 18 points, found 15",
        ),
        (
            good.replacen("\"alpha_u\":", "\"alpha_x\":", 1),
            "meshes[0].points[0].alpha_x: unknown field",
        ),
        (
            good.replacen(",\"alpha_v\":1.0", "", 1),
            "meshes[0].points[0]: missing field `alpha_v`",
        ),
        (
            good.replacen("\"pos\":[", "\"pos\":[1,", 1),
            "meshes[0].points[0].pos: expected 2 numbers, found 3",
        ),
        (
            good.replacen("\"pos\":[", "\"pos\":[null,", 1),
            "meshes[0].points[0].pos: expected 2 numbers",
        ),
        (
            good.replacen("\"color\":[", "\"color\":[1e999,", 1),
            "not valid JSON",
        ),
    ];
    for (text, want) in cases {
        let got = error_of(&text);
        assert!(got.starts_with(want), "got {got:?}, want {want:?}");
    }
    let e = error_of("[]");
    assert!(
        e.starts_with("(document): invalid type: sequence, expected an object"),
        "{e}"
    );
    // Serde's positional form of a struct is not the format.
    let e = error_of("[\"ogm\", 1, 64, 48, []]");
    assert!(
        e.starts_with("(document): invalid type: sequence, expected an object"),
        "{e}"
    );
    let e = error_of(&good.replacen("{\"pos\"", "[\"pos\"", 1));
    assert!(
        e.starts_with("meshes[0].points[0]: invalid type: sequence, expected an object"),
        "{e}"
    );
    let e = error_of(&good.replacen("\"width\":64", "\"width\":64.5", 1));
    assert!(
        e.starts_with("width: expected a non-negative integer, found 64.5"),
        "{e}"
    );
    let e = error_of(&good.replacen("\"alpha_u\":1.0", "\"alpha_u\":\"x\"", 1));
    assert!(
        e.starts_with("meshes[0].points[0].alpha_u: invalid type: string"),
        "{e}"
    );
    let e = error_of(&good.replacen("\"pos\":[", "\"pos\":[true],\"x\":[", 1));
    assert!(
        e.starts_with("meshes[0].points[0].pos: expected 2 numbers, found 1"),
        "{e}"
    );
    let e = error_of(&good.replacen("\"m_u\":[", "\"m_u\":[null,0],\"x\":[", 1));
    assert!(
        e.starts_with("meshes[0].points[0].m_u: element 0 is null, not a number"),
        "{e}"
    );
    assert!(error_of("{\"format\":\"ogm\"").starts_with("not valid JSON"));
}

#[test]
fn files_are_written_whole_or_not_at_all() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.ogm.json");
    let art = artwork();
    write_json(&path, &art).unwrap();
    assert_eq!(read_json(&path).unwrap(), art);
    // A mesh with NaN is refused and the existing file stays as it was.
    let mut bad = art.clone();
    bad.meshes[1].points_mut()[0].color.x = f64::NAN;
    assert!(matches!(
        write_json(&path, &bad),
        Err(IoError::Invalid { .. })
    ));
    assert_eq!(read_json(&path).unwrap(), art);
    // A write that fails half way (after some bytes went out) leaves the old file as it
    // was and no temporary file behind.
    let failed = ogm_io::write_atomic(&path, |w| {
        w.write_all(b"{\"format\": \"ogm\", \"part")
            .map_err(|source| IoError::Io {
                path: path.clone(),
                source,
            })?;
        Err(IoError::Invalid {
            field: "(test)".into(),
            message: "stopped half way".into(),
        })
    });
    assert!(failed.is_err());
    assert_eq!(read_json(&path).unwrap(), art);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(leftovers.len(), 1, "no temporary file is left behind");
    // Writing into a missing directory fails cleanly.
    assert!(write_json(dir.path().join("no/such/dir/x.ogm.json"), &art).is_err());
}

#[test]
fn fixture_meshes_are_rewritten_byte_for_byte() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/meshes");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if !path.to_string_lossy().ends_with(".ogm.json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let art = read_json(&path).unwrap();
        assert!(to_json_string(&art) == text, "{} changed", path.display());
        n += 1;
    }
    assert!(n >= 5, "only {n} fixture meshes");
}
