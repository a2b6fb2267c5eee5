//! What the crawl simulator reports: per sub-step, per phase, per cycle, and its costs.

use super::fidelity::Fidelity;
use super::roof::Clearance;
use crate::robot::FrictionZone;

/// What happened in one sub-step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepRecord {
    /// Phase index within the cycle.
    pub phase: usize,
    /// Sub-step index within the phase (1-based: 1 … substeps); a bisected sub-step's
    /// records share it.
    pub substep: usize,
    /// Fraction of the phase's voltage ramp reached (1 at the phase's end).
    pub fraction: f64,
    /// Voltages at the end of the sub-step.
    pub voltages: Vec<f64>,
    /// World x of the back end (m).
    pub back_x: f64,
    /// World x of the front end (m).
    pub front_x: f64,
    /// Rigid shift of this sub-step (m).
    pub shift: f64,
    /// Friction zone of the contact that stuck.
    pub anchored: FrictionZone,
    /// True if the anchor was a near-tie.
    pub ambiguous: bool,
    /// Clearance under the roof, if there is one.
    pub clearance: Option<Clearance>,
    /// The largest slope magnitude of the new shape (rad; of the model that produced it).
    pub max_slope: f64,
    /// The model that produced the new shape: small-slope or exact.
    pub fidelity: Fidelity,
}

/// The outcome of one phase.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PhaseReport {
    /// Displacement of the back end (m).
    pub back: f64,
    /// Displacement of the front end (m).
    pub front: f64,
    /// Which zones anchored, in order of occurrence (consecutive repeats merged).
    pub anchors: Vec<FrictionZone>,
    /// True if any sub-step's anchor was ambiguous.
    pub ambiguous: bool,
    /// Sum over the sub-steps of how much the shift would change had their near-ties gone
    /// the other way (m): an uncertainty of the displacement.
    pub ambiguity: f64,
    /// The worst (largest) `Δy_max` over the phase's sub-steps (m), if under a roof.
    pub worst_delta: Option<f64>,
    /// True if any sub-step collided with the safety line.
    pub collided: bool,
    /// The largest slope magnitude of the phase's shapes (rad).
    pub max_slope: f64,
    /// The model that produced the phase's steepest shape.
    pub fidelity: Fidelity,
}

impl PhaseReport {
    /// Takes in a sub-step's slope and fidelity: the steepest shape's are kept.
    pub(crate) fn note_slope(&mut self, slope: f64, fidelity: Fidelity) {
        if slope > self.max_slope || (slope == self.max_slope && fidelity == Fidelity::Exact) {
            self.max_slope = slope;
            self.fidelity = fidelity;
        }
    }
}

/// The outcome of one gait cycle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CycleReport {
    /// Displacement of the back end over the cycle (m): the displacement per cycle.
    pub displacement: f64,
    /// Displacement of the front end (m).
    pub front_displacement: f64,
    /// Per-phase reports.
    pub phases: Vec<PhaseReport>,
    /// True if any anchor was ambiguous.
    pub ambiguous: bool,
    /// Sum of the phases' [`PhaseReport::ambiguity`] (m).
    pub ambiguity: f64,
    /// The worst `Δy_max` of the cycle (m), if under a roof: the smallest clearance is its
    /// negative.
    pub worst_delta: Option<f64>,
    /// True if the robot crossed the safety line anywhere in the cycle.
    pub collided: bool,
    /// The largest roof loss of the cycle (m), if under a roof.
    pub worst_loss: Option<f64>,
    /// The largest slope magnitude of the cycle's shapes (rad).
    pub max_slope: f64,
    /// The model that produced the cycle's steepest shape.
    pub fidelity: Fidelity,
}

/// What the simulator has cost since it was made (not part of its state: a restored
/// simulator keeps counting).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CrawlCounters {
    /// Shapes solved (warm, cold or taken from the cycle memory).
    pub solves: u64,
    /// Factorisations of the banded system, over every solve.
    pub factorizations: u64,
    /// Samples reported (moves committed).
    pub samples: u64,
    /// Exact (elastica) shapes solved, hand-over counterparts included.
    pub exact_solves: u64,
    /// Exact solves that found no equilibrium, so that the crawl kept the small-slope shape
    /// (see [`crate::sim::Fidelity`]; the shape reports fidelity `small_slope`).
    pub exact_fallbacks: u64,
}
