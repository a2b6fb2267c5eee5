//! A small Gaussian-process regression for Bayesian optimisation on the unit cube: a
//! Matérn-5/2 kernel with one length scale per input (ARD), a nugget, standardised outputs,
//! and hyperparameters by maximum likelihood.
//!
//! With `K = σ² (R(ℓ) + g I)` the likelihood is maximised over `σ²` in closed form
//! (`σ̂² = yᵀ(R + gI)⁻¹y / n`), which leaves the concentrated log-likelihood
//! `−½ n ln σ̂² − ½ ln |R + gI|` to maximise over `ln ℓ` and `ln g`: a compass (pattern)
//! search in log space, warm-started from the previous fit.

use crate::error::{Error, Result};
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

/// Range of the length scales (unit-cube units).
const LENGTH_SCALE_RANGE: (f64, f64) = (0.01, 10.0);
/// Range of the nugget `g` (relative to the signal variance).
const NUGGET_RANGE: (f64, f64) = (1e-10, 1e-2);
/// The compass search stops when its step in log space falls below this.
const SEARCH_STEP_END: f64 = 0.05;

/// The hyperparameters: length scales per input and the nugget.
#[derive(Clone, Debug, PartialEq)]
pub struct Hyperparameters {
    /// Length scales per input (unit-cube units).
    pub length_scales: Vec<f64>,
    /// Nugget `g`: noise variance relative to the signal variance.
    pub nugget: f64,
}

impl Hyperparameters {
    /// Length scales of 0.3 and a nugget of 1e-6 (a start for the likelihood search).
    pub fn initial(dim: usize) -> Hyperparameters {
        Hyperparameters { length_scales: vec![0.3; dim], nugget: 1e-6 }
    }
}

/// A fitted Gaussian process.
#[derive(Clone, Debug)]
pub struct GaussianProcess {
    inputs: Vec<Vec<f64>>,
    hyper: Hyperparameters,
    mean: f64,
    scale: f64,
    /// `σ̂²` of the standardised outputs.
    signal: f64,
    /// The lower Cholesky factor of `R + gI`.
    lower: DMatrix<f64>,
    /// `(R + gI)⁻¹ y` of the standardised outputs.
    weights: DVector<f64>,
}

/// Matérn 5/2 correlation at scaled distance `r`.
fn matern52(r: f64) -> f64 {
    let a = 5f64.sqrt() * r;
    (1.0 + a + a * a / 3.0) * (-a).exp()
}

fn correlation(a: &[f64], b: &[f64], length_scales: &[f64]) -> f64 {
    let r2: f64 = a.iter().zip(b).zip(length_scales).map(|((x, y), l)| ((x - y) / l).powi(2)).sum();
    matern52(r2.sqrt())
}

/// The factorised correlation matrix `R + gI` and the standardised outputs' weights, with
/// the concentrated log-likelihood; `None` if the matrix is not positive definite.
fn factor(inputs: &[Vec<f64>], y: &DVector<f64>, hyper: &Hyperparameters) -> Option<(Cholesky<f64, Dyn>, f64, f64)> {
    let n = inputs.len();
    let mut r = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        r[(i, i)] = 1.0 + hyper.nugget;
        for j in 0..i {
            let c = correlation(&inputs[i], &inputs[j], &hyper.length_scales);
            r[(i, j)] = c;
            r[(j, i)] = c;
        }
    }
    let chol = Cholesky::new(r)?;
    let alpha = chol.solve(y);
    let signal = (y.dot(&alpha) / n as f64).max(1e-300);
    let log_det: f64 = 2.0 * chol.l_dirty().diagonal().iter().map(|d| d.ln()).sum::<f64>();
    let likelihood = -0.5 * n as f64 * signal.ln() - 0.5 * log_det;
    likelihood.is_finite().then_some((chol, signal, likelihood))
}

/// `Φ(u)`, the standard normal distribution function (Abramowitz & Stegun 7.1.26 for erfc,
/// absolute error below 1.5e-7).
pub fn normal_cdf(u: f64) -> f64 {
    let x = u.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erfc = poly * (-x * x).exp();
    if u >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

/// `φ(u)`, the standard normal density.
pub fn normal_pdf(u: f64) -> f64 {
    (-0.5 * u * u).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Expected improvement below `best` of a prediction with `mean` and standard deviation
/// `std` (for minimisation).
pub fn expected_improvement(mean: f64, std: f64, best: f64) -> f64 {
    if !(std > 0.0) {
        return (best - mean).max(0.0);
    }
    let u = (best - mean) / std;
    ((best - mean) * normal_cdf(u) + std * normal_pdf(u)).max(0.0)
}

impl GaussianProcess {
    /// Fits the process to `outputs` at `inputs` (points of the unit cube) with the
    /// hyperparameters of maximum likelihood, searched from `start`.
    pub fn fit(inputs: &[Vec<f64>], outputs: &[f64], start: &Hyperparameters) -> Result<GaussianProcess> {
        let n = inputs.len();
        let dim = start.length_scales.len();
        if n == 0 || outputs.len() != n || inputs.iter().any(|z| z.len() != dim) {
            return Err(Error::invalid(
                "Gaussian process data",
                format!("{n} inputs of dimension {dim} need as many outputs, got {}", outputs.len()),
            ));
        }
        if outputs.iter().any(|y| !y.is_finite()) {
            return Err(Error::invalid("Gaussian process data", "an output is not finite"));
        }
        let mean = outputs.iter().sum::<f64>() / n as f64;
        let var = outputs.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / n as f64;
        let scale = if var > 0.0 { var.sqrt() } else { 1.0 };
        let y = DVector::from_iterator(n, outputs.iter().map(|v| (v - mean) / scale));
        let hyper = maximise_likelihood(inputs, &y, start);
        let (cholesky, signal, _) = factor(inputs, &y, &hyper)
            .or_else(|| {
                let safe = Hyperparameters { nugget: NUGGET_RANGE.1, ..hyper.clone() };
                factor(inputs, &y, &safe)
            })
            .ok_or_else(|| {
                Error::NonConvergence("Gaussian process: correlation matrix not positive definite".into())
            })?;
        let weights = cholesky.solve(&y);
        let lower = cholesky.l();
        Ok(GaussianProcess { inputs: inputs.to_vec(), hyper, mean, scale, signal, lower, weights })
    }

    /// The fitted hyperparameters.
    pub fn hyperparameters(&self) -> &Hyperparameters {
        &self.hyper
    }

    /// Predictive mean and standard deviation of the latent function at each of `points`.
    pub fn predict(&self, points: &[Vec<f64>]) -> Vec<(f64, f64)> {
        let (n, m) = (self.inputs.len(), points.len());
        let mut cross = DMatrix::<f64>::zeros(n, m);
        for (j, p) in points.iter().enumerate() {
            for (i, z) in self.inputs.iter().enumerate() {
                cross[(i, j)] = correlation(z, p, &self.hyper.length_scales);
            }
        }
        let mean: Vec<f64> = (0..m).map(|j| cross.column(j).dot(&self.weights)).collect();
        let v = self.lower.solve_lower_triangular(&cross).unwrap_or_else(|| DMatrix::zeros(n, m));
        (0..m)
            .map(|j| {
                let var = (self.signal * (1.0 - v.column(j).norm_squared())).max(0.0);
                (self.mean + self.scale * mean[j], self.scale * var.sqrt())
            })
            .collect()
    }
}

/// Compass search of the concentrated log-likelihood over `ln ℓ` and `ln g` from `start`.
fn maximise_likelihood(inputs: &[Vec<f64>], y: &DVector<f64>, start: &Hyperparameters) -> Hyperparameters {
    let dim = start.length_scales.len();
    let clamp = |theta: &mut [f64]| {
        for t in theta[..dim].iter_mut() {
            *t = t.clamp(LENGTH_SCALE_RANGE.0.ln(), LENGTH_SCALE_RANGE.1.ln());
        }
        theta[dim] = theta[dim].clamp(NUGGET_RANGE.0.ln(), NUGGET_RANGE.1.ln());
    };
    let of = |theta: &[f64]| Hyperparameters {
        length_scales: theta[..dim].iter().map(|t| t.exp()).collect(),
        nugget: theta[dim].exp(),
    };
    let value = |theta: &[f64]| factor(inputs, y, &of(theta)).map_or(f64::NEG_INFINITY, |f| f.2);
    let mut theta: Vec<f64> = start.length_scales.iter().map(|l| l.ln()).chain([start.nugget.ln()]).collect();
    clamp(&mut theta);
    let mut best = value(&theta);
    let mut step = 1.0;
    while step >= SEARCH_STEP_END {
        let mut improved = false;
        for k in 0..=dim {
            for sign in [1.0, -1.0] {
                let mut trial = theta.clone();
                trial[k] += sign * step;
                clamp(&mut trial);
                let v = value(&trial);
                if v > best + 1e-9 {
                    (best, theta, improved) = (v, trial, true);
                    break;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    of(&theta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_process_interpolates_its_data_and_is_uncertain_away_from_it() {
        let inputs: Vec<Vec<f64>> = (0..8).map(|i| vec![i as f64 / 7.0]).collect();
        let outputs: Vec<f64> = inputs.iter().map(|z| (6.0 * z[0]).sin()).collect();
        let gp = GaussianProcess::fit(&inputs, &outputs, &Hyperparameters::initial(1)).unwrap();
        for (p, y) in gp.predict(&inputs).iter().zip(&outputs) {
            assert!((p.0 - y).abs() < 1e-3 && p.1 < 1e-2, "{p:?} vs {y}");
        }
        // Between the data: close to the function, with some uncertainty.
        let mid = gp.predict(&[vec![0.5 / 7.0]])[0];
        assert!((mid.0 - (6.0 * 0.5 / 7.0f64).sin()).abs() < 0.05 && mid.1 > 1e-4, "{mid:?}");
        let far = gp.predict(&[vec![3.0]])[0];
        assert!(far.1 > 10.0 * mid.1, "{far:?} vs {mid:?}");
    }

    #[test]
    fn the_likelihood_prefers_long_length_scales_for_irrelevant_inputs() {
        // y depends on the first input only.
        let mut rng = crate::math::rng::Rng::seed_from_u64(3);
        let inputs: Vec<Vec<f64>> = (0..30).map(|_| vec![rng.uniform(), rng.uniform()]).collect();
        let outputs: Vec<f64> = inputs.iter().map(|z| (4.0 * z[0]).cos()).collect();
        let gp = GaussianProcess::fit(&inputs, &outputs, &Hyperparameters::initial(2)).unwrap();
        let l = &gp.hyperparameters().length_scales;
        assert!(l[1] > 3.0 * l[0], "{l:?}");
    }

    #[test]
    fn expected_improvement_matches_its_closed_form() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-9);
        assert!((normal_cdf(1.959_964) - 0.975).abs() < 2e-7);
        assert!((normal_cdf(-1.0) - 0.158_655_254).abs() < 2e-7);
        // At the best value EI = σ φ(0).
        assert!((expected_improvement(1.0, 2.0, 1.0) - 2.0 * 0.398_942_280_4).abs() < 1e-9);
        // Far below the best: the improvement itself; far above: nothing.
        assert!((expected_improvement(-9.0, 0.1, 1.0) - 10.0).abs() < 1e-6);
        assert!(expected_improvement(9.0, 0.1, 1.0) < 1e-12);
        assert_eq!(expected_improvement(0.5, 0.0, 1.0), 0.5);
        let bad = GaussianProcess::fit(&[vec![0.1]], &[f64::NAN], &Hyperparameters::initial(1));
        assert!(bad.unwrap_err().to_string().contains("not finite"));
    }
}
