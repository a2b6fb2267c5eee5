//! The noise floor: how well the camera repeats itself, before any model is judged.
//!
//! From immediate repeats (consecutive shots of a session at identical voltages) the profile
//! difference is pure noise: each point of the second shot against the first shot's profile
//! interpolated at its x, `d = y_b − (t y_a,j + (1 − t) y_a,j+1)`, has variance
//! `σ² (1 + t² + (1 − t)²)`, which gives an unbiased σ². Without repeats the floor is
//! estimated from the profiles' roughness — the scatter of each point about a local quadratic
//! through its neighbours — which is an upper bound (it includes unresolved shape detail), and
//! the report says so. The spatial correlation length of the noise (from the repeat
//! differences) sets the effective number of independent points used by the selection rule.

use super::dataset::Dataset;

/// How the noise floor was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseSource {
    /// Immediate repeats.
    Repeats,
    /// Profile roughness (no repeats in the data): an upper bound.
    Roughness,
    /// The σ column of the file.
    Stated,
}

/// The noise floor.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct NoiseFloor {
    /// Noise variance (m²).
    pub variance: f64,
    /// How it was found.
    pub source: NoiseSource,
    /// Number of point differences or residuals it rests on.
    pub samples: usize,
    /// Spatial correlation length of the noise along x (m); 0 for white noise.
    pub correlation_length: f64,
}

/// Pairs of consecutive shots with identical voltages (the first, the second).
pub fn repeat_pairs(data: &Dataset) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for range in &data.sessions {
        for i in range.start + 1..range.end {
            if data.volts[i] == data.volts[i - 1] {
                out.push((i - 1, i));
            }
        }
    }
    out
}

/// Interpolates shot `a`'s profile at `x`: `(value, weight t of the left point)`.
fn interpolate(data: &Dataset, a: usize, x: f64) -> Option<(f64, f64)> {
    let r = data.points[a].clone();
    let xs = &data.x[r.clone()];
    let j = xs.partition_point(|&v| v <= x);
    if j == 0 || j >= xs.len() {
        return None;
    }
    let (x0, x1) = (xs[j - 1], xs[j]);
    if x1 <= x0 {
        return None;
    }
    let t = (x1 - x) / (x1 - x0);
    Some((t * data.y[r.start + j - 1] + (1.0 - t) * data.y[r.start + j], t))
}

/// Lag-1 autocorrelation of a sequence (0 for fewer than 3 values).
fn lag1(values: &[f64]) -> f64 {
    if values.len() < 3 {
        return 0.0;
    }
    let m = values.iter().sum::<f64>() / values.len() as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for w in values.windows(2) {
        num += (w[0] - m) * (w[1] - m);
    }
    for v in values {
        den += (v - m) * (v - m);
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// The noise floor of `data`.
pub fn noise_floor(data: &Dataset) -> NoiseFloor {
    noise_floor_pooled(&[data])
}

/// The noise floor of one camera seen in several files (train and held-out): the repeats of
/// all of them are pooled — they measure the camera, not the model, so the held-out file
/// stays untouched by any fit. Stated σ and roughness fall back to the first file.
pub fn noise_floor_pooled(files: &[&Dataset]) -> NoiseFloor {
    let Some(&first) = files.first() else {
        return NoiseFloor { variance: 0.0, source: NoiseSource::Roughness, samples: 0, correlation_length: 0.0 };
    };
    let stated: Vec<f64> = first.sigma.iter().flatten().map(|s| s * s).collect();
    let (mut sum, mut weight, mut count) = (0.0, 0.0, 0usize);
    let mut correlations = Vec::new();
    let mut spacing = Vec::new();
    for (data, (a, b)) in files.iter().flat_map(|d| repeat_pairs(d).into_iter().map(move |p| (*d, p))) {
        let mut diffs = Vec::new();
        for i in data.points[b].clone() {
            if let Some((v, t)) = interpolate(data, a, data.x[i]) {
                let d = data.y[i] - v;
                sum += d * d;
                weight += 1.0 + t * t + (1.0 - t) * (1.0 - t);
                count += 1;
                diffs.push(d);
            }
        }
        correlations.push(lag1(&diffs));
        let xs = &data.x[data.points[b].clone()];
        if xs.len() > 1 {
            spacing.push((xs[xs.len() - 1] - xs[0]) / (xs.len() - 1) as f64);
        }
    }
    if count >= 20 {
        // A lag-1 correlation ρ of an exponentially correlated noise: ℓ = −Δx / ln ρ.
        let rho = correlations.iter().sum::<f64>() / correlations.len() as f64;
        let dx = spacing.iter().sum::<f64>() / spacing.len().max(1) as f64;
        let length = if rho > 0.2 { -dx / rho.min(0.99).ln() } else { 0.0 };
        return NoiseFloor {
            variance: sum / weight,
            source: NoiseSource::Repeats,
            samples: count,
            correlation_length: length,
        };
    }
    if !stated.is_empty() {
        let v = stated.iter().sum::<f64>() / stated.len() as f64;
        return NoiseFloor { variance: v, source: NoiseSource::Stated, samples: stated.len(), correlation_length: 0.0 };
    }
    roughness(first)
}

/// σ² from the scatter of each point about the least-squares quadratic through its two
/// neighbours on each side (robust: the median of the squared residuals, scaled).
fn roughness(data: &Dataset) -> NoiseFloor {
    let mut r2 = Vec::new();
    for range in &data.points {
        let (xs, ys) = (&data.x[range.clone()], &data.y[range.clone()]);
        for c in 2..xs.len().saturating_sub(2) {
            let w = c - 2..c + 3;
            // Fit y = a + b u + c u² on the 5 points (u = x − x_c), leave-one-out at the centre.
            let h = ((xs[c + 2] - xs[c - 2]) / 4.0).max(1e-12);
            let (mut s, mut rhs) = ([0.0; 9], [0.0; 3]);
            for k in w.clone().filter(|&k| k != c) {
                let u = (xs[k] - xs[c]) / h;
                let basis = [1.0, u, u * u];
                for i in 0..3 {
                    for j in 0..3 {
                        s[3 * i + j] += basis[i] * basis[j];
                    }
                    rhs[i] += basis[i] * ys[k];
                }
            }
            if crate::math::dense::solve_in_place(&mut s, &mut rhs, 3) {
                let d = ys[c] - rhs[0];
                r2.push(d * d);
            }
        }
    }
    if r2.is_empty() {
        return NoiseFloor { variance: 0.0, source: NoiseSource::Roughness, samples: 0, correlation_length: 0.0 };
    }
    let n = r2.len();
    r2.sort_by(f64::total_cmp);
    // For Gaussian noise the median of d² is 0.455 var(d); the leave-one-out prediction of a
    // quadratic through four evenly spaced points adds 0.944 σ² of its own: var(d) ≈ 1.944 σ².
    let variance = r2[n / 2] / 0.455 / 1.944;
    NoiseFloor { variance, source: NoiseSource::Roughness, samples: n, correlation_length: 0.0 }
}
