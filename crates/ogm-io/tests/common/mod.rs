//! Test support shared by the export tests: the fixture meshes and their generator.

#![allow(dead_code)]

use std::path::PathBuf;

use ogm_mesh::{samples, Artwork, GradientMesh};
use ogm_raster::Image;

/// The repository root.
pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A mesh with its geometry scaled by `s` about the origin (positions, tangents, twists;
/// colours unchanged).
pub(crate) fn scaled(mesh: &GradientMesh, s: f64) -> GradientMesh {
    let mut m = mesh.clone();
    for q in m.points_mut() {
        q.pos *= s;
        q.m_u *= s;
        q.m_v *= s;
        q.m_uv *= s;
    }
    m
}

/// The export fixtures' file names under `fixtures/meshes`, in [`fixtures`] order.
pub(crate) const FIXTURE_NAMES: [&str; 2] =
    ["export-curved-3x3.ogm.json", "export-coffee-10x10.ogm.json"];

/// The export fixtures, `(file name under fixtures/meshes, artwork)`, built
/// deterministically: a curved 3x3 rainbow mesh on 256x256 and the 10x10 initial mesh of
/// the bundled photo (`fixtures/coffee.png`, 600x400) scaled by 0.4 onto 240x160. The
/// photo mesh is the initial mesh, not a fitted one, so that the fixtures do not change
/// whenever the fit does.
pub(crate) fn fixtures() -> Vec<(&'static str, Artwork)> {
    let curved = Artwork::single(256, 256, samples::curved(3, 3, 256.0));
    let photo = Image::load(root().join("fixtures/coffee.png")).expect("fixtures/coffee.png");
    let mesh = ogm_mesh::initial_mesh(&photo, None, 10, 10).expect("initial mesh");
    let coffee = Artwork::single(240, 160, scaled(&mesh, 0.4));
    vec![(FIXTURE_NAMES[0], curved), (FIXTURE_NAMES[1], coffee)]
}
