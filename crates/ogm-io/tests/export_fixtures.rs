//! The export fixture meshes in `fixtures/meshes/export-*.ogm.json` are what their generator
//! (`tests/common/mod.rs`) makes; `OGM_BLESS=1` rewrites them (and then fails, so a bless
//! is never mistaken for a pass).

mod common;

#[test]
fn export_fixtures_are_current() {
    let dir = common::root().join("fixtures/meshes");
    let bless = std::env::var_os("OGM_BLESS").is_some();
    let mut stale = Vec::new();
    for (name, art) in common::fixtures() {
        let path = dir.join(name);
        if bless {
            std::fs::create_dir_all(&dir).unwrap();
            ogm_io::write_json(&path, &art).unwrap();
            stale.push(format!("{name} (rewritten)"));
            continue;
        }
        match ogm_io::read_json(&path) {
            Ok(stored) if stored == art => {}
            Ok(_) => stale.push(format!("{name} differs from its generator")),
            Err(e) => stale.push(format!("{name}: {e}")),
        }
    }
    assert!(
        stale.is_empty(),
        "{}; run OGM_BLESS=1 cargo test -p ogm-io --test export_fixtures",
        stale.join(", ")
    );
}
