//! General (unsymmetric, indefinite) banded matrices and their LU factorisation with
//! partial pivoting.
//!
//! The elastica's Newton system couples tangent angles, heights and shear forces; it is
//! symmetric but indefinite, with zeros on the diagonal (heights and forces enter the
//! Lagrangian linearly), so the `LDLᵀ` of [`crate::math::banded`] does not apply. Row
//! exchanges widen the upper band from `ku` to `kl + ku`; rows are stored with room for it.

/// An `n × n` matrix with `A(i, j) ≠ 0` only for `−kl ≤ j − i ≤ ku`, factorable in place.
#[derive(Clone, Debug, Default)]
pub struct BandLu {
    n: usize,
    kl: usize,
    ku: usize,
    /// Row `i` holds columns `i − kl ..= i + kl + ku` (width `2 kl + ku + 1`).
    rows: Vec<f64>,
    /// Multipliers of step `k`: `L(k + 1 + m, k)` for `m < kl`.
    lower: Vec<f64>,
    /// The row exchanged with row `k` at step `k`.
    pivots: Vec<usize>,
}

/// Returned when a pivot column is zero to working precision: the linearised equilibrium is
/// singular (a rigid motion nothing holds, or a degenerate contact set).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Singular(pub usize);

impl BandLu {
    /// Resets to the `n × n` zero matrix of bandwidths `kl` (below) and `ku` (above),
    /// reusing the buffers.
    pub fn reset(&mut self, n: usize, kl: usize, ku: usize) {
        self.n = n;
        self.kl = kl;
        self.ku = ku;
        let w = 2 * kl + ku + 1;
        self.rows.clear();
        self.rows.resize(n * w, 0.0);
        self.lower.clear();
        self.lower.resize(n * kl.max(1), 0.0);
        self.pivots.clear();
        self.pivots.resize(n, 0);
    }

    #[inline]
    fn width(&self) -> usize {
        2 * self.kl + self.ku + 1
    }

    #[inline]
    fn at(&self, i: usize, j: usize) -> usize {
        debug_assert!(j + self.kl >= i && j <= i + self.kl + self.ku);
        i * self.width() + (j + self.kl - i)
    }

    /// `A(i, j) += v`; the entry must lie inside the declared band.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        debug_assert!(j + self.kl >= i && j <= i + self.ku, "({i}, {j}) outside the band");
        let k = self.at(i, j);
        self.rows[k] += v;
    }

    /// Replaces row `i` by that of the identity (the unknown `i` is prescribed by the
    /// right-hand side).
    pub fn set_identity_row(&mut self, i: usize) {
        let w = self.width();
        for v in &mut self.rows[i * w..(i + 1) * w] {
            *v = 0.0;
        }
        let k = self.at(i, i);
        self.rows[k] = 1.0;
    }

    /// `A(i, j)` (zero outside the band), before factorisation.
    #[cfg(test)]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if j + self.kl < i || j > i + self.ku {
            0.0
        } else {
            self.rows[self.at(i, j)]
        }
    }

    /// In-place `PA = LU`. A pivot below `rel_tol` times the largest entry of the matrix is
    /// reported as singular.
    pub fn factor(&mut self, rel_tol: f64) -> Result<(), Singular> {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.width());
        let scale = self.rows.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !(scale > 0.0) || !scale.is_finite() {
            return Err(Singular(0));
        }
        let tiny = rel_tol * scale;
        for k in 0..n {
            let last_row = (k + kl).min(n - 1);
            let last_col = (k + kl + ku).min(n - 1);
            let mut p = k;
            let mut best = self.rows[self.at(k, k)].abs();
            for i in k + 1..=last_row {
                let v = self.rows[self.at(i, k)].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > tiny) || !best.is_finite() {
                return Err(Singular(k));
            }
            self.pivots[k] = p;
            if p != k {
                for j in k..=last_col {
                    let (a, b) = (self.at(k, j), self.at(p, j));
                    self.rows.swap(a, b);
                }
            }
            let d = self.rows[self.at(k, k)];
            for i in k + 1..=last_row {
                let ik = self.at(i, k);
                let l = self.rows[ik] / d;
                self.rows[ik] = 0.0;
                self.lower[k * kl + (i - k - 1)] = l;
                if l != 0.0 {
                    let (ri, rk) = (i * w, k * w);
                    for j in k + 1..=last_col {
                        let v = self.rows[rk + (j + kl - k)];
                        self.rows[ri + (j + kl - i)] -= l * v;
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves `A x = b` in place after [`BandLu::factor`].
    pub fn solve(&self, b: &mut [f64]) {
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        for k in 0..n {
            let p = self.pivots[k];
            if p != k {
                b.swap(k, p);
            }
            let bk = b[k];
            if bk != 0.0 {
                for i in k + 1..=(k + kl).min(n.saturating_sub(1)) {
                    b[i] -= self.lower[k * kl + (i - k - 1)] * bk;
                }
            }
        }
        for k in (0..n).rev() {
            let mut s = b[k];
            for j in k + 1..=(k + kl + ku).min(n - 1) {
                s -= self.rows[self.at(k, j)] * b[j];
            }
            b[k] = s / self.rows[self.at(k, k)];
        }
    }
}
