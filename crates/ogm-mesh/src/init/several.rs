//! Several objects, several meshes (paper Sec. 4.3, 5): masks or a label image become
//! initial mesh objects in paint order.
//!
//! Paint order: the masks in the order given (later ones paint over earlier ones); within
//! one mask its 8-connected parts in label order (row-major order of their first pixel).
//! A label image gives one mask per non-zero label, in increasing label order.

use glam::DVec2;
use ogm_raster::{quantize_u8, Connectivity, Image, Mask};

use super::guides::Guides;
use super::options::{InitOptions, InitWarning, Initial, ObjectSource};
use super::single::initial_object_with;
use super::split::initial_parts;
use crate::MeshError;

/// One mask per non-zero label of a label image, in increasing label order. A pixel's label
/// is its 8-bit grey value, or for colour images the packed `0xRRGGBB` of its 8-bit
/// channels (alpha ignored), so both grey-coded and colour-coded label images work.
pub fn masks_from_labels(labels: &Image) -> Vec<(u32, Mask)> {
    let (w, h, c) = (labels.width(), labels.height(), labels.channels());
    let label_of = |px: &[f32]| -> u32 {
        if c < 3 {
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
    let mut ids: Vec<u32> = Vec::new();
    let mut map = vec![0u32; w * h];
    for y in 0..h {
        for x in 0..w {
            let l = label_of(labels.pixel(x, y));
            map[y * w + x] = l;
            if l != 0 {
                ids.push(l);
            }
        }
    }
    ids.sort_unstable();
    ids.dedup();
    ids.into_iter()
        .map(|id| {
            let data = map.iter().map(|&l| l == id).collect();
            (id, Mask::try_from_vec(w, h, data).expect("sizes match"))
        })
        .collect()
}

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
/// objects); also [`MeshError::EmptyMask`], [`MeshError::Object`] when every part of every
/// mask is too small, or corners that do not come in fours per object.
pub fn initial_objects(
    image: &Image,
    masks: &[Mask],
    guides: &Guides,
    options: &InitOptions,
) -> Result<Vec<Initial>, MeshError> {
    let sources: Vec<ObjectSource> = (0..masks.len()).map(ObjectSource::Mask).collect();
    initial_objects_from(image, masks, &sources, guides, options)
}

/// [`initial_objects`] with the name of each mask's source, for messages.
pub(crate) fn initial_objects_from(
    image: &Image,
    masks: &[Mask],
    sources: &[ObjectSource],
    guides: &Guides,
    options: &InitOptions,
) -> Result<Vec<Initial>, MeshError> {
    if guides.boundary.is_some() {
        if !masks.is_empty() {
            return Err(MeshError::Object(
                "give either masks or a guide boundary, not both".into(),
            ));
        }
        return Ok(vec![initial_object_with(image, None, guides, options)?]);
    }
    if masks.is_empty() {
        return Ok(vec![initial_object_with(image, None, guides, options)?]);
    }
    options.validate()?;
    // Split every mask into parts, in paint order; drop the specks: the parts too small for
    // the grid, or with `reduce_grid`, if that leaves none, those under `min_area` (the
    // others then get grids they carry).
    if let Some(k) = masks.iter().position(|m| m.is_empty()) {
        return Err(MeshError::EmptyMask { mask: sources[k] });
    }
    let components: Vec<_> = masks
        .iter()
        .map(|m| m.components(Connectivity::Eight))
        .collect();
    let largest_part = components
        .iter()
        .flat_map(|c| c.regions().iter().map(|r| r.area))
        .max()
        .unwrap_or(0);
    let mut threshold = options.speck_area();
    if options.reduce_grid && largest_part < threshold {
        threshold = options.min_area;
    }
    let mut parts: Vec<(usize, Mask)> = Vec::new();
    let mut dropped: Vec<InitWarning> = Vec::new();
    let mut dropped_of: Vec<usize> = Vec::new();
    for (k, comps) in components.iter().enumerate() {
        let (mut nd, mut pd, mut largest) = (0, 0, 0);
        for r in comps.regions() {
            if r.area < threshold {
                nd += 1;
                pd += r.area;
                largest = largest.max(r.area);
            } else {
                parts.push((k, comps.mask(r.label)));
            }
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
        let largest = dropped
            .iter()
            .map(|w| match w {
                InitWarning::SmallPartsDropped { largest, .. } => *largest,
                _ => 0,
            })
            .max()
            .unwrap_or(0);
        if options.reduce_grid {
            return Err(MeshError::Object(format!(
                "the object has {largest} px, fewer than the minimum of {threshold} px"
            )));
        }
        return Err(MeshError::Object(format!(
            "the object has {largest} px, fewer than the {threshold} px a {}x{} grid of \
             patches of at least {} px needs: use a coarser grid",
            options.cols, options.rows, options.min_patch_size
        )));
    }
    // Distribute the guides.
    let filled: Vec<Mask> = parts.iter().map(|(_, m)| m.fill_holes()).collect();
    let mut per: Vec<Guides> = vec![Guides::default(); parts.len()];
    let mut stray = Vec::new();
    for c in &guides.clicks {
        let (x, y) = (c.at.x.floor(), c.at.y.floor());
        let owner = (0..parts.len())
            .rev()
            .find(|&i| x >= 0.0 && y >= 0.0 && filled[i].get_or_false(x as isize, y as isize));
        match owner {
            Some(i) => per[i].clicks.push(*c),
            None => stray.push(InitWarning::ClickIgnored {
                at: c.at,
                reason: "not inside any object".into(),
            }),
        }
    }
    if let Some(corners) = guides.corners {
        let mut got: Vec<Vec<DVec2>> = vec![Vec::new(); parts.len()];
        for p in corners {
            let owner = nearest_part(&filled, p);
            got[owner].push(p);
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
    // The parts painted after each one (their masks cover some of its holes).
    let masks_only: Vec<&Mask> = parts.iter().map(|(_, m)| m).collect();
    let mut out = Vec::with_capacity(parts.len());
    for (i, (k, m)) in parts.iter().enumerate() {
        let mut first = initial_parts(image, m, &masks_only[i + 1..], &per[i], options);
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
            first = initial_parts(image, m, &masks_only[i + 1..], &per[i], &coarser);
            reduced = Some((cols, rows));
        }
        let mut inits = first.map_err(|e| {
            if parts.len() > 1 {
                MeshError::in_object(i, Some(sources[*k]), e)
            } else {
                e
            }
        })?;
        let init = &mut inits[0];
        if let Some(to) = reduced {
            init.warnings.push(InitWarning::GridReduced {
                from: (options.cols, options.rows),
                to,
            });
        }
        let first_of_mask = i == 0 || parts[i - 1].0 != *k;
        if first_of_mask {
            for (w, _) in dropped.iter().zip(&dropped_of).filter(|d| d.1 == k) {
                init.warnings.push(w.clone());
            }
        }
        if i == 0 {
            init.warnings.append(&mut stray);
        }
        for init in &mut inits {
            init.source = Some(sources[*k]);
        }
        out.extend(inits);
    }
    // Masks none of whose parts was kept: their warnings go on the first object.
    let kept: Vec<usize> = parts.iter().map(|p| p.0).collect();
    for (w, k) in dropped.into_iter().zip(dropped_of) {
        if !kept.contains(&k) {
            out[0].warnings.push(w);
        }
    }
    Ok(out)
}

/// The part whose mask has a pixel centre nearest to `p` (first on ties).
fn nearest_part(masks: &[Mask], p: DVec2) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (i, m) in masks.iter().enumerate() {
        for y in 0..m.height() {
            for x in 0..m.width() {
                if m.get(x, y) {
                    let d = p.distance_squared(DVec2::new(x as f64 + 0.5, y as f64 + 0.5));
                    if d < best.0 {
                        best = (d, i);
                    }
                }
            }
        }
    }
    best.1
}
