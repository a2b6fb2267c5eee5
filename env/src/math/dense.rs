//! Small dense linear algebra (a handful of unknowns) on `nalgebra`: LU with partial
//! pivoting for square systems, Cholesky for the symmetric positive definite normal equations
//! of least squares. The beam's banded systems have their own solver ([`super::banded`]).

use nalgebra::{Const, DMatrix, DVector, DVectorViewMut, DimMin, SMatrix, SVector};

/// A pivot at most this fraction of the largest entry makes a square system singular.
pub const SINGULAR_PIVOT: f64 = 1e-13;

/// Solves `a x = b` for an `n × n` row-major `a`, overwriting `b` with `x`: the slice form of
/// [`solve`] for callers that keep row-major buffers. `a` is scratch (its content afterwards is
/// unspecified). Returns false if the matrix is singular to working precision (then `b` is
/// unspecified). Up to 6 unknowns (the beam's feature placement, called every sub-step) the
/// matrices live on the stack: no allocation.
pub fn solve_in_place(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    debug_assert!(a.len() >= n * n && b.len() >= n);
    match n {
        1 => solve_fixed::<1>(a, b),
        2 => solve_fixed::<2>(a, b),
        3 => solve_fixed::<3>(a, b),
        4 => solve_fixed::<4>(a, b),
        5 => solve_fixed::<5>(a, b),
        6 => solve_fixed::<6>(a, b),
        _ => solve(DMatrix::from_row_slice(n, n, &a[..n * n]), DVectorViewMut::from_slice(&mut b[..n], n)),
    }
}

/// [`solve_in_place`] for a size known at compile time.
fn solve_fixed<const N: usize>(a: &[f64], b: &mut [f64]) -> bool
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let a = SMatrix::<f64, N, N>::from_row_slice(&a[..N * N]);
    let scale = a.amax();
    if !(scale > 0.0) || !scale.is_finite() {
        return false;
    }
    let lu = a.lu();
    if lu.u().diagonal().iter().any(|p| p.abs() <= SINGULAR_PIVOT * scale) {
        return false;
    }
    let mut x = SVector::<f64, N>::from_column_slice(&b[..N]);
    if !lu.solve_mut(&mut x) || !x.iter().all(|v| v.is_finite()) {
        return false;
    }
    b[..N].copy_from_slice(x.as_slice());
    true
}

/// Solves `a x = b` by LU with partial pivoting, overwriting `b` with `x`. Returns false if `a`
/// has a non-finite entry, a pivot at most [`SINGULAR_PIVOT`] × its largest entry, or the
/// solution is not finite.
pub fn solve(a: DMatrix<f64>, mut b: DVectorViewMut<'_, f64>) -> bool {
    let scale = a.amax();
    if !(scale > 0.0) || !scale.is_finite() || a.nrows() != a.ncols() || a.nrows() != b.len() {
        return false;
    }
    let lu = a.lu();
    if lu.u().diagonal().iter().any(|p| p.abs() <= SINGULAR_PIVOT * scale) {
        return false;
    }
    lu.solve_mut(&mut b) && b.iter().all(|v| v.is_finite())
}

/// Solves the symmetric positive definite system `a x = b` by Cholesky (only `a`'s lower
/// triangle is read). `None` if `a` is not positive definite or the solution is not finite.
pub fn solve_spd(a: DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let x = a.cholesky()?.solve(b);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_with_pivoting() {
        // A zero in the first pivot position: solvable only with row exchanges.
        let mut a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 2.0, 0.0, 3.0];
        let x = [1.0, -2.0, 0.5];
        let mut b: Vec<f64> = (0..3).map(|i| (0..3).map(|k| a[i * 3 + k] * x[k]).sum()).collect();
        assert!(solve_in_place(&mut a, &mut b, 3));
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14, "{b:?}");
        }
        // The same system embedded in a larger one (the heap path) gives the same solution.
        let n = 8;
        let mut big = vec![0.0; n * n];
        let mut rhs = vec![1.0; n];
        let small = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 2.0, 0.0, 3.0];
        for i in 0..n {
            for k in 0..n {
                big[i * n + k] = if i < 3 && k < 3 {
                    small[i * 3 + k]
                } else if i == k {
                    1.0
                } else {
                    0.0
                };
            }
        }
        rhs[..3].copy_from_slice(&(0..3).map(|i| (0..3).map(|k| small[i * 3 + k] * x[k]).sum()).collect::<Vec<f64>>());
        assert!(solve_in_place(&mut big, &mut rhs, n));
        assert!((0..3).all(|i| (rhs[i] - x[i]).abs() < 1e-14) && rhs[3..].iter().all(|&v| v == 1.0), "{rhs:?}");
    }

    #[test]
    fn singular_and_non_finite_systems_are_refused() {
        let mut s = vec![1.0, 2.0, 2.0, 4.0];
        assert!(!solve_in_place(&mut s, &mut [1.0, 1.0], 2));
        // Singular to working precision (second pivot ~1e-16 of the largest entry).
        let mut near = vec![1.0, 1.0, 1.0, 1.0 + 1e-16];
        assert!(!solve_in_place(&mut near, &mut [1.0, 2.0], 2));
        let mut nan = vec![1.0, 0.0, 0.0, f64::NAN];
        assert!(!solve_in_place(&mut nan, &mut [1.0, 1.0], 2));
        assert!(!solve_in_place(&mut [0.0; 4], &mut [1.0, 1.0], 2));
    }

    #[test]
    fn spd_systems_solve_and_indefinite_ones_are_refused() {
        let a = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
        let x = solve_spd(a.clone(), &DVector::from_vec(vec![2.0, 5.0])).unwrap();
        assert!((&a * &x - DVector::from_vec(vec![2.0, 5.0])).amax() < 1e-14);
        assert!(solve_spd(DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]), &x).is_none());
        assert!(solve_spd(DMatrix::zeros(2, 2), &x).is_none());
    }
}
