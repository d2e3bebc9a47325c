//! [`RenderOptions`]: the output size and the map from mesh coordinates to pixels.

use glam::DVec2;

/// How to render: output size and the map from mesh coordinates to pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Output width in pixels.
    pub width: usize,
    /// Output height in pixels.
    pub height: usize,
    /// Pixels per mesh unit along `x` and `y` (mesh point `p` lands at `p·scale`).
    pub scale: DVec2,
    /// Anti-alias the outer boundary by exact area coverage.
    pub antialias: bool,
    /// Target tessellation cell size in pixels (smaller is slower, not more exact: colour is
    /// always exact; the cell size bounds how far the flat-cell outline of a curved mesh
    /// boundary can be from the true curve).
    pub cell_size: f64,
}

impl RenderOptions {
    /// Renders a `width × height` canvas at scale `s` (output `⌈s·width⌉ × ⌈s·height⌉`).
    pub fn at_scale(width: usize, height: usize, s: f64) -> Self {
        Self {
            width: (width as f64 * s).ceil() as usize,
            height: (height as f64 * s).ceil() as usize,
            scale: DVec2::splat(s),
            ..Self::default()
        }
    }

    /// Renders a `canvas_w × canvas_h` canvas stretched to exactly `width × height` pixels.
    pub fn fit(canvas_w: f64, canvas_h: f64, width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            scale: DVec2::new(width as f64 / canvas_w, height as f64 / canvas_h),
            ..Self::default()
        }
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width: 0,
            height: 0,
            scale: DVec2::ONE,
            antialias: true,
            cell_size: 8.0,
        }
    }
}
