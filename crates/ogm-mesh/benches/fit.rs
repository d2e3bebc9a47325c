//! Criterion benchmark: the fit on a 512×512 image (issue 6): one LM iteration at full
//! resolution (set-up included: gradient planes, sampling, symbolic factorisation), and a
//! whole default fit, for 10×10 and 20×20 meshes, and with free colours at 20×20.

use std::ops::ControlFlow;

use criterion::{criterion_group, criterion_main, Criterion};
use ogm_mesh::fit::{fit, FitOptions};
use ogm_mesh::{initial_object, render, samples, RenderOptions};

fn bench_fit(c: &mut Criterion) {
    // A planted image: a curved mesh rendered at 512×512, on white.
    let truth = samples::curved(6, 6, 512.0);
    let rgba = render(&[truth], &RenderOptions::at_scale(512, 512, 1.0)).unwrap();
    let mut rgb = rgba.to_rgb();
    for (p, a) in rgb
        .data_mut()
        .chunks_exact_mut(3)
        .zip(rgba.data().chunks_exact(4))
    {
        for v in p.iter_mut() {
            *v = *v * a[3] + (1.0 - a[3]);
        }
    }
    let mut group = c.benchmark_group("fit 512x512");
    group.sample_size(10);
    let one = FitOptions {
        iterations: 1,
        levels: Some(1),
        ..FitOptions::default()
    };
    let full = FitOptions::default();
    for n in [10, 20] {
        let object = initial_object(&rgb, None, n, n).unwrap();
        group.bench_function(
            format!("one LM iteration, {n}x{n}, level 0 (with set-up)"),
            |b| b.iter(|| fit(&object, &rgb, None, &one, |_| ControlFlow::Continue(())).unwrap()),
        );
        group.bench_function(format!("default fit, {n}x{n}"), |b| {
            b.iter(|| fit(&object, &rgb, None, &full, |_| ControlFlow::Continue(())).unwrap())
        });
    }
    // Free colours, as a photo's region meshes are fitted.
    let free = FitOptions {
        free_colors: true,
        ..FitOptions::default()
    };
    let object = initial_object(&rgb, None, 20, 20).unwrap();
    group.bench_function("default fit, 20x20, free colours", |b| {
        b.iter(|| fit(&object, &rgb, None, &free, |_| ControlFlow::Continue(())).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench_fit);
criterion_main!(benches);
