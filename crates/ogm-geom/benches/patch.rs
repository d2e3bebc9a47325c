//! Criterion benchmarks of patch evaluation and point inversion.

fn main() {}
