//! The design paper's background calibration `ŷ(x, V) = ỹ(x, V) + α(x)ᵀV`: a correction
//! linear in the voltages, with coefficients that depend on the position along the floor.
//!
//! `α(x)` is piecewise constant on `bins` equal bins of x over the robot's length; each bin
//! holds one coefficient per actuator (m/V). The controller ([`crate::control`], which
//! re-exports these types) and the diagnostics' catch-all baseline ([`crate::diagnose`]) both
//! use this one representation. Three ways to fit it from residuals `Δy = y_measured − ỹ`:
//!
//! - **Prior calibration** ([`Calibration::fit_batch`]): batch least squares over reference
//!   shots, per bin `min ‖Σ (αᵀV − Δy)²‖`, solved as the *minimum-norm* least-squares solution
//!   (the pseudo-inverse of `Σ V Vᵀ`). The paper uses two reference shapes: two voltage vectors
//!   leave three of five directions unseen, and the minimum-norm solution puts nothing there —
//!   the same answer the paper's LMS rule reaches from `α = 0`.
//! - **Online calibration** ([`Calibration::nlms_update`]): the paper's rule
//!   `α ← α − η (αᵀV − Δy) V`, **normalised** (NLMS): the step is divided by `‖V‖² + ε`.
//!   Why normalised LMS and not a forgetting factor (exponentially weighted RLS): the plain
//!   rule's stable step size depends on `‖V‖²`, which spans six orders of magnitude between a
//!   relaxed and a fully arched robot, so one `η` either diverges at 1500 V or does nothing at
//!   100 V; NLMS is stable for every `0 < η < 2` whatever the voltages. A gait repeats the
//!   same few voltage vectors, which excites α in few directions: RLS with a forgetting factor
//!   `λ < 1` then inflates its covariance in the unexcited directions without bound
//!   ("wind-up") and jumps when they are finally excited, while NLMS simply leaves them
//!   alone. NLMS tracks a drift with a time constant of about `1/η` updates of a bin in the
//!   excited directions (`η = 0.2` by default: a 5-shot memory); it keeps no covariance, so
//!   its cost is `O(bins·n)` per shot.
//! - **Ridge fit** ([`Calibration::fit_ridge`]), the diagnostics' baseline: per bin
//!   `(Σ V Vᵀ + ρI) α = Σ V Δy` with `ρ` = 10⁻⁶ of the trace (at least 10⁻⁶ V²), so bins
//!   with few or degenerate voltages stay finite on noisy data with many shots.

use crate::error::{Error, Result};
use crate::math::dense;
use nalgebra::{DMatrix, DVector, DVectorView, SymmetricEigen};

/// Default number of x bins of α (the diagnostics use the same).
pub const DEFAULT_BINS: usize = 25;

/// Eigenvalues of `Σ V Vᵀ` below this fraction of the largest count as zero in the
/// minimum-norm solution.
const PSEUDO_INVERSE_CUTOFF: f64 = 1e-9;

/// One calibration shot: the commanded voltages and the residuals `Δy = y_measured − ỹ`
/// (m) of the model at measured positions `x` (m along the floor from the back end).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CalibrationShot {
    /// Commanded voltages (V).
    pub volts: Vec<f64>,
    /// Positions (m from the back end, the camera view).
    pub x: Vec<f64>,
    /// Residuals `y_measured − ỹ(x, V)` (m).
    pub residual: Vec<f64>,
}

/// A fitted `α(x)`: per bin of x, one coefficient per actuator (m/V).
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    length: f64,
    bins: usize,
    actuators: usize,
    alpha: Vec<f64>,
}

/// Settings of the online (NLMS) calibration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NlmsOptions {
    /// Step size `η ∈ (0, 2)`: the share of a bin's error corrected per shot.
    pub step: f64,
    /// Regularisation of the normalisation, `ε = (regularisation_v)²` (V): keeps the step
    /// finite at 0 V.
    pub regularisation_v: f64,
}

impl Default for NlmsOptions {
    /// `η = 0.2`, `ε = (50 V)²`.
    fn default() -> Self {
        NlmsOptions { step: 0.2, regularisation_v: 50.0 }
    }
}

impl NlmsOptions {
    /// Checks `0 < η < 2` and a finite, non-negative regularisation.
    pub fn validate(&self) -> Result<()> {
        if !(self.step > 0.0 && self.step < 2.0) {
            return Err(Error::invalid("NLMS step", format!("{} must be in (0, 2) for stability", self.step)));
        }
        if !(self.regularisation_v.is_finite() && self.regularisation_v >= 0.0) {
            return Err(Error::invalid(
                "NLMS regularisation",
                format!("{} V must be finite and non-negative", self.regularisation_v),
            ));
        }
        Ok(())
    }
}

impl CalibrationShot {
    /// Checks the shot against a robot of `actuators` actuators; `index` names it.
    fn validate(&self, actuators: usize, index: usize) -> Result<()> {
        let what = || format!("calibration shot {index}");
        if self.volts.len() != actuators {
            return Err(Error::invalid(what(), format!("has {} voltages, expected {actuators}", self.volts.len())));
        }
        if self.x.len() != self.residual.len() {
            return Err(Error::invalid(
                what(),
                format!("has {} positions but {} residuals", self.x.len(), self.residual.len()),
            ));
        }
        let bad = |v: &[f64]| v.iter().position(|a| !a.is_finite());
        if let Some(k) = bad(&self.volts) {
            return Err(Error::invalid(what(), format!("voltage V{} is not finite", k + 1)));
        }
        if let Some(i) = bad(&self.x).or_else(|| bad(&self.residual)) {
            return Err(Error::invalid(what(), format!("point {i} is not finite")));
        }
        Ok(())
    }
}

impl Calibration {
    /// `α = 0` for a robot of `length` (m) with `actuators` actuators, on `bins` bins.
    pub fn zero(length: f64, bins: usize, actuators: usize) -> Result<Calibration> {
        if !(length.is_finite() && length > 0.0) {
            return Err(Error::invalid("calibration length", format!("{length} m must be positive")));
        }
        if bins == 0 || bins > 10_000 {
            return Err(Error::invalid("calibration bins", format!("{bins} must be in 1..=10000")));
        }
        if actuators == 0 {
            return Err(Error::invalid("calibration actuators", "must be at least 1"));
        }
        Ok(Calibration { length, bins, actuators, alpha: vec![0.0; bins * actuators] })
    }

    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.bins
    }

    /// The bin of position `x` (clamped to the robot).
    pub fn bin(&self, x: f64) -> usize {
        ((x / self.length * self.bins as f64).floor().max(0.0) as usize).min(self.bins - 1)
    }

    /// `α` of bin `k` (m/V per actuator).
    pub fn alpha(&self, k: usize) -> &[f64] {
        &self.alpha[k * self.actuators..(k + 1) * self.actuators]
    }

    /// `α(x)` (m/V per actuator).
    pub fn alpha_at(&self, x: f64) -> &[f64] {
        self.alpha(self.bin(x))
    }

    /// The correction `α(x)ᵀV` (m).
    pub fn correction(&self, x: f64, volts: &[f64]) -> f64 {
        self.alpha_at(x).iter().zip(volts).map(|(a, v)| a * v).sum()
    }

    /// `‖α‖` (m/V), for showing how much the calibration absorbs.
    pub fn norm(&self) -> f64 {
        self.alpha.iter().map(|a| a * a).sum::<f64>().sqrt()
    }

    /// Prior calibration: the minimum-norm least-squares `α` of the residuals of `shots`,
    /// bin by bin (see the module documentation).
    pub fn fit_batch(length: f64, bins: usize, actuators: usize, shots: &[CalibrationShot]) -> Result<Calibration> {
        let mut c = Calibration::zero(length, bins, actuators)?;
        if shots.is_empty() {
            return Err(Error::invalid("calibration shots", "none given; prior calibration needs at least one"));
        }
        for (index, shot) in shots.iter().enumerate() {
            shot.validate(actuators, index)?;
        }
        let points = shots.iter().flat_map(|s| s.x.iter().zip(&s.residual).map(|(&x, &r)| (x, s.volts.as_slice(), r)));
        let (gram, rhs) = c.normal_equations(points);
        for (k, (a, b)) in gram.iter().zip(&rhs).enumerate() {
            c.alpha[k * actuators..(k + 1) * actuators].copy_from_slice(&minimum_norm_solution(a, b.as_slice()));
        }
        Ok(c)
    }

    /// The diagnostics' baseline: the ridge-regularised least-squares `α` of `points`
    /// (`(x, volts, residual)`, volts of `actuators` entries, all finite), bin by bin (see the
    /// module documentation); a bin without points, or one whose system is not solvable,
    /// keeps `α = 0`.
    pub fn fit_ridge<'a>(
        length: f64,
        bins: usize,
        actuators: usize,
        points: impl Iterator<Item = (f64, &'a [f64], f64)>,
    ) -> Result<Calibration> {
        let mut c = Calibration::zero(length, bins, actuators)?;
        let (gram, rhs) = c.normal_equations(points);
        for (k, (a, b)) in gram.into_iter().zip(&rhs).enumerate() {
            let ridge = 1e-6 * a.trace().max(1.0);
            if let Some(alpha) = dense::solve_spd(a + DMatrix::identity(actuators, actuators) * ridge, b) {
                c.alpha[k * actuators..(k + 1) * actuators].copy_from_slice(alpha.as_slice());
            }
        }
        Ok(c)
    }

    /// Per bin, `Σ V Vᵀ` and `Σ V Δy` over `points` (`(x, volts, residual)`).
    fn normal_equations<'a>(
        &self,
        points: impl Iterator<Item = (f64, &'a [f64], f64)>,
    ) -> (Vec<DMatrix<f64>>, Vec<DVector<f64>>) {
        let n = self.actuators;
        let mut gram = vec![DMatrix::<f64>::zeros(n, n); self.bins];
        let mut rhs = vec![DVector::<f64>::zeros(n); self.bins];
        for (x, volts, residual) in points {
            let k = self.bin(x);
            let v = DVectorView::from_slice(volts, n);
            gram[k].ger(1.0, &v, &v, 1.0);
            rhs[k].axpy(residual, &v, 1.0);
        }
        (gram, rhs)
    }

    /// Online calibration: one normalised-LMS step per bin the shot's points fall in, on the
    /// bin's mean residual, `α_k ← α_k + η (Δȳ_k − α_kᵀV) V / (‖V‖² + ε)`.
    pub fn nlms_update(&mut self, shot: &CalibrationShot, options: &NlmsOptions) -> Result<()> {
        options.validate()?;
        shot.validate(self.actuators, 0)?;
        let mut sums = vec![(0.0, 0usize); self.bins];
        for (&x, &r) in shot.x.iter().zip(&shot.residual) {
            let k = self.bin(x);
            sums[k].0 += r;
            sums[k].1 += 1;
        }
        let v = &shot.volts;
        let norm = v.iter().map(|a| a * a).sum::<f64>() + options.regularisation_v.powi(2);
        if !(norm > 0.0) {
            return Ok(());
        }
        for (k, &(sum, count)) in sums.iter().enumerate() {
            if count == 0 {
                continue;
            }
            let error = sum / count as f64 - self.correction_of_bin(k, v);
            let gain = options.step * error / norm;
            let n = self.actuators;
            for (a, &vp) in self.alpha[k * n..(k + 1) * n].iter_mut().zip(v) {
                *a += gain * vp;
            }
        }
        Ok(())
    }

    fn correction_of_bin(&self, k: usize, volts: &[f64]) -> f64 {
        self.alpha(k).iter().zip(volts).map(|(a, v)| a * v).sum()
    }
}

/// `A⁺ b` for a symmetric positive semi-definite `A`: the minimum-norm least-squares
/// solution of the normal equations.
fn minimum_norm_solution(a: &DMatrix<f64>, b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let eig = SymmetricEigen::new(a.clone());
    let largest = eig.eigenvalues.iter().fold(0.0f64, |m, &l| m.max(l));
    let mut out = vec![0.0; n];
    if !(largest > 0.0) {
        return out;
    }
    for (i, &lambda) in eig.eigenvalues.iter().enumerate() {
        if lambda <= PSEUDO_INVERSE_CUTOFF * largest {
            continue;
        }
        let u = eig.eigenvectors.column(i);
        let coefficient = (0..n).map(|p| u[p] * b[p]).sum::<f64>() / lambda;
        for p in 0..n {
            out[p] += coefficient * u[p];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_shots_and_options_are_named() {
        let shot = CalibrationShot { volts: vec![0.0; 4], x: vec![0.1], residual: vec![0.0] };
        let e = Calibration::fit_batch(0.5, 25, 5, &[shot]).unwrap_err().to_string();
        assert!(e.contains("shot 0") && e.contains("4 voltages"), "{e}");
        let shot = CalibrationShot { volts: vec![0.0; 5], x: vec![0.1, f64::NAN], residual: vec![0.0, 0.0] };
        assert!(Calibration::fit_batch(0.5, 25, 5, &[shot]).unwrap_err().to_string().contains("point 1"));
        assert!(Calibration::fit_batch(0.5, 25, 5, &[]).unwrap_err().to_string().contains("none given"));
        assert!(Calibration::zero(0.0, 25, 5).is_err() && Calibration::zero(0.5, 0, 5).is_err());
        let mut c = Calibration::zero(0.5, 25, 5).unwrap();
        let ok = CalibrationShot { volts: vec![0.0; 5], x: vec![0.1], residual: vec![0.0] };
        let bad = NlmsOptions { step: 2.5, ..NlmsOptions::default() };
        assert!(c.nlms_update(&ok, &bad).unwrap_err().to_string().contains("(0, 2)"));
    }

    #[test]
    fn two_reference_shapes_give_the_minimum_norm_solution() {
        // Residual exactly αᵀV in one bin, seen at two voltage vectors: the fit reproduces
        // both and has no component outside their span.
        let v1 = vec![300.0, 258.0, -1292.0, 258.0, 300.0];
        let v2 = vec![520.0, 0.0, 0.0, 0.0, 0.0];
        let truth = [1e-6, -2e-6, 3e-7, 0.0, 5e-7];
        let dot = |v: &[f64]| v.iter().zip(&truth).map(|(a, b)| a * b).sum::<f64>();
        let shots: Vec<CalibrationShot> = [&v1, &v2]
            .iter()
            .map(|v| CalibrationShot { volts: v.to_vec(), x: vec![0.01, 0.015], residual: vec![dot(v); 2] })
            .collect();
        let c = Calibration::fit_batch(0.5, 25, 5, &shots).unwrap();
        for v in [&v1, &v2] {
            assert!((c.correction(0.012, v) - dot(v)).abs() < 1e-12 * dot(v).abs().max(1e-9));
        }
        // In the span of v1 and v2: orthogonal to a vector orthogonal to both.
        let w = [0.0, 1.0, 0.0, -1.0, 0.0];
        assert!(c.alpha(0).iter().zip(&w).map(|(a, b)| a * b).sum::<f64>().abs() < 1e-18);
        assert!(c.alpha(5).iter().all(|&a| a == 0.0), "bins without points stay 0");
    }
}
