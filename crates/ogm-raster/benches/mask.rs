//! Criterion benchmarks of the mask operations on a 1024×1024 image: exact distance
//! transform, erosion, components, outer contour, foreground colours, inpainting.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use ogm_raster::{
    foreground_colors, inpaint, Connectivity, ContourOptions, FillOptions, ForegroundOptions,
    Image, Mask,
};

const N: usize = 1024;

/// A blob: a disk with a wavy radius, centred, and a small satellite.
fn blob() -> Mask {
    Mask::from_fn(N, N, |x, y| {
        let (dx, dy) = (x as f64 + 0.5 - 512.0, y as f64 + 0.5 - 480.0);
        let a = dy.atan2(dx);
        let r = 330.0 + 40.0 * (5.0 * a).sin();
        dx.hypot(dy) < r || (x as f64 - 900.0).hypot(y as f64 - 900.0) < 30.0
    })
}

fn picture() -> Image {
    let mut img = Image::new(N, N, 3);
    for y in 0..N {
        for x in 0..N {
            let (fx, fy) = (x as f32, y as f32);
            img.pixel_mut(x, y).copy_from_slice(&[
                0.5 + 0.4 * (0.013 * fx + 0.007 * fy).sin(),
                0.5 + 0.4 * (0.021 * fy).cos(),
                0.3 + 0.0004 * fx,
            ]);
        }
    }
    img
}

fn bench(c: &mut Criterion) {
    let m = blob();
    let img = picture();
    c.bench_function("distance transform 1024x1024", |b| {
        b.iter(|| black_box(&m).distance_to_background())
    });
    c.bench_function("erode(2.0) 1024x1024", |b| {
        b.iter(|| black_box(&m).erode(2.0))
    });
    c.bench_function("components 1024x1024", |b| {
        b.iter(|| black_box(&m).components(Connectivity::Eight))
    });
    c.bench_function("outer contour 1024x1024", |b| {
        b.iter(|| {
            black_box(&m)
                .outer_contour(&ContourOptions::default())
                .unwrap()
        })
    });
    c.bench_function("foreground colours 1024x1024", |b| {
        b.iter(|| foreground_colors(black_box(&img), &m, &ForegroundOptions::default()).unwrap())
    });
    // a 120-pixel-wide hole
    let hole = Mask::from_fn(N, N, |x, y| {
        (x as f64 - 300.0).hypot(y as f64 - 600.0) < 60.0
    });
    let mut g = c.benchmark_group("slow");
    g.sample_size(10);
    g.bench_function("inpaint 120 px disk hole", |b| {
        b.iter(|| inpaint(black_box(&img), &hole, &FillOptions::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
