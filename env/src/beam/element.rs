//! One cubic Hermite beam element: stiffness, consistent loads, and the exact local shape.
//!
//! Unknowns per element are `(w_a, θ_a, w_b, θ_b)`. With uniform stiffness, free curvature
//! and load on the element, the shape between the nodes is the Hermite interpolant of the
//! nodal values plus the *gravity bubble* `−q/(24 EI) (s−a)²(s−b)²`, the exact particular
//! solution of `EI w'''' = −q` with zero end values and slopes.

use crate::math::poly::Quartic;

/// Element stiffness `∫ EI N_i'' N_j''` for length `h`.
#[inline]
pub fn stiffness(ei: f64, h: f64) -> [[f64; 4]; 4] {
    let c = ei / (h * h * h);
    let (h2, h6) = (h * h, 6.0 * h);
    [
        [12.0 * c, h6 * c, -12.0 * c, h6 * c],
        [h6 * c, 4.0 * h2 * c, -h6 * c, 2.0 * h2 * c],
        [-12.0 * c, -h6 * c, 12.0 * c, -h6 * c],
        [h6 * c, 2.0 * h2 * c, -h6 * c, 4.0 * h2 * c],
    ]
}

/// Consistent load vector: the free curvature enters as end couples `∓EIκ`, the
/// downward load `q` as `−q h (½, h/12, ½, −h/12)`.
#[inline]
pub fn load(ei: f64, kappa: f64, q: f64, h: f64) -> [f64; 4] {
    let m = ei * kappa;
    [-0.5 * q * h, -m - q * h * h / 12.0, -0.5 * q * h, m + q * h * h / 12.0]
}

/// The local shape `w(t)`, `t = (s − a)/h`, as a quartic in `t`: the Hermite interpolant
/// of `u = (w_a, θ_a, w_b, θ_b)` plus the bubble of load-to-stiffness ratio `q_over_ei`.
#[inline]
pub fn local_shape(u: &[f64; 4], h: f64, q_over_ei: f64) -> Quartic {
    let (wa, ta, wb, tb) = (u[0], u[1] * h, u[2], u[3] * h);
    let b = -q_over_ei * h * h * h * h / 24.0;
    Quartic([wa, ta, -3.0 * wa - 2.0 * ta + 3.0 * wb - tb + b, 2.0 * wa + ta - 2.0 * wb + tb - 2.0 * b, b])
}

/// Values of the four shape functions at `t` (for interpolating nodal sensitivities).
#[inline]
#[cfg(test)]
pub fn shape_functions(t: f64, h: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [1.0 - 3.0 * t2 + 2.0 * t3, h * (t - 2.0 * t2 + t3), 3.0 * t2 - 2.0 * t3, h * (t3 - t2)]
}

/// s-derivatives of the four shape functions at `t`.
#[inline]
#[cfg(test)]
pub fn shape_function_slopes(t: f64, h: f64) -> [f64; 4] {
    let t2 = t * t;
    [(-6.0 * t + 6.0 * t2) / h, 1.0 - 4.0 * t + 3.0 * t2, (6.0 * t - 6.0 * t2) / h, 3.0 * t2 - 2.0 * t]
}

/// Gauss–Legendre nodes and weights on `[0, 1]`, four points (exact to degree 7).
pub const GAUSS4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_9, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bubble_is_the_exact_particular_solution() {
        let (h, r) = (0.03, 93.4);
        let p = local_shape(&[0.0; 4], h, r);
        assert!(p.eval(0.0).abs() < 1e-18 && p.eval(1.0).abs() < 1e-18);
        assert!(p.d1(0.0).abs() < 1e-18 && p.d1(1.0).abs() < 1e-18);
        // w'''' = 24 c4 / h^4 = -q/EI
        assert!((24.0 * p.0[4] / h.powi(4) + r).abs() < 1e-9);
    }

    #[test]
    fn hermite_interpolant_matches_nodal_data() {
        let u = [0.001, -0.2, 0.004, 0.3];
        let h = 0.05;
        let p = local_shape(&u, h, 0.0);
        assert!((p.eval(0.0) - u[0]).abs() < 1e-15);
        assert!((p.d1(0.0) / h - u[1]).abs() < 1e-12);
        assert!((p.eval(1.0) - u[2]).abs() < 1e-15);
        assert!((p.d1(1.0) / h - u[3]).abs() < 1e-12);
        let n = shape_functions(0.37, h);
        let v: f64 = n.iter().zip(&u).map(|(a, b)| a * b).sum();
        assert!((v - p.eval(0.37)).abs() < 1e-15);
        let d = shape_function_slopes(0.37, h);
        let dv: f64 = d.iter().zip(&u).map(|(a, b)| a * b).sum();
        assert!((dv - p.d1(0.37) / h).abs() < 1e-12);
    }

    #[test]
    fn stiffness_annihilates_rigid_motions() {
        let k = stiffness(2.0, 0.1);
        for u in [[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.1, 1.0]] {
            for row in &k {
                let f: f64 = row.iter().zip(&u).map(|(a, b)| a * b).sum();
                assert!(f.abs() < 1e-9);
            }
        }
    }
}
