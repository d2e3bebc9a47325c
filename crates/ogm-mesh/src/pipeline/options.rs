//! [`VectorizeOptions`]: the one options value of [`vectorize`](super::vectorize).

use super::AdaptiveOptions;
use crate::fit::FitOptions;
use crate::{InitOptions, MeshError};

/// Everything [`vectorize`](super::vectorize) can be told: how objects become initial
/// meshes (grid, boundary, holes, foreground estimate) and how they are fitted. Each
/// field's defaults are its own type's ([`InitOptions::default`], [`FitOptions::DEFAULT`]).
///
/// The struct is `#[non_exhaustive]`: start from [`VectorizeOptions::default`] and set the
/// fields you need (`options.fit.lambda = 20.0`).
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct VectorizeOptions {
    /// The initial meshes (`docs/init.md`); [`InitOptions::foreground`] also gives the fit
    /// its target near object borders.
    pub init: InitOptions,
    /// The fit (`docs/fit.md`).
    pub fit: FitOptions,
    /// Adaptive refinement after the fit: `None` (the default) keeps the grid as
    /// initialised.
    pub adaptive: Option<AdaptiveOptions>,
}

impl VectorizeOptions {
    /// Checks every option against its range ([`InitOptions::validate`],
    /// [`FitOptions::validate`]), and the grid against [`FitOptions::max_points`].
    ///
    /// # Errors
    /// [`MeshError::InvalidOption`] naming the first option out of range,
    /// [`MeshError::TooLarge`] for a grid the fit does not take on.
    pub fn validate(&self) -> Result<(), MeshError> {
        self.init.validate()?;
        self.fit.validate()?;
        if let Some(a) = &self.adaptive {
            a.validate()?;
        }
        let points = (self.init.cols + 1) * (self.init.rows + 1);
        if self.fit.iterations > 0 && points > self.fit.max_points {
            return Err(MeshError::TooLarge {
                points,
                limit: self.fit.max_points,
            });
        }
        Ok(())
    }
}
