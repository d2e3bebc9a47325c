//! The error a mesh leaves, as the PSNR counts it, binned by mesh-line parameter: where
//! along `u` and along `v` of the initial Coons patch a new mesh line would meet it.

use ogm_raster::{quantize_u8, spread_nearest, Image, Mask};

use crate::{render, GradientMesh, MeshError, RenderOptions};

/// Bins of the profile along each parameter over `[0, 1]`.
pub(super) const BINS: usize = 1024;

/// The squared error of a mesh over the object's pixels, binned by the pixels' mesh-line
/// parameters `(u, v)` on a `BINS × BINS` grid, kept as summed-area table:
/// `table[j·(BINS+1) + i]` is the error of the pixels with `u` in bins `< i` and `v` in
/// bins `< j`.
#[derive(Clone, Debug)]
pub(super) struct Profile {
    table: Vec<f64>,
}

impl Profile {
    /// The error of the pixels with `u ∈ [u0, u1)` and `v ∈ [v0, v1)` (parameters, to the
    /// bin).
    pub(super) fn sum(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> f64 {
        let (i0, i1, j0, j1) = (bin(u0), bin(u1), bin(v0), bin(v1));
        if i1 <= i0 || j1 <= j0 {
            return 0.0;
        }
        let t = |i: usize, j: usize| self.table[j * (BINS + 1) + i];
        (t(i1, j1) - t(i0, j1) - t(i1, j0) + t(i0, j0)).max(0.0)
    }
}

/// The bin edge at or below parameter `t` (`0..=BINS`).
pub(super) fn bin(t: f64) -> usize {
    ((t * BINS as f64).round().max(0.0) as usize).min(BINS)
}

/// The error profile of `mesh` against `image` on `mask` (`None`: every pixel), with the
/// mesh's lines at the Coons parameters `ku` (columns) and `kv` (rows).
///
/// Each pixel's error is the one the PSNR counts (`docs/metrics.md`): the squared RGB
/// difference in 8-bit levels of the render composited over black, so a mask pixel the
/// mesh leaves uncovered counts in full. Its parameters: the render's pixels are reached
/// by sampling each patch `(c, r)` at `n × n` parameter cell centres (`n` twice its
/// longest edge in pixels, so that every covered pixel is hit), the first sample in patch
/// order that lands in a pixel giving it `u = ku[c] + s·(ku[c+1] − ku[c])` at the local
/// parameter `s` (likewise `v`); a pixel no sample reaches (the mask beyond the mesh's
/// border) takes the parameters of the nearest pixel that one reached (breadth first,
/// 4-neighbours, seeded in pixel order: deterministic).
pub(super) fn profile(
    mesh: &GradientMesh,
    ku: &[f64],
    kv: &[f64],
    image: &Image,
    mask: Option<&Mask>,
) -> Result<Profile, MeshError> {
    let (w, h) = (image.width(), image.height());
    let render = render(
        std::slice::from_ref(mesh),
        &RenderOptions::at_scale(w, h, 1.0),
    )?;
    const NONE: (f32, f32) = (f32::NAN, f32::NAN);
    let mut at = vec![NONE; w * h];
    for r in 0..mesh.rows() {
        for c in 0..mesh.cols() {
            let g = mesh.patch_geometry(c, r);
            let corners = [
                g.eval(0.0, 0.0),
                g.eval(1.0, 0.0),
                g.eval(1.0, 1.0),
                g.eval(0.0, 1.0),
            ];
            let longest = (0..4)
                .map(|k| (corners[k] - corners[(k + 1) % 4]).length())
                .fold(0.0, f64::max);
            let n = ((2.0 * longest).ceil() as usize).clamp(2, 4096);
            for b in 0..n {
                let t = (b as f64 + 0.5) / n as f64;
                let gv = kv[r] + t * (kv[r + 1] - kv[r]);
                for a in 0..n {
                    let s = (a as f64 + 0.5) / n as f64;
                    let p = g.eval(s, t);
                    let (x, y) = (p.x.floor(), p.y.floor());
                    if !(x >= 0.0 && y >= 0.0 && x < w as f64 && y < h as f64) {
                        continue;
                    }
                    let k = y as usize * w + x as usize;
                    if at[k].0.is_nan() {
                        at[k] = ((ku[c] + s * (ku[c + 1] - ku[c])) as f32, gv as f32);
                    }
                }
            }
        }
    }
    // Pixels no sample reached: the parameters of the nearest one that was.
    spread_nearest(w, h, &mut at, |a| !a.0.is_nan(), |_| true);
    let (rc, rgba) = (image.channels(), render.data());
    let channel = |c: usize| if rc < 3 { 0 } else { c };
    let cell = |t: f32| ((f64::from(t) * BINS as f64).floor().max(0.0) as usize).min(BINS - 1);
    let mut hist = vec![0.0; BINS * BINS];
    for (k, (a, b)) in image
        .data()
        .chunks_exact(rc)
        .zip(rgba.chunks_exact(4))
        .enumerate()
    {
        if mask.is_some_and(|m| !m.data()[k]) || at[k].0.is_nan() {
            continue;
        }
        let alpha = b[3].clamp(0.0, 1.0);
        let d2: f64 = (0..3)
            .map(|c| {
                let d = quantize_u8(a[channel(c)]) as f64 - quantize_u8(b[c] * alpha) as f64;
                d * d
            })
            .sum();
        hist[cell(at[k].1) * BINS + cell(at[k].0)] += d2;
    }
    let n = BINS + 1;
    let mut table = vec![0.0; n * n];
    for j in 0..BINS {
        let mut row = 0.0;
        for i in 0..BINS {
            row += hist[j * BINS + i];
            table[(j + 1) * n + i + 1] = table[j * n + i + 1] + row;
        }
    }
    Ok(Profile { table })
}
