//! The fit: optimised gradient meshes by coarse-to-fine sparse Levenberg–Marquardt
//! (paper Sec. 4.1). `docs/fit.md` gives the conventions.

mod energy;
mod field;
mod layout;
mod lin;
mod lines;
mod outline;
#[cfg(test)]
mod tests;

use std::ops::ControlFlow;

use ogm_raster::{GradientOptions, GradientPyramid, Image, Pyramid, PyramidOptions};
use ogm_solve::{Iteration, LevenbergMarquardt, Options, Termination, Workspace};

use self::energy::Energy;
pub use self::field::{Field, LevelField, ValueField};
use self::layout::Layout;
pub use self::lines::VectorLines;
use self::outline::OutlineField;
use crate::{GradientMesh, MeshError, MeshObject};

/// Options of [`fit`]; [`FitOptions::DEFAULT`] gives each field's default, and
/// [`FitOptions::validate`] their ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Most LM iterations per pyramid level, 0 to [`MAX_ITERATIONS`]; 0 returns the
    /// initial mesh. Default 10. With free colours every level takes
    /// [`FREE_COLOR_SHARE`] of it ([`level_iterations`]).
    pub iterations: usize,
    /// Smoothness weight `λ ≥ 0` (Eq. 5). Default 50, the paper's.
    pub lambda: f64,
    /// Vector-line weight `β ≥ 0` (Eq. 6). Default 20, the paper's. Used only by
    /// [`fit_with_lines`].
    pub beta: f64,
    /// Colours as unknowns instead of `c = I(x, y)`. Default false.
    pub free_colors: bool,
    /// Pyramid levels, 1 to [`MAX_LEVELS`] (coarsest first in the solve); `None` (the
    /// default) picks [`default_levels`].
    pub levels: Option<usize>,
    /// σ > 0 of the derivative-of-Gaussian image gradient, pixels of each level. Default 1.
    pub gradient_sigma: f32,
    /// Most control points of a mesh the fit takes on, a resource limit: the sparse
    /// Cholesky factor grows faster than the mesh (measured peak memory of `ogm vectorize`
    /// on the 600×400 sample: 36 MB at 11×11 points, 400 MB at 51×51, 1.4 GB at 101×101,
    /// 2.5 GB at 151×101; `docs/reliability.md`). Default 10,201 (a 100×100 grid), about
    /// 1.5 GB.
    pub max_points: usize,
    /// The size `(width, height)` of the frame that the fitted image is a window of, if it
    /// is one: the smoothness and vector-line weights are normalised by the frame's
    /// diagonal `D` (Eq. 5, `energy` module docs), and [`default_levels`] halves while the
    /// frame's shorter side allows, so that an object fitted in a window of a photo is
    /// fitted as on the whole photo. `None` (the default): the image's own size.
    pub frame_size: Option<(usize, usize)>,
    /// Weight `μ ≥ 0` of the outline term (`docs/fit.md`, *The outline term*): the mesh's
    /// border edges held on the object's outline, `½·μ·(1/N_o)·Σ (d/D)²` over `N_o`
    /// samples of the border edges, `d` their distance to the outline and `D` the frame's
    /// diagonal. 0 turns it off; a mesh whose sides are straight lines (the frame's) has
    /// none. Default [`OUTLINE_WEIGHT`].
    pub outline: f64,
}

/// The default [`FitOptions::outline`].
pub const OUTLINE_WEIGHT: f64 = 3000.0;

/// The initial LM damping of every level of a fit with free colours (`docs/fit.md`,
/// Levels). Their colours enter the residual linearly, and the step limit keeps the
/// geometry's steps from folding the mesh, so they start near Gauss–Newton steps, where a
/// fit with sampled colours starts every level at damping 1.
pub const FREE_COLOR_DAMPING: f64 = 0.1;

/// The share of [`FitOptions::iterations`] that every level takes when the colours are
/// unknowns (`docs/fit.md`, Levels): started at [`FREE_COLOR_DAMPING`], they converge in
/// fewer steps.
pub const FREE_COLOR_SHARE: f64 = 0.6;

/// The most LM iterations at a level: [`FitOptions::iterations`], or, in a fit with free
/// colours, ⌈[`FREE_COLOR_SHARE`] · it⌉.
pub fn level_iterations(opts: &FitOptions) -> usize {
    if opts.free_colors {
        (opts.iterations as f64 * FREE_COLOR_SHARE).ceil() as usize
    } else {
        opts.iterations
    }
}

/// The initial LM damping at a level: 1 (full Gauss–Newton steps from a fresh mesh mostly
/// fold it), or, in a fit with free colours, [`FREE_COLOR_DAMPING`].
pub fn level_damping(opts: &FitOptions) -> f64 {
    if opts.free_colors {
        FREE_COLOR_DAMPING
    } else {
        1.0
    }
}

/// The most LM iterations per level [`FitOptions::validate`] accepts.
pub const MAX_ITERATIONS: usize = 1000;

/// The most pyramid levels [`FitOptions::validate`] accepts.
pub const MAX_LEVELS: usize = 8;

impl FitOptions {
    /// The defaults (each field's doc names its own).
    pub const DEFAULT: Self = Self {
        iterations: 10,
        lambda: 50.0,
        beta: 20.0,
        free_colors: false,
        levels: None,
        gradient_sigma: 1.0,
        max_points: 10_201,
        frame_size: None,
        outline: OUTLINE_WEIGHT,
    };

    /// Checks every field against its range (field docs).
    ///
    /// # Errors
    /// [`MeshError::InvalidOption`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), MeshError> {
        let weight = |w: f64| w.is_finite() && w >= 0.0;
        if self.iterations > MAX_ITERATIONS {
            return Err(MeshError::invalid_option(
                "fit.iterations",
                self.iterations,
                "must be 0 to 1000",
            ));
        }
        if !weight(self.lambda) {
            return Err(MeshError::invalid_option(
                "fit.lambda",
                self.lambda,
                "must be a finite number >= 0",
            ));
        }
        if !weight(self.outline) {
            return Err(MeshError::invalid_option(
                "fit.outline",
                self.outline,
                "must be a finite number >= 0",
            ));
        }
        if !weight(self.beta) {
            return Err(MeshError::invalid_option(
                "fit.beta",
                self.beta,
                "must be a finite number >= 0",
            ));
        }
        if let Some(n) = self.levels {
            if !(1..=MAX_LEVELS).contains(&n) {
                return Err(MeshError::invalid_option("fit.levels", n, "must be 1 to 8"));
            }
        }
        if self.max_points < 4 {
            return Err(MeshError::invalid_option(
                "fit.max_points",
                self.max_points,
                "must be at least 4",
            ));
        }
        if let Some((w, h)) = self.frame_size {
            if w == 0 || h == 0 {
                return Err(MeshError::invalid_option(
                    "fit.frame_size",
                    format!("{w}x{h}"),
                    "must have both sides at least 1",
                ));
            }
        }
        if !(self.gradient_sigma.is_finite() && self.gradient_sigma > 0.0) {
            return Err(MeshError::invalid_option(
                "fit.gradient_sigma",
                self.gradient_sigma,
                "must be a finite number > 0",
            ));
        }
        Ok(())
    }
}

impl Default for FitOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The most pixels of the finest level the fit builds gradient planes for (nine floats a
/// pixel): larger images are fitted from the first pyramid level at or below it, and only
/// their final point colours come from full resolution (`docs/fit.md`, Large images).
pub const MAX_FIT_PIXELS: usize = 16 << 20;

/// The finest pyramid level the fit uses on a `w × h` image: the first whose
/// `⌈w/2^k⌉ × ⌈h/2^k⌉` pixels are at most [`MAX_FIT_PIXELS`] (0 for all but huge images).
pub fn finest_level(w: usize, h: usize) -> usize {
    let mut k = 0;
    while w.div_ceil(1 << k) * h.div_ceil(1 << k) > MAX_FIT_PIXELS {
        k += 1;
    }
    k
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
///
/// # Errors
/// [`MeshError::InvalidOption`] for options out of range ([`FitOptions::validate`]),
/// [`MeshError::BorderMismatch`] for an inconsistent object, [`MeshError::BadStart`] for
/// a starting mesh that folds or is not finite, [`MeshError::Solve`] if the solver fails.
pub fn fit_with_lines(
    object: &MeshObject,
    image: &Image,
    colors: Option<&Image>,
    lines: &VectorLines,
    opts: &FitOptions,
    observer: impl FnMut(Progress<'_>) -> ControlFlow<()>,
) -> Result<(MeshObject, Vec<LevelReport>), MeshError> {
    fit_sharing(object, image, colors, None, lines, opts, observer)
}

/// [`fit_with_lines`], sampling `image` through `pyramid` if given: one that
/// [`fit_pyramid`] built of this very `image` for at least the levels this mesh wants
/// ([`fit_levels`]), shared by the fits of several meshes on one image (the parts of a
/// split object). The result is the same as with a pyramid of its own.
pub(crate) fn fit_sharing(
    object: &MeshObject,
    image: &Image,
    colors: Option<&Image>,
    pyramid: Option<&GradientPyramid>,
    lines: &VectorLines,
    opts: &FitOptions,
    observer: impl FnMut(Progress<'_>) -> ControlFlow<()>,
) -> Result<(MeshObject, Vec<LevelReport>), MeshError> {
    opts.validate()?;
    let points = object.mesh.points().len();
    if opts.iterations > 0 && points > opts.max_points {
        return Err(MeshError::TooLarge {
            points,
            limit: opts.max_points,
        });
    }
    if opts.iterations == 0 {
        Layout::new(object.mesh.cols(), object.mesh.rows(), opts.free_colors).pack(object)?;
        return Ok((object.clone(), Vec::new()));
    }
    let levels = fit_levels(image.width(), image.height(), &object.mesh, opts);
    let own;
    let pyramid = match pyramid {
        Some(p) => p,
        None => {
            own = fit_pyramid(image, levels, opts)?;
            &own
        }
    };
    let color_pyramid = match colors {
        Some(c) => Some(fit_pyramid(c, levels, opts)?),
        None => None,
    };
    fit_on_pyramids(
        object,
        image,
        colors,
        pyramid,
        color_pyramid.as_ref(),
        levels,
        lines,
        opts,
        observer,
    )
}

/// The pyramid levels [`fit_with_lines`] fits `mesh` on a `w × h` image with: `opts.levels`
/// or [`default_levels`] (of the frame, [`FitOptions::frame_size`]), and at least one level
/// at or above [`finest_level`] (of the image).
pub(crate) fn fit_levels(w: usize, h: usize, mesh: &GradientMesh, opts: &FitOptions) -> usize {
    let (fw, fh) = opts.frame_size.unwrap_or((w, h));
    opts.levels
        .unwrap_or_else(|| default_levels(fw, fh, mesh))
        .max(finest_level(w, h) + 1)
}

/// The gradient pyramid [`fit_with_lines`] samples `image` from, with `levels` levels.
/// A pyramid's level `k` does not depend on how many levels it has, so one built for the
/// most levels that several meshes want serves each of them.
pub(crate) fn fit_pyramid(
    image: &Image,
    levels: usize,
    opts: &FitOptions,
) -> Result<GradientPyramid, MeshError> {
    let pyr_opts = PyramidOptions {
        levels,
        ..PyramidOptions::default()
    };
    let grad = GradientOptions {
        sigma: opts.gradient_sigma,
        ..GradientOptions::default()
    };
    let finest = finest_level(image.width(), image.height());
    Ok(GradientPyramid::new_from(image, &pyr_opts, &grad, finest)?)
}

/// [`fit_with_lines`] on pyramids already built ([`fit_pyramid`], with at least `levels`
/// levels where the image allows): the coarse-to-fine fit over the first `levels` levels.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit_on_pyramids(
    object: &MeshObject,
    image: &Image,
    colors: Option<&Image>,
    pyramid: &GradientPyramid,
    color_pyramid: Option<&GradientPyramid>,
    levels: usize,
    lines: &VectorLines,
    opts: &FitOptions,
    mut observer: impl FnMut(Progress<'_>) -> ControlFlow<()>,
) -> Result<(MeshObject, Vec<LevelReport>), MeshError> {
    let (w, h) = opts.frame_size.unwrap_or((image.width(), image.height()));
    let layout = Layout::new(object.mesh.cols(), object.mesh.rows(), opts.free_colors);
    let diagonal = ((w * w + h * h) as f64).sqrt();
    let mut x = layout.pack(object)?;
    let mut reports = Vec::new();
    // The unknowns carry over from level to level (they are in level-0 units); each level
    // fixes its own sampling from the mesh as it stands.
    let mut stopped = false;
    // Every level's system has the mesh's pattern: one symbolic analysis for all.
    let mut workspace = Workspace::default();
    // The outline's distance field, the same at every level (level-0 units).
    let mu = opts.outline;
    let outline = match mu > 0.0 {
        true => OutlineField::new(&object.boundary),
        false => None,
    };
    for level in (pyramid.finest()..pyramid.len().min(levels)).rev() {
        let scale = Pyramid::scale(level);
        let field = LevelField {
            image: pyramid.level(level),
            scale,
        };
        let cfield = color_pyramid.map(|p| LevelField {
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
            outline.as_ref().map(|f| (f, mu)),
        );
        energy
            .diagnose(&x)
            .map_err(|problem| MeshError::BadStart { level, problem })?;
        let solver = LevenbergMarquardt::new(Options {
            max_iterations: level_iterations(opts),
            initial_damping: level_damping(opts),
            // The factorisation splits over rayon's pool; its results are bit-identical
            // for any thread count (ogm-solve's guarantee), so the fit stays deterministic.
            linear_solver_threads: 0,
            // Steps are mostly accepted (94 % on a photo's region meshes): a trial is judged
            // by the normal equations built there, kept if accepted (`docs/solver.md`).
            normal_equations_on_trial: true,
            ..Options::default()
        });
        let report = solver.solve_in(&mut energy, &mut x, &mut workspace, |it: &Iteration| {
            let flow = observer(Progress {
                level,
                iteration: it,
            });
            if flow.is_break() {
                stopped = true;
            }
            flow
        })?;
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
    // Colours c = I(x, y) from the full-resolution image (its level 0, or the image
    // itself where level 0 was not built).
    let full = ValueField {
        image: colors.unwrap_or(image),
    };
    let mesh = if pyramid.finest() == 0 {
        let fine = LevelField {
            image: pyramid.level(0),
            scale: 1.0,
        };
        let cfine = color_pyramid.map(|p| LevelField {
            image: p.level(0),
            scale: 1.0,
        });
        let cf: &dyn Field = cfine.as_ref().map_or(&fine, |c| c as &dyn Field);
        layout.unpack(&x, &object.boundary, cf)
    } else {
        layout.unpack(&x, &object.boundary, &full)
    };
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
