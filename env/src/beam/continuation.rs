//! Continuation along a parameter path: the tangent of a solved shape — how its contact
//! positions move per unit of a parameter — and the solve that starts from the contacts the
//! tangent predicts.
//!
//! Along a path `p(t)` of problems (a voltage ramp) the contact structure of the solution
//! stays the same between events, and its positions move smoothly. A warm solve from the
//! last solution's contacts needs a few Newton placements to move them; from the contacts
//! moved by the tangent (a predictor, `s(t + h) ≈ s(t) + h ṡ(t)`) it needs one or two (a
//! corrector), and the difference between prediction and correction measures the step's
//! local error. The rates come from the same implicit differentiation as the sensitivities
//! ([`super::sensitivity`]): `J ṡ = −∂r/∂p` with the placement Jacobian `J`.

use super::features::{structure_of_into, Feature, Structure};
use super::newton::Which;
use super::problem::ShapeProblem;
use super::sensitivity::{load_change_into, position_rates, Perturbation};
use super::shape::Shape;
use super::solver::ShapeSolver;
use crate::error::{Error, Result};

/// The tangent of a solved shape along a perturbation: its contact structure and the rate
/// of every contact position (m per unit of the parameter).
#[derive(Clone, Debug, Default)]
pub struct Tangent {
    /// The contact structure of the shape.
    structure: Structure,
    /// Per feature, the rates of its start and end (equal for a point; 0 where a position
    /// is not free: a tip, a zone edge at a beam end or held at a jump).
    rates: Vec<(f64, f64)>,
    /// Reused buffers: the load change, the response with contacts held, the rates in
    /// unknown order.
    load: Vec<f64>,
    held: Vec<f64>,
    unknown_rates: Vec<f64>,
}

impl Tangent {
    /// The contact structure the tangent belongs to.
    pub fn structure(&self) -> &Structure {
        &self.structure
    }

    /// The fastest contact motion (m per unit of the parameter).
    pub fn fastest(&self) -> f64 {
        self.rates.iter().fold(0.0f64, |m, &(a, b)| m.max(a.abs()).max(b.abs()))
    }

    /// The structure predicted a parameter step `h` on, into `out`: every position moved by
    /// `h` times its rate and kept on the beam `[0, length]`, in order.
    pub fn predict(&self, h: f64, length: f64, out: &mut Structure) {
        out.features.clear();
        for (f, &(ra, rb)) in self.structure.features.iter().zip(&self.rates) {
            out.features.push(match *f {
                Feature::Point { s, side } => Feature::Point { s: (s + h * ra).clamp(0.0, length), side },
                Feature::Zone { start, end } => {
                    let a = (start + h * ra).clamp(0.0, length);
                    let b = (end + h * rb).clamp(0.0, length);
                    if b > a {
                        Feature::Zone { start: a, end: b }
                    } else {
                        // Predicted to vanish: a point at its middle, as a search would make it.
                        Feature::Point { s: 0.5 * (a + b), side: super::mesh::Side::Ground }
                    }
                }
            });
        }
    }

    /// The largest distance (m) between the positions of `predicted` and `solved` when they
    /// have the same features in the same order; `None` when the structure changed.
    pub fn discrepancy(predicted: &Structure, solved: &Structure) -> Option<f64> {
        if predicted.features.len() != solved.features.len() {
            return None;
        }
        let mut worst = 0.0f64;
        for (p, q) in predicted.features.iter().zip(&solved.features) {
            match (p, q) {
                (Feature::Point { side: a, .. }, Feature::Point { side: b, .. }) if a == b => {}
                (Feature::Zone { .. }, Feature::Zone { .. }) => {}
                _ => return None,
            }
            worst = worst.max((p.start() - q.start()).abs()).max((p.end() - q.end()).abs());
        }
        Some(worst)
    }
}

impl ShapeSolver {
    /// The tangent of `shape` along `p` into `out`. `shape` must come from this solver's last
    /// solve (its factorisation is reused): a few forward substitutions and one small dense
    /// solve. A shape from the last-resort solve, or a singular placement Jacobian, gives a
    /// tangent with every rate 0 (a plain warm start).
    pub fn tangent_into(&mut self, shape: &Shape, p: &Perturbation, out: &mut Tangent) -> Result<()> {
        if shape.solve_id != self.last_solve_id() || !shape.is_solved() {
            return Err(Error::invalid(
                "tangent request",
                "the shape is not this solver's latest solution; solve it again first",
            ));
        }
        structure_of_into(shape.nodes(), &mut out.structure);
        out.rates.clear();
        out.rates.resize(out.structure.features.len(), (0.0, 0.0));
        let (system, newton) = self.system_and_newton();
        if newton.unknowns.is_empty() || shape.stats().approximate {
            return Ok(());
        }
        load_change_into(shape, system, p, &mut out.load);
        out.held.clear();
        out.held.extend(out.load.iter().enumerate().map(|(i, v)| if system.is_fixed(i) { 0.0 } else { *v }));
        system.solve_again(&mut out.held);
        if !position_rates(newton, system, shape, p, &out.load, &out.held, &mut out.unknown_rates) {
            return Ok(());
        }
        let nodes = shape.nodes();
        for (u, &rate) in newton.unknowns.iter().zip(&out.unknown_rates) {
            let s = nodes[u.node].s;
            // The feature at the unknown's node (by position: the solve's own feature indices
            // may belong to a structure normalised since).
            let Some(k) = out.structure.features.iter().position(|f| f.start() <= s && s <= f.end()) else {
                continue;
            };
            let r = &mut out.rates[k];
            match u.which {
                Which::Point => *r = (rate, rate),
                Which::Start => r.0 = rate,
                Which::End => r.1 = rate,
            }
        }
        Ok(())
    }

    /// Solves `problem` warm from `structure` (a predicted contact structure, e.g.
    /// [`Tangent::predict`]) into `out`: true on success; false, leaving `out` alone, when the
    /// warm search does not settle within a few structural changes (the caller goes on
    /// another way). `start` is the solved shape the prediction came from (its length must
    /// match the problem's).
    pub fn solve_from_structure(
        &mut self,
        problem: &ShapeProblem,
        start: &Shape,
        structure: &Structure,
        out: &mut Shape,
    ) -> Result<bool> {
        self.warm_from(problem, start, |s| s.clone_from(structure), out)
    }
}
