//! The design paper's background calibration `ŷ = ỹ + α(x)ᵀV`, fitted by least squares on
//! the train residual: the generic baseline that lowers the error without naming anything,
//! and a catch-all on top of the physics. `α` is piecewise constant on bins of x.

use super::dataset::Dataset;

/// Number of x bins of α.
pub const BINS: usize = 25;

/// A fitted `α(x)`: per bin, one coefficient per actuator (m/V).
#[derive(Clone, Debug, PartialEq)]
pub struct Lms {
    length: f64,
    alpha: Vec<Vec<f64>>,
}

fn bin(x: f64, length: f64) -> usize {
    ((x / length * BINS as f64).floor().max(0.0) as usize).min(BINS - 1)
}

impl Lms {
    /// Fits α to `residual` on the points of `data` selected by `mask` (ridge-regularised so
    /// bins with few or degenerate voltages stay finite).
    pub fn fit(data: &Dataset, residual: &[f64], length: f64, mask: Option<&[bool]>) -> Lms {
        let n = data.volts.first().map_or(0, |v| v.len());
        let mut alpha = vec![vec![0.0; n]; BINS];
        let mut a = vec![vec![0.0; n * n]; BINS];
        let mut b = vec![vec![0.0; n]; BINS];
        for i in (0..data.len()).filter(|&i| mask.is_none_or(|m| m[i])) {
            let k = bin(data.x[i], length);
            let v = &data.volts[data.shot_of[i]];
            for p in 0..n {
                b[k][p] += v[p] * residual[i];
                for q in 0..n {
                    a[k][p * n + q] += v[p] * v[q];
                }
            }
        }
        for k in 0..BINS {
            let ridge = 1e-6 * (0..n).map(|p| a[k][p * n + p]).sum::<f64>().max(1.0);
            for p in 0..n {
                a[k][p * n + p] += ridge;
            }
            let mut rhs = b[k].clone();
            if crate::math::dense::solve_in_place(&mut a[k], &mut rhs, n) {
                alpha[k] = rhs;
            }
        }
        Lms { length, alpha }
    }

    /// The correction `α(x)ᵀV` of every point of `data` (m).
    pub fn correction(&self, data: &Dataset) -> Vec<f64> {
        (0..data.len())
            .map(|i| {
                let a = &self.alpha[bin(data.x[i], self.length)];
                a.iter().zip(&data.volts[data.shot_of[i]]).map(|(x, v)| x * v).sum()
            })
            .collect()
    }

    /// `‖α‖`, for showing how much the calibration has to absorb.
    pub fn norm(&self) -> f64 {
        self.alpha.iter().flatten().map(|a| a * a).sum::<f64>().sqrt()
    }
}
