//! [`Artwork`]: a canvas holding several gradient meshes in paint order.

use ogm_raster::Image;

use crate::{render, GradientMesh, MeshError, RenderOptions};

/// What a vectorisation produces and a file holds: a canvas (the source image's size, in
/// pixels = mesh units) and the meshes painted on it, first to last.
#[derive(Clone, Debug, PartialEq)]
pub struct Artwork {
    /// Canvas width in mesh units (the source image's pixels).
    pub width: u32,
    /// Canvas height in mesh units.
    pub height: u32,
    /// The meshes, in paint order (later ones paint over earlier ones).
    pub meshes: Vec<GradientMesh>,
}

impl Artwork {
    /// An artwork of one mesh.
    pub fn single(width: u32, height: u32, mesh: GradientMesh) -> Self {
        Self {
            width,
            height,
            meshes: vec![mesh],
        }
    }

    /// Renders the whole canvas at scale `s` (anti-aliased).
    pub fn render_at_scale(&self, s: f64) -> Result<Image, MeshError> {
        let opts = RenderOptions::at_scale(self.width as usize, self.height as usize, s);
        render(&self.meshes, &opts)
    }

    /// Renders the whole canvas stretched to `width × height` pixels (anti-aliased).
    pub fn render_to_size(&self, width: usize, height: usize) -> Result<Image, MeshError> {
        let opts = RenderOptions::fit(self.width as f64, self.height as f64, width, height);
        render(&self.meshes, &opts)
    }

    /// Total control points over all meshes.
    pub fn point_count(&self) -> usize {
        self.meshes.iter().map(|m| m.points().len()).sum()
    }

    /// Total patches over all meshes.
    pub fn patch_count(&self) -> usize {
        self.meshes.iter().map(GradientMesh::patch_count).sum()
    }
}
