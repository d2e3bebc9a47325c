//! [`Lin`]: a scalar with its (sparse) gradient with respect to the fit's unknowns — the
//! first-order forward-mode form the chain rule from unknowns to patch-corner data needs.

/// Most unknowns one patch-corner datum depends on (e.g. `α_u·m_u.x` on 2, a border
/// tangent `S'(t_i)·(t_{i+1} − t_i)` on 2, a border colour derivative on 3).
const CAP: usize = 4;

/// `value + Σ dᵢ·δz[varᵢ]`: a value and its partial derivatives with respect to at most
/// [`CAP`] unknowns (indices into the unknown vector).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Lin {
    pub(crate) value: f64,
    len: usize,
    vars: [u32; CAP],
    coefs: [f64; CAP],
}

impl Lin {
    /// A constant.
    pub(crate) fn constant(value: f64) -> Self {
        Self {
            value,
            len: 0,
            vars: [0; CAP],
            coefs: [0.0; CAP],
        }
    }

    /// The unknown `var` itself, at `value`.
    pub(crate) fn var(var: usize, value: f64) -> Self {
        let mut l = Self::constant(value);
        l.push(var as u32, 1.0);
        l
    }

    /// `(variable, ∂/∂variable)` pairs.
    pub(crate) fn terms(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.len).map(|k| (self.vars[k] as usize, self.coefs[k]))
    }

    fn push(&mut self, var: u32, c: f64) {
        if c == 0.0 {
            return;
        }
        if let Some(k) = self.vars[..self.len].iter().position(|&v| v == var) {
            self.coefs[k] += c;
            return;
        }
        assert!(
            self.len < CAP,
            "a corner datum depends on more than {CAP} unknowns"
        );
        self.vars[self.len] = var;
        self.coefs[self.len] = c;
        self.len += 1;
    }

    /// `a·self + b·other`.
    pub(crate) fn lincomb(self, a: f64, other: Lin, b: f64) -> Lin {
        let mut out = Lin::constant(a * self.value + b * other.value);
        for (v, c) in self.terms() {
            out.push(v as u32, a * c);
        }
        for (v, c) in other.terms() {
            out.push(v as u32, b * c);
        }
        out
    }

    /// `self · other` (product rule).
    pub(crate) fn mul(self, other: Lin) -> Lin {
        let mut out = Lin::constant(self.value * other.value);
        for (v, c) in self.terms() {
            out.push(v as u32, c * other.value);
        }
        for (v, c) in other.terms() {
            out.push(v as u32, c * self.value);
        }
        out
    }

    /// `f(self)` for a function with value `f` and derivative `df` at `self.value`.
    pub(crate) fn chain(self, f: f64, df: f64) -> Lin {
        let mut out = Lin::constant(f);
        for (v, c) in self.terms() {
            out.push(v as u32, df * c);
        }
        out
    }
}

/// At most [`CAP`] `(index, coefficient)` pairs held in place: a [`Lin`]'s terms mapped to
/// other indices (a patch's local unknowns), without a heap allocation each.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Terms {
    len: usize,
    pairs: [(usize, f64); CAP],
}

impl Terms {
    /// `(index, coefficient)` pairs, in the order they were given.
    pub(crate) fn from_pairs(pairs: impl Iterator<Item = (usize, f64)>) -> Self {
        let mut t = Self {
            len: 0,
            pairs: [(0, 0.0); CAP],
        };
        for p in pairs {
            t.pairs[t.len] = p;
            t.len += 1;
        }
        t
    }

    /// The pairs.
    #[inline]
    fn as_slice(&self) -> &[(usize, f64)] {
        &self.pairs[..self.len]
    }

    /// The pairs, in order.
    #[inline]
    pub(crate) fn iter(&self) -> std::slice::Iter<'_, (usize, f64)> {
        self.as_slice().iter()
    }

    /// Whether there is no pair (a constant).
    #[inline]
    pub(crate) fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl<'a> IntoIterator for &'a Terms {
    type Item = &'a (usize, f64);
    type IntoIter = std::slice::Iter<'a, (usize, f64)>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_and_chain_rules() {
        let a = Lin::var(3, 2.0);
        let b = Lin::var(5, -1.5);
        let p = a.mul(b).lincomb(1.0, a.chain(4.0, 4.0), 2.0); // a·b + 2·a² (a²' = 2a = 4)
        assert_eq!(p.value, -3.0 + 8.0);
        let d: Vec<(usize, f64)> = p.terms().collect();
        assert_eq!(d, vec![(3, -1.5 + 8.0), (5, 2.0)]);
    }
}
