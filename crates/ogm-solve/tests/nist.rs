//! The 27 NIST StRD nonlinear regression problems from both starting points.

mod support;

use support::nist::{self, Dataset};

/// Problems the solver does not reach from start 1 (see docs/solver.md for why).
const START1_FAILURES: [&str; 2] = ["BoxBOD", "MGH10"];

fn datasets() -> Vec<Dataset> {
    nist::NAMES.iter().map(|n| nist::load(n)).collect()
}

#[test]
fn parser_reads_every_file() {
    for d in datasets() {
        let p = d.certified.len();
        assert!((2..=9).contains(&p), "{}: {p} parameters", d.name);
        assert_eq!(d.start[0].len(), p, "{}", d.name);
        assert_eq!(d.start[1].len(), p, "{}", d.name);
        assert_eq!(d.y.len(), d.x.len(), "{}", d.name);
        assert!(d.y.len() > p, "{}", d.name);
        assert!(d.certified_rss > 0.0, "{}", d.name);
    }
    // Spot checks against the files.
    let m = nist::load("MGH09");
    assert_eq!(m.y.len(), 11);
    assert_eq!(m.start[0], vec![25.0, 39.0, 41.5, 39.0]);
    assert_eq!(m.certified_rss, 3.0750560385E-04);
    assert_eq!(nist::load("Nelson").x[0], vec![1.0, 180.0]);
}

#[test]
fn certified_parameters_reproduce_certified_rss() {
    // Validates models and data: the RSS at the certified parameters (rounded to 11
    // digits in the files) matches the certified RSS. Lanczos1 is the exception: its
    // RSS (1.4e-25) is so small that the 11-digit rounding of the parameters raises it
    // ~3e4-fold; there we only check it is not below the certified minimum.
    for d in datasets() {
        let rss = d.rss(&d.certified);
        if d.name == "Lanczos1" {
            assert!(
                rss >= d.certified_rss,
                "Lanczos1: {rss:e} below the minimum"
            );
            continue;
        }
        let l = nist::lre(rss, d.certified_rss);
        assert!(l >= 9.0, "{}: LRE {l:.2} at certified parameters", d.name);
    }
}

#[test]
fn analytic_jacobians_match_central_differences() {
    for d in datasets() {
        let (m, n) = (d.y.len(), d.certified.len());
        for b in [&d.start[0], &d.start[1], &d.certified] {
            let mut jac = vec![0.0; m * n];
            if !d.jacobian(b, &mut jac) {
                continue; // start point outside the model's domain
            }
            for j in 0..n {
                let col = &jac[j * m..(j + 1) * m];
                let scale = col.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                // Central differences with relative steps 1e-3 .. 1e-9 (the best step
                // depends on the parameter's scale and the model's curvature): the
                // analytic column must agree with at least one of them everywhere.
                let mut best = f64::INFINITY;
                for e in 3..=9 {
                    let h = 10f64.powi(-e) * b[j].abs().max(1e-12);
                    let (mut bp, mut bm) = (b.clone(), b.clone());
                    bp[j] += h;
                    bm[j] -= h;
                    let (mut rp, mut rm) = (vec![0.0; m], vec![0.0; m]);
                    if !d.residuals(&bp, &mut rp) || !d.residuals(&bm, &mut rm) {
                        continue;
                    }
                    let err = (0..m)
                        .map(|i| ((rp[i] - rm[i]) / (2.0 * h) - col[i]).abs())
                        .fold(0.0, f64::max);
                    best = best.min(err);
                }
                // Floor: rounding of the residuals (~1e-16·|r|) over the steps tried.
                let mut r0 = vec![0.0; m];
                d.residuals(b, &mut r0);
                let rmax = r0.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                let floor = 1e-10 * rmax / b[j].abs().max(1e-12);
                assert!(
                    best <= 1e-6 * scale + floor,
                    "{} b{}: analytic column differs from central differences by {best:e} (scale {scale:e})",
                    d.name,
                    j + 1
                );
            }
        }
    }
}

fn check_start(s: usize, failures: &[&str]) {
    let mut failed = Vec::new();
    for d in datasets() {
        let run = nist::run(&d, s);
        // Guarantees hold on every run, reached or not.
        assert!(run.params.iter().all(|v| v.is_finite()), "{}: NaN", d.name);
        assert!(
            run.report.final_cost <= run.report.initial_cost,
            "{}",
            d.name
        );
        if failures.contains(&d.name.as_str()) {
            continue;
        }
        if run.lre_rss < 4.0 {
            failed.push(format!(
                "{} (LRE {:.2}, {:?})",
                d.name, run.lre_rss, run.report.termination
            ));
        }
    }
    assert!(
        failed.is_empty(),
        "start {}: LRE(RSS) < 4 on {failed:?}",
        s + 1
    );
}

#[test]
fn start2_reaches_certified_rss_on_all_27() {
    check_start(1, &[]);
}

#[test]
fn start1_reaches_certified_rss_except_known_failures() {
    check_start(0, &START1_FAILURES);
}
