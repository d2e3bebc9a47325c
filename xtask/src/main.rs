//! Project chores: `cargo xtask golden [--bless]` (golden-image regression) and
//! `cargo xtask fixtures` (rewrite the sample mesh fixtures), `cargo xtask fit-report`
//! (the fit's quality and speed table over sample photos, and its ablations),
//! `cargo xtask size-report` (fitted-mesh bytes beside a JPEG and a WebP of the same PSNR),
//! `cargo xtask shape-report` (how the meshes of masked objects cover their masks),
//! `cargo xtask rd-report` (PSNR against points and bytes, uniform and adaptive meshes) and
//! `cargo xtask quality [--bless]` (the fixture cases' PSNR against the recorded values).

mod golden;
mod quality;
mod rd_report;
mod regions_report;
mod report;
mod shape_report;
mod size_report;

use std::path::PathBuf;
use std::process::ExitCode;

/// The workspace root (xtask lives one level below it).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the workspace")
        .to_path_buf()
}

/// The image folder of the reports: the argument after the subcommand, or the
/// repository's `fixtures/` (a fresh clone has it).
fn images_dir(args: &[String]) -> PathBuf {
    args.get(1)
        .map_or_else(|| root().join("fixtures"), PathBuf::from)
}

#[allow(clippy::print_stderr)]
fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("golden") => golden::run(&root(), args[1..].iter().any(|a| a == "--bless")),
        Some("fixtures") => golden::write_fixtures(&root()),
        Some("fit-report") => report::run(&images_dir(&args))
            .and_then(|()| report::ablation(&root()))
            .and_then(|()| report::line_ablation()),
        Some("size-report") => size_report::sizes(&images_dir(&args)),
        Some("shape-report") => {
            let pictures = args.iter().position(|a| a == "--pictures");
            let out = pictures.and_then(|i| args.get(i + 1)).map(PathBuf::from);
            let rest: Vec<String> = match pictures {
                Some(i) => args.iter().enumerate().filter(|(k, _)| *k != i && *k != i + 1).map(|(_, a)| a.clone()).collect(),
                None => args.clone(),
            };
            shape_report::run_all(&images_dir(&rest), out.as_deref())
        }
        Some("rd-report") => rd_report::run_all(&root(), &images_dir(&args)),
        Some("regions-report") => {
            let mut details = Vec::new();
            let mut rest = Vec::new();
            let mut spots = None;
            let mut runs = 3;
            let mut it = args.iter().cloned();
            while let Some(a) = it.next() {
                if a == "--runs" {
                    let n = it.next().unwrap_or_default();
                    match n.parse::<usize>() {
                        Ok(n) if n > 0 => runs = n,
                        _ => {
                            eprintln!("error: --runs takes a count of at least 1, got '{n}'");
                            return ExitCode::FAILURE;
                        }
                    }
                } else if a == "--spots" {
                    let n = it.next().unwrap_or_default();
                    match n.parse::<usize>() {
                        Ok(n) => spots = Some(n),
                        Err(_) => {
                            eprintln!("error: --spots takes a count, got '{n}'");
                            return ExitCode::FAILURE;
                        }
                    }
                } else if a == "--detail" {
                    let d = it.next().unwrap_or_default();
                    match ogm_mesh::Detail::from_name(&d) {
                        Some(d) => details.push(d),
                        None => {
                            eprintln!("error: --detail takes low, medium or high, got '{d}'");
                            return ExitCode::FAILURE;
                        }
                    }
                } else {
                    rest.push(a);
                }
            }
            if details.is_empty() {
                details.push(ogm_mesh::Detail::Medium);
            }
            regions_report::run_all(&images_dir(&rest), &details, spots, runs)
        }
        Some("quality") => quality::run(&root(), args[1..].iter().any(|a| a == "--bless")),
        _ => Err("usage: cargo xtask golden [--bless] | cargo xtask quality [--bless] | cargo xtask fixtures | cargo xtask fit-report [IMAGES_DIR] | cargo xtask size-report [IMAGES_DIR] | cargo xtask rd-report [IMAGES_DIR] | cargo xtask regions-report [IMAGES_DIR] [--detail D]... [--spots N] [--runs N] | cargo xtask shape-report [IMAGES_DIR] [--pictures DIR]".to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
