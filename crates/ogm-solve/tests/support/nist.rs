//! NIST StRD nonlinear regression problems: `.dat` parser, the 20 model functions with
//! analytic Jacobians, and the log relative error (shared by tests and examples).

#![allow(dead_code, unreachable_pub)]

use std::f64::consts::PI;
use std::path::PathBuf;

use ogm_solve::{DenseLeastSquares, DenseProblem, LevenbergMarquardt, Options, Report};

/// The 27 problem names, in NIST's order of difficulty (lower, average, higher).
pub const NAMES: [&str; 27] = [
    "Misra1a", "Chwirut2", "Chwirut1", "Lanczos3", "Gauss1", "Gauss2", "DanWood", "Misra1b",
    "Kirby2", "Hahn1", "Nelson", "MGH17", "Lanczos1", "Lanczos2", "Gauss3", "Misra1c", "Misra1d",
    "Roszman1", "ENSO", "MGH09", "Thurber", "BoxBOD", "Rat42", "MGH10", "Eckerle4", "Rat43",
    "Bennett5",
];

/// A model `f(x; b)` writing `∂f/∂b` into `grad`.
pub type Model = fn(b: &[f64], x: &[f64], grad: &mut [f64]) -> f64;

/// One parsed `.dat` file.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub name: String,
    pub start: [Vec<f64>; 2],
    pub certified: Vec<f64>,
    pub certified_rss: f64,
    /// Responses (for Nelson: `ln y`, the model's response).
    pub y: Vec<f64>,
    /// Predictors, one `Vec` per observation.
    pub x: Vec<Vec<f64>>,
    pub model: Model,
    /// Data `(y, x)` as double-doubles, parsed exactly from the decimal text.
    pub data_dd: Vec<(Dd, Dd)>,
    /// Residual evaluated in double-double arithmetic, for the problems whose
    /// certified RSS is below double-precision rounding of their data (Lanczos1).
    pub model_dd: Option<fn(b: &[f64], x: Dd) -> Dd>,
}

fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/nist-strd")
}

/// Parses `fixtures/nist-strd/<name>.dat`.
pub fn load(name: &str) -> Dataset {
    let path = fixtures_dir().join(format!("{name}.dat"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let mut start1 = Vec::new();
    let mut start2 = Vec::new();
    let mut certified = Vec::new();
    let mut rss = None;
    let mut y = Vec::new();
    let mut x = Vec::new();
    let mut data_dd = Vec::new();
    let mut in_data = false;
    for line in text.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        if in_data {
            let v: Vec<f64> = t.iter().map(|s| s.parse().expect("data value")).collect();
            if !v.is_empty() {
                y.push(v[0]);
                x.push(v[1..].to_vec());
                data_dd.push((Dd::parse(t[0]), Dd::parse(t[1])));
            }
        } else if t.len() >= 2 && t[0] == "Data:" && t[1] == "y" {
            in_data = true;
        } else if t.len() == 6 && t[0].starts_with('b') && t[1] == "=" {
            start1.push(t[2].parse().expect("start 1"));
            start2.push(t[3].parse().expect("start 2"));
            certified.push(t[4].parse().expect("certified"));
        } else if line.trim_start().starts_with("Residual Sum of Squares:") {
            rss = Some(t[t.len() - 1].parse().expect("rss"));
        }
    }
    let model = model(name);
    if name == "Nelson" {
        for v in &mut y {
            *v = v.ln();
        }
    }
    Dataset {
        name: name.to_owned(),
        start: [start1, start2],
        certified,
        certified_rss: rss.expect("certified RSS"),
        y,
        x,
        model,
        data_dd,
        model_dd: name
            .starts_with("Lanczos")
            .then_some(lanczos_dd as fn(&[f64], Dd) -> Dd),
    }
}

/// Log relative error `−log₁₀(|q − c| / |c|)` (`−log₁₀|q|` if `c = 0`), clamped to
/// `[0, 11]` (the certified values carry 11 significant digits).
pub fn lre(q: f64, c: f64) -> f64 {
    if !q.is_finite() {
        return 0.0;
    }
    let e = if c == 0.0 {
        q.abs()
    } else {
        (q - c).abs() / c.abs()
    };
    if e == 0.0 {
        11.0
    } else {
        (-e.log10()).clamp(0.0, 11.0) + 0.0 // no "-0.0"
    }
}

impl Dataset {
    /// Residuals `rᵢ = f(xᵢ; b) − yᵢ`.
    pub fn residuals(&self, b: &[f64], r: &mut [f64]) -> bool {
        if let Some(f) = self.model_dd {
            for (ri, &(y, x)) in r.iter_mut().zip(&self.data_dd) {
                *ri = f(b, x).add(y.neg()).hi;
            }
            return r.iter().all(|v| v.is_finite());
        }
        let mut g = vec![0.0; b.len()];
        for (i, ri) in r.iter_mut().enumerate() {
            *ri = (self.model)(b, &self.x[i], &mut g) - self.y[i];
        }
        r.iter().all(|v| v.is_finite())
    }

    /// Jacobian column-major.
    pub fn jacobian(&self, b: &[f64], jac: &mut [f64]) -> bool {
        let (m, n) = (self.y.len(), b.len());
        let mut g = vec![0.0; n];
        for i in 0..m {
            (self.model)(b, &self.x[i], &mut g);
            for j in 0..n {
                jac[i + m * j] = g[j];
            }
        }
        jac.iter().all(|v| v.is_finite())
    }

    /// Residual sum of squares at `b`.
    pub fn rss(&self, b: &[f64]) -> f64 {
        let mut r = vec![0.0; self.y.len()];
        self.residuals(b, &mut r);
        r.iter().map(|v| v * v).sum()
    }
}

impl DenseProblem for &Dataset {
    fn num_params(&self) -> usize {
        self.certified.len()
    }
    fn num_residuals(&self) -> usize {
        self.y.len()
    }
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) -> bool {
        Dataset::residuals(self, x, r)
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) -> bool {
        Dataset::jacobian(self, x, jac)
    }
}

/// Options used for the NIST runs.
pub fn options() -> Options {
    Options {
        max_iterations: 1000,
        ..Options::default()
    }
}

/// Result of one run.
#[derive(Debug, Clone)]
pub struct Run {
    pub params: Vec<f64>,
    pub rss: f64,
    pub lre_rss: f64,
    pub lre_params: Vec<f64>,
    pub report: Report,
}

/// Solves `data` from start `s` (0 or 1).
pub fn run(data: &Dataset, s: usize) -> Run {
    let mut problem = DenseLeastSquares::new(data).expect("problem");
    let mut b = data.start[s].clone();
    let report = LevenbergMarquardt::new(options())
        .solve(&mut problem, &mut b)
        .expect("solve");
    let rss = data.rss(&b);
    Run {
        lre_rss: lre(rss, data.certified_rss),
        lre_params: b
            .iter()
            .zip(&data.certified)
            .map(|(&q, &c)| lre(q, c))
            .collect(),
        params: b,
        rss,
        report,
    }
}

/// The model of a problem, by name.
pub fn model(name: &str) -> Model {
    match name {
        "Misra1a" | "BoxBOD" => misra1a,
        "Chwirut1" | "Chwirut2" => chwirut,
        "DanWood" => danwood,
        "ENSO" => enso,
        "Eckerle4" => eckerle4,
        "Gauss1" | "Gauss2" | "Gauss3" => gauss,
        "Hahn1" | "Thurber" => cubic_cubic,
        "Kirby2" => kirby2,
        "Lanczos1" | "Lanczos2" | "Lanczos3" => lanczos,
        "MGH09" => mgh09,
        "MGH10" => mgh10,
        "MGH17" => mgh17,
        "Misra1b" => misra1b,
        "Misra1c" => misra1c,
        "Misra1d" => misra1d,
        "Nelson" => nelson,
        "Rat42" => rat42,
        "Rat43" => rat43,
        "Roszman1" => roszman1,
        "Bennett5" => bennett5,
        other => panic!("unknown NIST problem {other}"),
    }
}

/// `b1·(1 − exp(−b2·x))`.
fn misra1a(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let e = (-b[1] * x[0]).exp();
    g[0] = 1.0 - e;
    g[1] = b[0] * x[0] * e;
    b[0] * (1.0 - e)
}

/// `exp(−b1·x) / (b2 + b3·x)`.
fn chwirut(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let x = x[0];
    let e = (-b[0] * x).exp();
    let d = b[1] + b[2] * x;
    g[0] = -x * e / d;
    g[1] = -e / (d * d);
    g[2] = -x * e / (d * d);
    e / d
}

/// `b1·x^b2`.
fn danwood(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let p = x[0].powf(b[1]);
    g[0] = p;
    g[1] = b[0] * p * x[0].ln();
    b[0] * p
}

/// `b1 + b2 cos(2πx/12) + b3 sin(2πx/12) + b5 cos(2πx/b4) + b6 sin(2πx/b4)
///  + b8 cos(2πx/b7) + b9 sin(2πx/b7)`.
fn enso(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let x = x[0];
    let t0 = 2.0 * PI * x / 12.0;
    let t4 = 2.0 * PI * x / b[3];
    let t7 = 2.0 * PI * x / b[6];
    g[0] = 1.0;
    g[1] = t0.cos();
    g[2] = t0.sin();
    g[4] = t4.cos();
    g[5] = t4.sin();
    g[7] = t7.cos();
    g[8] = t7.sin();
    // dθ/db = −θ/b
    g[3] = (-b[4] * t4.sin() + b[5] * t4.cos()) * (-t4 / b[3]);
    g[6] = (-b[7] * t7.sin() + b[8] * t7.cos()) * (-t7 / b[6]);
    b[0] + b[1] * g[1] + b[2] * g[2] + b[4] * g[4] + b[5] * g[5] + b[7] * g[7] + b[8] * g[8]
}

/// `(b1/b2)·exp(−½((x − b3)/b2)²)`.
fn eckerle4(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let z = (x[0] - b[2]) / b[1];
    let e = (-0.5 * z * z).exp();
    let f = b[0] / b[1] * e;
    g[0] = e / b[1];
    g[1] = -f / b[1] + f * z * z / b[1];
    g[2] = f * z / b[1];
    f
}

/// `b1 exp(−b2 x) + b3 exp(−(x − b4)²/b5²) + b6 exp(−(x − b7)²/b8²)`.
fn gauss(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let x = x[0];
    let e1 = (-b[1] * x).exp();
    g[0] = e1;
    g[1] = -b[0] * x * e1;
    let mut f = b[0] * e1;
    for (a, c, w) in [(2, 3, 4), (5, 6, 7)] {
        let d = x - b[c];
        let e = (-d * d / (b[w] * b[w])).exp();
        g[a] = e;
        g[c] = b[a] * e * 2.0 * d / (b[w] * b[w]);
        g[w] = b[a] * e * 2.0 * d * d / (b[w] * b[w] * b[w]);
        f += b[a] * e;
    }
    f
}

/// `(b1 + b2 x + b3 x² + b4 x³) / (1 + b5 x + b6 x² + b7 x³)`.
fn cubic_cubic(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let x = x[0];
    let p = [1.0, x, x * x, x * x * x];
    let num = b[0] + b[1] * p[1] + b[2] * p[2] + b[3] * p[3];
    let den = 1.0 + b[4] * p[1] + b[5] * p[2] + b[6] * p[3];
    for k in 0..4 {
        g[k] = p[k] / den;
    }
    for k in 1..4 {
        g[3 + k] = -num * p[k] / (den * den);
    }
    num / den
}

/// `(b1 + b2 x + b3 x²) / (1 + b4 x + b5 x²)`.
fn kirby2(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let x = x[0];
    let num = b[0] + b[1] * x + b[2] * x * x;
    let den = 1.0 + b[3] * x + b[4] * x * x;
    g[0] = 1.0 / den;
    g[1] = x / den;
    g[2] = x * x / den;
    g[3] = -num * x / (den * den);
    g[4] = -num * x * x / (den * den);
    num / den
}

/// `b1 exp(−b2 x) + b3 exp(−b4 x) + b5 exp(−b6 x)`.
fn lanczos(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let mut f = 0.0;
    for i in 0..3 {
        let e = (-b[2 * i + 1] * x[0]).exp();
        g[2 * i] = e;
        g[2 * i + 1] = -b[2 * i] * x[0] * e;
        f += b[2 * i] * e;
    }
    f
}

/// `b1 (x² + x b2) / (x² + x b3 + b4)`.
fn mgh09(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let x = x[0];
    let num = x * x + x * b[1];
    let den = x * x + x * b[2] + b[3];
    g[0] = num / den;
    g[1] = b[0] * x / den;
    g[2] = -b[0] * num * x / (den * den);
    g[3] = -b[0] * num / (den * den);
    b[0] * num / den
}

/// `b1 exp(b2 / (x + b3))`.
fn mgh10(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let d = x[0] + b[2];
    let e = (b[1] / d).exp();
    g[0] = e;
    g[1] = b[0] * e / d;
    g[2] = -b[0] * e * b[1] / (d * d);
    b[0] * e
}

/// `b1 + b2 exp(−x b4) + b3 exp(−x b5)`.
fn mgh17(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let x = x[0];
    let e4 = (-x * b[3]).exp();
    let e5 = (-x * b[4]).exp();
    g[0] = 1.0;
    g[1] = e4;
    g[2] = e5;
    g[3] = -b[1] * x * e4;
    g[4] = -b[2] * x * e5;
    b[0] + b[1] * e4 + b[2] * e5
}

/// `b1 (1 − (1 + b2 x / 2)^−2)`.
fn misra1b(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let u = 1.0 + b[1] * x[0] / 2.0;
    g[0] = 1.0 - u.powi(-2);
    g[1] = b[0] * x[0] * u.powi(-3);
    b[0] * g[0]
}

/// `b1 (1 − (1 + 2 b2 x)^−½)`.
fn misra1c(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let u = 1.0 + 2.0 * b[1] * x[0];
    g[0] = 1.0 - u.powf(-0.5);
    g[1] = b[0] * x[0] * u.powf(-1.5);
    b[0] * g[0]
}

/// `b1 b2 x / (1 + b2 x)`.
fn misra1d(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let u = 1.0 + b[1] * x[0];
    g[0] = b[1] * x[0] / u;
    g[1] = b[0] * x[0] / (u * u);
    b[0] * g[0]
}

/// `ln y = b1 − b2 x1 exp(−b3 x2)`.
fn nelson(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let e = (-b[2] * x[1]).exp();
    g[0] = 1.0;
    g[1] = -x[0] * e;
    g[2] = b[1] * x[0] * x[1] * e;
    b[0] - b[1] * x[0] * e
}

/// `b1 / (1 + exp(b2 − b3 x))`.
fn rat42(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let e = (b[1] - b[2] * x[0]).exp();
    let u = 1.0 + e;
    g[0] = 1.0 / u;
    g[1] = -b[0] * e / (u * u);
    g[2] = b[0] * x[0] * e / (u * u);
    b[0] / u
}

/// `b1 / (1 + exp(b2 − b3 x))^(1/b4)`.
fn rat43(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let e = (b[1] - b[2] * x[0]).exp();
    let u = 1.0 + e;
    let p = u.powf(-1.0 / b[3]);
    g[0] = p;
    g[1] = -b[0] / b[3] * p / u * e;
    g[2] = b[0] / b[3] * p / u * e * x[0];
    g[3] = b[0] * p * u.ln() / (b[3] * b[3]);
    b[0] * p
}

/// `b1 − b2 x − arctan(b3 / (x − b4)) / π`.
fn roszman1(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let w = x[0] - b[3];
    let q = b[2] / w;
    let s = 1.0 / (PI * (1.0 + q * q));
    g[0] = 1.0;
    g[1] = -x[0];
    g[2] = -s / w;
    g[3] = -s * b[2] / (w * w);
    b[0] - b[1] * x[0] - q.atan() / PI
}

/// `b1 (b2 + x)^(−1/b3)`.
fn bennett5(b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
    let u = b[1] + x[0];
    let p = u.powf(-1.0 / b[2]);
    g[0] = p;
    g[1] = -b[0] / b[2] * p / u;
    g[2] = b[0] * p * u.ln() / (b[2] * b[2]);
    b[0] * p
}

/// Double-double number `hi + lo` (|lo| <= ulp(hi)/2), ~32 significant digits
/// (Dekker 1971; Hida, Li & Bailey 2001).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dd {
    pub hi: f64,
    pub lo: f64,
}

impl Dd {
    fn from(v: f64) -> Self {
        Self { hi: v, lo: 0.0 }
    }

    /// Knuth's error-free sum.
    fn two_sum(a: f64, b: f64) -> Self {
        let s = a + b;
        let bb = s - a;
        let e = (a - (s - bb)) + (b - bb);
        Self { hi: s, lo: e }
    }

    fn renorm(hi: f64, lo: f64) -> Self {
        let s = hi + lo;
        Self {
            hi: s,
            lo: lo - (s - hi),
        }
    }

    fn neg(self) -> Self {
        Self {
            hi: -self.hi,
            lo: -self.lo,
        }
    }

    fn add(self, o: Self) -> Self {
        let s = Self::two_sum(self.hi, o.hi);
        let t = Self::two_sum(self.lo, o.lo);
        let u = Self::renorm(s.hi, s.lo + t.hi);
        Self::renorm(u.hi, u.lo + t.lo)
    }

    fn mul(self, o: Self) -> Self {
        let p = self.hi * o.hi;
        let e = self.hi.mul_add(o.hi, -p);
        Self::renorm(p, e + (self.hi * o.lo + self.lo * o.hi))
    }

    fn div_f64(self, d: f64) -> Self {
        let q1 = self.hi / d;
        // remainder self - q1·d, exactly up to the dd precision
        let p = q1 * d;
        let pe = q1.mul_add(d, -p);
        let r = Self::two_sum(self.hi, -p).add(Self::from(self.lo - pe));
        let q2 = r.hi / d;
        Self::renorm(q1, q2)
    }

    fn scale(self, s: f64) -> Self {
        Self {
            hi: self.hi * s,
            lo: self.lo * s,
        }
    }

    /// Parses a decimal `d.ddddE±ee` exactly to double-double precision.
    pub fn parse(text: &str) -> Self {
        let t = text.to_ascii_uppercase();
        let (mant, exp) = match t.split_once('E') {
            Some((m, e)) => (m.to_owned(), e.parse::<i32>().expect("exponent")),
            None => (t.clone(), 0),
        };
        let neg = mant.starts_with('-');
        let mant = mant.trim_start_matches(['-', '+']);
        let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
        let digits = format!("{int}{frac}");
        let m: u64 = digits.parse().expect("mantissa");
        assert!(m < (1 << 53), "mantissa must be exact in f64");
        let e = exp - frac.len() as i32;
        let mut v = Self::from(m as f64);
        if e >= 0 {
            for _ in 0..e {
                v = v.mul(Self::from(10.0));
            }
        } else {
            for _ in 0..-e {
                v = v.div_f64(10.0);
            }
        }
        if neg {
            v.neg()
        } else {
            v
        }
    }

    /// `exp` by argument reduction `a = k ln 2 + r`, Taylor series of `exp(r/2¹⁰)`,
    /// then ten squarings.
    fn exp(self) -> Self {
        const LN2: Dd = Dd {
            hi: std::f64::consts::LN_2,
            lo: 2.319_046_813_846_299_6e-17,
        };
        let k = (self.hi / LN2.hi).round();
        let r = self.add(LN2.scale(-k)).scale(1.0 / 1024.0);
        let mut sum = Self::from(1.0);
        let mut term = Self::from(1.0);
        for i in 1..=12 {
            term = term.mul(r).div_f64(i as f64);
            sum = sum.add(term);
        }
        for _ in 0..10 {
            sum = sum.mul(sum);
        }
        sum.scale(2f64.powi(k as i32))
    }
}

/// Lanczos model in double-double: `b1 exp(−b2 x) + b3 exp(−b4 x) + b5 exp(−b6 x)`.
fn lanczos_dd(b: &[f64], x: Dd) -> Dd {
    let mut f = Dd::from(0.0);
    for i in 0..3 {
        let e = x.mul(Dd::from(-b[2 * i + 1])).exp();
        f = f.add(e.mul(Dd::from(b[2 * i])));
    }
    f
}
