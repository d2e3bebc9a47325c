//! Criterion benchmark: Gaussian pyramid plus derivative-of-Gaussian gradients of a
//! 1024×1024 RGB image (issue 3 target: under 40 ms on the 2-core machine), and the cost
//! of one gradient sample.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use ogm_raster::{GradientImage, GradientOptions, GradientPyramid, Image, Pyramid, PyramidOptions};

fn test_image(n: usize) -> Image {
    let mut img = Image::new(n, n, 3);
    for y in 0..n {
        for x in 0..n {
            let (fx, fy) = (x as f32, y as f32);
            img.pixel_mut(x, y).copy_from_slice(&[
                0.5 + 0.4 * (0.013 * fx + 0.007 * fy).sin(),
                0.5 + 0.4 * (0.021 * fy).cos(),
                ((x ^ y) & 255) as f32 / 255.0,
            ]);
        }
    }
    img
}

fn bench(c: &mut Criterion) {
    let img = test_image(1024);
    let popts = PyramidOptions::default();
    let gopts = GradientOptions::default();
    c.bench_function("pyramid+gradients 1024x1024 rgb, 4 levels", |b| {
        b.iter(|| GradientPyramid::new(black_box(&img), &popts, &gopts).unwrap())
    });
    c.bench_function("pyramid 1024x1024 rgb, 4 levels", |b| {
        b.iter(|| Pyramid::new(black_box(&img), &popts).unwrap())
    });
    c.bench_function("gradient image 1024x1024 rgb", |b| {
        b.iter(|| GradientImage::new(black_box(&img), &gopts).unwrap())
    });
    let g = GradientImage::new(&img, &gopts).unwrap();
    c.bench_function("1000 gradient samples", |b| {
        b.iter(|| {
            let mut acc = 0.0f32;
            for k in 0..1000 {
                let t = k as f64 * 0.7311;
                let s = g.sample(black_box(100.0 + t), black_box(200.0 + 0.5 * t));
                acc += s.dx[0] + s.structure_tensor()[1];
            }
            acc
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
