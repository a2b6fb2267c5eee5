//! Second-order forward differentiation in two variables: a value with its gradient and
//! Hessian with respect to two neighbouring segment angles `(θ_{j−1}, θ_j)`.
//!
//! The tangent-point contact gap is a short composition of products, `sin` and a
//! reciprocal; carrying derivatives through the arithmetic gives the exact gradient and
//! Hessian the Newton solver needs, with no hand-derived formulas to get wrong.

use std::ops::{Add, Mul};

/// `f(θ₀, θ₁)` with `∂f/∂θ_k` and `∂²f/∂θ_k∂θ_l`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct D2 {
    /// Value.
    pub v: f64,
    /// Gradient.
    pub g: [f64; 2],
    /// Hessian (symmetric).
    pub h: [[f64; 2]; 2],
}

impl D2 {
    /// `a·θ₀ + b·θ₁ + c`, an affine combination of the variables.
    pub fn affine(a: f64, b: f64, c: f64, theta: [f64; 2]) -> Self {
        Self { v: a * theta[0] + b * theta[1] + c, g: [a, b], h: [[0.0; 2]; 2] }
    }

    /// `self + c` for a constant `c`.
    pub fn offset(mut self, c: f64) -> Self {
        self.v += c;
        self
    }

    /// Applies a scalar function given its value and first two derivatives at `self.v`.
    #[inline]
    pub fn chain(self, f: f64, df: f64, d2f: f64) -> Self {
        let mut h = [[0.0; 2]; 2];
        for k in 0..2 {
            for l in 0..2 {
                h[k][l] = d2f * self.g[k] * self.g[l] + df * self.h[k][l];
            }
        }
        Self { v: f, g: [df * self.g[0], df * self.g[1]], h }
    }

    /// Sine.
    pub fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(s, c, -s)
    }

    /// `1 / self` (the caller keeps the value away from zero).
    pub fn recip(self) -> Self {
        let r = 1.0 / self.v;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }

    /// `self²`.
    pub fn square(self) -> Self {
        self * self
    }

    /// `k · self` for a constant `k`.
    pub fn scale(self, k: f64) -> Self {
        Self {
            v: k * self.v,
            g: [k * self.g[0], k * self.g[1]],
            h: [[k * self.h[0][0], k * self.h[0][1]], [k * self.h[1][0], k * self.h[1][1]]],
        }
    }
}

impl Add for D2 {
    type Output = D2;
    fn add(self, o: D2) -> D2 {
        let mut h = self.h;
        for k in 0..2 {
            for l in 0..2 {
                h[k][l] += o.h[k][l];
            }
        }
        D2 { v: self.v + o.v, g: [self.g[0] + o.g[0], self.g[1] + o.g[1]], h }
    }
}

impl Mul for D2 {
    type Output = D2;
    fn mul(self, o: D2) -> D2 {
        let mut h = [[0.0; 2]; 2];
        for k in 0..2 {
            for l in 0..2 {
                h[k][l] = self.h[k][l] * o.v + o.h[k][l] * self.v + self.g[k] * o.g[l] + self.g[l] * o.g[k];
            }
        }
        D2 { v: self.v * o.v, g: [self.g[0] * o.v + o.g[0] * self.v, self.g[1] * o.v + o.g[1] * self.v], h }
    }
}
