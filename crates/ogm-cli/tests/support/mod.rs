//! What the command-line tests share: running the built `ogm` binary.

use std::path::Path;
use std::process::{Command, Output};

/// Runs `ogm ARGS` in `dir` and waits for it.
pub(crate) fn ogm(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ogm"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("ogm runs")
}

/// What a run printed on stderr.
#[allow(dead_code)] // not every test binary reads it
pub(crate) fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
