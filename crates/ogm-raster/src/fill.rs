//! Harmonic (membrane) filling: inpainting masked-out regions from their surroundings
//! (paper Sec. 5 inpaints an occluded shadow) and estimating foreground colours in a band
//! along an object's boundary by extrapolating interior colours outward (stand-in for the
//! paper's coherent matting, Sec. 4.1).

use rayon::prelude::*;

use crate::multigrid::{Multigrid, NONE};
use crate::{Image, Mask, RasterError};

/// Options of the harmonic solve shared by [`inpaint`] and [`foreground_colors`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FillOptions {
    /// Stop when the residual norm falls below `tolerance` times the right-hand side's.
    /// Default 1e-7.
    pub tolerance: f64,
    /// Iteration cap of the conjugate-gradient solve per channel. Default 20 000.
    pub max_iterations: usize,
}

impl Default for FillOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-7,
            max_iterations: 20_000,
        }
    }
}

/// Options of [`foreground_colors`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForegroundOptions {
    /// Object pixels farther than this (pixels, Euclidean) from every background pixel are
    /// trusted as pure foreground; the ones closer are re-estimated. Default 2.0.
    pub inner_margin: f32,
    /// Width (pixels) of the band outside the object that receives extrapolated colours.
    /// Default 3.0.
    pub outer_band: f32,
    /// The harmonic solve.
    pub fill: FillOptions,
}

impl Default for ForegroundOptions {
    fn default() -> Self {
        Self {
            inner_margin: 2.0,
            outer_band: 3.0,
            fill: FillOptions::default(),
        }
    }
}

/// Fills the pixels of `region` smoothly from the rest of `image`: every channel of the
/// filled pixels solves the discrete Laplace equation `Δu = 0` (5-point stencil) with the
/// surrounding pixels as Dirichlet data and no-flux (Neumann) conditions at the image
/// border. Pixels outside `region` are unchanged. A connected part of `region` that
/// covers the whole image (no known neighbour) keeps the mean of the known pixels, or 0.
///
/// A linear ramp is harmonic, so a hole in a ramp is filled with the ramp itself.
///
/// # Errors
/// [`RasterError::MaskSize`] if `region` and `image` differ in size.
pub fn inpaint(image: &Image, region: &Mask, options: &FillOptions) -> Result<Image, RasterError> {
    region.check_size(image)?;
    let domain = Mask::filled(image.width(), image.height(), true);
    Ok(harmonic_fill(image, &region.inverted(), &domain, options))
}

/// Foreground colours along an object boundary: the colours of object pixels deeper than
/// `inner_margin` are kept and extended harmonically over the rest of the object and over
/// a band of width `outer_band` outside it (Dirichlet on the trusted pixels, no flux at the
/// band's outer edge), so that boundary samples take the object's colour instead of a mix
/// with the background. Returns an image of the input's size: estimated colours on the
/// object and band, the input elsewhere; and the mask of re-estimated pixels.
///
/// If no object pixel is deeper than `inner_margin`, the deepest object pixels are
/// trusted instead.
///
/// # Errors
/// [`RasterError::MaskSize`] on a size mismatch, [`RasterError::EmptyMask`] if the mask
/// has no object pixel.
pub fn foreground_colors(
    image: &Image,
    mask: &Mask,
    options: &ForegroundOptions,
) -> Result<(Image, Mask), RasterError> {
    mask.check_size(image)?;
    let Some(bbox) = mask.bounding_box() else {
        return Err(RasterError::EmptyMask);
    };
    // Everything below happens within `outer_band` of the object: worked out in the
    // object's window (a margin of two more pixels, so that no pixel of the band is on an
    // edge of the window that is not one of the image), with the same result as on the
    // whole frame: the pixel order is the frame's, the nearest background pixel of an
    // object pixel is never farther inside the window than outside it, and no pixel of the
    // band loses a neighbour.
    let margin = (options.outer_band.max(0.0).ceil() as usize).saturating_add(2);
    let (w, h) = (image.width(), image.height());
    let win = bbox.grown(margin, w, h);
    if (win.width(), win.height()) == (w, h) {
        return foreground_in(image, mask, options);
    }
    let (local, estimated) = foreground_in(&image.crop(win), &mask.crop(win), options)?;
    let mut out = image.clone();
    let c = image.channels();
    for y in 0..win.height() {
        let dst = ((win.y0 + y) * w + win.x0) * c;
        out.data_mut()[dst..dst + win.width() * c].copy_from_slice(local.row(y));
    }
    Ok((out, estimated.uncrop(win.x0, win.y0, w, h)))
}

/// [`foreground_colors`] on the whole of `image` (`mask` not empty, of its size).
fn foreground_in(
    image: &Image,
    mask: &Mask,
    options: &ForegroundOptions,
) -> Result<(Image, Mask), RasterError> {
    let depth = mask.distance_to_background();
    let deepest = mask
        .data()
        .iter()
        .zip(&depth)
        .filter(|(&m, _)| m)
        .map(|(_, &d)| d)
        .fold(0.0f32, f32::max);
    // On an all-object mask every depth is infinite: everything is trusted.
    let margin = options.inner_margin.min(deepest * 0.999);
    let trusted_data = mask
        .data()
        .iter()
        .zip(&depth)
        .map(|(&m, &d)| m && (d > margin || d.is_infinite()))
        .collect();
    let trusted = Mask::try_from_vec(mask.width(), mask.height(), trusted_data)?;
    let domain = mask.dilate(options.outer_band);
    let estimated = domain.minus(&trusted);
    Ok((
        harmonic_fill(image, &trusted, &domain, &options.fill),
        estimated,
    ))
}

/// Unknowns from which [`harmonic_fill`] preconditions with [`Multigrid`] instead of Jacobi.
const MULTIGRID_UNKNOWNS: usize = 1 << 15;

/// Solves `Δu = 0` on the unknown pixels `domain \ known` for every channel, with the
/// values of `known` pixels as Dirichlet data and edges to pixels outside
/// `domain ∪ known` dropped (Neumann). Matrix-free Jacobi-preconditioned conjugate
/// gradient on the graph Laplacian (symmetric positive definite on every part of the
/// unknown set that touches a known pixel), preconditioned by Jacobi or, on large systems
/// whose every part touches a known pixel, by a multigrid V-cycle ([`Multigrid`]). A large
/// system of several connected parts is solved part by part (`harmonic_fill_with`); a part
/// that touches no known pixel keeps their mean.
fn harmonic_fill(image: &Image, known: &Mask, domain: &Mask, options: &FillOptions) -> Image {
    harmonic_fill_with(image, known, domain, options, Preconditioner::Auto).0
}

/// How [`harmonic_fill_with`] preconditions its conjugate gradients.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Preconditioner {
    /// Multigrid from [`MULTIGRID_UNKNOWNS`] unknowns where it applies, else Jacobi; a
    /// system of that size in several parts solved part by part, multigrid from
    /// [`SMALL_PART`] unknowns a part.
    Auto,
    /// Jacobi always, on the whole system at once (the tests' reference).
    #[cfg_attr(not(test), allow(dead_code))]
    Jacobi,
}

/// What [`harmonic_fill_with`] did: per channel the most iterations any of its systems
/// took, and how many systems the unknowns were solved as.
#[derive(Debug)]
#[cfg_attr(not(test), allow(dead_code))]
struct FillStats {
    iterations: Vec<usize>,
    systems: usize,
}

/// [`harmonic_fill`], and what its solves took.
fn harmonic_fill_with(
    image: &Image,
    known: &Mask,
    domain: &Mask,
    options: &FillOptions,
    preconditioner: Preconditioner,
) -> (Image, FillStats) {
    let (w, h, nc) = (image.width(), image.height(), image.channels());
    let kd = known.data();
    let dd = domain.data();
    let mut index = vec![u32::MAX; w * h];
    let mut pixels = Vec::new();
    for p in 0..w * h {
        if dd[p] && !kd[p] {
            index[p] = pixels.len() as u32;
            pixels.push(p);
        }
    }
    let mut out = image.clone();
    if pixels.is_empty() {
        let stats = FillStats {
            iterations: vec![0; nc],
            systems: 0,
        };
        return (out, stats);
    }
    // Graph: up to 4 unknown neighbours, the degree, and the known neighbours' pixels.
    let n = pixels.len();
    let mut nbrs = vec![[u32::MAX; 4]; n];
    let mut degree = vec![0.0f64; n];
    let mut known_nbrs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, &p) in pixels.iter().enumerate() {
        let (x, y) = (p % w, p / w);
        let cand = [
            (x > 0).then(|| p - 1),
            (x + 1 < w).then(|| p + 1),
            (y > 0).then(|| p - w),
            (y + 1 < h).then(|| p + w),
        ];
        for (k, q) in cand.into_iter().enumerate() {
            let Some(q) = q else { continue };
            if kd[q] {
                degree[i] += 1.0;
                known_nbrs[i].push(q);
            } else if dd[q] {
                degree[i] += 1.0;
                nbrs[i][k] = index[q];
            }
        }
    }
    let known_count = kd.iter().filter(|&&b| b).count();
    // Initial guess: the mean of the known pixels (what a part without Dirichlet data keeps).
    let means: Vec<f64> = (0..nc)
        .map(|c| {
            if known_count == 0 {
                return 0.0;
            }
            let src = image.data();
            kd.iter()
                .enumerate()
                .filter(|(_, &b)| b)
                .map(|(p, _)| f64::from(src[p * nc + c]))
                .sum::<f64>()
                / known_count as f64
        })
        .collect();
    let system = System {
        nbrs,
        degree,
        known_nbrs,
        cells: pixels
            .iter()
            .map(|&p| ((p % w) as u32, (p / w) as u32))
            .collect(),
    };
    // A large system of several parts (the holes of a cheese, the cells of a lattice) is
    // solved part by part: the parts do not interact, and each part's solve then works in
    // memory of about its own size, to its share of the whole system's criterion (below).
    // Parts under `SMALL_PART` unknowns are solved together, as one system.
    let groups = if preconditioner == Preconditioner::Auto && n >= MULTIGRID_UNKNOWNS {
        let (mut small, mut large): (Vec<u32>, Vec<Vec<u32>>) = (Vec::new(), Vec::new());
        for part in system.parts() {
            if part.len() < SMALL_PART {
                small.extend(part);
            } else {
                large.push(part);
            }
        }
        if !small.is_empty() {
            small.sort_unstable();
            large.push(small);
        }
        large
    } else {
        Vec::new()
    };
    // Per channel, the norm of the whole system's right-hand side `‖b‖`: a part of `n_k`
    // unknowns stops where its residual is `tolerance·‖b‖·√(n_k/n)`, so that the parts'
    // residuals together meet the whole system's criterion (a part's own `‖b_k‖` can be
    // 0: a part without data, or whose known neighbours are all 0).
    let src = image.data();
    let rhs =
        |qs: &Vec<usize>, c: usize| -> f64 { qs.iter().map(|&q| f64::from(src[q * nc + c])).sum() };
    let (systems, members, references): (Vec<System>, Vec<Vec<u32>>, Vec<f64>) =
        if groups.len() <= 1 {
            // One system (also when every part is small: they are all solved together).
            (vec![system], vec![Vec::new()], Vec::new())
        } else {
            let norms: Vec<f64> = (0..nc)
                .map(|c| {
                    let sq: f64 = system.known_nbrs.iter().map(|qs| rhs(qs, c).powi(2)).sum();
                    sq.sqrt()
                })
                .collect();
            let mut local = vec![NONE; n];
            for m in &groups {
                for (k, &i) in m.iter().enumerate() {
                    local[i as usize] = k as u32;
                }
            }
            let systems = groups
                .iter()
                .map(|m| system.restricted(m, &local))
                .collect();
            // The whole system is not needed any more: only its parts are solved.
            drop(system);
            let references = groups
                .iter()
                .flat_map(|m| {
                    let share = (m.len() as f64 / n as f64).sqrt();
                    norms.iter().map(move |&b| b * share)
                })
                .collect();
            (systems, groups, references)
        };
    let jobs: Vec<(usize, usize)> = (0..systems.len())
        .flat_map(|k| (0..nc).map(move |c| (k, c)))
        .collect();
    // Large systems are preconditioned by multigrid (Jacobi-preconditioned CG took ~1,800
    // iterations, 20 s, on a 660,000 px hole), if it applies: every part has data. Parts
    // solved on their own take it from `SMALL_PART` unknowns, as the large system they
    // came from did (the 21 holes of a 7.7 MP cheese photo: 6.7 s in all with Jacobi on
    // the parts under `MULTIGRID_UNKNOWNS`, 5.9 s so).
    let multigrid_from = if systems.len() == 1 {
        MULTIGRID_UNKNOWNS
    } else {
        SMALL_PART
    };
    let multigrids: Vec<Option<Multigrid>> = systems
        .par_iter()
        .map(|sys| {
            (preconditioner == Preconditioner::Auto
                && sys.nbrs.len() >= multigrid_from
                && every_part_has_data(&sys.nbrs, &sys.known_nbrs))
            .then(|| Multigrid::new(&sys.nbrs, &sys.degree, sys.cells.clone()))
            .flatten()
        })
        .collect();
    let solved: Vec<(Vec<f64>, usize)> = jobs
        .par_iter()
        .map(|&(k, c)| {
            let sys = &systems[k];
            let b: Vec<f64> = sys.known_nbrs.iter().map(|qs| rhs(qs, c)).collect();
            let mut u = vec![means[c]; b.len()];
            // A part without data keeps the mean (its Laplacian is singular).
            if sys.known_nbrs.iter().all(Vec::is_empty) {
                return (u, 0);
            }
            let reference = references.get(k * nc + c).copied();
            let (nbrs, degree) = (&sys.nbrs, &sys.degree);
            let iterations = match &multigrids[k] {
                Some(mg) => {
                    let mut ws = mg.workspace();
                    pcg(nbrs, degree, &b, &mut u, options, reference, &mut |r, z| {
                        mg.cycle(&mut ws, r, z)
                    })
                }
                None => pcg(
                    nbrs,
                    degree,
                    &b,
                    &mut u,
                    options,
                    reference,
                    &mut jacobi(degree),
                ),
            };
            (u, iterations)
        })
        .collect();
    let data = out.data_mut();
    let mut iterations = vec![0; nc];
    for (&(k, c), (u, it)) in jobs.iter().zip(&solved) {
        iterations[c] = iterations[c].max(*it);
        if members[k].is_empty() {
            for (i, &p) in pixels.iter().enumerate() {
                data[p * nc + c] = u[i] as f32;
            }
        } else {
            for (&i, &v) in members[k].iter().zip(u) {
                data[pixels[i as usize] * nc + c] = v as f32;
            }
        }
    }
    let stats = FillStats {
        iterations,
        systems: systems.len(),
    };
    (out, stats)
}

/// Parts of fewer unknowns than this are solved together by [`harmonic_fill_with`].
const SMALL_PART: usize = 1 << 12;

/// The graph Laplacian of a fill's unknowns: up to 4 unknown neighbours (index, or
/// [`NONE`]), the degree, the known neighbours' pixels and each unknown's `(x, y)`.
struct System {
    nbrs: Vec<[u32; 4]>,
    degree: Vec<f64>,
    known_nbrs: Vec<Vec<usize>>,
    cells: Vec<(u32, u32)>,
}

impl System {
    /// The connected parts of the unknowns, each in increasing index order, the parts in
    /// the order of their first unknown.
    fn parts(&self) -> Vec<Vec<u32>> {
        let n = self.nbrs.len();
        let mut seen = vec![false; n];
        let mut parts = Vec::new();
        let mut stack = Vec::new();
        for start in 0..n {
            if seen[start] {
                continue;
            }
            seen[start] = true;
            stack.push(start as u32);
            let mut part = Vec::new();
            while let Some(i) = stack.pop() {
                part.push(i);
                for &j in &self.nbrs[i as usize] {
                    if j != NONE && !seen[j as usize] {
                        seen[j as usize] = true;
                        stack.push(j);
                    }
                }
            }
            part.sort_unstable();
            parts.push(part);
        }
        parts
    }

    /// The system of the unknowns `members` (increasing, closed under neighbours: whole
    /// parts), renumbered in that order: `local[i]` is unknown `i`'s position among the
    /// members of its own system (one map for all the systems, which are disjoint). Cells
    /// are moved to the members' bounding box, its origin rounded down to even
    /// coordinates (multigrid's 2 × 2 aggregates stay the same).
    fn restricted(&self, members: &[u32], local: &[u32]) -> System {
        let (x0, y0) = members.iter().fold((u32::MAX, u32::MAX), |(x, y), &i| {
            let (cx, cy) = self.cells[i as usize];
            (x.min(cx), y.min(cy))
        });
        let (x0, y0) = (x0 & !1, y0 & !1);
        System {
            nbrs: members
                .iter()
                .map(|&i| {
                    self.nbrs[i as usize].map(|j| if j == NONE { NONE } else { local[j as usize] })
                })
                .collect(),
            degree: members.iter().map(|&i| self.degree[i as usize]).collect(),
            known_nbrs: members
                .iter()
                .map(|&i| self.known_nbrs[i as usize].clone())
                .collect(),
            cells: members
                .iter()
                .map(|&i| {
                    let (x, y) = self.cells[i as usize];
                    (x - x0, y - y0)
                })
                .collect(),
        }
    }
}

/// `y = L x` with `L_ii = degree_i` and `L_ij = -1` for unknown neighbours.
fn apply(nbrs: &[[u32; 4]], degree: &[f64], x: &[f64], y: &mut [f64]) {
    for i in 0..x.len() {
        let mut s = degree[i] * x[i];
        for &j in &nbrs[i] {
            if j != u32::MAX {
                s -= x[j as usize];
            }
        }
        y[i] = s;
    }
}

/// Preconditioned conjugate gradient for `L u = b`, starting from `u` (Shewchuk 1994, "An
/// Introduction to the Conjugate Gradient Method Without the Agonizing Pain", §12, Fig.
/// B3); `precondition(r, z)` sets `z = M⁻¹ r`. Stops when `‖r‖ ≤ tolerance · ‖b‖`, or
/// `tolerance · reference` when a reference is given (a part of a larger system), or
/// relative to the first residual when that reference is 0. Returns the iterations taken.
fn pcg(
    nbrs: &[[u32; 4]],
    degree: &[f64],
    b: &[f64],
    u: &mut [f64],
    options: &FillOptions,
    reference: Option<f64>,
    precondition: &mut dyn FnMut(&[f64], &mut [f64]),
) -> usize {
    let n = b.len();
    let mut r = vec![0.0; n];
    apply(nbrs, degree, u, &mut r);
    for i in 0..n {
        r[i] = b[i] - r[i];
    }
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let bnorm = match reference {
        None => norm(b),
        Some(0.0) => norm(&r),
        Some(x) => x,
    }
    .max(1e-300);
    let mut z = vec![0.0; n];
    precondition(&r, &mut z);
    let mut p = z.clone();
    let mut q = vec![0.0; n];
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    for it in 0..options.max_iterations {
        let rnorm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if rnorm <= options.tolerance * bnorm {
            return it;
        }
        apply(nbrs, degree, &p, &mut q);
        let pq: f64 = p.iter().zip(&q).map(|(a, b)| a * b).sum();
        if pq <= 0.0 {
            return it;
        }
        let alpha = rz / pq;
        for i in 0..n {
            u[i] += alpha * p[i];
            r[i] -= alpha * q[i];
        }
        precondition(&r, &mut z);
        let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    options.max_iterations
}

/// The Jacobi preconditioner `z = D⁻¹ r` (`D = diag L`; 0 where the degree is 0).
fn jacobi(degree: &[f64]) -> impl Fn(&[f64], &mut [f64]) + '_ {
    move |r, z| {
        for i in 0..r.len() {
            let inv = if degree[i] > 0.0 {
                1.0 / degree[i]
            } else {
                0.0
            };
            z[i] = r[i] * inv;
        }
    }
}

/// Whether every connected part of the unknowns has a known neighbour (`L` is then
/// positive definite, as [`Multigrid`] needs).
fn every_part_has_data(nbrs: &[[u32; 4]], known_nbrs: &[Vec<usize>]) -> bool {
    let n = nbrs.len();
    let mut seen = vec![false; n];
    let mut stack = Vec::new();
    for start in 0..n {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut data = false;
        while let Some(i) = stack.pop() {
            data |= !known_nbrs[i].is_empty();
            for &j in &nbrs[i] {
                if j != NONE && !seen[j as usize] {
                    seen[j as usize] = true;
                    stack.push(j as usize);
                }
            }
        }
        if !data {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An anti-aliased disk of `fg` over `bg` (16×16 supersampled coverage per pixel).
    fn disk_image(n: usize, cx: f64, cy: f64, r: f64, fg: [f32; 3], bg: [f32; 3]) -> Image {
        let mut img = Image::new(n, n, 3);
        for y in 0..n {
            for x in 0..n {
                let mut cov = 0.0;
                for sy in 0..16 {
                    for sx in 0..16 {
                        let px = x as f64 + (sx as f64 + 0.5) / 16.0;
                        let py = y as f64 + (sy as f64 + 0.5) / 16.0;
                        if (px - cx).hypot(py - cy) <= r {
                            cov += 1.0 / 256.0;
                        }
                    }
                }
                let a = cov as f32;
                let p = img.pixel_mut(x, y);
                for c in 0..3 {
                    p[c] = a * fg[c] + (1.0 - a) * bg[c];
                }
            }
        }
        img
    }

    #[test]
    fn foreground_in_the_window_is_the_whole_frame_result() {
        // A shaded disk (so the fill has something to extend), near an edge and well
        // inside; bit for bit what the solve on the whole frame gives.
        for (cx, cy) in [(20.0, 26.0), (4.0, 30.0), (38.0, 57.5)] {
            let mut img = disk_image(64, cx, cy, 9.5, [0.9, 0.3, 0.1], [0.1, 0.2, 0.6]);
            for y in 0..64 {
                for x in 0..64 {
                    img.pixel_mut(x, y)[1] += 0.002 * (x + 2 * y) as f32;
                }
            }
            let mask = Mask::from_fn(64, 64, |x, y| {
                (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy) <= 9.5
            });
            let options = ForegroundOptions::default();
            let (a, ma) = foreground_colors(&img, &mask, &options).unwrap();
            let (b, mb) = foreground_in(&img, &mask, &options).unwrap();
            assert_eq!(ma, mb);
            assert!(ma.count() > 0);
            assert_eq!(a.data(), b.data(), "disk at ({cx}, {cy})");
        }
    }

    #[test]
    fn foreground_band_keeps_the_disk_colour() {
        let fg = [0.85, 0.2, 0.1];
        let img = disk_image(48, 24.3, 23.6, 14.2, fg, [0.05, 0.3, 0.9]);
        // mask as a matte would give it: coverage >= 1/2, from the red channel
        let mask = Mask::from_fn(48, 48, |x, y| img.pixel(x, y)[0] >= 0.45);
        let (est, band) = foreground_colors(&img, &mask, &ForegroundOptions::default()).unwrap();
        // the band reaches outside the object, and mixed pixels are in it
        assert!(band.minus(&mask).count() > 100);
        let mut mixed = 0;
        for y in 0..48 {
            for x in 0..48 {
                if !band.get(x, y) {
                    continue;
                }
                let p = est.pixel(x, y);
                for c in 0..3 {
                    assert!((p[c] - fg[c]).abs() <= 2.0 / 255.0, "({x},{y}) {p:?}");
                }
                if (img.pixel(x, y)[0] - fg[0]).abs() > 0.05 {
                    mixed += 1;
                }
            }
        }
        assert!(
            mixed > 50,
            "the test must exercise contaminated pixels, saw {mixed}"
        );
        // far background untouched
        assert_eq!(est.pixel(0, 0), img.pixel(0, 0));
    }

    #[test]
    fn inpainting_a_hole_in_a_ramp_restores_the_ramp() {
        let (w, h) = (64, 48);
        let ramp = |x: usize, y: usize| {
            let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
            [
                0.1 + 0.01 * cx,
                0.9 - 0.012 * cy,
                0.3 + 0.004 * cx + 0.005 * cy,
            ]
        };
        let mut img = Image::new(w, h, 3);
        let hole = Mask::from_fn(w, h, |x, y| {
            (x as f64 - 30.0).hypot((y as f64 - 22.0) * 1.3) < 15.0
                || (40..52).contains(&x) && (5..40).contains(&y)
        });
        for y in 0..h {
            for x in 0..w {
                let v = if hole.get(x, y) {
                    [0.0, 1.0, 0.5]
                } else {
                    ramp(x, y)
                };
                img.pixel_mut(x, y).copy_from_slice(&v);
            }
        }
        let out = inpaint(&img, &hole, &FillOptions::default()).unwrap();
        let mut worst = 0.0f32;
        for y in 0..h {
            for x in 0..w {
                let want = ramp(x, y);
                for c in 0..3 {
                    worst = worst.max((out.pixel(x, y)[c] - want[c]).abs());
                }
            }
        }
        assert!(worst <= 1.0 / 255.0, "worst error {worst}");
        assert!(hole.count() > 500);
    }

    #[test]
    fn a_large_hole_is_filled_by_multigrid_as_by_jacobi_in_far_fewer_iterations() {
        // A 240×200 hole (48,000 unknowns, over the multigrid threshold) in a shaded image,
        // its left side on the image's border (Neumann there), with an island of data.
        let (w, h) = (300, 240);
        let mut img = Image::new(w, h, 3);
        for y in 0..h {
            for x in 0..w {
                let (fx, fy) = (x as f32 / w as f32, y as f32 / h as f32);
                img.pixel_mut(x, y).copy_from_slice(&[
                    0.5 + 0.4 * (6.0 * fx).sin() * fy,
                    0.2 + 0.6 * fx * fx,
                    0.8 - 0.5 * fy,
                ]);
            }
        }
        let hole = Mask::from_fn(w, h, |x, y| {
            x < 240 && (20..220).contains(&y) && !((100..110).contains(&x) && (90..95).contains(&y))
        });
        assert!(hole.count() >= MULTIGRID_UNKNOWNS);
        let domain = Mask::filled(w, h, true);
        let known = hole.inverted();
        let options = FillOptions::default();
        let (mg, mg_stats) =
            harmonic_fill_with(&img, &known, &domain, &options, Preconditioner::Auto);
        let (jac, jac_stats) =
            harmonic_fill_with(&img, &known, &domain, &options, Preconditioner::Jacobi);
        let (mg_its, jac_its) = (mg_stats.iterations, jac_stats.iterations);
        let worst = mg
            .data()
            .iter()
            .zip(jac.data())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        // Both solve to the same relative residual: the fills agree far below a level.
        assert!(worst < 1e-4, "largest difference {worst}");
        for (m, j) in mg_its.iter().zip(&jac_its) {
            assert!(
                10 * m < *j,
                "multigrid {mg_its:?} against Jacobi {jac_its:?} iterations"
            );
        }
    }

    #[test]
    fn the_cells_of_a_lattice_are_filled_part_by_part_as_in_one_system() {
        // One-pixel lines of data at uneven spacing cut the unknowns into 20 parts, some
        // under `SMALL_PART` (solved together) and some over it (each on its own, with
        // multigrid): the fill agrees with one Jacobi solve of the whole system.
        let (w, h) = (330, 250);
        let mut img = Image::new(w, h, 3);
        for y in 0..h {
            for x in 0..w {
                let (fx, fy) = (x as f32 / w as f32, y as f32 / h as f32);
                img.pixel_mut(x, y).copy_from_slice(&[
                    0.5 + 0.4 * (9.0 * fx).sin() * (5.0 * fy).cos(),
                    0.3 + 0.5 * fx * fy,
                    0.9 - 0.6 * fy * fy,
                ]);
            }
        }
        let (xs, ys) = ([0, 40, 130, 200, 260, 329], [0, 35, 130, 190, 249]);
        let known = Mask::from_fn(w, h, |x, y| xs.contains(&x) || ys.contains(&y));
        let hole = known.inverted();
        assert!(hole.count() >= MULTIGRID_UNKNOWNS);
        let domain = Mask::filled(w, h, true);
        let options = FillOptions::default();
        let (parts, stats) =
            harmonic_fill_with(&img, &known, &domain, &options, Preconditioner::Auto);
        // 6 cells of at least `SMALL_PART` unknowns, and the 14 others together.
        assert_eq!(stats.systems, 7, "{stats:?}");
        let (whole, _) =
            harmonic_fill_with(&img, &known, &domain, &options, Preconditioner::Jacobi);
        let worst = parts
            .data()
            .iter()
            .zip(whole.data())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "largest difference {worst}");
        // Known pixels are kept, and the fill changed the unknown ones.
        for p in 0..w * h {
            let (a, b) = (
                &parts.data()[3 * p..3 * p + 3],
                &img.data()[3 * p..3 * p + 3],
            );
            assert_eq!(known.data()[p], a == b, "pixel {p}");
        }
    }

    #[test]
    fn a_part_without_data_keeps_the_mean_and_costs_no_iterations() {
        // Two parts of a large system: the left one touches the known column x < 10, the
        // right one (beyond a gap outside the domain) touches nothing. Its Laplacian is
        // singular and its right-hand side 0: it keeps the known pixels' mean, without
        // iterating (a relative stop on its own zero right-hand side never came).
        let (w, h) = (400, 200);
        let mut img = Image::new(w, h, 3);
        for y in 0..h {
            for x in 0..w {
                let v = 0.2 + 0.6 * y as f32 / h as f32;
                img.pixel_mut(x, y).copy_from_slice(&[v, 1.0 - v, 0.5]);
            }
        }
        let domain = Mask::from_fn(w, h, |x, _| !(190..210).contains(&x));
        let known = Mask::from_fn(w, h, |x, _| x < 10);
        assert!(domain.minus(&known).count() >= MULTIGRID_UNKNOWNS);
        let options = FillOptions::default();
        let (parts, stats) =
            harmonic_fill_with(&img, &known, &domain, &options, Preconditioner::Auto);
        assert_eq!(stats.systems, 2, "{stats:?}");
        let (whole, _) =
            harmonic_fill_with(&img, &known, &domain, &options, Preconditioner::Jacobi);
        for (c, &its) in stats.iterations.iter().enumerate() {
            assert!(its < 200, "channel {c}: {its} iterations");
        }
        // The mean of the known column, per channel.
        let mean: Vec<f32> = (0..3)
            .map(|c| (0..h).map(|y| img.pixel(0, y)[c]).sum::<f32>() / h as f32)
            .collect();
        for y in 0..h {
            for x in (10..190).chain(210..w) {
                let (a, b) = (parts.pixel(x, y), whole.pixel(x, y));
                for c in 0..3 {
                    let want = if x >= 210 { mean[c] } else { b[c] };
                    assert!(
                        (a[c] - want).abs() < 1e-4,
                        "({x}, {y}) {c}: {} vs {want}",
                        a[c]
                    );
                }
            }
        }
    }

    #[test]
    fn the_multigrid_cycle_is_symmetric_and_positive() {
        // B must be SPD for conjugate gradients: <Bx, y> = <x, By>, <Bx, x> > 0.
        let (w, h) = (90, 70);
        let known = Mask::from_fn(w, h, |x, y| x == 0 || y == h - 1 || (x + 2 * y) % 97 == 0);
        let (mut nbrs, mut degree, mut cells) = (Vec::new(), Vec::new(), Vec::new());
        let mut index = vec![NONE; w * h];
        for p in 0..w * h {
            if !known.data()[p] {
                index[p] = cells.len() as u32;
                cells.push(((p % w) as u32, (p / w) as u32));
            }
        }
        for &(x, y) in &cells {
            let (x, y) = (x as usize, y as usize);
            let mut n = [NONE; 4];
            let mut d = 0.0;
            let cand = [
                (x > 0).then(|| (x - 1, y)),
                (x + 1 < w).then(|| (x + 1, y)),
                (y > 0).then(|| (x, y - 1)),
                (y + 1 < h).then(|| (x, y + 1)),
            ];
            for (k, c) in cand.into_iter().enumerate() {
                let Some((cx, cy)) = c else { continue };
                d += 1.0;
                if !known.get(cx, cy) {
                    n[k] = index[cy * w + cx];
                }
            }
            nbrs.push(n);
            degree.push(d);
        }
        let mg = Multigrid::new(&nbrs, &degree, cells).expect("a rectangle aggregates");
        assert!(mg.depth() >= 3, "{} levels", mg.depth());
        let n = degree.len();
        let vec_of = |seed: f64| -> Vec<f64> {
            (0..n)
                .map(|i| (i as f64 * 0.37 + seed).sin() * 1.3 + (i as f64 * 0.011).cos())
                .collect()
        };
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        for seeds in [(0.1, 2.0), (1.5, 0.7), (3.0, 5.5)] {
            let (x, y) = (vec_of(seeds.0), vec_of(seeds.1));
            let (mut bx, mut by) = (vec![0.0; n], vec![0.0; n]);
            let mut ws = mg.workspace();
            mg.cycle(&mut ws, &x, &mut bx);
            mg.cycle(&mut ws, &y, &mut by);
            let (a, b) = (dot(&bx, &y), dot(&x, &by));
            assert!(
                (a - b).abs() <= 1e-9 * a.abs().max(b.abs()),
                "{a} against {b}"
            );
            assert!(dot(&bx, &x) > 0.0);
        }
    }

    #[test]
    fn inpainting_at_the_border_is_smooth_and_bounded() {
        // Neumann at the border: a hole touching the left edge takes values within the
        // range of its Dirichlet data (maximum principle).
        let mut img = Image::new(20, 10, 1);
        for y in 0..10 {
            for x in 0..20 {
                img.pixel_mut(x, y)[0] = (x as f32 * 0.3).sin() * 0.5 + 0.5;
            }
        }
        let hole = Mask::from_fn(20, 10, |x, y| x < 6 && (2..8).contains(&y));
        let out = inpaint(&img, &hole, &FillOptions::default()).unwrap();
        let (lo, hi) = img
            .data()
            .iter()
            .enumerate()
            .filter(|(p, _)| !hole.data()[*p])
            .fold((f32::MAX, f32::MIN), |(a, b), (_, &v)| (a.min(v), b.max(v)));
        for y in 2..8 {
            for x in 0..6 {
                let v = out.pixel(x, y)[0];
                assert!(v >= lo - 1e-6 && v <= hi + 1e-6);
            }
        }
        assert!(matches!(
            inpaint(&img, &Mask::filled(3, 3, false), &FillOptions::default()),
            Err(RasterError::MaskSize { .. })
        ));
    }
}
