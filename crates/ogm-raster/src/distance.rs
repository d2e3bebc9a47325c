//! Exact Euclidean distance transform of a [`Mask`] (Felzenszwalb & Huttenlocher,
//! "Distance Transforms of Sampled Functions", Theory of Computing 8, 2012), and erosion
//! and dilation by a Euclidean radius built on it.

use rayon::prelude::*;

use crate::Mask;

/// Squared "infinite" distance; finite so that parabola intersections stay well defined.
const FAR: f64 = 1e20;

impl Mask {
    /// For every pixel, the Euclidean distance (in pixels, centre to centre) to the nearest
    /// pixel whose value is `target`; 0 on such pixels, `f32::INFINITY` everywhere if there
    /// is none. Pixels outside the image never count as targets.
    ///
    /// Exact: `d(p) = min_q |p - q|` over target pixels `q`. Columns first (the distance to
    /// the nearest target in the column, by two linear scans), then along each row the
    /// lower envelope of parabolas `(x - q)² + g(q)²`; O(width·height).
    pub fn distance_to(&self, target: bool) -> Vec<f32> {
        let (w, h) = (self.width(), self.height());
        if w == 0 || h == 0 {
            return Vec::new();
        }
        // Columns: for a binary image the 1-D transform is the distance to the nearest
        // target in the same column, two row-major linear scans (vectorised over x).
        let none = u32::MAX / 2;
        let data = self.data();
        let mut g = vec![0u32; w * h];
        for (o, &b) in g[..w].iter_mut().zip(&data[..w]) {
            *o = if b == target { 0 } else { none };
        }
        for y in 1..h {
            let (prev, cur) = g[(y - 1) * w..(y + 1) * w].split_at_mut(w);
            for ((o, &p), &b) in cur
                .iter_mut()
                .zip(prev.iter())
                .zip(&data[y * w..(y + 1) * w])
            {
                *o = if b == target { 0 } else { (p + 1).min(none) };
            }
        }
        for y in (0..h - 1).rev() {
            let (cur, next) = g[y * w..(y + 2) * w].split_at_mut(w);
            for (o, &n) in cur.iter_mut().zip(next.iter()) {
                *o = (*o).min(n + 1);
            }
        }
        // Rows: lower envelope of parabolas (x - q)² + g(q)².
        let mut out = vec![0.0f32; w * h];
        out.par_chunks_mut(w).zip(g.par_chunks(w)).for_each_init(
            || (Scratch::new(w), vec![0.0f64; w]),
            |(s, f), (o, gr)| {
                for (fv, &gv) in f.iter_mut().zip(gr) {
                    *fv = if gv >= none {
                        FAR
                    } else {
                        f64::from(gv) * f64::from(gv)
                    };
                }
                envelope_1d(f, s);
                for (ov, &d2) in o.iter_mut().zip(f.iter()) {
                    *ov = if d2 >= FAR * 0.5 {
                        f32::INFINITY
                    } else {
                        d2.sqrt() as f32
                    };
                }
            },
        );
        out
    }

    /// Distance of each pixel to the nearest background pixel (0 on background).
    pub fn distance_to_background(&self) -> Vec<f32> {
        self.distance_to(false)
    }

    /// Distance of each pixel to the nearest object pixel (0 on the object).
    pub fn distance_to_object(&self) -> Vec<f32> {
        self.distance_to(true)
    }

    /// Erosion by a disk of Euclidean radius `radius` pixels: a pixel stays object iff every
    /// pixel centre within distance `<= radius` of it is object, i.e. its distance to the
    /// nearest background pixel is `> radius`. The image border does not erode (outside is
    /// not background); an all-object mask stays all-object. `radius <= 0` returns a copy.
    pub fn erode(&self, radius: f32) -> Mask {
        if radius <= 0.0 {
            return self.clone();
        }
        let d = self.distance_to_background();
        let data = self
            .data()
            .iter()
            .zip(&d)
            .map(|(&m, &dist)| m && dist > radius)
            .collect();
        Mask::try_from_vec(self.width(), self.height(), data).expect("sizes match")
    }

    /// Dilation by a disk of Euclidean radius `radius`: a pixel becomes object iff some
    /// object pixel centre is within distance `<= radius`. `radius <= 0` returns a copy.
    pub fn dilate(&self, radius: f32) -> Mask {
        if radius <= 0.0 {
            return self.clone();
        }
        let d = self.distance_to_object();
        let data = d.iter().map(|&dist| dist <= radius).collect();
        Mask::try_from_vec(self.width(), self.height(), data).expect("sizes match")
    }
}

struct Scratch {
    v: Vec<usize>,
    z: Vec<f64>,
    out: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Self {
            v: vec![0; n],
            z: vec![0.0; n + 1],
            out: vec![0.0; n],
        }
    }
}

/// In place `f(p) ← min_q (p - q)² + f(q)`: the lower envelope of parabolas rooted at
/// each `q` (Felzenszwalb & Huttenlocher 2012, algorithm DT).
fn envelope_1d(f: &mut [f64], s: &mut Scratch) {
    let n = f.len();
    let (v, z) = (&mut s.v, &mut s.z);
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let fq = f[q] + (q * q) as f64;
        loop {
            let p = v[k];
            let sct = (fq - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if sct <= z[k] && k > 0 {
                k -= 1;
            } else {
                k += 1;
                v[k] = q;
                z[k] = sct;
                z[k + 1] = f64::INFINITY;
                break;
            }
        }
    }
    k = 0;
    for q in 0..n {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - v[k] as f64;
        s.out[q] = d * d + f[v[k]];
    }
    f.copy_from_slice(&s.out[..n]);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force reference.
    fn brute(m: &Mask, target: bool) -> Vec<f32> {
        let (w, h) = (m.width(), m.height());
        let mut out = vec![f32::INFINITY; w * h];
        for y in 0..h {
            for x in 0..w {
                for qy in 0..h {
                    for qx in 0..w {
                        if m.get(qx, qy) == target {
                            let d = (((x as f64 - qx as f64).powi(2)
                                + (y as f64 - qy as f64).powi(2))
                            .sqrt()) as f32;
                            out[y * w + x] = out[y * w + x].min(d);
                        }
                    }
                }
            }
        }
        out
    }

    #[test]
    fn matches_brute_force_on_pseudo_random_masks() {
        let mut state = 12345u64;
        for &(w, h, density) in &[
            (17usize, 11usize, 10u64),
            (9, 23, 50),
            (30, 30, 3),
            (1, 7, 30),
        ] {
            let m = Mask::from_fn(w, h, |_, _| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 33) % 100 < density
            });
            for target in [true, false] {
                let got = m.distance_to(target);
                let want = brute(&m, target);
                for (a, b) in got.iter().zip(&want) {
                    assert!(a == b || (a - b).abs() < 1e-5, "{a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn no_target_is_infinite() {
        let m = Mask::filled(4, 3, true);
        assert!(m.distance_to_background().iter().all(|d| d.is_infinite()));
        assert!(m.distance_to_object().iter().all(|&d| d == 0.0));
        assert_eq!(m.erode(2.0), m, "the image border does not erode");
    }

    #[test]
    fn erode_and_dilate_by_euclidean_radius() {
        // single pixel dilated by 2.0: the lattice points within a closed disk of radius 2
        let mut m = Mask::filled(9, 9, false);
        m.set(4, 4, true);
        let d = m.dilate(2.0);
        assert_eq!(d.count(), 13);
        assert!(d.get(6, 4) && !d.get(6, 5) && d.get(5, 5));
        assert_eq!(m.dilate(2.3).count(), 21);
        // eroding the dilation by the same radius gives the pixel back (disk is convex)
        assert_eq!(d.erode(2.0).count(), 1);
        // a 7x7 square eroded by 2.0 leaves 3x3
        let sq = Mask::from_fn(11, 11, |x, y| (2..9).contains(&x) && (2..9).contains(&y));
        let e = sq.erode(2.0);
        assert_eq!(e.count(), 9);
        assert!(e.get(4, 4) && e.get(6, 6) && !e.get(3, 5));
        assert_eq!(sq.erode(0.0), sq);
    }
}
