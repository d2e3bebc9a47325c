//! `cargo run -p ogm-fuzz --example show -- TARGET FILE…`: what a target says about saved
//! inputs (the failure, or that it passes).

#[allow(clippy::print_stdout)]
fn main() {
    let mut args = std::env::args().skip(1);
    let target = ogm_fuzz::Target::from_name(&args.next().expect("target")).expect("target");
    for f in args {
        let bytes = std::fs::read(&f).expect("read");
        let t = std::time::Instant::now();
        let r = ogm_fuzz::check_catching(target, &bytes);
        println!(
            "{f}: {:.1?} {:?}",
            t.elapsed(),
            r.map_err(|e| e.to_string().chars().take(400).collect::<String>())
        );
    }
}
