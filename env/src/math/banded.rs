//! Symmetric banded matrices of half-bandwidth 3 and their LDLᵀ factorisation.
//!
//! A beam discretised with cubic Hermite elements and interleaved unknowns
//! `(w₀, θ₀, w₁, θ₁, …)` couples each unknown with at most three neighbours on either
//! side, so the stiffness matrix is exactly this shape. The factorisation costs
//! about 15 flops per unknown and allocates nothing once the buffers exist.

/// Half-bandwidth of the stored matrices.
pub const BAND: usize = 3;

/// A symmetric matrix with entries `A(i, j)` for `|i − j| ≤ 3`, stored by rows as
/// `[A(i,i), A(i,i−1), A(i,i−2), A(i,i−3)]`. After [`BandedMatrix::factor`] the same
/// storage holds `1 / D(i)` and the multipliers `L(i, i−k)`.
#[derive(Debug, Default)]
pub struct BandedMatrix {
    rows: Vec<[f64; BAND + 1]>,
    factored: bool,
}

impl Clone for BandedMatrix {
    fn clone(&self) -> Self {
        Self { rows: self.rows.clone(), factored: self.factored }
    }

    /// Reuses the buffer (the system copies its assembled matrix at every solve).
    fn clone_from(&mut self, source: &Self) {
        self.rows.clone_from(&source.rows);
        self.factored = source.factored;
    }
}

/// Returned by [`BandedMatrix::factor`] when a pivot vanishes: the matrix is singular,
/// in practice because a rigid-body motion of the beam is held by nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SingularPivot(pub usize);

impl BandedMatrix {
    /// Resets to the `n × n` zero matrix, reusing the buffer.
    pub fn reset(&mut self, n: usize) {
        self.rows.clear();
        self.rows.resize(n, [0.0; BAND + 1]);
        self.factored = false;
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True for the 0 × 0 matrix.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// `A(i, j) += v` for `i ≥ j`, `i − j ≤ 3` (the symmetric partner is implied).
    #[inline]
    pub fn add_lower(&mut self, i: usize, j: usize, v: f64) {
        debug_assert!(i >= j && i - j <= BAND && !self.factored);
        self.rows[i][i - j] += v;
    }

    /// `A(i, j)` for any `i, j` (zero outside the band).
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        if r - c > BAND {
            0.0
        } else {
            self.rows[r][r - c]
        }
    }

    /// Adds the 4 × 4 symmetric block `k` at unknowns `first..first+4`.
    #[inline]
    pub fn add_block4(&mut self, first: usize, k: &[[f64; 4]; 4]) {
        for a in 0..4 {
            for b in 0..=a {
                self.rows[first + a][a - b] += k[a][b];
            }
        }
    }

    /// `y = A x` (before factorisation).
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        debug_assert!(!self.factored);
        let n = self.rows.len();
        for yi in y.iter_mut().take(n) {
            *yi = 0.0;
        }
        for i in 0..n {
            let row = &self.rows[i];
            y[i] += row[0] * x[i];
            for k in 1..=BAND.min(i) {
                let j = i - k;
                y[i] += row[k] * x[j];
                y[j] += row[k] * x[i];
            }
        }
    }

    /// `(A x)_i` for one row `i` (before factorisation).
    pub fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let n = self.rows.len();
        if i >= BAND && i + BAND < n {
            let rows: &[[f64; BAND + 1]; 2 * BAND + 1] = (&self.rows[i - BAND..=i + BAND]).try_into().unwrap();
            let x: &[f64; 2 * BAND + 1] = (&x[i - BAND..=i + BAND]).try_into().unwrap();
            let r = &rows[BAND];
            return r[0] * x[BAND]
                + (r[1] * x[BAND - 1] + r[2] * x[BAND - 2] + r[3] * x[BAND - 3])
                + (rows[BAND + 1][1] * x[BAND + 1]
                    + rows[BAND + 2][2] * x[BAND + 2]
                    + rows[BAND + 3][3] * x[BAND + 3]);
        }
        let mut s = self.rows[i][0] * x[i];
        for k in 1..=BAND.min(i) {
            s += self.rows[i][k] * x[i - k];
        }
        for k in 1..=BAND {
            let r = i + k;
            if r >= n {
                break;
            }
            s += self.rows[r][k] * x[r];
        }
        s
    }

    /// Replaces unknown `i` by the fixed value `value`: moves its column to the right-hand
    /// side and turns its row and column into those of the identity.
    pub fn fix(&mut self, i: usize, value: f64, rhs: &mut [f64]) {
        debug_assert!(!self.factored);
        let n = self.rows.len();
        if i >= BAND && i + BAND < n {
            // Interior row: the seven rows around it, no bounds checks.
            let rows: &mut [[f64; BAND + 1]; 2 * BAND + 1] = (&mut self.rows[i - BAND..=i + BAND]).try_into().unwrap();
            let b: &mut [f64; 2 * BAND + 1] = (&mut rhs[i - BAND..=i + BAND]).try_into().unwrap();
            for k in 1..=BAND {
                b[BAND - k] -= rows[BAND][k] * value;
                rows[BAND][k] = 0.0;
                b[BAND + k] -= rows[BAND + k][k] * value;
                rows[BAND + k][k] = 0.0;
            }
            rows[BAND][0] = 1.0;
            b[BAND] = value;
            return;
        }
        for k in 1..=BAND.min(i) {
            let j = i - k;
            rhs[j] -= self.rows[i][k] * value;
            self.rows[i][k] = 0.0;
        }
        for k in 1..=BAND {
            let r = i + k;
            if r >= n {
                break;
            }
            rhs[r] -= self.rows[r][k] * value;
            self.rows[r][k] = 0.0;
        }
        self.rows[i][0] = 1.0;
        rhs[i] = value;
    }

    /// In-place LDLᵀ factorisation without pivoting (the matrix must be positive definite).
    /// A pivot below `rel_tol` times its original diagonal entry is reported as singular.
    pub fn factor(&mut self, rel_tol: f64) -> Result<(), SingularPivot> {
        // One recurrence for every row: the rows "before the first" are zero rows with zero
        // inverse pivots, and entries left of the first column are zero (nothing writes
        // them), so the first rows need no special case. r_k holds row i−k of the factor:
        // `[1/D, L(·,·−1), L(·,·−2), L(·,·−3)]`.
        let (mut r1, mut r2, mut r3) = ([0.0; BAND + 1], [0.0; BAND + 1], [0.0; BAND + 1]);
        for (i, row) in self.rows.iter_mut().enumerate() {
            // v_k = L(i, i−k) D(i−k).
            let a = *row;
            let v3 = a[3];
            let l3 = v3 * r3[0];
            let v2 = a[2] - v3 * r2[1];
            let l2 = v2 * r2[0];
            let v1 = a[1] - v3 * r1[2] - v2 * r1[1];
            let l1 = v1 * r1[0];
            let d = a[0] - v3 * l3 - v2 * l2 - v1 * l1;
            if !(d > rel_tol * a[0].abs()) || !d.is_finite() {
                return Err(SingularPivot(i));
            }
            *row = [1.0 / d, l1, l2, l3];
            (r3, r2, r1) = (r2, r1, *row);
        }
        self.factored = true;
        Ok(())
    }

    /// Solves `A x = b` in place after [`BandedMatrix::factor`].
    pub fn solve(&self, b: &mut [f64]) {
        self.solve_from(b, 0);
    }

    /// [`BandedMatrix::solve`] for a right-hand side that is zero before index `first`: the
    /// forward substitution starts there.
    pub fn solve_from(&self, b: &mut [f64], first: usize) {
        self.forward_from(b, first);
        self.backward(b);
    }

    /// Forward substitution `b ← L⁻¹ b` after [`BandedMatrix::factor`], for `b` zero before
    /// index `first` (those entries are left alone).
    pub fn forward_from(&self, b: &mut [f64], first: usize) {
        debug_assert!(self.factored);
        let n = self.rows.len();
        let first = first.min(n);
        let (mut y1, mut y2, mut y3) = (0.0, 0.0, 0.0);
        for (bi, r) in b[first..n].iter_mut().zip(&self.rows[first..]) {
            // The newest value last: the dependency chain per row is one multiply-subtract.
            let y = (*bi - r[3] * y3 - r[2] * y2) - r[1] * y1;
            *bi = y;
            (y3, y2, y1) = (y2, y1, y);
        }
    }

    /// Back substitution `b ← L⁻ᵀ D⁻¹ b` after [`BandedMatrix::forward_from`].
    fn backward(&self, b: &mut [f64]) {
        let n = self.rows.len();
        // x_{i+k} and row i+k of the factor, k = 1, 2, 3 (zero past the end).
        let (mut x1, mut x2, mut x3) = (0.0, 0.0, 0.0);
        let (mut c1, mut c2, mut c3) = ([0.0; BAND + 1], [0.0; BAND + 1], [0.0; BAND + 1]);
        for (bi, r) in b[..n].iter_mut().zip(&self.rows).rev() {
            let x = (*bi * r[0] - c3[3] * x3 - c2[2] * x2) - c1[1] * x1;
            *bi = x;
            (x3, x2, x1) = (x2, x1, x);
            (c3, c2, c1) = (c2, c1, *r);
        }
    }

    /// `Σ y_i z_i / D_i` over `i ≥ first` after [`BandedMatrix::factor`]: with `y = L⁻¹ a`
    /// and `z = L⁻¹ c` (forward substitutions) this is `aᵀ A⁻¹ c`.
    pub fn weighted_dot(&self, y: &[f64], z: &[f64], first: usize) -> f64 {
        debug_assert!(self.factored);
        let n = self.rows.len();
        let first = first.min(n);
        y[first..n].iter().zip(&z[first..n]).zip(&self.rows[first..]).map(|((a, c), r)| a * c * r[0]).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_matrix(n: usize) -> BandedMatrix {
        let mut a = BandedMatrix::default();
        a.reset(n);
        for i in 0..n {
            a.add_lower(i, i, 10.0 + i as f64);
            for k in 1..=BAND.min(i) {
                a.add_lower(i, i - k, 1.0 / (k as f64 + i as f64 * 0.1));
            }
        }
        a
    }

    #[test]
    fn solves_a_diagonally_dominant_system() {
        let n = 17;
        let a = test_matrix(n);
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut b = vec![0.0; n];
        a.mul(&x, &mut b);
        for i in 0..n {
            assert!((a.row_dot(i, &x) - b[i]).abs() < 1e-12);
        }
        let mut f = a.clone();
        f.factor(1e-14).unwrap();
        f.solve(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "{i}: {} vs {}", b[i], x[i]);
        }
    }

    #[test]
    fn fixed_unknowns_keep_their_values() {
        let n = 12;
        let mut a = test_matrix(n);
        let x_true: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let mut b = vec![0.0; n];
        a.mul(&x_true, &mut b);
        a.fix(4, x_true[4], &mut b);
        a.fix(0, x_true[0], &mut b);
        a.factor(1e-14).unwrap();
        a.solve(&mut b);
        for i in 0..n {
            assert!((b[i] - x_true[i]).abs() < 1e-11);
        }
    }

    #[test]
    fn partial_substitutions_agree_with_the_full_solve() {
        let n = 15;
        let mut a = test_matrix(n);
        a.factor(1e-14).unwrap();
        // Right-hand sides zero before their first entry.
        let unit = |k: usize, w: f64| {
            let mut v = vec![0.0; n];
            for (j, e) in v.iter_mut().enumerate().skip(k).take(4) {
                *e = w * (1.0 + j as f64);
            }
            v
        };
        let (p, q) = (unit(5, 1.0), unit(9, -0.5));
        let mut x = p.clone();
        a.solve(&mut x);
        let mut x_from = p.clone();
        a.solve_from(&mut x_from, 5);
        assert!(x.iter().zip(&x_from).all(|(u, v)| (u - v).abs() < 1e-15));
        // qᵀ A⁻¹ p from two forward substitutions.
        let direct: f64 = q.iter().zip(&x).map(|(u, v)| u * v).sum();
        let (mut y, mut z) = (p.clone(), q.clone());
        a.forward_from(&mut y, 5);
        a.forward_from(&mut z, 9);
        let gram = a.weighted_dot(&y, &z, 9);
        assert!((gram - direct).abs() < 1e-14 * direct.abs().max(1.0), "{gram} vs {direct}");
    }

    #[test]
    fn singular_matrix_is_reported() {
        let mut a = BandedMatrix::default();
        a.reset(2);
        a.add_lower(0, 0, 1.0);
        a.add_lower(1, 0, 1.0);
        a.add_lower(1, 1, 1.0);
        assert_eq!(a.factor(1e-12), Err(SingularPivot(1)));
    }
}
