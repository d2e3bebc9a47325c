//! `ogm-fuzz TARGET SECONDS [OUT]`: fuzzes one target (`json`, `svg`, `guides`) for a
//! while, saving the first input of each kind of failure under `OUT/TARGET/` (default
//! `target/ogm-fuzz`), and prints the executions, accepted inputs, slowest input and
//! failures. Exits 1 if anything failed, 2 on a usage error. Build with `--release`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use ogm_fuzz::Target;

#[allow(clippy::print_stdout, clippy::print_stderr)]
fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: ogm-fuzz json|svg|guides SECONDS [OUT]";
    let (Some(target), Some(secs)) = (
        args.first().and_then(|a| Target::from_name(a)),
        args.get(1).and_then(|s| s.parse::<u64>().ok()),
    ) else {
        eprintln!("error: {usage}");
        return ExitCode::from(2);
    };
    let out = args
        .get(2)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/ogm-fuzz"));
    let s = ogm_fuzz::run_for(target, Duration::from_secs(secs), &out);
    println!(
        "{}: {} executions in {:.0?} ({:.0}/s), {} accepted, slowest input {:.1?}, {} kinds of failure",
        target.name(),
        s.executions,
        s.elapsed,
        s.executions as f64 / s.elapsed.as_secs_f64(),
        s.accepted,
        s.slowest,
        s.failures.len()
    );
    for (key, (n, path)) in &s.failures {
        println!("  {n} x {key} (first: {})", path.display());
    }
    if s.failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
