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

/// The bandwidths (below and above) with a specialised factorisation: the elastica's.
const FIXED: usize = 4;
/// Columns of a factored row of the [`FIXED`] band: the diagonal and the upper band with its
/// fill-in.
const SPAN_FIXED: usize = 2 * FIXED + 1;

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
        // Every multiplier and pivot is written by the factorisation before it is read.
        self.lower.resize(n * kl.max(1), 0.0);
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
        let scale = largest_magnitude(&self.rows);
        if !(scale > 0.0) || !scale.is_finite() {
            return Err(Singular(0));
        }
        let tiny = rel_tol * scale;
        if (self.kl, self.ku) == (FIXED, FIXED) {
            self.factor_fixed(tiny)
        } else {
            self.factor_any(tiny)
        }
    }

    /// [`BandLu::factor`] for any bandwidths.
    fn factor_any(&mut self, tiny: f64) -> Result<(), Singular> {
        let (n, kl, w) = (self.n, self.kl, self.width());
        for k in 0..n {
            let last_row = (k + kl).min(n - 1);
            // Row i's entry in column k sits at offset k + kl − i of its stored row.
            let column = |rows: &[f64], i: usize| rows[i * w + k + kl - i];
            let mut p = k;
            let mut best = column(&self.rows, k).abs();
            for i in k + 1..=last_row {
                let v = column(&self.rows, i).abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > tiny) || !best.is_finite() {
                return Err(Singular(k));
            }
            self.pivots[k] = p;
            // Columns k ..= k + kl + ku of the pivot row (those past n are zero).
            let span = w - kl;
            if p != k {
                let (upper, lower) = self.rows.split_at_mut(p * w);
                let a = &mut upper[k * w + kl..k * w + kl + span];
                let b = &mut lower[k + kl - p..k + kl - p + span];
                a.swap_with_slice(b);
            }
            let (upper, lower) = self.rows.split_at_mut((k + 1) * w);
            let pivot_row = &upper[k * w + kl..k * w + kl + span];
            let d = pivot_row[0];
            for i in k + 1..=last_row {
                let row = &mut lower[(i - k - 1) * w + k + kl - i..(i - k - 1) * w + k + kl - i + span];
                let l = row[0] / d;
                row[0] = 0.0;
                self.lower[k * kl + (i - k - 1)] = l;
                if l != 0.0 {
                    for (x, &v) in row[1..].iter_mut().zip(&pivot_row[1..]) {
                        *x -= l * v;
                    }
                }
            }
        }
        Ok(())
    }

    /// [`BandLu::factor`] for the bandwidths [`FIXED`] (the elastica's), with the row width
    /// a constant: the same operations in the same order, without the index arithmetic.
    fn factor_fixed(&mut self, tiny: f64) -> Result<(), Singular> {
        const KL: usize = FIXED;
        const W: usize = 3 * FIXED + 1;
        let n = self.n;
        debug_assert_eq!(self.rows.len(), n * W);
        for k in 0..n {
            let below = (k + KL).min(n - 1) - k;
            let mut p = 0;
            let mut best = self.rows[k * W + KL].abs();
            for d in 1..=below {
                let v = self.rows[(k + d) * W + KL - d].abs();
                if v > best {
                    best = v;
                    p = d;
                }
            }
            if !(best > tiny) || !best.is_finite() {
                return Err(Singular(k));
            }
            self.pivots[k] = k + p;
            let (upper, rows_below) = self.rows.split_at_mut((k + 1) * W);
            let pivot: &mut [f64; SPAN_FIXED] = (&mut upper[k * W + KL..k * W + KL + SPAN_FIXED]).try_into().unwrap();
            if p != 0 {
                let other: &mut [f64; SPAN_FIXED] =
                    (&mut rows_below[(p - 1) * W + KL - p..(p - 1) * W + KL - p + SPAN_FIXED]).try_into().unwrap();
                std::mem::swap(pivot, other);
            }
            let d = pivot[0];
            let multipliers: &mut [f64] = &mut self.lower[k * KL..k * KL + KL];
            for r in 1..=below {
                let row: &mut [f64; SPAN_FIXED] =
                    (&mut rows_below[(r - 1) * W + KL - r..(r - 1) * W + KL - r + SPAN_FIXED]).try_into().unwrap();
                let l = row[0] / d;
                row[0] = 0.0;
                multipliers[r - 1] = l;
                if l != 0.0 {
                    for c in 1..SPAN_FIXED {
                        row[c] -= l * pivot[c];
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves `A x = b` in place after [`BandLu::factor`].
    pub fn solve(&self, b: &mut [f64]) {
        self.forward(b);
        if (self.kl, self.ku) == (FIXED, FIXED) && self.n > SPAN_FIXED {
            self.backward_fixed(b);
        } else {
            self.backward_any(b);
        }
    }

    /// The row exchanges and `L⁻¹` of [`BandLu::solve`].
    fn forward(&self, b: &mut [f64]) {
        let (n, kl) = (self.n, self.kl);
        for k in 0..n {
            let p = self.pivots[k];
            if p != k {
                b.swap(k, p);
            }
            let bk = b[k];
            if bk != 0.0 {
                let below = &mut b[k + 1..(k + kl + 1).min(n)];
                for (x, &l) in below.iter_mut().zip(&self.lower[k * kl..k * kl + kl]) {
                    *x -= l * bk;
                }
            }
        }
    }

    /// `U⁻¹` of [`BandLu::solve`], any bandwidths.
    fn backward_any(&self, b: &mut [f64]) {
        let (n, kl, w) = (self.n, self.kl, self.width());
        let span = w - kl;
        for k in (0..n).rev() {
            let row = &self.rows[k * w + kl..k * w + kl + span];
            let after = &b[k + 1..(k + span).min(n)];
            let s = row[1..].iter().zip(after).fold(b[k], |s, (&a, &x)| s - a * x);
            b[k] = s / row[0];
        }
    }

    /// `U⁻¹` of [`BandLu::solve`] for the bandwidths [`FIXED`] and more than
    /// [`SPAN_FIXED`] unknowns, with constant widths (the same operations in the same order).
    fn backward_fixed(&self, b: &mut [f64]) {
        const KL: usize = FIXED;
        const W: usize = 3 * FIXED + 1;
        let n = self.n;
        // Rows whose band reaches past the last unknown: the general loop.
        let tail = n - SPAN_FIXED;
        for k in (tail..n).rev() {
            let row = &self.rows[k * W + KL..k * W + KL + SPAN_FIXED];
            let s = row[1..].iter().zip(&b[k + 1..n]).fold(b[k], |s, (&a, &x)| s - a * x);
            b[k] = s / row[0];
        }
        for k in (0..tail).rev() {
            let row: &[f64; SPAN_FIXED] = (&self.rows[k * W + KL..k * W + KL + SPAN_FIXED]).try_into().unwrap();
            let after: &[f64; SPAN_FIXED] = (&b[k..k + SPAN_FIXED]).try_into().unwrap();
            let mut s = after[0];
            for c in 1..SPAN_FIXED {
                s -= row[c] * after[c];
            }
            b[k] = s / row[0];
        }
    }
}

/// The largest `|v|` of `values`, in four independent lanes (a reduction the compiler can
/// vectorise); a NaN makes it NaN.
fn largest_magnitude(values: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 4];
    let chunks = values.chunks_exact(4);
    let rest = chunks.remainder();
    let mut nan = false;
    for c in chunks {
        for (m, v) in lanes.iter_mut().zip(c) {
            let a = v.abs();
            nan |= a.is_nan();
            *m = if a > *m { a } else { *m };
        }
    }
    for v in rest {
        let a = v.abs();
        nan |= a.is_nan();
        lanes[0] = if a > lanes[0] { a } else { lanes[0] };
    }
    if nan {
        return f64::NAN;
    }
    lanes.iter().fold(0.0f64, |m, &v| m.max(v))
}
