//! The end-to-end test package has no library code: its tests are the `[[test]]` targets
//! (`synthetic.rs`, `shapes.rs`).
