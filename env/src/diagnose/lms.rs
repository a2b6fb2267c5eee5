//! The design paper's background calibration `ŷ = ỹ + α(x)ᵀV`, fitted by least squares on
//! the train residual: the generic baseline that lowers the error without naming anything,
//! and a catch-all on top of the physics. `α` is piecewise constant on bins of x: the
//! controller's [`Calibration`] with its ridge fit, applied to a [`Dataset`].

use super::dataset::Dataset;
use crate::calibration::Calibration;
use crate::error::Result;

/// Number of x bins of α.
pub const BINS: usize = 25;

/// A fitted `α(x)` on [`BINS`] bins: per bin, one coefficient per actuator (m/V).
#[derive(Clone, Debug, PartialEq)]
pub struct Lms(Calibration);

impl Lms {
    /// Fits α to `residual` on the points of `data` selected by `mask` by
    /// [`Calibration::fit_ridge`]: per bin `(VᵀV + ρI) α = Vᵀr` (`ρ` = 10⁻⁶ of the trace, at
    /// least 10⁻⁶ V², so bins with few or degenerate voltages stay finite), solved by
    /// Cholesky; a bin without points keeps α = 0.
    pub fn fit(data: &Dataset, residual: &[f64], length: f64, mask: Option<&[bool]>) -> Result<Lms> {
        let actuators = data.volts.first().map_or(0, |v| v.len());
        let points = (0..data.len())
            .filter(|&i| mask.is_none_or(|m| m[i]))
            .map(|i| (data.x[i], data.volts[data.shot_of[i]].as_slice(), residual[i]));
        Calibration::fit_ridge(length, BINS, actuators, points).map(Lms)
    }

    /// The correction `α(x)ᵀV` of every point of `data` (m).
    pub fn correction(&self, data: &Dataset) -> Vec<f64> {
        (0..data.len()).map(|i| self.0.correction(data.x[i], &data.volts[data.shot_of[i]])).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::{Measurements, Point, Session, Shot};

    /// Residuals that are exactly `α(x)ᵀV` for a known α (one value per bin and actuator)
    /// are fitted back, and bins without points stay 0. The ridge (10⁻⁶ of the trace) biases
    /// the weakest voltage direction by about trace/λ_min · 10⁻⁶ ≈ 2·10⁻⁵ here.
    #[test]
    fn recovers_a_known_calibration() {
        let length = 0.5;
        let truth = |k: usize, p: usize| 1e-6 * (k as f64 - 10.0) * (p as f64 + 1.0);
        let shots: Vec<Shot> = (0..12)
            .map(|i| Shot {
                shot: i,
                time_s: i as f64,
                volts: (0..5).map(|p| 100.0 * (((i * 7 + p as i64 * 3) % 11) as f64 - 5.0)).collect(),
                temperature_c: None,
                // Points in the first 20 of the 25 bins only.
                points: (0..40).map(|j| Point { x: 0.4 * (j as f64 + 0.5) / 40.0, y: 0.0, sigma: None }).collect(),
            })
            .collect();
        let m = Measurements { sessions: vec![Session { name: "s".into(), shots }], warnings: vec![] };
        let data = Dataset::new(&m, 5).unwrap();
        let residual: Vec<f64> = (0..data.len())
            .map(|i| {
                let k = ((data.x[i] / length * BINS as f64).floor() as usize).min(BINS - 1);
                (0..5).map(|p| truth(k, p) * data.volts[data.shot_of[i]][p]).sum()
            })
            .collect();
        let lms = Lms::fit(&data, &residual, length, None).unwrap();
        for k in 0..BINS {
            for p in 0..5 {
                let want = if k < 20 { truth(k, p) } else { 0.0 };
                let got = lms.0.alpha(k)[p];
                assert!((got - want).abs() <= 1e-4 * want.abs() + 1e-15, "bin {k} actuator {p}: {got} vs {want}");
            }
        }
        let correction = lms.correction(&data);
        let largest = residual.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        assert!(correction.iter().zip(&residual).all(|(c, r)| (c - r).abs() < 1e-4 * largest));
    }
}
