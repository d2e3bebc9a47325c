//! Where the next round's mesh lines go on the object's initial Coons patch: the grid for a
//! number of points, the lines spread by equidistribution of the measured error, and the
//! mesh of those lines built anew on the Coons patch.

use glam::{DVec2, DVec3};
use ogm_geom::{CoonsPatch, Surface};
use ogm_raster::Image;

use super::residual::{Profile, BINS};
use crate::{GradientMesh, MeshError, MeshObject};

/// The fewest pixels a column (row) of patches spans across it, everywhere along it (the
/// chord at seven parameters along the Coons patch): the initial mesh's minimum patch size
/// (`InitOptions::min_patch_size`, 2 px).
const MIN_PIECE: f64 = 2.0;

/// The narrowest chord, pixels, across `[a, b]` of `u` (`along_u`) or of `v` on `patch`.
fn width(patch: &CoonsPatch, along_u: bool, a: f64, b: f64) -> f64 {
    (1..8)
        .map(|k| {
            let t = k as f64 / 8.0;
            let (p, q): (DVec2, DVec2) = match along_u {
                true => (patch.point(a, t), patch.point(b, t)),
                false => (patch.point(t, a), patch.point(t, b)),
            };
            (q - p).length()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The mesh with lines at `ku`, `kv` on `patch`, coloured from `colors`, as the initial mesh
/// is built (`GradientMesh::from_surface`; evenly spaced lines get `α = 1` exactly, as
/// [`GradientMesh::even`] gives them).
pub(super) fn rebuild(
    patch: &CoonsPatch,
    ku: &[f64],
    kv: &[f64],
    colors: &Image,
) -> Result<MeshObject, MeshError> {
    let color_at = |p: DVec2| {
        let mut s = [0.0f32; 4];
        let c = colors.channels().min(4);
        colors.sample_bilinear(p.x, p.y, &mut s[..c]);
        DVec3::new(f64::from(s[0]), f64::from(s[1]), f64::from(s[2]))
    };
    let mesh = if is_even(ku) && is_even(kv) {
        GradientMesh::even(patch, ku.len() - 1, kv.len() - 1, color_at)?
    } else {
        GradientMesh::from_surface(patch, ku, kv, color_at)?
    };
    Ok(MeshObject::new(
        mesh,
        patch.clone(),
        ku.to_vec(),
        kv.to_vec(),
    ))
}

/// The `n + 1` evenly spaced lines `i / n` of `n` patches: a uniform grid's.
pub(super) fn even(n: usize) -> Vec<f64> {
    (0..=n).map(|i| i as f64 / n as f64).collect()
}

/// Whether the lines `k` are [`even`] (exactly `i / n`).
pub(super) fn is_even(k: &[f64]) -> bool {
    let n = k.len().saturating_sub(1).max(1);
    k.iter().enumerate().all(|(i, &t)| t == i as f64 / n as f64)
}

/// The mean length, pixels, of the iso-lines `v = const` (`along_u`) or `u = const` of
/// `patch` (seven of them, each as a 32-segment polyline).
fn extent(patch: &CoonsPatch, along_u: bool) -> f64 {
    let line = |t: f64| {
        (0..32)
            .map(|k| {
                let (s0, s1) = (k as f64 / 32.0, (k + 1) as f64 / 32.0);
                match along_u {
                    true => (patch.point(s1, t) - patch.point(s0, t)).length(),
                    false => (patch.point(t, s1) - patch.point(t, s0)).length(),
                }
            })
            .sum::<f64>()
    };
    (1..8).map(|k| line(k as f64 / 8.0)).sum::<f64>() / 7.0
}

/// The grid `(cols, rows)` of at most `points` control points whose patches are closest to
/// square on `patch`: among the grids of at most `points` points, those whose `cols/rows`
/// is within 15% of the ratio of the patch's mean extents along `u` and `v`, the one of
/// most points (then the nearest ratio); if none is within 15%, the nearest ratio.
pub(super) fn grid_for(patch: &CoonsPatch, points: usize) -> (usize, usize) {
    let ratio = (extent(patch, true) / extent(patch, false).max(1e-9)).ln();
    let near = 0.15f64.ln_1p();
    let grids = (1..points.min(MAX_SIDE + 1)).filter_map(|cols| {
        let rows = (points / (cols + 1)).saturating_sub(1).min(MAX_SIDE);
        let off = ((cols as f64 / rows as f64).ln() - ratio).abs();
        (rows > 0).then_some((cols, rows, off, (cols + 1) * (rows + 1)))
    });
    let key = |g: &(usize, usize, f64, usize)| (g.2 <= near, if g.2 <= near { g.3 } else { 0 });
    grids
        .fold(
            None,
            |best: Option<(usize, usize, f64, usize)>, g| match best {
                Some(b) if (key(&b), -b.2) >= (key(&g), -g.2) => Some(b),
                _ => Some(g),
            },
        )
        .map_or((1, 1), |g| (g.0, g.1))
}

/// The most patches `(cols, rows)` of at least `min_patch` px that `patch` carries: its mean
/// extents along `u` and `v` over `min_patch`, at least 1, at most [`MAX_SIDE`].
pub(super) fn carried(patch: &CoonsPatch, min_patch: f64) -> (usize, usize) {
    let most = |e: f64| ((e / min_patch).floor() as usize).clamp(1, MAX_SIDE);
    (most(extent(patch, true)), most(extent(patch, false)))
}

/// The most patches along one side the refinement makes (the initial mesh's limit).
const MAX_SIDE: usize = crate::init::MAX_GRID_SIDE;

/// `n` intervals of mesh lines along `u` (`along_u`) or `v`, spread by the error `profile`
/// measured on the mesh with lines `k` there: equidistribution (de Boor's, for an error that
/// goes as `h^p` in the spacing `h`). The detail density at parameter `t` is estimated as
/// `D(t) = e(t)/h(t)^p`, `e` the error measured per unit parameter and `h(t)` the current
/// interval holding `t`; the error `Σ_i D_i h_i^{p+1}` of `n` intervals is least for
/// spacing `h ∝ D^{−1/(p+1)}`, so the new lines cut the parameter where
/// `∫₀ᵗ D^{1/(p+1)}` reaches `i/n` of its total. `D` is floored at 1% of its mean (a
/// region without error still gets lines). If an interval would span fewer than
/// `MIN_PIECE` pixels somewhere, the density is blended half-way towards even, up to
/// 8 times, then the lines are even.
pub(super) fn equidistribute(
    patch: &CoonsPatch,
    k: &[f64],
    profile: &Profile,
    along_u: bool,
    n: usize,
    p: f64,
) -> Vec<f64> {
    let e: Vec<f64> = (0..BINS)
        .map(|b| {
            let (a, c) = (b as f64 / BINS as f64, (b + 1) as f64 / BINS as f64);
            match along_u {
                true => profile.sum(a, c, 0.0, 1.0),
                false => profile.sum(0.0, 1.0, a, c),
            }
        })
        .collect();
    let mut d: Vec<f64> = (0..BINS)
        .map(|b| {
            let t = (b as f64 + 0.5) / BINS as f64;
            let i = k.partition_point(|&x| x <= t).clamp(1, k.len() - 1);
            let h = (k[i] - k[i - 1]).max(1e-9);
            e[b] * BINS as f64 / h.powf(p)
        })
        .collect();
    let mean = d.iter().sum::<f64>() / BINS as f64;
    if !(mean > 0.0 && mean.is_finite()) {
        return (0..=n).map(|i| i as f64 / n as f64).collect();
    }
    for x in &mut d {
        *x = x.max(0.01 * mean).powf(1.0 / (p + 1.0));
    }
    let even = |n: usize| (0..=n).map(|i| i as f64 / n as f64).collect::<Vec<f64>>();
    for _ in 0..8 {
        let total: f64 = d.iter().sum();
        let mut knots = vec![0.0];
        let mut acc = 0.0;
        for (b, &x) in d.iter().enumerate() {
            while knots.len() < n && acc + x >= total * knots.len() as f64 / n as f64 {
                let want = total * knots.len() as f64 / n as f64;
                let inside = if x > 0.0 { (want - acc) / x } else { 0.5 };
                knots.push((b as f64 + inside.clamp(0.0, 1.0)) / BINS as f64);
            }
            acc += x;
        }
        while knots.len() < n {
            knots.push(1.0);
        }
        knots.push(1.0);
        let ok = knots
            .windows(2)
            .all(|w| w[1] > w[0] && width(patch, along_u, w[0], w[1]) >= MIN_PIECE);
        if ok {
            return knots;
        }
        let m = total / BINS as f64;
        for x in &mut d {
            *x = 0.5 * (*x + m);
        }
    }
    even(n)
}
