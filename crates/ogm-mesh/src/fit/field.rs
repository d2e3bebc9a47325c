//! [`Field`]: what the fit needs of an image — RGB value and spatial gradient at a point.

use glam::{DVec2, DVec3};
use ogm_raster::GradientImage;

/// An RGB image as a differentiable function of position (mesh coordinates: level-0 pixels).
pub trait Field: Sync {
    /// `(I(p), ∂I/∂x(p), ∂I/∂y(p))`, per channel.
    fn sample(&self, p: DVec2) -> (DVec3, DVec3, DVec3);

    /// `I(p)` alone: the first of [`Field::sample`], for the energy without its gradient.
    #[inline]
    fn value(&self, p: DVec2) -> DVec3 {
        self.sample(p).0
    }
}

/// One pyramid level seen in level-0 coordinates: `I_k(p / 2^k)`, gradients scaled by
/// `2^−k` (chain rule), so the fit's unknowns keep their units at every level.
pub struct LevelField<'a> {
    /// The level's value and derivative-of-Gaussian gradient planes.
    pub image: &'a GradientImage,
    /// `2^−k`.
    pub scale: f64,
}

impl Field for LevelField<'_> {
    #[inline]
    fn sample(&self, p: DVec2) -> (DVec3, DVec3, DVec3) {
        let s = self.image.sample(p.x * self.scale, p.y * self.scale);
        let v = |a: [f32; 3]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        (v(s.value), v(s.dx) * self.scale, v(s.dy) * self.scale)
    }

    #[inline]
    fn value(&self, p: DVec2) -> DVec3 {
        let s = self.image.sample_value(p.x * self.scale, p.y * self.scale);
        DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64)
    }
}

/// An image's values alone, bilinear, with zero gradient: where the fit samples the final
/// point colours of a full-resolution image whose gradient planes it did not build
/// (`docs/fit.md`, Large images). The image has at least 3 channels (RGB first).
pub struct ValueField<'a> {
    /// The image.
    pub image: &'a ogm_raster::Image,
}

impl Field for ValueField<'_> {
    fn sample(&self, p: DVec2) -> (DVec3, DVec3, DVec3) {
        let mut s = [0.0f32; 4];
        let c = self.image.channels().min(4);
        self.image.sample_bilinear(p.x, p.y, &mut s[..c]);
        let v = DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64);
        (v, DVec3::ZERO, DVec3::ZERO)
    }
}
