//! Criterion benchmark: rendering a curved 20×20-patch mesh at 1024×1024 (issue 2's target:
//! under 50 ms on the project's 2-core machine).

use criterion::{criterion_group, criterion_main, Criterion};
use ogm_mesh::{render, samples, RenderOptions};

fn bench_render(c: &mut Criterion) {
    let mesh = samples::curved(20, 20, 1024.0);
    let opts = RenderOptions::at_scale(1024, 1024, 1.0);
    c.bench_function("render 20x20 mesh at 1024x1024", |b| {
        b.iter(|| render(std::slice::from_ref(&mesh), &opts).unwrap())
    });
    let small = samples::curved(10, 10, 512.0);
    let opts8 = RenderOptions::at_scale(512, 512, 1.0);
    c.bench_function("render 10x10 mesh at 512x512", |b| {
        b.iter(|| render(std::slice::from_ref(&small), &opts8).unwrap())
    });
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
