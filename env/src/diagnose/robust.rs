//! Robust residuals: outlier shots found and trimmed, so that a few frames with a run of
//! points off by millimetres (a reflection, an edge-detector jump) neither steer the fit nor
//! inflate the χ² that judges it.
//!
//! The rule, applied to the residual of the model being judged: a shot is an *outlier shot*
//! when (1) its mean square residual is over [`OUTLIER_CHI2`] times the noise floor and over
//! [`OUTLIER_OVER_MEDIAN`] times the median shot's, (2) most of it ([`RUN_SHARE`] of its sum of
//! squares or more) sits in one run of consecutive points beyond 3 σ of one sign, covering at
//! most [`RUN_COVER`] of the shot's points, and (3) the run starts or ends with a jump between
//! neighbours beyond 3 σ √2 — a step no smooth model residual makes. At most [`MAX_SHARE`] of
//! the shots (the worst first) are outliers: more than that is structure, not outliers. The
//! points of outlier shots are left out of the fit, the selection and the verdicts, and the
//! report names the shots.

use super::dataset::Dataset;

/// A shot's mean square residual must exceed this many noise floors to be an outlier.
pub const OUTLIER_CHI2: f64 = 4.0;
/// … and this many times the median shot's.
pub const OUTLIER_OVER_MEDIAN: f64 = 3.0;
/// Share of the shot's sum of squares its worst run must hold.
pub const RUN_SHARE: f64 = 0.5;
/// Most of a shot's points the run may cover.
pub const RUN_COVER: f64 = 0.4;
/// Most of the shots that may be outliers.
pub const MAX_SHARE: f64 = 0.1;

/// The worst run of a shot's residual: consecutive points beyond `3σ` of one sign; its sum of
/// squares, length and whether it starts or ends with a jump beyond `3σ√2`.
fn worst_run(r: &[f64], sigma: f64) -> (f64, usize, bool) {
    let big = |v: f64| v.abs() > 3.0 * sigma;
    let jump = |i: usize, j: usize| (r[i] - r[j]).abs() > 3.0 * sigma * std::f64::consts::SQRT_2;
    let (mut best, mut start) = ((0.0, 0, false), 0);
    while start < r.len() {
        if !big(r[start]) {
            start += 1;
            continue;
        }
        let mut end = start + 1;
        while end < r.len() && big(r[end]) && r[end].signum() == r[start].signum() {
            end += 1;
        }
        let sum: f64 = r[start..end].iter().map(|v| v * v).sum();
        let stepped = (start > 0 && jump(start, start - 1)) || (end < r.len() && jump(end - 1, end));
        if sum > best.0 {
            best = (sum, end - start, stepped);
        }
        start = end;
    }
    best
}

/// The outlier shots of `data` under residual `r` with noise variance `variance` (m²), among
/// the shots `candidate` admits (all if `None`), worst first.
pub fn outlier_shots(data: &Dataset, r: &[f64], variance: f64, candidate: Option<&[bool]>) -> Vec<usize> {
    if !(variance > 0.0) {
        return Vec::new();
    }
    let sigma = variance.sqrt();
    let shots: Vec<usize> = (0..data.shots())
        .filter(|&s| !data.points[s].is_empty() && candidate.is_none_or(|c| c[data.points[s].start]))
        .collect();
    let mse = |s: usize| {
        let p = data.points[s].clone();
        r[p.clone()].iter().map(|v| v * v).sum::<f64>() / p.len() as f64
    };
    let mut all: Vec<f64> = shots.iter().map(|&s| mse(s)).collect();
    if all.is_empty() {
        return Vec::new();
    }
    all.sort_by(f64::total_cmp);
    let median = all[all.len() / 2];
    let limit = (OUTLIER_CHI2 * variance).max(OUTLIER_OVER_MEDIAN * median);
    let mut found: Vec<(f64, usize)> = shots
        .iter()
        .filter(|&&s| mse(s) > limit)
        .filter(|&&s| {
            let v = &r[data.points[s].clone()];
            let (sum, len, stepped) = worst_run(v, sigma);
            let total: f64 = v.iter().map(|x| x * x).sum();
            stepped && sum >= RUN_SHARE * total && len as f64 <= RUN_COVER * v.len() as f64
        })
        .map(|&s| (mse(s), s))
        .collect();
    found.sort_by(|a, b| b.0.total_cmp(&a.0));
    found.truncate((MAX_SHARE * shots.len() as f64).floor() as usize);
    found.into_iter().map(|(_, s)| s).collect()
}

/// `base` (all points if `None`) without the points of `shots`.
pub fn without_shots(data: &Dataset, base: Option<&[bool]>, shots: &[usize]) -> Vec<bool> {
    let mut mask: Vec<bool> = base.map_or_else(|| vec![true; data.len()], <[bool]>::to_vec);
    for &s in shots {
        for i in data.points[s].clone() {
            mask[i] = false;
        }
    }
    mask
}

/// The label of shot `s` for reports: `session#shot-in-session` (1-based).
pub fn shot_label(data: &Dataset, s: usize) -> String {
    let session = data.session[s];
    let number = s - data.sessions[session].start + 1;
    format!("{}#{number}", data.session_names[session])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnose::predict::Predictor;
    use crate::diagnose::synth::{synthesize, SynthOptions};
    use crate::effects::EffectStack;
    use crate::robot::Robot;

    /// The train data of `options` on null data and its residual under the base model.
    fn data(options: &SynthOptions) -> (Dataset, Vec<f64>) {
        let robot = Robot::default_robot();
        let (train, _) = synthesize(&robot, &EffectStack::default(), options).unwrap();
        let d = Dataset::new(&train, robot.actuator_count()).unwrap();
        let mut model = Vec::new();
        Predictor::new(&robot).unwrap().predict(&d, &EffectStack::default(), &mut model).unwrap();
        let r = d.y.iter().zip(&model).map(|(a, b)| a - b).collect();
        (d, r)
    }

    /// On null data the residual of the base model is the noise: the shots with an outlier run
    /// are found, and only they, over seeds and with correlated noise.
    #[test]
    fn outlier_runs_are_found_and_nothing_else() {
        for seed in 1..=6 {
            let options = SynthOptions { shots: 30, ..SynthOptions::realistic(3e-4, seed) };
            let (d, r) = data(&options);
            let (clean, rc) = data(&SynthOptions { outlier_shots: 0, ..options.clone() });
            let truth: Vec<usize> =
                (0..d.shots()).filter(|&s| d.points[s].clone().any(|i| d.y[i] != clean.y[i])).collect();
            assert_eq!(truth.len(), 2, "seed {seed}");
            let mut found = outlier_shots(&d, &r, 9e-8, None);
            found.sort();
            assert_eq!(found, truth, "seed {seed}");
            assert_eq!(outlier_shots(&clean, &rc, 9e-8, None), Vec::<usize>::new(), "seed {seed}");
        }
    }
}
