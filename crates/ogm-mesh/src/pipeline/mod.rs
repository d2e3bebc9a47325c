//! The whole vectorization as one call: [`vectorize`] takes an image, the objects to mesh
//! ([`Objects`]), the user's [`Guides`] and one [`VectorizeOptions`] value, and returns
//! the fitted [`Artwork`] with a report per object ([`Vectorization`]).
//!
//! The steps, each documented where it lives:
//!
//! 1. **Objects** (`docs/init.md`): the masks given, one mask per label of a label image,
//!    the image's alpha channel ([`Objects::Auto`], when it cuts an object out), or the
//!    whole frame; every 8-connected part of a mask is one object, in paint order.
//! 2. **Initial meshes** ([`initial_objects`](crate::initial_objects)): boundary, four sides, Coons patch, colours.
//!    Each masked object is initialised and fitted in its own window of the image (its
//!    bounding box and a margin, `docs/init.md`, Windows), fitted as on the frame
//!    ([`FitOptions::frame_size`](crate::fit::FitOptions::frame_size)), and its mesh moved
//!    back onto the frame: the work follows the objects, not the frame.
//! 3. **Fit targets.** An object's pixels at its border mix with the background, so a
//!    masked object is fitted to (and takes its point colours from) the foreground
//!    estimate ([`ogm_raster::foreground_colors`] with [`InitOptions::foreground`]), as the
//!    paper does with coherent matting. It is estimated on the image as it is, not on the
//!    image inpainted in the mask's holes that the initial colours came from: the mesh
//!    covers the holes and is judged on their real pixels.
//! 4. **The fit** ([`fit::fit_with_lines`], `docs/fit.md`) of every object, guided by the
//!    guides' vector lines; objects are fitted in parallel (rayon), and the result is the
//!    same bytes for any thread count.
//! 5. **Adaptive refinement** (with [`VectorizeOptions::adaptive`]): mesh lines inserted
//!    where the residual is largest, warm re-fits, until a target PSNR, a point budget or
//!    a too-small gain (`adaptive` module docs).
//!
//! [`vectorize_within_size`] runs it within a size budget in the caller's measure (e.g.
//! the `.ogm` bytes), by point budgets (`size` module docs).
//!
//! [`InitOptions::foreground`]: crate::InitOptions::foreground

mod adaptive;
mod options;
mod regions;
mod report;
mod size;

use std::borrow::Cow;
use std::ops::ControlFlow;
use std::time::Instant;

use glam::DVec2;
use ogm_geom::BezierSpline;
use ogm_raster::{foreground_colors, Connectivity, GradientPyramid, Image, Mask, PixelRect};
use rayon::prelude::*;

pub use self::adaptive::{AdaptiveOptions, AdaptiveReport, StopReason, REACH_MARGIN, SLOW_GAIN};
pub use self::options::VectorizeOptions;
pub use self::regions::{ArtworkRefinement, RegionReport};
pub use self::report::{ObjectReport, Vectorization};
pub use self::size::{vectorize_within_size, SizeRefinement, SizeRun, MAX_SIZE_RUNS};
use crate::fit::{self, VectorLines};
use crate::init::{initial_objects_from, LabelMap, PlacedMask, OBJECT_MARGIN};
use crate::{
    Artwork, GradientMesh, Guides, InitOptions, InitWarning, Initial, MeshError, MeshObject,
    ObjectSource, RegionOptions,
};

/// What to vectorize in the image.
#[derive(Clone, Copy, Debug, Default)]
pub enum Objects<'a> {
    /// The image's alpha channel as the object mask if it has one that cuts an object out
    /// ([`alpha_cutout`]: transparent parts larger than specks) and the guides give no
    /// boundary, otherwise the whole frame.
    #[default]
    Auto,
    /// The whole frame (or the guides' boundary), whatever the alpha channel says.
    Frame,
    /// Object masks, the size of the image, in paint order (later ones paint over earlier
    /// ones); each 8-connected part of a mask is one object.
    Masks(&'a [Mask]),
    /// A label image, the size of the image: one mask per non-zero label, in increasing
    /// label order ([`masks_from_labels`](crate::masks_from_labels)).
    Labels(&'a Image),
    /// The whole photo, no mask needed: a background mesh over the frame and one mesh per
    /// region of coherent colour, layered (`regions` module, `docs/regions.md`). Guides
    /// are refused: they are drawn on one object.
    Regions(&'a RegionOptions),
}

/// Something the pipeline tells its observer while it works.
#[derive(Clone, Copy, Debug)]
#[non_exhaustive]
pub enum Event<'a> {
    /// The initial meshes are built: `objects` of them will be fitted.
    Initialised {
        /// How many objects.
        objects: usize,
    },
    /// One LM iteration of one object's fit ended.
    Iteration {
        /// The object (index in paint order).
        object: usize,
        /// The fit's progress record.
        progress: fit::Progress<'a>,
    },
    /// A step of the adaptive refinement ended ([`AdaptiveOptions`]). For a photo cut into
    /// regions ([`Objects::Regions`]) it is an artwork made: `object` 0, `step` the
    /// artwork's number (the detail's is 0), and the whole artwork's points and PSNR, kept
    /// or not.
    Refined {
        /// The object (index in paint order).
        object: usize,
        /// Steps kept so far.
        step: usize,
        /// The mesh's points now.
        points: usize,
        /// The PSNR on the object now, dB.
        psnr: f64,
    },
    /// One object's fit ended (for a photo cut into regions, also a region mesh left
    /// unfitted because it could not pay for its points: `RegionReport::unfitted`).
    Fitted {
        /// The object (index in paint order).
        object: usize,
    },
}

/// What [`fit_initial`] tells its observer.
#[derive(Clone, Copy, Debug)]
#[non_exhaustive]
pub enum ObjectEvent<'a> {
    /// One LM iteration of the fit ended.
    Iteration(fit::Progress<'a>),
    /// A step of the adaptive refinement ended.
    Refined {
        /// Steps kept so far.
        step: usize,
        /// The mesh's points now.
        points: usize,
        /// The PSNR on the object now, dB.
        psnr: f64,
    },
}

impl<'a> ObjectEvent<'a> {
    /// The same event as [`vectorize`] tells it, for the object at `object` in paint order.
    fn of_object(self, object: usize) -> Event<'a> {
        match self {
            ObjectEvent::Iteration(progress) => Event::Iteration { object, progress },
            ObjectEvent::Refined { step, points, psnr } => Event::Refined {
                object,
                step,
                points,
                psnr,
            },
        }
    }
}

/// Vectorizes `image`: the objects' initial meshes, fitted (module docs).
///
/// `observer` sees every [`Event`]; objects are fitted in parallel, so it is called from
/// several threads (events of one object come in order). Returning
/// [`ControlFlow::Break`] from an [`Event::Iteration`] stops that object's fit where it is
/// (its mesh is kept); an observer that keeps answering `Break` (on Ctrl-C, say) stops every
/// fit at its next iteration (with [`Objects::Regions`], the background's events are held
/// until [`Event::Initialised`]: its fit stops at its first event after that).
///
/// ```
/// use std::ops::ControlFlow;
/// use ogm_mesh::pipeline::{vectorize, Objects, VectorizeOptions};
/// use ogm_mesh::raster::Image;
/// use ogm_mesh::Guides;
///
/// // A 48×32 image: a horizontal colour ramp.
/// let mut image = Image::new(48, 32, 3);
/// for y in 0..32 {
///     for x in 0..48 {
///         let t = x as f32 / 47.0;
///         image.pixel_mut(x, y).copy_from_slice(&[t, 0.5, 1.0 - t]);
///     }
/// }
/// let mut options = VectorizeOptions::default();
/// options.init.cols = 3;
/// options.init.rows = 2;
/// let result = vectorize(&image, Objects::Auto, &Guides::default(), &options, |_| {
///     ControlFlow::Continue(())
/// })?;
/// assert_eq!(result.artwork.meshes.len(), 1);
/// assert_eq!(result.artwork.point_count(), 4 * 3);
/// let rendered = result.artwork.render_at_scale(1.0)?;
/// let error = result.metrics(&image, &rendered)?;
/// assert!(error.psnr > 40.0, "a ramp is what a mesh draws best: {} dB", error.psnr);
/// # Ok::<(), ogm_mesh::MeshError>(())
/// ```
///
/// # Errors
/// [`MeshError::InvalidOption`] for options out of range ([`VectorizeOptions::validate`]),
/// checked before any work; [`MeshError::SizeMismatch`] for masks or labels of another
/// size, or an empty image; [`MeshError::Object`] for objects that cannot be meshed (no
/// label, an empty mask, a fully transparent image, objects too small for the grid, …);
/// what the fit returns ([`fit::fit_with_lines`]).
pub fn vectorize<O>(
    image: &Image,
    objects: Objects<'_>,
    guides: &Guides,
    options: &VectorizeOptions,
    observer: O,
) -> Result<Vectorization, MeshError>
where
    O: Fn(Event<'_>) -> ControlFlow<()> + Sync,
{
    vectorize_with(image, objects, guides, options, observer, None)
}

/// [`vectorize`], a photo cut into regions kept within `sized` if given (`size` module).
fn vectorize_with<O>(
    image: &Image,
    objects: Objects<'_>,
    guides: &Guides,
    options: &VectorizeOptions,
    observer: O,
    sized: Option<size::SizeBudget<'_>>,
) -> Result<Vectorization, MeshError>
where
    O: Fn(Event<'_>) -> ControlFlow<()> + Sync,
{
    options.validate()?;
    let start = Instant::now();
    let (w, h) = (image.width(), image.height());
    if w == 0 || h == 0 {
        return Err(MeshError::SizeMismatch("the image is empty".into()));
    }
    if let Objects::Regions(regions) = objects {
        regions.validate()?;
        guides.check()?;
        // Guides are drawn on one object: the regions' meshes are fitted in windows and at
        // other scales, where neither clicks nor vector lines would land where drawn.
        if *guides != Guides::default() {
            return Err(MeshError::Object(
                "guides (corners, clicks, vector lines, a boundary) need an object: give a \
                 mask, or vectorize the frame"
                    .into(),
            ));
        }
        let rgb = image.to_rgb();
        return regions::vectorize_regions(&rgb, regions, options, &observer, start, sized);
    }
    let (masks, sources) = object_masks(image, objects, guides)?;
    // A point budget is a most: the grids follow it, not the outlines.
    let init = match options.adaptive.and_then(|a| a.max_points) {
        Some(_) => Cow::Owned(InitOptions {
            border_tolerance: None,
            ..options.init.clone()
        }),
        None => Cow::Borrowed(&options.init),
    };
    // Each object in its own window of the image (`initial_objects_from`): 200 small
    // objects on a 12 MP photo are 200 small fits, not 200 fits of the frame.
    let inits = initial_objects_from(image, &masks, &sources, guides, &init, Some(OBJECT_MARGIN))?;
    let init_time = start.elapsed();
    // The observer's control flow is ignored here: nothing to stop yet.
    let _ = observer(Event::Initialised {
        objects: inits.len(),
    });
    let rgb = match image.channels() {
        3 => Cow::Borrowed(image),
        _ => Cow::Owned(image.to_rgb()),
    };
    type Fitted = Result<(crate::GradientMesh, ObjectReport), (Option<ObjectSource>, MeshError)>;
    // One job per object: the parts of a split object share one target (`SharedTarget`),
    // made when their job starts and dropped when it ends, so memory follows the objects
    // being fitted, not all of them.
    let several = inits.len() > 1;
    let jobs = object_groups(inits);
    let fitted: Vec<Vec<(usize, Fitted)>> = jobs
        .into_par_iter()
        .map(|job| {
            let ObjectJob {
                window,
                parts,
                whole: whole_mesh,
            } = job;
            // The job's image and guide lines, in its window, fitted as on the frame.
            let whole = window == PixelRect::of_size(w, h);
            let (rgb, options) = match whole {
                true => (Cow::Borrowed(&*rgb), Cow::Borrowed(options)),
                false => {
                    let mut windowed = options.clone();
                    windowed.fit.frame_size = Some((w, h));
                    (Cow::Owned(rgb.crop(window)), Cow::Owned(windowed))
                }
            };
            let options = &*options;
            let lines = vector_lines_in(guides, window);
            let shared = match parts.len() {
                1 => None,
                _ => match shared_target(&rgb, &parts, options) {
                    Ok(s) => s,
                    Err(e) => return vec![(parts[0].0, Err((parts[0].1.source, e)))],
                },
            };
            // A point budget is the object's: its parts share it in proportion to their
            // initial points (each had the whole budget: a ring cut in two at
            // `--max-points 50` took 99 points).
            let initial_points: usize = parts
                .iter()
                .map(|(_, i)| i.object.mesh.points().len())
                .sum();
            let split = parts.len() > 1;
            let budget_of = |init: &Initial| -> Option<VectorizeOptions> {
                let a = options.adaptive?;
                let n = a.max_points.filter(|_| split)?;
                let share = init.object.mesh.points().len() as f64 / initial_points.max(1) as f64;
                let mut o = options.clone();
                o.adaptive = Some(AdaptiveOptions {
                    max_points: Some(((n as f64 * share).floor() as usize).max(4)),
                    ..a
                });
                Some(o)
            };
            let first = parts[0].0;
            let evaluated_on = parts[0].1.part.as_ref().map(|p| p.object_mask.clone());
            let fit_parts = || -> Vec<PartFit> {
                parts
                    .into_par_iter()
                    .map(|(k, init)| {
                        let from = init.source;
                        let seen = |e: ObjectEvent<'_>| observer(e.of_object(k));
                        let budgeted = budget_of(&init);
                        let options = budgeted.as_ref().unwrap_or(options);
                        let fitted = match &shared {
                            Some(s) => fit_to_target(
                                &rgb,
                                &s.target,
                                Some(&s.pyramid),
                                init,
                                &lines,
                                options,
                                Instant::now(),
                                seen,
                            ),
                            None => fit_initial(&rgb, init, &lines, options, seen),
                        };
                        let _ = observer(Event::Fitted { object: k });
                        (k, from, fitted)
                    })
                    .collect()
            };
            // A split object is also fitted whole, beside its parts (its events told as
            // its first part's), and the one that draws the object better is kept
            // (`whole_draws_better`).
            let fit_whole = |init: Initial| {
                let seen = |e: ObjectEvent<'_>| observer(e.of_object(first));
                fit_initial(&rgb, init, &lines, options, seen)
            };
            let (mut chosen, whole_fit) = match whole_mesh {
                Some(w) => {
                    let (p, w) = rayon::join(fit_parts, || fit_whole(w));
                    (p, Some(w))
                }
                None => (fit_parts(), None),
            };
            if let (Some(Ok(mut w)), Some(mask)) = (whole_fit, evaluated_on) {
                if whole_draws_better(&rgb, &chosen, &w.0.mesh, &mask) {
                    let from = chosen[0].1;
                    w.1.warnings.push(InitWarning::SplitNotKept {
                        parts: chosen.len(),
                    });
                    chosen = vec![(first, from, Ok(w))];
                }
            }
            chosen
                .into_iter()
                .map(|(k, from, fitted)| {
                    let fitted = fitted
                        .map(|(object, mut report)| {
                            if whole {
                                return (object.mesh, report);
                            }
                            report.window = Some(window);
                            (to_frame(window, object.mesh), report)
                        })
                        .map_err(|e| (from, e));
                    (k, fitted)
                })
                .collect()
        })
        .collect();
    let mut fitted: Vec<(usize, Fitted)> = fitted.into_iter().flatten().collect();
    // In object order; a group whose target failed reports its first part.
    fitted.sort_by_key(|(k, _)| *k);
    if let Some(k) = fitted.iter().position(|(_, f)| f.is_err()) {
        fitted.truncate(k + 1);
    }
    let fitted: Vec<Fitted> = fitted.into_iter().map(|(_, f)| f).collect();
    let mut meshes = Vec::with_capacity(fitted.len());
    let mut reports = Vec::with_capacity(fitted.len());
    let mut coverage: Option<Mask> = None;
    for (k, f) in fitted.into_iter().enumerate() {
        let (mesh, report) = f.map_err(|(from, e)| match several {
            false => e,
            true => MeshError::in_object(k, from, e),
        })?;
        if let Some(m) = &report.mask {
            let covered = coverage.get_or_insert_with(|| Mask::filled(w, h, false));
            covered.paint(m, report.window.map_or((0, 0), |r| (r.x0, r.y0)));
        }
        meshes.push(mesh);
        reports.push(report);
    }
    Ok(Vectorization {
        artwork: Artwork {
            width: w as u32,
            height: h as u32,
            meshes,
        },
        objects: reports,
        coverage,
        init_time,
        total_time: start.elapsed(),
        regions: None,
    })
}

/// The object an RGBA image's alpha channel cuts out ([`Mask::from_alpha`]: alpha ≥ ½), or
/// `None` if it cuts nothing out: the image has no alpha channel, or each 8-connected part
/// of its transparent pixels (holes included) is a speck — smaller than the default grid's
/// [`InitOptions::speck_area`] (400 px: a mask's parts that small are specks,
/// [`initial_objects`](crate::initial_objects)) and than 1 % of the image (so a small
/// icon's transparent corners still cut it out): the rounded corners of a screenshot, a few
/// stray pixels. The rule does not depend on the options, so a photo is a cut-out or not
/// whatever grid or target is asked for. [`Objects::Auto`] fits the frame then, the specks'
/// hidden colours included. A fully transparent image gives an empty mask.
pub fn alpha_cutout(image: &Image) -> Option<Mask> {
    if image.channels() != 4 {
        return None;
    }
    let alpha = Mask::from_alpha(image).ok()?;
    if alpha.is_empty() {
        return Some(alpha);
    }
    let pixels = alpha.width() * alpha.height();
    let speck = InitOptions::default().speck_area().min(pixels / 100).max(1);
    let transparent = alpha.inverted().components(Connectivity::Eight);
    transparent
        .regions()
        .iter()
        .any(|r| r.area >= speck)
        .then_some(alpha)
}

/// Most frames that the bounding boxes of a label image's labels may add up to: each label
/// is a mask over its box, and a photo given as a label image has tens of thousands of
/// colours, each spread over the frame (24 GB for a 512×512 JPEG, before this limit).
pub const MAX_LABEL_FRAMES: usize = 64;

/// The masks that [`initial_objects`](crate::initial_objects) splits into objects (empty: the frame or the guides'
/// boundary), each over its rectangle of the frame, with their sources.
fn object_masks<'a>(
    image: &Image,
    objects: Objects<'a>,
    guides: &Guides,
) -> Result<(Vec<PlacedMask<'a>>, Vec<ObjectSource>), MeshError> {
    let (w, h) = (image.width(), image.height());
    let numbered = |masks: Vec<PlacedMask<'a>>| {
        let sources = (0..masks.len()).map(ObjectSource::Mask).collect();
        (masks, sources)
    };
    match objects {
        Objects::Frame | Objects::Regions(_) => Ok(numbered(Vec::new())),
        Objects::Masks(masks) => {
            for (k, m) in masks.iter().enumerate() {
                if (m.width(), m.height()) != (w, h) {
                    return Err(MeshError::SizeMismatch(format!(
                        "mask {} is {}x{}, the image {w}x{h}",
                        k + 1,
                        m.width(),
                        m.height()
                    )));
                }
            }
            Ok(numbered(masks.iter().map(PlacedMask::frame).collect()))
        }
        Objects::Labels(labels) => {
            if (labels.width(), labels.height()) != (w, h) {
                return Err(MeshError::SizeMismatch(format!(
                    "the label image is {}x{}, the image {w}x{h}",
                    labels.width(),
                    labels.height()
                )));
            }
            let map = LabelMap::new(labels);
            if map.boxes.is_empty() {
                return Err(MeshError::Object(
                    "the label image has no non-zero label".into(),
                ));
            }
            let covered: usize = map.boxes.values().map(|r| r.width() * r.height()).sum();
            if covered > MAX_LABEL_FRAMES.saturating_mul(w * h) {
                return Err(MeshError::Object(format!(
                    "the label image has {} labels spread over the image (their bounding \
                     boxes add up to {:.0} images, more than {MAX_LABEL_FRAMES}): a label \
                     image paints each object in one flat colour; is it a photo?",
                    map.boxes.len(),
                    covered as f64 / (w * h) as f64
                )));
            }
            let (sources, masks) = map
                .masks()
                .into_iter()
                .map(|(label, m)| (ObjectSource::Label(label), m))
                .unzip();
            Ok((masks, sources))
        }
        Objects::Auto => {
            if guides.boundary.is_some() {
                return Ok(numbered(Vec::new()));
            }
            let Some(alpha) = alpha_cutout(image) else {
                return Ok(numbered(Vec::new()));
            };
            if alpha.is_empty() {
                Err(MeshError::Object(
                    "the image is fully transparent: its alpha channel leaves no object".into(),
                ))
            } else {
                let rect = PixelRect::of_size(w, h);
                let mask = Cow::Owned(alpha);
                Ok((vec![PlacedMask { mask, rect }], vec![ObjectSource::Alpha]))
            }
        }
    }
}

/// One initialised object fitted to `image` (module docs, steps 3–4): to the foreground
/// estimate of `image` on the object's mask if it has one, with `lines` as the vector
/// lines; the fitted object (mesh and border parameters, ready for a warm start) and its
/// report. [`vectorize`] calls it for every object; call it directly to fit an initial
/// object made another way.
///
/// `observer` sees every LM iteration and may stop the fit ([`fit::fit_with_lines`]).
///
/// # Errors
/// As [`fit::fit_with_lines`]; [`MeshError::Raster`] if the foreground estimate fails.
pub fn fit_initial(
    image: &Image,
    init: Initial,
    lines: &VectorLines,
    options: &VectorizeOptions,
    observer: impl FnMut(ObjectEvent<'_>) -> ControlFlow<()>,
) -> Result<(MeshObject, ObjectReport), MeshError> {
    let start = Instant::now();
    let rgb = match image.channels() {
        3 => Cow::Borrowed(image),
        _ => Cow::Owned(image.to_rgb()),
    };
    // A part of a split object is fitted to the estimate on the whole object, so that the
    // cuts between its parts are not taken for borders with the background.
    let estimate_on = match &init.part {
        Some(p) => Some(&*p.object_mask),
        None => init.mask.as_ref(),
    };
    let target = match estimate_on {
        Some(m) => Cow::Owned(foreground_colors(&rgb, m, &options.init.foreground)?.0),
        None => rgb.clone(),
    };
    fit_to_target(&rgb, &target, None, init, lines, options, start, observer)
}

/// What the parts of one split object are fitted to: the foreground estimate on the whole
/// object ([`fit_initial`]) and its pyramid, made once for all of them.
struct SharedTarget {
    target: Image,
    pyramid: GradientPyramid,
}

/// `inits` in jobs of one object each, numbered, with the object's window: the parts of a
/// split object (their `Part::object_mask` is one `Arc`, and their window one) together, in
/// order of their first part.
fn object_groups(inits: Vec<(Initial, PixelRect, Option<Initial>)>) -> Vec<ObjectJob> {
    let mut groups: Vec<ObjectJob> = Vec::new();
    for (k, (init, window, whole)) in inits.into_iter().enumerate() {
        let same = |g: &&mut ObjectJob| match (&g.parts[0].1.part, &init.part) {
            (Some(a), Some(b)) => std::sync::Arc::ptr_eq(&a.object_mask, &b.object_mask),
            _ => false,
        };
        match groups.iter_mut().find(same) {
            Some(g) => g.parts.push((k, init)),
            None => groups.push(ObjectJob {
                window,
                parts: vec![(k, init)],
                whole,
            }),
        }
    }
    groups
}

/// Whether the whole object's fitted `mesh` draws the object better than its fitted
/// `parts` do, as a cut-out: the lower RMS error of the render over black (the parts in
/// paint order) against `rgb` (the window's image) cut out by `mask` (the parts' pixels)
/// over black, on the whole window, so that colour painted outside the object counts as
/// much as colour wrong inside it (`docs/init.md`, Objects of any shape, 8). Parts that
/// failed lose to the whole.
fn whole_draws_better(rgb: &Image, parts: &[PartFit], mesh: &GradientMesh, mask: &Mask) -> bool {
    let meshes: Option<Vec<GradientMesh>> = parts
        .iter()
        .map(|(_, _, f)| f.as_ref().ok().map(|(o, _)| o.mesh.clone()))
        .collect();
    let Some(meshes) = meshes else {
        return true;
    };
    // The photo cut out by the object's mask, over black.
    let mut cutout = rgb.clone();
    let c = cutout.channels();
    for (px, &m) in cutout.data_mut().chunks_exact_mut(c).zip(mask.data()) {
        if !m {
            px.fill(0.0);
        }
    }
    let error = |meshes: &[GradientMesh]| {
        crate::metrics::compare_render(meshes, &cutout, None, |_| {})
            .map_or(f64::INFINITY, |m| m.rmse)
    };
    error(std::slice::from_ref(mesh)) < error(&meshes)
}

/// A part's fit, before it is moved to the frame: its number in paint order, its source
/// and the fitted mesh with its report.
type PartFit = (
    usize,
    Option<ObjectSource>,
    Result<(MeshObject, ObjectReport), MeshError>,
);

/// One object to fit ([`object_groups`]): its window, its parts numbered in paint order
/// (one if it was not split), and for a split object the whole object's mesh, when the
/// split made it.
struct ObjectJob {
    window: PixelRect,
    parts: Vec<(usize, Initial)>,
    whole: Option<Initial>,
}

/// The guides' vector lines in the coordinates of the window `rect`.
fn vector_lines_in(guides: &Guides, rect: PixelRect) -> VectorLines {
    let offset = DVec2::new(rect.x0 as f64, rect.y0 as f64);
    let moved = |lines: &[BezierSpline]| -> Vec<BezierSpline> {
        lines.iter().map(|l| l.map_points(|p| p - offset)).collect()
    };
    VectorLines::from_splines(&moved(&guides.u_lines), &moved(&guides.v_lines))
}

/// `mesh` moved from the coordinates of the window `rect` to the frame's.
fn to_frame(rect: PixelRect, mut mesh: GradientMesh) -> GradientMesh {
    mesh.map_geometry(DVec2::ONE, DVec2::new(rect.x0 as f64, rect.y0 as f64));
    mesh
}

/// The target the parts of one split object share (`None` if the fit does no
/// iterations): the foreground estimate on the whole object, as [`fit_initial`] makes it
/// for each part, and its pyramid with the most levels any of the parts wants; a
/// pyramid's levels do not depend on how many it has, so each part is fitted as on a
/// pyramid of its own.
fn shared_target(
    rgb: &Image,
    parts: &[(usize, Initial)],
    options: &VectorizeOptions,
) -> Result<Option<SharedTarget>, MeshError> {
    if options.fit.iterations == 0 {
        return Ok(None);
    }
    let mask = &parts[0]
        .1
        .part
        .as_ref()
        .expect("grouped inits are parts")
        .object_mask;
    let target = foreground_colors(rgb, mask, &options.init.foreground)?.0;
    let (w, h) = (target.width(), target.height());
    let levels = parts
        .iter()
        .map(|(_, init)| fit::fit_levels(w, h, &init.object.mesh, &options.fit))
        .max()
        .expect("a group has parts");
    let pyramid = fit::fit_pyramid(&target, levels, &options.fit)?;
    Ok(Some(SharedTarget { target, pyramid }))
}

/// [`fit_initial`] with the fit's target given: `image` is the RGB photo (the adaptive
/// refinement's PSNR is measured on it), `target` what the mesh is fitted to, `pyramid`
/// the target's pyramid if it is shared with other meshes ([`fit::fit_sharing`]).
#[allow(clippy::too_many_arguments)]
fn fit_to_target(
    image: &Image,
    target: &Image,
    pyramid: Option<&GradientPyramid>,
    init: Initial,
    lines: &VectorLines,
    options: &VectorizeOptions,
    start: Instant,
    mut observer: impl FnMut(ObjectEvent<'_>) -> ControlFlow<()>,
) -> Result<(MeshObject, ObjectReport), MeshError> {
    let mut stopped = false;
    let (fitted, levels) = fit::fit_sharing(
        &init.object,
        target,
        None,
        pyramid,
        lines,
        &options.fit,
        |progress| {
            let flow = observer(ObjectEvent::Iteration(progress));
            stopped |= flow.is_break();
            flow
        },
    )?;
    let (fitted, adaptive) = match &options.adaptive {
        Some(a) if !stopped => {
            let (refined, report) = adaptive::refine(
                fitted,
                &init.object,
                image,
                target,
                init.mask.as_ref(),
                lines,
                &options.fit,
                a,
                options.init.min_patch_size,
                |step, points, psnr| observer(ObjectEvent::Refined { step, points, psnr }),
            )?;
            stopped |= report.stop == StopReason::Stopped;
            (refined, Some(report))
        }
        _ => (fitted, None),
    };
    let mesh = &fitted.mesh;
    let report = ObjectReport {
        grid: (mesh.cols(), mesh.rows()),
        points: mesh.points().len(),
        iterations: levels.iter().map(|l| l.iterations).sum(),
        levels,
        warnings: init.warnings,
        mask: init.mask,
        part: init.part,
        window: None,
        stopped,
        adaptive,
        fit_time: start.elapsed(),
    };
    Ok((fitted, report))
}
