//! Criterion benchmarks of patch evaluation (Ferguson, power form, Coons) and point inversion.
//!
//! Each evaluation benchmark evaluates a 32 × 32 grid of parameters (1024 points), so the
//! reported throughput is points per second. Run with `cargo bench -p ogm-geom`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::{DVec2, DVec3};
use kurbo::CubicBez;
use ogm_geom::{
    invert, BezierSpline, CoonsPatch, Corner, FergusonPatch, InvertOptions, Inverter, PatchWeights,
    Surface,
};

const N: usize = 32;

fn grid() -> Vec<(f64, f64)> {
    (0..N * N)
        .map(|k| {
            (
                (k % N) as f64 / (N - 1) as f64,
                (k / N) as f64 / (N - 1) as f64,
            )
        })
        .collect()
}

fn ferguson() -> FergusonPatch<DVec2> {
    let c = |x: f64, y: f64, du: (f64, f64), dv: (f64, f64)| Corner {
        p: DVec2::new(x, y),
        du: DVec2::new(du.0, du.1),
        dv: DVec2::new(dv.0, dv.1),
        twist: DVec2::ZERO,
    };
    FergusonPatch::new([
        c(0.0, 0.0, (40.0, 6.0), (-4.0, 35.0)),
        c(42.0, 3.0, (38.0, -5.0), (5.0, 40.0)),
        c(-2.0, 38.0, (45.0, 3.0), (3.0, 37.0)),
        c(41.0, 44.0, (36.0, 4.0), (-6.0, 42.0)),
    ])
}

fn colour() -> FergusonPatch<DVec3> {
    let c = |r: f64, g: f64, b: f64| Corner {
        p: DVec3::new(r, g, b),
        du: DVec3::new(0.1, -0.2, 0.05),
        dv: DVec3::new(-0.1, 0.1, 0.2),
        twist: DVec3::ZERO,
    };
    FergusonPatch::new([
        c(0.2, 0.3, 0.4),
        c(0.8, 0.1, 0.3),
        c(0.5, 0.5, 0.9),
        c(0.1, 0.9, 0.2),
    ])
}

/// A Coons patch on a 40 × 40 square whose sides have three wobbly segments each.
fn coons() -> CoonsPatch {
    let side = |a: DVec2, b: DVec2, n: DVec2| {
        let pts: Vec<DVec2> = (0..=9)
            .map(|k| {
                let w = [0.0, 1.0, -1.5, 0.5, 2.0, -1.0, 0.0, 1.5, -0.5, 0.0][k];
                a.lerp(b, k as f64 / 9.0) + n * w
            })
            .collect();
        let p = |v: DVec2| kurbo::Point::new(v.x, v.y);
        BezierSpline::try_new(
            (0..3)
                .map(|s| {
                    CubicBez::new(
                        p(pts[3 * s]),
                        p(pts[3 * s + 1]),
                        p(pts[3 * s + 2]),
                        p(pts[3 * s + 3]),
                    )
                })
                .collect(),
        )
        .unwrap()
    };
    let (p00, p10, p01, p11) = (
        DVec2::new(0.0, 0.0),
        DVec2::new(40.0, 0.0),
        DVec2::new(0.0, 40.0),
        DVec2::new(40.0, 40.0),
    );
    CoonsPatch::try_new(
        side(p00, p10, DVec2::Y),
        side(p10, p11, DVec2::X),
        side(p01, p11, DVec2::Y),
        side(p00, p01, DVec2::X),
        0.0,
    )
    .unwrap()
}

fn evaluation(c: &mut Criterion) {
    let uv = grid();
    let f = ferguson();
    let pw = f.to_power();
    let col = colour();
    let k = coons();
    let mut g = c.benchmark_group("eval_1024");
    g.throughput(Throughput::Elements(uv.len() as u64));
    g.bench_function("ferguson_value", |b| {
        b.iter(|| {
            uv.iter()
                .fold(DVec2::ZERO, |acc, &(u, v)| acc + f.eval(black_box(u), v))
        })
    });
    g.bench_function("ferguson_value_derivs_weights", |b| {
        b.iter(|| {
            uv.iter().fold(DVec2::ZERO, |acc, &(u, v)| {
                let u = black_box(u);
                acc + f.combine(&PatchWeights::value(u, v))
                    + f.combine(&PatchWeights::deriv_u(u, v))
                    + f.combine(&PatchWeights::deriv_v(u, v))
            })
        })
    });
    g.bench_function("power_value", |b| {
        b.iter(|| {
            uv.iter()
                .fold(DVec2::ZERO, |acc, &(u, v)| acc + pw.eval(black_box(u), v))
        })
    });
    g.bench_function("power_value_derivs", |b| {
        b.iter(|| {
            uv.iter().fold(DVec2::ZERO, |acc, &(u, v)| {
                let (m, mu, mv) = pw.eval_with_derivs(black_box(u), v);
                acc + m + mu + mv
            })
        })
    });
    g.bench_function("ferguson_colour_value", |b| {
        b.iter(|| {
            uv.iter()
                .fold(DVec3::ZERO, |acc, &(u, v)| acc + col.eval(black_box(u), v))
        })
    });
    g.bench_function("coons_point", |b| {
        b.iter(|| {
            uv.iter()
                .fold(DVec2::ZERO, |acc, &(u, v)| acc + k.point(black_box(u), v))
        })
    });
    g.bench_function("coons_point_derivs", |b| {
        b.iter(|| {
            uv.iter().fold(DVec2::ZERO, |acc, &(u, v)| {
                let (p, du, dv) = k.eval_with_derivs(black_box(u), v);
                acc + p + du + dv
            })
        })
    });
    g.finish();
}

fn inversion(c: &mut Criterion) {
    let o = InvertOptions::default();
    let f = ferguson();
    let k = coons();
    // 64 targets spread over each patch.
    let params: Vec<(f64, f64)> = (0..64)
        .map(|i| (((i % 8) as f64 + 0.37) / 8.0, ((i / 8) as f64 + 0.61) / 8.0))
        .collect();
    let ft: Vec<DVec2> = params.iter().map(|&(u, v)| f.eval(u, v)).collect();
    let kt: Vec<DVec2> = params.iter().map(|&(u, v)| k.point(u, v)).collect();
    let mut g = c.benchmark_group("invert_64");
    g.throughput(Throughput::Elements(64));
    g.bench_function("ferguson_one_shot", |b| {
        b.iter(|| {
            ft.iter()
                .map(|&t| invert(&f, black_box(t), &o).unwrap().0)
                .sum::<f64>()
        })
    });
    g.bench_function("ferguson_inverter_reused", |b| {
        let inv = Inverter::new(&f, &o).unwrap();
        b.iter(|| {
            ft.iter()
                .map(|&t| inv.invert(black_box(t)).unwrap().0)
                .sum::<f64>()
        })
    });
    g.bench_function("ferguson_from_seed", |b| {
        let inv = Inverter::new(&f, &o).unwrap();
        b.iter(|| {
            ft.iter()
                .zip(&params)
                .map(|(&t, &(u, v))| {
                    inv.invert_from(black_box(t), (u + 0.01, v - 0.01))
                        .unwrap()
                        .0
                })
                .sum::<f64>()
        })
    });
    g.bench_function("coons_one_shot", |b| {
        b.iter(|| {
            kt.iter()
                .map(|&t| invert(&k, black_box(t), &o).unwrap().0)
                .sum::<f64>()
        })
    });
    g.bench_function("coons_inverter_reused", |b| {
        let inv = Inverter::new(&k, &o).unwrap();
        b.iter(|| {
            kt.iter()
                .map(|&t| inv.invert(black_box(t)).unwrap().0)
                .sum::<f64>()
        })
    });
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

criterion_group! {
    name = benches;
    config = config();
    targets = evaluation, inversion
}
criterion_main!(benches);
