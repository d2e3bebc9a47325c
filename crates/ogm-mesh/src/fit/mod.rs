//! The fit: optimised gradient meshes by coarse-to-fine sparse Levenberg–Marquardt
//! (paper Sec. 4.1). `docs/fit.md` gives the conventions.

mod energy;
mod field;
mod layout;
mod lin;
mod lines;
#[cfg(test)]
mod tests;

use std::ops::ControlFlow;

use ogm_raster::{GradientOptions, GradientPyramid, Image, Pyramid, PyramidOptions};
use ogm_solve::{Iteration, LevenbergMarquardt, Options, Termination};

use self::energy::Energy;
pub use self::field::{Field, LevelField};
use self::layout::Layout;
pub use self::lines::VectorLines;
use crate::{MeshError, MeshObject};

/// Options of [`fit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Most LM iterations per pyramid level; 0 returns the initial mesh.
    pub iterations: usize,
    /// Smoothness weight `λ` (Eq. 5); the paper's default is 50.
    pub lambda: f64,
    /// Vector-line weight `β` (Eq. 6); the paper's default is 20. Used only by
    /// [`fit_with_lines`].
    pub beta: f64,
    /// Colours as unknowns instead of `c = I(x, y)`.
    pub free_colors: bool,
    /// Pyramid levels (coarsest first in the solve); `None` picks [`default_levels`].
    pub levels: Option<usize>,
    /// σ of the derivative-of-Gaussian image gradient, pixels of each level.
    pub gradient_sigma: f32,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            iterations: 10,
            lambda: 50.0,
            beta: 20.0,
            free_colors: false,
            levels: None,
            gradient_sigma: 1.0,
        }
    }
}

/// The smallest median patch extent, in pixels of a level, that the default pyramid
/// still fits at.
pub const MIN_PATCH_PIXELS: f64 = 8.0;

/// The default number of pyramid levels for `mesh` on a `w × h` image: halve the image
/// while the coarsest level stays at least 64 pixels across and the mesh's median patch
/// extent there stays at least [`MIN_PATCH_PIXELS`], at most 5 levels. A patch smaller
/// than that has too few pixels to say where its interior goes, and every level costs the
/// solver the same (it factors the whole mesh's system), so such levels cost time for
/// nothing.
pub fn default_levels(w: usize, h: usize, mesh: &crate::GradientMesh) -> usize {
    let mut extents: Vec<f64> = (0..mesh.rows())
        .flat_map(|r| (0..mesh.cols()).map(move |c| (c, r)))
        .map(|(c, r)| energy::patch_extent(mesh, c, r))
        .collect();
    extents.sort_by(f64::total_cmp);
    let median = extents.get(extents.len() / 2).copied().unwrap_or(0.0);
    let mut n = 1;
    while n < 5 && (w.min(h) >> n) >= 64 && median / f64::from(1u32 << n) >= MIN_PATCH_PIXELS {
        n += 1;
    }
    n
}

/// What the fit did at one level.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelReport {
    /// Pyramid level (0 = full resolution).
    pub level: usize,
    /// LM iterations run.
    pub iterations: usize,
    /// Energy before the level's solve.
    pub initial_cost: f64,
    /// Energy after.
    pub final_cost: f64,
    /// Why the solve stopped.
    pub termination: Termination,
}

/// Progress of the fit, given to the observer after each LM iteration.
#[derive(Clone, Copy, Debug)]
pub struct Progress<'a> {
    /// Pyramid level.
    pub level: usize,
    /// The solver's iteration record.
    pub iteration: &'a Iteration,
}

/// Fits `object`'s mesh to `image` (RGB or RGBA; alpha ignored), coarse to fine. Point
/// colours are sampled from `colors` (e.g. a foreground estimate near object borders) or,
/// if `None`, from the image.
pub fn fit(
    object: &MeshObject,
    image: &Image,
    colors: Option<&Image>,
    opts: &FitOptions,
    observer: impl FnMut(Progress<'_>) -> ControlFlow<()>,
) -> Result<(MeshObject, Vec<LevelReport>), MeshError> {
    fit_with_lines(object, image, colors, &VectorLines::none(), opts, observer)
}

/// [`fit`] guided by the user's vector lines (paper Sec. 4.2: the `E''` term, Eq. 6, with
/// weight [`FitOptions::beta`]).
pub fn fit_with_lines(
    object: &MeshObject,
    image: &Image,
    colors: Option<&Image>,
    lines: &VectorLines,
    opts: &FitOptions,
    mut observer: impl FnMut(Progress<'_>) -> ControlFlow<()>,
) -> Result<(MeshObject, Vec<LevelReport>), MeshError> {
    let (w, h) = (image.width(), image.height());
    let levels = opts
        .levels
        .unwrap_or_else(|| default_levels(w, h, &object.mesh));
    let pyr_opts = PyramidOptions {
        levels,
        ..PyramidOptions::default()
    };
    let grad = GradientOptions {
        sigma: opts.gradient_sigma,
        ..GradientOptions::default()
    };
    let layout = Layout::new(object.mesh.cols(), object.mesh.rows(), opts.free_colors);
    let diagonal = ((w * w + h * h) as f64).sqrt();
    let mut x = layout.pack(object)?;
    let mut reports = Vec::new();
    if opts.iterations == 0 {
        return Ok((object.clone(), reports));
    }
    let err = |e: ogm_raster::RasterError| MeshError::SizeMismatch(e.to_string());
    let pyramid = GradientPyramid::new(image, &pyr_opts, &grad).map_err(err)?;
    let color_pyramid = match colors {
        Some(c) => Some(GradientPyramid::new(c, &pyr_opts, &grad).map_err(err)?),
        None => None,
    };
    // The unknowns carry over from level to level (they are in level-0 units); each level
    // fixes its own sampling from the mesh as it stands.
    let mut stopped = false;
    for level in (0..pyramid.len()).rev() {
        let scale = Pyramid::scale(level);
        let field = LevelField {
            image: pyramid.level(level),
            scale,
        };
        let cfield = color_pyramid.as_ref().map(|p| LevelField {
            image: p.level(level),
            scale,
        });
        let cf: &dyn Field = cfield.as_ref().map_or(&field, |c| c as &dyn Field);
        let mesh = layout.unpack(&x, &object.boundary, cf);
        let mut energy = Energy::new(
            &layout,
            &object.boundary,
            &field,
            cf,
            &mesh,
            scale,
            opts.lambda,
            diagonal,
            lines,
            opts.beta,
        );
        energy.diagnose(&x).map_err(|why| {
            MeshError::Grid(format!("cannot fit this mesh at level {level}: {why}"))
        })?;
        let solver = LevenbergMarquardt::new(Options {
            max_iterations: opts.iterations,
            // Full Gauss–Newton steps from a fresh mesh mostly fold it: start damped.
            initial_damping: 1.0,
            // The factorisation splits over rayon's pool; its results are bit-identical
            // for any thread count (ogm-solve's guarantee), so the fit stays deterministic.
            linear_solver_threads: 0,
            ..Options::default()
        });
        let report = solver
            .solve_with_observer(&mut energy, &mut x, |it: &Iteration| {
                let flow = observer(Progress {
                    level,
                    iteration: it,
                });
                if flow.is_break() {
                    stopped = true;
                }
                flow
            })
            .map_err(|e| MeshError::Grid(format!("the solver failed: {e}")))?;
        reports.push(LevelReport {
            level,
            iterations: report.iterations,
            initial_cost: report.initial_cost,
            final_cost: report.final_cost,
            termination: report.termination,
        });
        if stopped {
            break;
        }
    }
    // Colours c = I(x, y) from the full-resolution image.
    let fine = LevelField {
        image: pyramid.level(0),
        scale: 1.0,
    };
    let cfine = color_pyramid.as_ref().map(|p| LevelField {
        image: p.level(0),
        scale: 1.0,
    });
    let cf: &dyn Field = cfine.as_ref().map_or(&fine, |c| c as &dyn Field);
    let mesh = layout.unpack(&x, &object.boundary, cf);
    let [us, us_bottom, vs, vs_right] = layout.border_params(&x);
    Ok((
        MeshObject {
            mesh,
            boundary: object.boundary.clone(),
            us,
            vs,
            us_bottom,
            vs_right,
        },
        reports,
    ))
}
