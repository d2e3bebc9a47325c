//! The fuzz targets as regression tests: a short deterministic run of each (fixed arbtest
//! seeds), and every saved crash input in `fuzz/regressions/<target>/` replayed. A long
//! run: `OGM_FUZZ_SECONDS=600 cargo test -p ogm-fuzz --release -- json --nocapture`
//! (or `cargo run -p ogm-fuzz --release -- json 600`).

use std::path::Path;
use std::time::Duration;

use ogm_fuzz::Target;

/// Inputs per target in the short run (about a second each in a debug build).
const SHORT_RUN: u64 = 800;

#[allow(clippy::print_stdout)]
fn fuzz(target: Target) {
    match std::env::var("OGM_FUZZ_SECONDS") {
        Ok(secs) => {
            let secs: u64 = secs
                .parse()
                .expect("OGM_FUZZ_SECONDS is a number of seconds");
            let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/ogm-fuzz");
            let s = ogm_fuzz::run_for(target, Duration::from_secs(secs), &out);
            println!(
                "{}: {} executions in {:.0?}, {} accepted, slowest {:.1?}",
                target.name(),
                s.executions,
                s.elapsed,
                s.accepted,
                s.slowest
            );
            assert!(s.failures.is_empty(), "failures: {:#?}", s.failures);
        }
        Err(_) => ogm_fuzz::run_seeds(target, SHORT_RUN),
    }
}

#[test]
fn json() {
    fuzz(Target::Json);
}

#[test]
fn svg() {
    fuzz(Target::Svg);
}

#[test]
fn guides() {
    fuzz(Target::Guides);
}

#[test]
fn regressions_replay() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions");
    for target in Target::ALL {
        let n = ogm_fuzz::replay_dir(target, &root.join(target.name()))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(n > 0, "no regression inputs for {}", target.name());
    }
}

#[test]
fn ogm() {
    fuzz(Target::Ogm);
}
