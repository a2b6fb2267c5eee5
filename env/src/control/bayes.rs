//! Bayesian optimisation (efficient global optimisation) of a black-box function over a box,
//! as the design paper searches its controllers' voltages.
//!
//! A Latin-hypercube design of `initial` points, then one evaluation per iteration at the
//! maximiser of the expected improvement of a Gaussian-process surrogate ([`super::gp`])
//! refitted by maximum likelihood at every iteration. Global and local steps alternate (as in
//! TREGO): a global step maximises the expected improvement over random candidates from the
//! whole box, a local one over candidates from a trust region around the best point, whose
//! half-width doubles after a local improvement and halves after a local step without one.
//! Either maximum is polished by a compass search. Only the box's free variables (those with
//! a non-zero range) are searched.
//!
//! Why not the `egobox-ego` crate: it builds here without system BLAS, but a release build of
//! it took 6 min 34 s of CPU (22 min wall on the shared 2 cores) against 33 s for `nalgebra`
//! alone, and brings ~90 crates, among them three more versions of `nalgebra`, into a core
//! that has 62; this module is a few hundred lines on `nalgebra`.

use super::bounds::Bounds;
use super::gp::{expected_improvement, GaussianProcess, Hyperparameters};
use crate::error::{Error, Result};
use crate::math::rng::Rng;

/// Settings of [`minimize`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BayesOptions {
    /// Function evaluations in all (the budget).
    pub evaluations: usize,
    /// Evaluations of the initial Latin-hypercube design.
    pub initial: usize,
    /// Random candidates per iteration for maximising the expected improvement.
    pub candidates: usize,
    /// Seed of the design and the candidates.
    pub seed: u64,
}

impl Default for BayesOptions {
    /// 100 evaluations (10 of them the initial design), 2000 candidates per iteration, seed 0:
    /// the usual budget of BO in five dimensions (scikit-optimize's `gp_minimize` defaults
    /// to 100 calls with 10 initial points).
    fn default() -> Self {
        BayesOptions { evaluations: 100, initial: 10, candidates: 2000, seed: 0 }
    }
}

impl BayesOptions {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        if self.initial < 2 || self.evaluations < self.initial {
            return Err(Error::invalid(
                "Bayesian optimisation budget",
                format!(
                    "needs at least 2 initial evaluations and no fewer in all, got {} of {}",
                    self.initial, self.evaluations
                ),
            ));
        }
        if self.evaluations > 2000 || self.candidates == 0 || self.candidates > 1_000_000 {
            return Err(Error::invalid(
                "Bayesian optimisation options",
                format!(
                    "evaluations {} must be ≤ 2000 and candidates {} in 1..=1000000",
                    self.evaluations, self.candidates
                ),
            ));
        }
        Ok(())
    }
}

/// The result of [`minimize`].
#[derive(Clone, Debug, PartialEq)]
pub struct BayesOutcome {
    /// The best point evaluated.
    pub best: Vec<f64>,
    /// Its value.
    pub value: f64,
    /// The values in the order evaluated.
    pub values: Vec<f64>,
}

/// The trust region around the best point (half-width in unit-cube units).
struct TrustRegion {
    radius: f64,
}

impl TrustRegion {
    /// After a local step: twice as wide after an improvement, half as wide after none.
    fn update(&mut self, improved: bool) {
        self.radius = if improved { (2.0 * self.radius).min(0.5) } else { (0.5 * self.radius).max(1e-6) };
    }
}

/// A local step's surrogate is fitted to this many points per dimension nearest the best
/// one (as TuRBO fits its trust region's own model).
const LOCAL_POINTS_PER_DIM: usize = 6;

/// Moves of the compass polish of the expected improvement at most.
const POLISH_MOVES: usize = 60;

/// The search's state: free variables, the points so far (unit cube of the free variables).
struct Search<'a> {
    bounds: &'a Bounds,
    free: Vec<usize>,
    inputs: Vec<Vec<f64>>,
    values: Vec<f64>,
    full: Vec<f64>,
    volts: Vec<f64>,
}

impl Search<'_> {
    /// The point in the problem's units of `z` (free variables in the unit cube).
    fn point(&mut self, z: &[f64]) -> &[f64] {
        self.full.iter_mut().for_each(|f| *f = 0.5);
        for (&k, &zk) in self.free.iter().zip(z) {
            self.full[k] = zk;
        }
        self.bounds.from_unit(&self.full, &mut self.volts);
        &self.volts
    }

    /// Indices of the `count` evaluated points nearest the best one (itself included).
    fn nearest_to_best(&self, count: usize) -> Vec<usize> {
        let centre = &self.inputs[self.best()];
        let distance = |i: usize| self.inputs[i].iter().zip(centre).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        let mut order: Vec<usize> = (0..self.inputs.len()).collect();
        order.sort_by(|&a, &b| distance(a).total_cmp(&distance(b)));
        order.truncate(count.max(2));
        order
    }

    fn best(&self) -> usize {
        (0..self.values.len()).min_by(|&a, &b| self.values[a].total_cmp(&self.values[b])).unwrap_or(0)
    }
}

/// Minimises `f` over `bounds` within `options.evaluations` evaluations.
pub fn minimize(
    mut f: impl FnMut(&[f64]) -> Result<f64>,
    bounds: &Bounds,
    options: &BayesOptions,
) -> Result<BayesOutcome> {
    options.validate()?;
    let free: Vec<usize> = (0..bounds.dim()).filter(|&k| bounds.width(k) > 0.0).collect();
    let n = bounds.dim();
    let mut search =
        Search { bounds, free, inputs: Vec::new(), values: Vec::new(), full: vec![0.5; n], volts: vec![0.0; n] };
    let mut rng = Rng::seed_from_u64(options.seed);
    let mut evaluate = |search: &mut Search, z: Vec<f64>| -> Result<()> {
        let value = f(search.point(&z))?;
        if !value.is_finite() {
            return Err(Error::NonConvergence(format!("the objective is {value} at {:?}", search.volts)));
        }
        search.inputs.push(z);
        search.values.push(value);
        Ok(())
    };
    let d = search.free.len();
    if d == 0 {
        evaluate(&mut search, Vec::new())?;
    } else {
        for z in latin_hypercube(options.initial, d, &mut rng) {
            evaluate(&mut search, z)?;
        }
        let mut hyper = Hyperparameters::initial(d);
        let mut region = TrustRegion { radius: 0.1 };
        let mut local = false;
        while search.values.len() < options.evaluations {
            let gp = if local {
                let near = search.nearest_to_best(LOCAL_POINTS_PER_DIM * d);
                let inputs: Vec<Vec<f64>> = near.iter().map(|&i| search.inputs[i].clone()).collect();
                let values: Vec<f64> = near.iter().map(|&i| search.values[i]).collect();
                GaussianProcess::fit(&inputs, &values, &hyper)?
            } else {
                let gp = GaussianProcess::fit(&search.inputs, &search.values, &hyper)?;
                hyper = gp.hyperparameters().clone();
                gp
            };
            let before = search.values[search.best()];
            let z = next_point(&gp, &search, local.then_some(&region), options.candidates, &mut rng);
            evaluate(&mut search, z)?;
            let after = *search.values.last().expect("just pushed");
            if local {
                region.update(after < before - 1e-6 * before.abs().max(1e-12));
            }
            local = !local;
        }
    }
    let best = search.best();
    let z = search.inputs[best].clone();
    Ok(BayesOutcome { best: search.point(&z).to_vec(), value: search.values[best], values: search.values })
}

/// `count` points of a Latin hypercube in `[0, 1]^dim`.
fn latin_hypercube(count: usize, dim: usize, rng: &mut Rng) -> Vec<Vec<f64>> {
    let mut points = vec![vec![0.0; dim]; count];
    for k in 0..dim {
        let mut strata: Vec<usize> = (0..count).collect();
        for i in (1..count).rev() {
            strata.swap(i, rng.below(i as u64 + 1) as usize);
        }
        for (p, &s) in points.iter_mut().zip(&strata) {
            p[k] = (s as f64 + rng.uniform()) / count as f64;
        }
    }
    points
}

/// The maximiser of the expected improvement over random candidates — from the whole cube
/// on a global step, from the trust region on a local one — polished by a compass search
/// (within the same region), and never a point already evaluated.
fn next_point(
    gp: &GaussianProcess,
    search: &Search,
    region: Option<&TrustRegion>,
    count: usize,
    rng: &mut Rng,
) -> Vec<f64> {
    let d = search.free.len();
    let centre = &search.inputs[search.best()];
    let best = search.values[search.best()];
    let (lo, hi): (Vec<f64>, Vec<f64>) = match region {
        Some(r) => (
            centre.iter().map(|c| (c - r.radius).max(0.0)).collect(),
            centre.iter().map(|c| (c + r.radius).min(1.0)).collect(),
        ),
        None => (vec![0.0; d], vec![1.0; d]),
    };
    let mut candidates: Vec<Vec<f64>> =
        (0..count).map(|_| (0..d).map(|k| lo[k] + (hi[k] - lo[k]) * rng.uniform()).collect()).collect();
    let score = |points: &[Vec<f64>]| -> Vec<f64> {
        gp.predict(points).iter().map(|&(m, s)| expected_improvement(m, s, best)).collect()
    };
    let scores = score(&candidates);
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
    let top = order[0];
    let mut z = std::mem::take(&mut candidates[top]);
    let mut value = scores[top];
    // Compass polish of the expected improvement from a quarter of the region's width down.
    let width = (0..d).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max);
    let mut step = 0.25 * width;
    let mut moves = 0;
    while step > 1e-3 * width && moves < POLISH_MOVES {
        let trials: Vec<Vec<f64>> = (0..2 * d)
            .map(|j| {
                let mut t = z.clone();
                let k = j / 2;
                t[k] = (t[k] + if j % 2 == 0 { step } else { -step }).clamp(lo[k], hi[k]);
                t
            })
            .collect();
        let s = score(&trials);
        moves += 1;
        match (0..trials.len()).max_by(|&a, &b| s[a].total_cmp(&s[b])) {
            Some(j) if s[j] > value => (z, value) = (trials[j].clone(), s[j]),
            _ => step *= 0.5,
        }
    }
    let seen = |p: &[f64]| search.inputs.iter().any(|q| q.iter().zip(p).all(|(a, b)| (a - b).abs() < 1e-12));
    if seen(&z) {
        // A repeat teaches the surrogate nothing: take the best unseen candidate instead.
        if let Some(&i) = order.iter().skip(1).find(|&&i| !seen(&candidates[i])) {
            return candidates[i].clone();
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_a_smooth_function_within_its_budget() {
        // The Branin function on [−5, 10] × [0, 15]: global minimum 0.397887 at three points.
        let branin = |v: &[f64]| -> Result<f64> {
            let (x, y) = (v[0], v[1]);
            let pi = std::f64::consts::PI;
            let a = y - 5.1 / (4.0 * pi * pi) * x * x + 5.0 / pi * x - 6.0;
            Ok(a * a + 10.0 * (1.0 - 1.0 / (8.0 * pi)) * x.cos() + 10.0)
        };
        let bounds = Bounds::from_ranges(&[-5.0, 0.0], &[10.0, 15.0]).unwrap();
        let options = BayesOptions { evaluations: 40, initial: 8, candidates: 500, seed: 2 };
        let out = minimize(branin, &bounds, &options).unwrap();
        assert_eq!(out.values.len(), 40);
        assert!(out.value < 0.397_887 + 0.02, "{out:?}");
        // Random search with the same budget does far worse on average.
        let mut rng = Rng::seed_from_u64(2);
        let random_best = (0..40)
            .map(|_| branin(&[rng.range(-5.0, 10.0), rng.range(0.0, 15.0)]).unwrap())
            .fold(f64::INFINITY, f64::min);
        assert!(out.value < random_best, "{} vs random {random_best}", out.value);
    }

    #[test]
    fn fixed_variables_are_not_searched_and_bad_budgets_are_named() {
        let bounds = Bounds::from_ranges(&[-1.0, 2.0], &[1.0, 2.0]).unwrap();
        let options = BayesOptions { evaluations: 12, initial: 4, candidates: 200, seed: 0 };
        let out = minimize(|v| Ok((v[0] - 0.3).powi(2) + v[1]), &bounds, &options).unwrap();
        assert_eq!(out.best[1], 2.0);
        assert!((out.best[0] - 0.3).abs() < 0.05, "{out:?}");
        let bad = BayesOptions { initial: 20, ..options };
        assert!(minimize(|_| Ok(0.0), &bounds, &bad).unwrap_err().to_string().contains("initial"));
        let nan = minimize(|_| Ok(f64::NAN), &bounds, &options).unwrap_err().to_string();
        assert!(nan.contains("NaN"), "{nan}");
    }
}
