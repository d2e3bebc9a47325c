//! Criterion benchmark: encoding and decoding the `.ogm` form of a fitted 20×20 mesh (the
//! 120×42 crop `fixtures/crops/coffee_crema.png`, fitted in the set-up; issue 13's
//! target: under 1 ms each on the project's 2-core machine), and of a JSON reading for
//! comparison.

use std::ops::ControlFlow;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use ogm_io::{from_ogm_bytes, to_ogm, Quantization};
use ogm_mesh::pipeline::{vectorize, Objects, VectorizeOptions};
use ogm_mesh::Guides;
use ogm_raster::Image;

fn bench_ogm(c: &mut Criterion) {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let image = Image::load(root.join("fixtures/crops/coffee_crema.png")).unwrap();
    let mut options = VectorizeOptions::default();
    options.init.cols = 20;
    options.init.rows = 20;
    let art = vectorize(&image, Objects::Frame, &Guides::default(), &options, |_| {
        ControlFlow::Continue(())
    })
    .unwrap()
    .artwork;
    let q = Quantization::DEFAULT;
    let bytes = to_ogm(&art, &q).unwrap();
    c.bench_function("encode fitted 20x20 mesh as .ogm", |b| {
        b.iter(|| to_ogm(&art, &q).unwrap())
    });
    c.bench_function("decode fitted 20x20 mesh from .ogm", |b| {
        b.iter(|| from_ogm_bytes(&bytes).unwrap())
    });
    let json = ogm_io::to_json_string(&art);
    c.bench_function("decode fitted 20x20 mesh from .ogm.json", |b| {
        b.iter(|| ogm_io::from_json_str(&json).unwrap())
    });
}

criterion_group!(benches, bench_ogm);
criterion_main!(benches);
