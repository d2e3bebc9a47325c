//! Several objects, several meshes (paper Sec. 4.3, 5): masks or a label image become
//! initial mesh objects in paint order.
//!
//! Paint order: the masks in the order given (later ones paint over earlier ones); within
//! one mask its 8-connected parts in label order (row-major order of their first pixel).
//! A label image gives one mask per non-zero label, in increasing label order.

use std::borrow::Cow;

use glam::DVec2;
use ogm_raster::{quantize_u8, Connectivity, Image, Mask, PixelRect};

use super::boundary::BoundaryOptions;
use super::guides::{Click, Guides};
use super::options::{InitOptions, InitWarning, Initial, ObjectSource};
use super::single::initial_object_with;
use super::split::initial_parts_or_whole;
use crate::MeshError;

/// One mask per non-zero label of a label image, in increasing label order. A pixel's label
/// is its grey value — 8-bit, or 16-bit (0 … 65535) where a grey image (one channel, or
/// colour channels alike; alpha ignored) holds values between the 8-bit levels: a 16-bit
/// grey PNG of labels 1, 2, 3 or 256 … — or for colour images the packed `0xRRGGBB` of its
/// 8-bit channels (alpha ignored), so both grey-coded and colour-coded label images work.
/// The colours of an anti-aliased image's blended edges are given to the flat labels they
/// blend (`resolve_blends`, `docs/init.md`).
pub fn masks_from_labels(labels: &Image) -> Vec<(u32, Mask)> {
    let (w, h) = (labels.width(), labels.height());
    LabelMap::new(labels)
        .masks()
        .into_iter()
        .map(|(id, m)| (id, m.mask.uncrop(m.rect.x0, m.rect.y0, w, h)))
        .collect()
}

/// A mask of the pixels of `rect`, a rectangle of the frame: the frame's pixels outside
/// it are background. A mask the size of the frame has the frame as `rect`.
#[derive(Clone, Debug)]
pub(crate) struct PlacedMask<'a> {
    pub(crate) mask: Cow<'a, Mask>,
    pub(crate) rect: PixelRect,
}

impl<'a> PlacedMask<'a> {
    /// `mask`, of the frame's size.
    pub(crate) fn frame(mask: &'a Mask) -> Self {
        PlacedMask {
            mask: Cow::Borrowed(mask),
            rect: PixelRect::of_size(mask.width(), mask.height()),
        }
    }
}

/// The labels of a label image ([`masks_from_labels`]): the label of every pixel, and the
/// bounding box of every non-zero label, in increasing label order.
pub(crate) struct LabelMap {
    width: usize,
    labels: Vec<u32>,
    /// Each label's bounding box, by label.
    pub(crate) boxes: std::collections::BTreeMap<u32, PixelRect>,
}

impl LabelMap {
    /// The labels of `labels`, in one pass.
    pub(crate) fn new(labels: &Image) -> Self {
        let (w, h, c) = (labels.width(), labels.height(), labels.channels());
        // A grey image with values between the 8-bit levels is read at 16 bits: quantised to
        // 8, its labels 1, 2, 3 were all 0 ("no non-zero label") and 256 … 258 one label.
        let level16 = |v: f32| (f64::from(v.clamp(0.0, 1.0)) * 65535.0).round() as u32;
        // The 8-bit level k is 257·k at 16 bits.
        let off_level = |v: f32| level16(v) % 257 != 0;
        // Grey: one channel, or colour channels alike everywhere (a grey PNG with alpha is
        // read as RGBA, a grey one saved as RGB16 is RGB).
        let grey = c < 3
            || labels
                .data()
                .chunks_exact(c)
                .all(|px| px[0] == px[1] && px[1] == px[2]);
        let deep = grey && labels.data().chunks_exact(c).any(|px| off_level(px[0]));
        let label_of = |px: &[f32]| -> u32 {
            if deep {
                level16(px[0])
            } else if c < 3 {
                quantize_u8(px[0]) as u32
            } else {
                let [r, g, b] = [px[0], px[1], px[2]].map(|s| quantize_u8(s) as u32);
                if r == g && g == b {
                    r
                } else {
                    (r << 16) | (g << 8) | b
                }
            }
        };
        let mut map = vec![0u32; w * h];
        for y in 0..h {
            for x in 0..w {
                map[y * w + x] = label_of(labels.pixel(x, y));
            }
        }
        let map = resolve_blends(labels, map);
        let mut boxes: std::collections::BTreeMap<u32, PixelRect> = Default::default();
        for y in 0..h {
            for x in 0..w {
                let l = map[y * w + x];
                if l != 0 {
                    let b = boxes.get(&l).copied();
                    boxes.insert(l, PixelRect::with_run(b, x, x + 1, y));
                }
            }
        }
        LabelMap {
            width: w,
            labels: map,
            boxes,
        }
    }

    /// One mask per label over its bounding box, in increasing label order.
    pub(crate) fn masks(&self) -> Vec<(u32, PlacedMask<'static>)> {
        self.boxes
            .iter()
            .map(|(&id, &rect)| {
                let mask = Mask::from_fn(rect.width(), rect.height(), |x, y| {
                    self.labels[(y + rect.y0) * self.width + x + rect.x0] == id
                });
                let mask = Cow::Owned(mask);
                (id, PlacedMask { mask, rect })
            })
            .collect()
    }
}

/// Pixels an object's mask reaches into the masks (labels) painted after it
/// ([`initial_objects_from`]): 1 px closes straight borders but not the holes where the
/// outlines' rounded corners meet (63 pixels of a test's 10-label tiling); 2 px closes
/// both. A 300×200 crop of the bundled photo with labels tiling it in 80 and 250 cells:
/// 30.03 / 26.79 dB before, 31.29 / 28.73 dB at 1 px, 31.86 / 29.74 dB at 2 px. 3 px since
/// the fit's outline term (`docs/fit.md`): it holds each mesh's border edges on its
/// outline, where before they bulged past it, and at 2 px the tiling then left 7 pixels
/// where three labels meet 0.2–2.4 % transparent.
pub(crate) const UNDER_LATER: usize = 3;

/// `mask` grown `reach` times by one 8-neighbour step into the pixels where `later(x, y)`
/// (those of objects painted after it): its mesh then runs under their anti-aliased edges.
pub(crate) fn reach_under(mask: Mask, later: impl Fn(usize, usize) -> bool, reach: usize) -> Mask {
    let (w, h) = (mask.width(), mask.height());
    // Only the mask's box, grown by the reach, can change (a part in a frame-sized window
    // is not a frame of work).
    let Some(b) = mask.bounding_box() else {
        return mask;
    };
    let b = b.grown(reach, w, h);
    let mut mask = mask;
    for _ in 0..reach {
        let grown = mask.clone();
        let near = |x: usize, y: usize| {
            let (x0, y0) = (x.saturating_sub(1), y.saturating_sub(1));
            (y0..(y + 2).min(h)).any(|v| (x0..(x + 2).min(w)).any(|u| grown.get(u, v)))
        };
        for y in b.y0..b.y1 {
            for x in b.x0..b.x1 {
                if !grown.get(x, y) && later(x, y) && near(x, y) {
                    mask.set(x, y, true);
                }
            }
        }
    }
    mask
}

/// A label image's blended edges given to the labels they blend: a label with no pixel
/// whose 8 neighbours (those in the frame) all have it is no flat-colour area but a colour
/// an anti-aliased edge takes between two (each a line a pixel wide along an edge, dropped
/// as specks, the objects shrunk by the fringe). Its pixels are resolved in waves out from
/// the flat areas, at most [`BLEND_REACH`]: a pixel next to resolved ones takes, of their
/// labels, the one whose flat colour is nearest its own (the first in scan order among
/// equals), so an edge is cut where its blend is half-way. Pixels out of reach keep theirs.
fn resolve_blends(labels: &Image, map: Vec<u32>) -> Vec<u32> {
    let (w, h) = (labels.width(), labels.height());
    let around = |x: usize, y: usize| {
        let (x0, x1) = (x.saturating_sub(1), (x + 1).min(w - 1));
        (y.saturating_sub(1)..=(y + 1).min(h - 1)).flat_map(move |v| (x0..=x1).map(move |u| (u, v)))
    };
    // Each flat label's colour: that of its first pixel with all its neighbours alike.
    let mut flat: std::collections::HashMap<u32, &[f32]> = Default::default();
    for y in 0..h {
        for x in 0..w {
            let l = map[y * w + x];
            if !flat.contains_key(&l) && around(x, y).all(|(u, v)| map[v * w + u] == l) {
                flat.insert(l, labels.pixel(x, y));
            }
        }
    }
    let mut resolved: Vec<Option<u32>> = map
        .iter()
        .map(|l| flat.contains_key(l).then_some(*l))
        .collect();
    let mut open: Vec<usize> = (0..w * h).filter(|&i| resolved[i].is_none()).collect();
    for _ in 0..BLEND_REACH {
        let taken: Vec<(usize, u32)> = open
            .iter()
            .filter_map(|&i| {
                let c = labels.pixel(i % w, i / w);
                let mut best: Option<(f32, u32)> = None;
                for (u, v) in around(i % w, i / w) {
                    let Some(l) = resolved[v * w + u] else {
                        continue;
                    };
                    let d: f32 = c.iter().zip(flat[&l]).map(|(a, b)| (a - b) * (a - b)).sum();
                    if best.is_none_or(|(e, _)| d < e) {
                        best = Some((d, l));
                    }
                }
                best.map(|(_, l)| (i, l))
            })
            .collect();
        if taken.is_empty() {
            break;
        }
        for &(i, l) in &taken {
            resolved[i] = Some(l);
        }
        open.retain(|&i| resolved[i].is_none());
    }
    map.iter()
        .zip(resolved)
        .map(|(&l, r)| r.unwrap_or(l))
        .collect()
}

/// Most pixels a label image's blended edge reaches out from a flat area
/// ([`resolve_blends`]): a Gaussian blur of σ = 2 px spreads an edge over about 12 px.
const BLEND_REACH: usize = 8;

/// The initial objects of several masks, in paint order (module docs): every 8-connected
/// part of every mask becomes one object ([`initial_object_with`]); parts smaller than
/// [`InitOptions::speck_area`] (too small for the grid: specks of a segmentation) are
/// dropped with a warning on the mask's first object (or the first object, if none of the
/// mask's parts is kept).
///
/// Guides: each click goes to the last-painted object whose mask contains it (clicks in no
/// object are ignored with a warning on the first object); each corner goes to the object
/// whose mask is nearest to it, and an object must receive none or four. A guide boundary
/// replaces the masks and allows none.
///
/// # Errors
/// As [`initial_object_with`] (wrapped in [`MeshError::InObject`] when there are several
/// objects); also [`MeshError::SizeMismatch`] for a mask of another size than the image,
/// [`MeshError::EmptyMask`], [`MeshError::Object`] when every part of every mask is too
/// small, or corners that do not come in fours per object.
pub fn initial_objects(
    image: &Image,
    masks: &[Mask],
    guides: &Guides,
    options: &InitOptions,
) -> Result<Vec<Initial>, MeshError> {
    let (w, h) = (image.width(), image.height());
    if let Some((k, m)) = masks
        .iter()
        .enumerate()
        .find(|(_, m)| (m.width(), m.height()) != (w, h))
    {
        return Err(MeshError::SizeMismatch(format!(
            "mask {} is {}x{}, the image {w}x{h}",
            k + 1,
            m.width(),
            m.height()
        )));
    }
    let sources: Vec<ObjectSource> = (0..masks.len()).map(ObjectSource::Mask).collect();
    let masks: Vec<PlacedMask<'_>> = masks.iter().map(PlacedMask::frame).collect();
    let placed = initial_objects_from(image, &masks, &sources, guides, options, None)?;
    Ok(placed.into_iter().map(|(init, _, _)| init).collect())
}

/// How far (px) an object's window reaches past its bounding box ([`initial_objects_from`]):
/// past the band of the foreground estimate ([`ogm_raster::ForegroundOptions::outer_band`],
/// 3 px) and the reach of the fit's gradient filters at the finest levels.
pub(crate) const OBJECT_MARGIN: usize = 16;
/// The grid an object's window is aligned to: 2^5, so that up to 5 halvings (the fit's
/// pyramid levels, the split's halved masks) fall on the same pixels as the frame's.
pub(crate) const OBJECT_ALIGN: usize = 32;

/// [`initial_objects`] with the name of each mask's source, for messages, and each object
/// in its window: with `margin`, the window of a part of a mask is its bounding box grown
/// by `margin` px and aligned to [`OBJECT_ALIGN`] (clamped to the frame), and the object is
/// initialised on the image cropped to it, in its coordinates (frame pixel `(x, y)` is
/// `(x − x0, y − y0)` there), so the work and memory follow the object, not the frame; with
/// `None` every window is the frame. The whole frame and a guide boundary have the frame as
/// window. The first part of an object split into parts also carries the whole object's
/// mesh when the split made it ([`super::split::initial_parts_or_whole`]), for the fit to
/// keep whichever draws the object better.
pub(crate) fn initial_objects_from(
    image: &Image,
    masks: &[PlacedMask<'_>],
    sources: &[ObjectSource],
    guides: &Guides,
    options: &InitOptions,
    margin: Option<usize>,
) -> Result<Vec<(Initial, PixelRect, Option<Initial>)>, MeshError> {
    let (w, h) = (image.width(), image.height());
    let frame = PixelRect::of_size(w, h);
    if guides.boundary.is_some() {
        if !masks.is_empty() {
            return Err(MeshError::Object(
                "give either masks or a guide boundary, not both".into(),
            ));
        }
        return Ok(vec![(
            initial_object_with(image, None, guides, options)?,
            frame,
            None,
        )]);
    }
    if masks.is_empty() {
        return Ok(vec![(
            initial_object_with(image, None, guides, options)?,
            frame,
            None,
        )]);
    }
    options.validate()?;
    // Split every mask into parts, in paint order; drop the specks: the parts too small for
    // the grid, or with `reduce_grid`, if that leaves none, those under `min_area` (the
    // others then get grids they carry).
    if let Some(k) = masks.iter().position(|m| m.mask.is_empty()) {
        return Err(MeshError::EmptyMask { mask: sources[k] });
    }
    let window_of = |bbox: PixelRect| match margin {
        Some(m) => bbox.grown(m, w, h).aligned(OBJECT_ALIGN, w, h),
        None => frame,
    };
    // The parts of at least `threshold` px, each in its window, with the area of every
    // part, mask by mask (a mask's labelling is dropped once its parts are out): first at
    // the grid's speck area; with `reduce_grid`, if no part has that many pixels, once more
    // at `min_area`.
    let parts_over = |threshold: usize| {
        let mut parts: Vec<(usize, Mask, PixelRect)> = Vec::new();
        let mut areas: Vec<Vec<usize>> = Vec::with_capacity(masks.len());
        for (k, placed) in masks.iter().enumerate() {
            let comps = placed.mask.components(Connectivity::Eight);
            let r0 = placed.rect;
            areas.push(comps.regions().iter().map(|r| r.area).collect());
            for r in comps.regions().iter().filter(|r| r.area >= threshold) {
                let bbox = PixelRect {
                    x0: r.bbox.x0 + r0.x0,
                    y0: r.bbox.y0 + r0.y0,
                    x1: r.bbox.x1 + r0.x0,
                    y1: r.bbox.y1 + r0.y0,
                };
                let window = window_of(bbox);
                let labels = comps.labels();
                let part = Mask::from_fn(window.width(), window.height(), |x, y| {
                    let (fx, fy) = (x + window.x0, y + window.y0);
                    r0.contains(fx, fy) && labels[(fy - r0.y0) * r0.width() + fx - r0.x0] == r.label
                });
                parts.push((k, part, window));
            }
        }
        (parts, areas)
    };
    let mut threshold = options.speck_area();
    // (mask, the part's mask in its window, the window)
    let (mut parts, mut areas) = parts_over(threshold);
    if options.reduce_grid && parts.is_empty() && threshold > options.min_area {
        threshold = options.min_area;
        (parts, areas) = parts_over(threshold);
    }
    let mut dropped: Vec<InitWarning> = Vec::new();
    let mut dropped_of: Vec<usize> = Vec::new();
    for (k, areas) in areas.iter().enumerate() {
        let (mut nd, mut pd, mut largest) = (0, 0, 0);
        for &a in areas.iter().filter(|&&a| a < threshold) {
            nd += 1;
            pd += a;
            largest = largest.max(a);
        }
        if nd > 0 {
            dropped.push(InitWarning::SmallPartsDropped {
                source: sources[k],
                parts: nd,
                pixels: pd,
                largest,
                threshold,
            });
            dropped_of.push(k);
        }
    }
    if parts.is_empty() {
        let (count, pixels, largest) = dropped_totals(&dropped);
        // One part: its size; many (a label image of a photo, a mask of noise): how many.
        let object = match (count, masks.len()) {
            (0 | 1, _) => format!("the object has {largest} px,"),
            (_, 1) => format!(
                "the object is {count} separate specks of at most {largest} px \
                 ({pixels} px in all), each"
            ),
            (_, m) => format!(
                "the {m} objects are {count} separate specks of at most {largest} px \
                 ({pixels} px in all), each"
            ),
        };
        if options.reduce_grid {
            return Err(MeshError::Object(format!(
                "{object} fewer than the minimum of {threshold} px"
            )));
        }
        return Err(MeshError::Object(format!(
            "{object} fewer than the {threshold} px a {}x{} grid of \
             patches of at least {} px needs: use a coarser grid",
            options.cols, options.rows, options.min_patch_size
        )));
    }
    // Distribute the guides, each moved into its object's window.
    let offset = |win: &PixelRect| DVec2::new(win.x0 as f64, win.y0 as f64);
    let filled: Vec<Mask> = match guides.clicks.is_empty() && guides.corners.is_none() {
        true => Vec::new(),
        false => parts.iter().map(|(_, m, _)| m.fill_holes()).collect(),
    };
    let mut per: Vec<Guides> = vec![Guides::default(); parts.len()];
    let mut stray = Vec::new();
    for c in &guides.clicks {
        let (x, y) = (c.at.x.floor(), c.at.y.floor());
        let inside = |i: usize| {
            let win = &parts[i].2;
            x >= 0.0
                && y >= 0.0
                && win.contains(x as usize, y as usize)
                && filled[i].get(x as usize - win.x0, y as usize - win.y0)
        };
        match (0..parts.len()).rev().find(|&i| inside(i)) {
            Some(i) => per[i].clicks.push(Click {
                at: c.at - offset(&parts[i].2),
                ..*c
            }),
            None => stray.push(InitWarning::ClickIgnored {
                at: c.at,
                reason: "not inside any object".into(),
            }),
        }
    }
    if let Some(corners) = guides.corners {
        let mut got: Vec<Vec<DVec2>> = vec![Vec::new(); parts.len()];
        let windows: Vec<PixelRect> = parts.iter().map(|p| p.2).collect();
        for p in corners {
            let owner = nearest_part(&filled, &windows, p);
            got[owner].push(p - offset(&windows[owner]));
        }
        for (i, g) in got.into_iter().enumerate() {
            match g.len() {
                0 => {}
                4 => per[i].corners = Some([g[0], g[1], g[2], g[3]]),
                n => {
                    return Err(MeshError::Object(format!(
                        "object {} (mask {}) is nearest to {n} of the corners; each object \
                         needs none or four",
                        i + 1,
                        parts[i].0 + 1
                    )))
                }
            }
        }
    }
    // Masks (labels) that meet, as those tiling the frame do, left a seam of partial alpha
    // along every border (their meshes' anti-aliased edges over each other: alpha 246–254 of
    // 255) and holes where outlines' rounded corners meet: each part (specks already out)
    // reaches `UNDER_LATER` px under the masks painted after it. After the guides went to
    // their objects, on the objects' own pixels (a corner 2 px inside the later object
    // went to the earlier one, which then had two of the four).
    // Masks that meet another keep the corner rule of regions (no `all_sharp_corners`):
    // their outlines are shared borders whose sharp corners are T-junctions, and a patch
    // corner there left slivers under full alpha where the meshes meet (two made masks
    // splitting coffee along a wave: 21.98 → 21.49 dB).
    let mut meets = vec![false; masks.len()];
    if masks.len() > 1 {
        let mut owner = vec![0u32; w * h];
        for (k, placed) in masks.iter().enumerate() {
            let r = placed.rect;
            for y in 0..r.height() {
                for x in (0..r.width()).filter(|&x| placed.mask.get(x, y)) {
                    owner[(y + r.y0) * w + x + r.x0] = k as u32 + 1;
                }
            }
        }
        for (k, placed) in masks.iter().enumerate() {
            let (r, id) = (placed.rect, k as u32 + 1);
            meets[k] = (0..r.height()).any(|y| {
                (0..r.width()).filter(|&x| placed.mask.get(x, y)).any(|x| {
                    let (fx, fy) = (x + r.x0, y + r.y0);
                    let other = |o: u32| o != 0 && o != id;
                    other(owner[fy * w + fx])
                        || (fx > 0 && other(owner[fy * w + fx - 1]))
                        || (fx + 1 < w && other(owner[fy * w + fx + 1]))
                        || (fy > 0 && other(owner[(fy - 1) * w + fx]))
                        || (fy + 1 < h && other(owner[(fy + 1) * w + fx]))
                })
            });
        }
        for (k, part, window) in &mut parts {
            let (win, id) = (*window, *k as u32 + 1);
            let later = |x: usize, y: usize| owner[(y + win.y0) * w + x + win.x0] > id;
            *part = reach_under(part.clone(), later, UNDER_LATER);
        }
    }
    let mut out = Vec::with_capacity(parts.len());
    for (i, (k, m, win)) in parts.iter().enumerate() {
        // What the parts painted after this one cover of its window (they cover some of its
        // holes): one mask, their union, made of their overlaps with the window.
        let overlapping: Vec<&(usize, Mask, PixelRect)> = parts[i + 1..]
            .iter()
            .filter(|(_, _, other)| other.intersects(win))
            .collect();
        let later: Option<Cow<'_, Mask>> = match overlapping[..] {
            [] => None,
            [(_, mask, other)] if other == win => Some(Cow::Borrowed(mask)),
            _ => {
                let mut union = Mask::filled(win.width(), win.height(), false);
                for (_, mask, other) in overlapping {
                    paint_moved(&mut union, *win, mask, *other);
                }
                Some(Cow::Owned(union))
            }
        };
        let later: Vec<&Mask> = later.iter().map(|m| &**m).collect();
        let image = match *win == frame {
            true => Cow::Borrowed(image),
            false => Cow::Owned(image.crop(*win)),
        };
        let image = &*image;
        let meeting;
        let options = if meets[*k] {
            meeting = InitOptions {
                boundary: BoundaryOptions {
                    all_sharp_corners: false,
                    ..options.boundary
                },
                ..options.clone()
            };
            &meeting
        } else {
            options
        };
        let mut first = initial_parts_or_whole(image, m, &later, &per[i], options);
        // One of several objects too small for the grid gets a coarser one (halving its
        // finer direction until its sides carry it), rather than stopping the others.
        let mut reduced = None;
        let (mut cols, mut rows) = (options.cols, options.rows);
        // With `reduce_grid` the grid was already reduced to what the sides carry.
        while parts.len() > 1
            && !options.reduce_grid
            && matches!(first, Err(MeshError::SideTooShort { .. }))
        {
            if cols == 1 && rows == 1 {
                break;
            }
            if cols >= rows {
                cols = cols.div_ceil(2);
            } else {
                rows = rows.div_ceil(2);
            }
            let coarser = InitOptions {
                cols,
                rows,
                ..options.clone()
            };
            first = initial_parts_or_whole(image, m, &later, &per[i], &coarser);
            reduced = Some((cols, rows));
        }
        let (mut inits, mut whole) = first.map_err(|e| {
            if parts.len() > 1 {
                MeshError::in_object(i, Some(sources[*k]), e)
            } else {
                e
            }
        })?;
        // Warnings name points in the frame's coordinates.
        for w in inits
            .iter_mut()
            .chain(whole.as_mut())
            .flat_map(|init| &mut init.warnings)
        {
            if let InitWarning::ClickIgnored { at, .. } = w {
                *at += offset(win);
            }
        }
        // The object's own warnings go on its first part, and on the whole object's mesh.
        let mut own = Vec::new();
        if let Some(to) = reduced {
            own.push(InitWarning::GridReduced {
                from: (options.cols, options.rows),
                to,
            });
        }
        let first_of_mask = i == 0 || parts[i - 1].0 != *k;
        if first_of_mask {
            for (w, _) in dropped.iter().zip(&dropped_of).filter(|d| d.1 == k) {
                own.push(w.clone());
            }
        }
        if i == 0 {
            own.append(&mut stray);
        }
        for init in inits.iter_mut().take(1).chain(whole.as_mut()) {
            init.warnings.extend(own.iter().cloned());
        }
        for init in inits.iter_mut().chain(whole.as_mut()) {
            init.source = Some(sources[*k]);
        }
        let mut whole = whole.into_iter();
        out.extend(inits.into_iter().map(|init| (init, *win, whole.next())));
    }
    // Masks none of whose parts was kept: their warnings go on the first object, one each,
    // or one for all of them when there are more than `NAMED_LOST_MASKS`.
    let mut kept = vec![false; masks.len()];
    for p in &parts {
        kept[p.0] = true;
    }
    let lost: Vec<(InitWarning, usize)> = dropped
        .into_iter()
        .zip(dropped_of)
        .filter(|&(_, k)| !kept[k])
        .collect();
    if lost.len() > NAMED_LOST_MASKS {
        let (count, pixels, largest) = dropped_totals(lost.iter().map(|(w, _)| w));
        let all = InitWarning::MasksDropped {
            masks: lost.len(),
            labels: lost
                .iter()
                .all(|&(_, k)| matches!(sources[k], ObjectSource::Label(_))),
            parts: count,
            pixels,
            largest,
            threshold,
        };
        let first = &mut out[0];
        for init in std::iter::once(&mut first.0).chain(first.2.as_mut()) {
            init.warnings.push(all.clone());
        }
    } else {
        let first = &mut out[0];
        for init in std::iter::once(&mut first.0).chain(first.2.as_mut()) {
            init.warnings.extend(lost.iter().map(|(w, _)| w.clone()));
        }
    }
    Ok(out)
}

/// The parts, pixels and largest part of the [`InitWarning::SmallPartsDropped`] among
/// `warnings`, all together.
fn dropped_totals<'a>(
    warnings: impl IntoIterator<Item = &'a InitWarning>,
) -> (usize, usize, usize) {
    warnings
        .into_iter()
        .fold((0, 0, 0), |(n, p, l), w| match w {
            InitWarning::SmallPartsDropped {
                parts,
                pixels,
                largest,
                ..
            } => (n + parts, p + pixels, l.max(*largest)),
            _ => (n, p, l),
        })
}

/// Most masks without a kept part that are named one by one in the warnings; more are
/// said in one [`InitWarning::MasksDropped`].
const NAMED_LOST_MASKS: usize = 3;

/// Sets in `target` (the pixels of the window `to`) the object pixels of `mask` (those of
/// the window `from`), over the windows' overlap only.
fn paint_moved(target: &mut Mask, to: PixelRect, mask: &Mask, from: PixelRect) {
    let Some(o) = to.intersection(&from) else {
        return;
    };
    let in_from = PixelRect {
        x0: o.x0 - from.x0,
        y0: o.y0 - from.y0,
        x1: o.x1 - from.x0,
        y1: o.y1 - from.y0,
    };
    target.paint(&mask.crop(in_from), (o.x0 - to.x0, o.y0 - to.y0));
}

/// The part whose mask (in its window) has a pixel centre nearest to `p`, in frame
/// coordinates (first on ties).
fn nearest_part(masks: &[Mask], windows: &[PixelRect], p: DVec2) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (i, (m, win)) in masks.iter().zip(windows).enumerate() {
        for y in 0..m.height() {
            for x in 0..m.width() {
                if m.get(x, y) {
                    let (fx, fy) = ((x + win.x0) as f64, (y + win.y0) as f64);
                    let d = p.distance_squared(DVec2::new(fx + 0.5, fy + 0.5));
                    if d < best.0 {
                        best = (d, i);
                    }
                }
            }
        }
    }
    best.1
}
