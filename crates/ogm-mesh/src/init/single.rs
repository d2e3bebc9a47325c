//! The initial mesh of an object (paper Sec. 4.3): its boundary in four fitted sides
//! bounds a Coons patch, divided evenly in `(u, v)` and/or through the user's clicks,
//! coloured from the foreground estimate of the image.
//!
//! Without a mask (and without a guide boundary) the Coons patch is the whole frame.
//! The rules (corners, limits, warnings) are in `docs/init.md`.

use std::borrow::Cow;

use glam::{DVec2, DVec3};
use ogm_geom::{BezierSpline, CoonsPatch, Hermite, InvertOptions, Inverter};
use ogm_raster::{foreground_colors, inpaint, Connectivity, FillOptions};
use ogm_raster::{Image, Mask};

use super::boundary::{fit_boundary, trace_boundary, BoundaryFit};
use super::guides::{Guides, LineKind};
use super::options::{InitOptions, InitWarning, Initial, MAX_GRID_SIDE};
use crate::{GradientMesh, MeshError, MeshObject};

/// An evenly divided `cols × rows` mesh over the object (`object` mask, or the whole frame),
/// see [`initial_object`].
pub fn initial_mesh(
    image: &Image,
    object: Option<&Mask>,
    cols: usize,
    rows: usize,
) -> Result<GradientMesh, MeshError> {
    initial_object(image, object, cols, rows).map(|o| o.mesh)
}

/// [`initial_mesh`] with its boundary, ready for the fit: [`initial_object_with`] with
/// default options and no guides (warnings are dropped).
pub fn initial_object(
    image: &Image,
    object: Option<&Mask>,
    cols: usize,
    rows: usize,
) -> Result<MeshObject, MeshError> {
    let options = InitOptions {
        cols,
        rows,
        ..InitOptions::default()
    };
    initial_object_with(image, object, &Guides::default(), &options).map(|i| i.object)
}

/// The mask of the pixels whose centres lie inside `polygon` (even–odd rule, scanlines).
pub fn polygon_mask(width: usize, height: usize, polygon: &[DVec2]) -> Mask {
    let mut m = Mask::filled(width, height, false);
    let n = polygon.len();
    let mut xs = Vec::new();
    for y in 0..height {
        let yc = y as f64 + 0.5;
        xs.clear();
        for i in 0..n {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            if (a.y <= yc) != (b.y <= yc) {
                xs.push(a.x + (yc - a.y) / (b.y - a.y) * (b.x - a.x));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            // Pixel centres x + 0.5 in [pair[0], pair[1]).
            let x0 = (pair[0] - 0.5).ceil().max(0.0) as usize;
            let x1 = ((pair[1] - 0.5).ceil().max(0.0) as usize).min(width);
            for x in x0..x1 {
                m.set(x, y, true);
            }
        }
    }
    m
}

/// Checks a single-component object mask against the limits of `options`, fills its holes
/// (or refuses them), and returns the mask to use with the image to sample (inpainted in
/// the holes) and warnings.
pub(super) fn prepare_mask<'a>(
    image: &'a Image,
    mask: &Mask,
    options: &InitOptions,
    warnings: &mut Vec<InitWarning>,
) -> Result<(Mask, Cow<'a, Image>), MeshError> {
    if mask.is_empty() {
        return Err(MeshError::Object("the mask is empty".into()));
    }
    let comps = mask.components(Connectivity::Eight);
    if comps.len() > 1 {
        return Err(MeshError::Object(format!(
            "the mask has {} separate parts; one mesh covers one part (initial_objects makes \
             one mesh per part)",
            comps.len()
        )));
    }
    let holes = mask.holes();
    let mut rgb = match image.channels() {
        3 => Cow::Borrowed(image),
        _ => Cow::Owned(image.to_rgb()),
    };
    let mut m = mask.clone();
    if !holes.is_empty() {
        let pixels: usize = holes.iter().map(|h| h.area).sum();
        if !options.fill_holes {
            return Err(MeshError::Object(format!(
                "the mask has {} hole(s) ({pixels} px) and filling is refused; a gradient mesh \
                 cannot have holes (fill them, or split the object into parts without holes)",
                holes.len()
            )));
        }
        let filled = mask.fill_holes();
        rgb = Cow::Owned(inpaint(&rgb, &filled.minus(mask), &FillOptions::default())?);
        warnings.push(InitWarning::HolesFilled {
            holes: holes.len(),
            pixels,
        });
        m = filled;
    }
    let area = m.count();
    if area < options.min_area {
        return Err(MeshError::Object(format!(
            "the object has {area} px, fewer than the minimum of {} px",
            options.min_area
        )));
    }
    let depth = inscribed_radius(&m);
    if depth < options.min_thickness {
        return Err(MeshError::Object(format!(
            "the object is too thin: its inscribed radius is {depth:.1} px, less than {} px",
            options.min_thickness
        )));
    }
    if comps.regions()[0].touches_border {
        warnings.push(InitWarning::TouchesBorder);
    }
    Ok((m, rgb))
}

/// The radius of the largest disk inside `mask`: its greatest distance to the background
/// (pixels).
pub(super) fn inscribed_radius(mask: &Mask) -> f32 {
    mask.distance_to_background()
        .into_iter()
        .fold(0.0f32, f32::max)
}

/// The initial mesh of one object, with options and user guidance.
///
/// 1. The object: `mask` (one 8-connected part; holes filled and inpainted with a
///    warning, or refused), or `guides.boundary` rasterised, or (neither) the whole frame.
/// 2. Its boundary traced, smoothed, split into four sides at `guides.corners` or by the
///    automatic rule, each side fitted to `options.boundary.tolerance`
///    ([`fit_boundary`]); the sides bound a Coons patch.
/// 3. Mesh lines at `u = i/cols`, `v = j/rows`, plus one through each click
///    (`(u, v)` by [`Inverter`]; `U` clicks add `v = v_click`, `V` clicks `u = u_click`).
/// 4. Colours sampled bilinearly from the foreground estimate
///    ([`ogm_raster::foreground_colors`]), so points on the boundary take the object's
///    colour rather than a mix with the background; colour derivatives by monotone
///    interpolation along the mesh lines.
///
/// # Errors
/// [`MeshError::SizeMismatch`] for an empty image or a mask of another size;
/// [`MeshError::Object`] for an empty, several-part, too small or too thin object, refused
/// holes, a boundary that cannot be split, or sides too short for the grid;
/// [`MeshError::InvalidOption`] for options out of range ([`InitOptions::validate`]).
pub fn initial_object_with(
    image: &Image,
    mask: Option<&Mask>,
    guides: &Guides,
    options: &InitOptions,
) -> Result<Initial, MeshError> {
    let (w, h) = (image.width(), image.height());
    if w == 0 || h == 0 {
        return Err(MeshError::SizeMismatch("the image is empty".into()));
    }
    options.validate()?;
    let (cols, rows) = (options.cols, options.rows);
    if let Some(m) = mask {
        if m.width() != w || m.height() != h {
            return Err(MeshError::SizeMismatch(format!(
                "mask is {}x{}, image {w}x{h}",
                m.width(),
                m.height()
            )));
        }
    }
    let s = options.min_patch_size;
    let frame = mask.is_none() && guides.boundary.is_none();
    let auto = options.patch_extent.is_some();
    let mut warnings = Vec::new();
    let mut options = Cow::Borrowed(options);
    if frame && !auto && options.reduce_grid {
        // The most patches of at least `s` px a side of `len` px carries (at least one).
        let carried = |n: usize, len: usize| n.min(((len as f64 / s).floor() as usize).max(1));
        let to = (carried(cols, w), carried(rows, h));
        if to != (cols, rows) {
            warnings.push(InitWarning::GridReduced {
                from: (cols, rows),
                to,
            });
            let o = options.to_mut();
            (o.cols, o.rows) = to;
        }
    }
    let (cols, rows) = (options.cols, options.rows);
    if frame && !auto && ((w as f64) < s || (h as f64) < s) {
        return Err(MeshError::Object(format!(
            "the image is {w}x{h} px: a patch needs at least {s} px a side"
        )));
    }
    if frame && !auto && ((w as f64) < cols as f64 * s || (h as f64) < rows as f64 * s) {
        return Err(MeshError::Object(format!(
            "the image is {w}x{h} px, too small for {cols}x{rows} patches of at least {s} px: \
             use a coarser grid"
        )));
    }
    let options = options.as_ref();
    match (mask, &guides.boundary) {
        (Some(_), Some(_)) => Err(MeshError::Object(
            "give either a mask or a guide boundary, not both".into(),
        )),
        (None, None) => {
            if guides.corners.is_some() {
                return Err(MeshError::Object(
                    "corners need an object (a mask or a guide boundary)".into(),
                ));
            }
            let patch = CoonsPatch::rect(0.0, 0.0, w as f64, h as f64);
            let rgb = match image.channels() {
                3 => Cow::Borrowed(image),
                _ => Cow::Owned(image.to_rgb()),
            };
            finish(&rgb, patch, None, None, guides, options, warnings)
        }
        (Some(m), None) => {
            let (m, rgb) = prepare_mask(image, m, options, &mut warnings)?;
            from_prepared(&rgb, m, guides, options, warnings)
        }
        (None, Some(poly)) => {
            let m = polygon_mask(w, h, poly);
            if m.count() == 0 {
                return Err(MeshError::Guides(
                    "the boundary encloses no pixel centre: draw it at least a pixel across".into(),
                ));
            }
            let (m, rgb) = prepare_mask(image, &m, options, &mut warnings)?;
            let fit = fit_boundary(poly, guides.corners, &options.boundary)?;
            finish(
                &rgb,
                fit.patch.clone(),
                Some(fit),
                Some(m),
                guides,
                options,
                warnings,
            )
        }
    }
}

/// The initial object of a prepared mask (one part, holes filled; [`prepare_mask`]) on
/// `rgb` (3 channels, inpainted in the holes): its boundary traced and fitted, then
/// [`finish`].
pub(super) fn from_prepared(
    rgb: &Image,
    m: Mask,
    guides: &Guides,
    options: &InitOptions,
    warnings: Vec<InitWarning>,
) -> Result<Initial, MeshError> {
    let contour = trace_boundary(&m, &options.boundary.contour)?;
    let fit = fit_boundary(&contour, guides.corners, &options.boundary)?;
    finish(
        rgb,
        fit.patch.clone(),
        Some(fit),
        Some(m),
        guides,
        options,
        warnings,
    )
}

/// The mesh on a Coons patch: the grid (from `options`, or from the sides' lengths with
/// [`InitOptions::patch_extent`]), the side and fold checks, mesh lines and colours.
fn finish(
    rgb: &Image,
    patch: CoonsPatch,
    fit: Option<BoundaryFit>,
    used_mask: Option<Mask>,
    guides: &Guides,
    options: &InitOptions,
    mut warnings: Vec<InitWarning>,
) -> Result<Initial, MeshError> {
    let (w, h) = (rgb.width(), rgb.height());
    let s = options.min_patch_size;
    let (mut cols, mut rows) = (options.cols, options.rows);
    if let Some(extent) = options.patch_extent {
        // The grid from the object's size: its sides' lengths over the patch extent, at
        // least one patch and at most what the shorter of two opposite sides carries.
        let lengths = match &fit {
            Some(f) => side_lengths(f),
            None => [w as f64, h as f64, w as f64, h as f64],
        };
        (cols, rows) = grid_for_extent(lengths, extent, s);
        // The grid carries the outline (a split part of a ragged mask, given a 1×1 grid
        // for its share of the points, left its lobes unpainted): to the tolerance, or to
        // a hundredth of the object's size on a large one.
        if let (Some(t), Some(f)) = (options.border_tolerance, &fit) {
            let size = used_mask
                .as_ref()
                .map_or(0.0, |m| (m.count() as f64).sqrt());
            let t = t.max(size * InitOptions::BORDER_TOLERANCE_OF_SIZE);
            (cols, rows) = grid_carrying_outline(&f.patch, lengths, (cols, rows), t, s);
        }
    } else if let (true, Some(f)) = (options.reduce_grid, &fit) {
        // The grid is a most: what the shorter of two opposite sides carries.
        let [top, right, bottom, left] = side_lengths(f);
        let carried = |n: usize, a: f64, b: f64| n.min(((a.min(b) / s).floor() as usize).max(1));
        let to = (carried(cols, top, bottom), carried(rows, right, left));
        if to != (cols, rows) {
            warnings.push(InitWarning::GridReduced {
                from: (cols, rows),
                to,
            });
            (cols, rows) = to;
        }
    }
    if let Some(fit) = &fit {
        const NAMES: [&str; 4] = ["top", "right", "bottom", "left"];
        for (k, s) in fit.sides.iter().enumerate() {
            let len = s.spline.arc_length(1e-3);
            let patches = if k % 2 == 0 { cols } else { rows };
            if len < patches as f64 * options.min_patch_size {
                return Err(MeshError::SideTooShort {
                    side: NAMES[k],
                    length: len,
                    patches,
                    min_patch_size: options.min_patch_size,
                });
            }
            if s.max_error > options.boundary.tolerance {
                warnings.push(InitWarning::Tolerance {
                    side: NAMES[k],
                    max_error: s.max_error,
                });
            }
        }
        if let Some(fraction) = fold_check(&patch) {
            warnings.push(InitWarning::Folded { fraction });
        }
    }
    let (us, vs) = mesh_lines(&patch, cols, rows, guides, &mut warnings)?;
    let colors = match &used_mask {
        Some(m) => Cow::Owned(foreground_colors(rgb, m, &options.foreground)?.0),
        None => Cow::Borrowed(rgb),
    };
    let color_at = |p: DVec2| {
        let mut s = [0.0f32; 3];
        colors.sample_bilinear(p.x, p.y, &mut s);
        DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64)
    };
    let even = us.len() == cols + 1 && vs.len() == rows + 1;
    let mesh = if even {
        GradientMesh::even(&patch, cols, rows, color_at)?
    } else {
        GradientMesh::from_surface(&patch, &us, &vs, color_at)?
    };
    Ok(Initial {
        object: MeshObject::new(mesh, patch, us, vs),
        fit,
        mask: used_mask,
        source: None,
        warnings,
        part: None,
    })
}

/// The arc lengths of a boundary fit's sides: top, right, bottom, left.
pub(super) fn side_lengths(fit: &BoundaryFit) -> [f64; 4] {
    fit.sides.clone().map(|s| s.spline.arc_length(1e-3))
}

/// The grid `(cols, rows)` of a patch with side `lengths` (top, right, bottom, left) for a
/// patch extent of `extent` px: the mean of two opposite sides over the extent, rounded, at
/// least 1 and at most what the shorter of the two carries with patches of
/// `min_patch_size` px (and [`MAX_GRID_SIDE`]).
pub(crate) fn grid_for_extent(
    lengths: [f64; 4],
    extent: f64,
    min_patch_size: f64,
) -> (usize, usize) {
    let pick = |a: f64, b: f64| {
        let most = (a.min(b) / min_patch_size).floor().max(1.0);
        (((a + b) / 2.0 / extent).round()).clamp(1.0, most) as usize
    };
    (
        pick(lengths[0], lengths[2]).min(MAX_GRID_SIDE),
        pick(lengths[1], lengths[3]).min(MAX_GRID_SIDE),
    )
}

/// The grid, at least `(cols, rows)`, whose mesh border stays within `tolerance` px of
/// the Coons `patch`'s boundary (the object's fitted outline): along each side pair the
/// fewest patches `n` for which both sides pass, at most what the shorter side carries
/// with patches of `min_patch_size` px (and [`MAX_GRID_SIDE`]).
///
/// The mesh takes the surface's points and tangents at its grid lines
/// ([`GradientMesh::from_surface`]), so between `u_i` and `u_{i+1} = u_i + h` the top side
/// `T(u)` is drawn as the Hermite cubic
/// `H(t) = h₀₀(t)·T(u_i) + h₁₀(t)·h·T′(u_i) + h₀₁(t)·T(u_{i+1}) + h₁₁(t)·h·T′(u_{i+1})`
/// (Sec. 3.1; the other sides alike in `u` or `v`); the distance is the largest
/// `|H(t) − T(u_i + t·h)|` at 8 points a span, and more where a span holds several of the
/// side's Bézier segments.
pub(crate) fn grid_carrying_outline(
    patch: &CoonsPatch,
    lengths: [f64; 4],
    (cols, rows): (usize, usize),
    tolerance: f64,
    min_patch_size: f64,
) -> (usize, usize) {
    let strays = |side: &BezierSpline, n: usize| -> bool {
        let samples = 8.max(4 * side.num_segments() / n);
        let h = 1.0 / n as f64;
        (0..n).any(|i| {
            let (u0, u1) = (i as f64 * h, (i + 1) as f64 * h);
            let edge = Hermite::new(
                side.eval(u0),
                side.eval(u1),
                side.deriv(u0) * h,
                side.deriv(u1) * h,
            );
            (1..samples).any(|k| {
                let t = k as f64 / samples as f64;
                edge.eval(t).distance(side.eval(u0 + t * h)) > tolerance
            })
        })
    };
    let pick = |n: usize, a: &BezierSpline, b: &BezierSpline, la: f64, lb: f64| -> usize {
        let most = ((la.min(lb) / min_patch_size).floor() as usize).clamp(1, MAX_GRID_SIDE);
        (n..=most.max(n))
            .find(|&k| !strays(a, k) && !strays(b, k))
            .unwrap_or(most.max(n))
    };
    (
        pick(cols, patch.top(), patch.bottom(), lengths[0], lengths[2]),
        pick(rows, patch.right(), patch.left(), lengths[1], lengths[3]),
    )
}

/// The fraction of the parameter square where the Coons patch folds
/// (`det(∂C/∂u, ∂C/∂v) ≤ 0`), sampled at the 64 × 64 cell centres away from the corners,
/// if any sample there folds. Near a corner (`(u, v)` within [`CORNER_ZONE`] of it in
/// both coordinates) folds are expected and not counted: where a smooth boundary is split
/// the two sides are tangent at the corner, the determinant is 0 there, and the slightest
/// curvature difference between the sides makes it change sign in a sliver.
pub(super) fn fold_check(patch: &CoonsPatch) -> Option<f64> {
    let n = 64;
    let mut folded = 0;
    let mut checked = 0;
    let near = |t: f64| !(CORNER_ZONE..=1.0 - CORNER_ZONE).contains(&t);
    let ts: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) / n as f64).collect();
    let derivs = patch.derivs_on_grid(&ts, &ts);
    for (j, &v) in ts.iter().enumerate() {
        for (i, &u) in ts.iter().enumerate() {
            if near(u) && near(v) {
                continue;
            }
            checked += 1;
            let (du, dv) = derivs[j * n + i];
            if du.perp_dot(dv) <= 0.0 {
                folded += 1;
            }
        }
    }
    (folded > 0).then_some(folded as f64 / checked as f64)
}

/// Parameter distance from a corner within which `fold_check` ignores folds.
pub const CORNER_ZONE: f64 = 0.125;

/// Mesh-line parameters: the even ones and one per click direction (clicks closer than
/// `1/(4·(n + 4))` in parameter to an existing line, `n` the number of patches in that
/// direction so far, are ignored with a warning).
fn mesh_lines(
    patch: &CoonsPatch,
    cols: usize,
    rows: usize,
    guides: &Guides,
    warnings: &mut Vec<InitWarning>,
) -> Result<(Vec<f64>, Vec<f64>), MeshError> {
    let mut us: Vec<f64> = (0..=cols).map(|i| i as f64 / cols as f64).collect();
    let mut vs: Vec<f64> = (0..=rows).map(|j| j as f64 / rows as f64).collect();
    if guides.clicks.is_empty() {
        return Ok((us, vs));
    }
    let inv = Inverter::new(
        patch,
        &InvertOptions {
            tolerance: 1e-6,
            ..InvertOptions::default()
        },
    )?;
    let min_gap = |k: &[f64]| 0.25 / (k.len() - 1 + 4) as f64;
    for c in &guides.clicks {
        let (u, v) = match inv.invert(c.at) {
            Ok(uv) => uv,
            Err(e) => {
                warnings.push(InitWarning::ClickIgnored {
                    at: c.at,
                    reason: e.to_string(),
                });
                continue;
            }
        };
        let mut add = |k: &mut Vec<f64>, t: f64| {
            let gap = min_gap(k);
            if k.iter().any(|&x| (x - t).abs() < gap) {
                warnings.push(InitWarning::ClickIgnored {
                    at: c.at,
                    reason: format!("parameter {t:.3} is within {gap:.3} of an existing line"),
                });
            } else {
                k.push(t);
                k.sort_by(f64::total_cmp);
            }
        };
        match c.kind {
            LineKind::U => add(&mut vs, v),
            LineKind::V => add(&mut us, u),
            LineKind::UV => {
                add(&mut vs, v);
                add(&mut us, u);
            }
        }
    }
    Ok((us, vs))
}

#[cfg(test)]
mod tests {
    use kurbo::{CubicBez, Point};

    use super::*;

    /// The largest distance between a side and its mesh border at `n` even patches,
    /// sampled densely (64 points a span), independently of `grid_carrying_outline`.
    fn stray(side: &BezierSpline, n: usize) -> f64 {
        let h = 1.0 / n as f64;
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let u0 = i as f64 * h;
            let edge = Hermite::new(
                side.eval(u0),
                side.eval(u0 + h),
                side.deriv(u0) * h,
                side.deriv(u0 + h) * h,
            );
            for k in 0..=64 {
                let t = k as f64 / 64.0;
                worst = worst.max(edge.eval(t).distance(side.eval(u0 + t * h)));
            }
        }
        worst
    }

    #[test]
    fn a_wavy_side_gets_the_fewest_patches_that_follow_it() {
        // A 200 × 60 px patch whose top is four waves of ±10 px; the other sides straight.
        let half = |k: usize| {
            let (x0, s) = (25.0 * k as f64, if k % 2 == 0 { -13.3 } else { 13.3 });
            CubicBez::new(
                Point::new(x0, 0.0),
                Point::new(x0 + 25.0 / 3.0, s),
                Point::new(x0 + 50.0 / 3.0, s),
                Point::new(x0 + 25.0, 0.0),
            )
        };
        let top = BezierSpline::try_new((0..8).map(half).collect()).unwrap();
        let line = |a: (f64, f64), b: (f64, f64)| {
            BezierSpline::line(DVec2::new(a.0, a.1), DVec2::new(b.0, b.1))
        };
        let patch = CoonsPatch::try_new(
            top.clone(),
            line((200.0, 0.0), (200.0, 60.0)),
            line((0.0, 60.0), (200.0, 60.0)),
            line((0.0, 0.0), (0.0, 60.0)),
            1e-9,
        )
        .unwrap();
        let lengths = [top.arc_length(1e-3), 60.0, 200.0, 60.0];
        for tolerance in [1.0, 2.0, 4.0] {
            let (cols, rows) = grid_carrying_outline(&patch, lengths, (1, 1), tolerance, 2.0);
            assert_eq!(rows, 1, "straight sides need no more rows");
            assert!(
                stray(&top, cols) <= tolerance * 1.01,
                "{cols} cols at {tolerance} px"
            );
            assert!(
                stray(&top, cols - 1) > tolerance,
                "{} cols would do at {tolerance} px",
                cols - 1
            );
            // A finer grid asked for is a least (the stray need not fall with every patch
            // more: the waves and the spans go in and out of phase).
            let (c, r) = grid_carrying_outline(&patch, lengths, (cols + 3, 2), tolerance, 2.0);
            assert!(c >= cols + 3 && r == 2, "{c}x{r}");
            assert!(
                stray(&top, c) <= tolerance * 1.01,
                "{c} cols at {tolerance} px"
            );
        }
        // A rectangle's sides are followed by any grid.
        let rect = CoonsPatch::rect(0.0, 0.0, 200.0, 60.0);
        let l = [200.0, 60.0, 200.0, 60.0];
        assert_eq!(grid_carrying_outline(&rect, l, (1, 1), 0.5, 2.0), (1, 1));
        // A span on each of the side's cubics draws it exactly (the Hermite cubic of a
        // cubic's ends and tangents is that cubic).
        assert_eq!(
            grid_carrying_outline(&patch, lengths, (1, 1), 1e-6, 2.0).0,
            8
        );
        // At most what the shorter side carries with patches of the smallest size.
        assert_eq!(
            grid_carrying_outline(&patch, lengths, (1, 1), 1e-6, 40.0).0,
            5
        );
    }
}
