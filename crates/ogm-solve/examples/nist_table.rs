//! Prints the NIST StRD LRE table (Markdown) for docs/solver.md:
//! `cargo run --release -p ogm-solve --example nist_table`.

#![allow(clippy::print_stdout)]

#[path = "../tests/support/nist.rs"]
mod nist;

fn main() {
    println!("| problem | start | LRE(RSS) | min LRE(b) | LRE of b1..bp | iterations | evaluations | termination |");
    println!("|---|---|---|---|---|---|---|---|");
    for name in nist::NAMES {
        let data = nist::load(name);
        for s in 0..2 {
            let run = nist::run(&data, s);
            let min = run.lre_params.iter().copied().fold(f64::INFINITY, f64::min);
            let all: Vec<String> = run.lre_params.iter().map(|l| format!("{l:.1}")).collect();
            println!(
                "| {name} | {} | {:.1} | {:.1} | {} | {} | {} | {:?} |",
                s + 1,
                run.lre_rss,
                min,
                all.join(" "),
                run.report.iterations,
                run.report.cost_evaluations + run.report.normal_evaluations,
                run.report.termination
            );
        }
    }
}
