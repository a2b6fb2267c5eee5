//! Adaptive steps along a phase's ramp ([`super::PhaseSteps::Adaptive`]).
//!
//! Between events (the contact that sticks switching, the contact structure changing) the
//! rigid shift of a move is a smooth function of the ramp fraction, and a long step gives
//! the same shift as its two halves; across an event it does not. So each step is checked
//! against its halves (step doubling, as in embedded error estimates): the midpoint is
//! solved, the step is anchored whole and in halves, and the two shifts compared. Where they
//! agree within the tolerance the halves are committed (a half whose own ends make different
//! contacts stick is bisected on, as with fixed sub-steps); where they do not, the event is
//! bracketed in the step and each half is checked the same way, up to ten halvings.
//! This is bisection on the event's indicator (the difference between the whole step's
//! shift and its halves' is zero away from events), so a phase costs a couple of solves
//! per event, not a fixed count. A switch that reverts inside a step shows as a mismatch of
//! the whole and its halves when the midpoint falls on the other side; the first steps of a
//! phase are quarters of it, sampled at their midpoints, so such an excursion must fall
//! between two eighths of the phase to hide.
//!
//! Under a roof the clearance is checked the same way: a step whose midpoint's `Δy_max` is
//! not the mean of its ends' within [`CLEARANCE_TOLERANCE`] is halved (while it may hold the
//! phase's worst, and at most [`CLEARANCE_DEPTH`] times): where `Δy_max` is
//! smooth along the ramp the worst clearance between samples is then not missed by much
//! (a peak moving under a roof corner is not smooth, and can still fall between samples).

use super::{Anchoring, Crawler, Ramp, MAX_REFINEMENT, SWITCH_TOLERANCE};
use crate::error::Result;
use crate::sim::cycle_memory::{Slot, Stamp};
use crate::sim::fidelity::CrawlShape;
use crate::sim::report::{PhaseReport, StepRecord};
use crate::sim::roof::Clearance;

/// The default tolerance (m) of a step's shift against its halves'.
pub(crate) const DEFAULT_TOLERANCE: f64 = 0.5e-6;
/// Steps a phase starts from, each then checked against its halves.
const FIRST_STEPS: usize = 4;
/// Solves in one phase at most (bounds a step's cost and the cycle memory): a step is
/// committed unchecked beyond.
const MAX_PHASE_SOLVES: usize = 160;
/// Largest accepted difference (m) between the roof clearance `Δy_max` of a step's midpoint
/// and the mean of its ends'.
const CLEARANCE_TOLERANCE: f64 = 2e-6;
/// A step whose `Δy_max` stays this far (m) below the phase's worst so far is not halved for
/// its clearance: it cannot hold the worst.
const CLEARANCE_SLACK: f64 = 20e-6;
/// Halvings at most for the clearance alone (down to 1/128 of a phase): at a kink of
/// `Δy_max` (two peaks trading places) the mismatch only halves with each halving.
const CLEARANCE_DEPTH: u32 = 5;

/// Where a step sits in the refinement of a phase.
#[derive(Clone, Copy, Debug)]
struct Level {
    /// The tolerance of the shift (m).
    tolerance: f64,
    /// Halvings from a first step.
    depth: u32,
}

/// A solved point of the ramp that is not (yet) the current state.
struct Point<'a> {
    shape: &'a mut CrawlShape,
    stamp: Option<Stamp>,
    fraction: f64,
}

impl Crawler {
    /// The phase of `ramp` in adaptive steps of tolerance `tolerance` (m).
    pub(super) fn ramp_adaptively(
        &mut self,
        ramp: &mut Ramp<'_>,
        tolerance: f64,
        report: &mut PhaseReport,
        on_step: &mut dyn FnMut(&StepRecord, &CrawlShape),
    ) -> Result<()> {
        ramp.slot = (ramp.phase, 0);
        ramp.delta = ramp.roof.map(|(r, l)| self.clearance(r, l).delta_max);
        for k in 1..=FIRST_STEPS {
            let from = (k - 1) as f64 / FIRST_STEPS as f64;
            let fraction = k as f64 / FIRST_STEPS as f64;
            ramp.substep = k;
            let (mut mid, mut end) = (self.spare.pop().unwrap_or_default(), self.spare.pop().unwrap_or_default());
            let done = self.first_step(ramp, (from, fraction), (&mut mid, &mut end), tolerance, report, on_step);
            self.spare.extend([mid, end]);
            done?;
        }
        Ok(())
    }

    /// One of the first steps of a phase, from the current state at ramp fraction `span.0`
    /// to `span.1`: solves its midpoint, its end warm from the midpoint (half as far as from
    /// the start), and checks it.
    fn first_step(
        &mut self,
        ramp: &mut Ramp<'_>,
        span: (f64, f64),
        (mid, end): (&mut CrawlShape, &mut CrawlShape),
        tolerance: f64,
        report: &mut PhaseReport,
        on_step: &mut dyn FnMut(&StepRecord, &CrawlShape),
    ) -> Result<()> {
        let middle = 0.5 * (span.0 + span.1);
        let mid_stamp = self.solve_next(ramp, middle, mid)?;
        let mut mid_v = ramp.at(middle);
        let x = self.back_x;
        let end_stamp = self.as_if_at(mid, &mut mid_v, mid_stamp, x, |c| c.solve_next(ramp, span.1, end))?;
        let mid = Point { shape: mid, stamp: mid_stamp, fraction: middle };
        let end = Point { shape: end, stamp: end_stamp, fraction: span.1 };
        self.check_halves(ramp, span.0, mid, end, Level { tolerance, depth: 0 }, report, on_step)
    }

    /// Solves the shape at ramp fraction `fraction` into `out`, in the phase's next slot.
    fn solve_next(&mut self, ramp: &mut Ramp<'_>, fraction: f64, out: &mut CrawlShape) -> Result<Option<Stamp>> {
        let slot = Slot::Split(ramp.slot.0, ramp.slot.1);
        ramp.slot.1 += 1;
        self.solve_at(&ramp.at(fraction), slot, out)
    }

    /// Moves from the current state (at ramp fraction `from`) to `end`: checks the step
    /// against its halves and commits them, or halves it on (see the module text).
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &mut self,
        ramp: &mut Ramp<'_>,
        from: f64,
        end: Point<'_>,
        level: Level,
        report: &mut PhaseReport,
        on_step: &mut dyn FnMut(&StepRecord, &CrawlShape),
    ) -> Result<()> {
        if level.depth >= MAX_REFINEMENT || ramp.slot.1 >= MAX_PHASE_SOLVES {
            let went = self.anchored(end.shape, end.stamp, &ramp.at(end.fraction))?;
            self.commit_at(ramp, end, went, None, report, on_step);
            return Ok(());
        }
        let fraction = 0.5 * (from + end.fraction);
        let mut shape = self.spare.pop().unwrap_or_default();
        let done = self.solve_next(ramp, fraction, &mut shape).and_then(|stamp| {
            let mid = Point { shape: &mut shape, stamp, fraction };
            self.check_halves(ramp, from, mid, end, level, report, on_step)
        });
        self.spare.push(shape);
        done
    }

    /// [`Crawler::refine`] with the midpoint `mid` solved.
    #[allow(clippy::too_many_arguments)]
    fn check_halves(
        &mut self,
        ramp: &mut Ramp<'_>,
        from: f64,
        mid: Point<'_>,
        end: Point<'_>,
        level: Level,
        report: &mut PhaseReport,
        on_step: &mut dyn FnMut(&StepRecord, &CrawlShape),
    ) -> Result<()> {
        let (mut mid_v, mut end_v) = (ramp.at(mid.fraction), ramp.at(end.fraction));
        let whole = self.anchored(end.shape, end.stamp, &end_v)?;
        let first = self.anchored(mid.shape, mid.stamp, &mid_v)?;
        let x_mid = self.back_x + first.anchor.shift;
        let second =
            self.as_if_at(mid.shape, &mut mid_v, mid.stamp, x_mid, |c| c.anchored(end.shape, end.stamp, &end_v))?;
        let error = (whole.anchor.shift - first.anchor.shift - second.anchor.shift).abs();
        let clearances = match ramp.roof {
            Some((r, l)) if error <= level.tolerance => {
                let at_mid = self.as_if_at(mid.shape, &mut mid_v, mid.stamp, x_mid, |c| Ok(c.clearance(r, l)))?;
                let x_end = x_mid + second.anchor.shift;
                let at_end = self.as_if_at(end.shape, &mut end_v, end.stamp, x_end, |c| Ok(c.clearance(r, l)))?;
                Some((at_mid, at_end))
            }
            _ => None,
        };
        let smooth = match (ramp.delta, clearances) {
            (Some(a), Some((m, e))) => {
                let (m, e) = (m.delta_max, e.delta_max);
                let below_worst = report.worst_delta.is_some_and(|w| a.max(m).max(e) < w - CLEARANCE_SLACK);
                level.depth >= CLEARANCE_DEPTH || below_worst || interpolates(a, m, e)
            }
            _ => true,
        };
        let deeper = Level { depth: level.depth + 1, ..level };
        if error > level.tolerance || !smooth {
            self.refine(ramp, from, mid, deeper, report, on_step)?;
            return self.refine(ramp, 0.5 * (from + end.fraction), end, deeper, report, on_step);
        }
        let middle = mid.fraction;
        let switches = |a: &Anchoring| a.switch.is_some_and(|jump| jump > SWITCH_TOLERANCE);
        let first_refined = switches(&first);
        if first_refined {
            self.refine(ramp, from, mid, deeper, report, on_step)?;
        } else {
            self.commit_at(ramp, mid, first, clearances.map(|c| c.0), report, on_step);
        }
        if switches(&second) {
            return self.refine(ramp, middle, end, deeper, report, on_step);
        }
        // The end's clearance was found at the position the unrefined first half reaches.
        let known = clearances.filter(|_| !first_refined).map(|c| c.1);
        self.commit_at(ramp, end, second, known, report, on_step);
        Ok(())
    }

    /// Commits the move `went` to the point `end` (see [`Crawler::commit`]), noting its
    /// clearance as the phase's latest.
    fn commit_at(
        &mut self,
        ramp: &mut Ramp<'_>,
        end: Point<'_>,
        went: Anchoring,
        known: Option<Clearance>,
        report: &mut PhaseReport,
        on_step: &mut dyn FnMut(&StepRecord, &CrawlShape),
    ) {
        let mut delta = None;
        self.commit(ramp, end.fraction, (end.shape, end.stamp), went, known, report, &mut |record, shape| {
            delta = record.clearance.map(|c| c.delta_max);
            on_step(record, shape)
        });
        if delta.is_some() {
            ramp.delta = delta;
        }
    }

    /// Runs `f` with the simulator as if it stood at `shape` (solved at `voltages`, stored
    /// as `stamp`) with its back end at `back_x`, then puts the current state back.
    fn as_if_at<T>(
        &mut self,
        shape: &mut CrawlShape,
        voltages: &mut Vec<f64>,
        stamp: Option<Stamp>,
        back_x: f64,
        f: impl FnOnce(&mut Self) -> Result<T>,
    ) -> Result<T> {
        let swap =
            |c: &mut Self, shape: &mut CrawlShape, voltages: &mut Vec<f64>, here: &mut Option<Stamp>, x: &mut f64| {
                std::mem::swap(&mut c.shape, shape);
                std::mem::swap(&mut c.voltages, voltages);
                std::mem::swap(&mut c.here, here);
                std::mem::swap(&mut c.back_x, x);
            };
        let (mut here, mut x) = (stamp, back_x);
        swap(self, shape, voltages, &mut here, &mut x);
        let out = f(self);
        swap(self, shape, voltages, &mut here, &mut x);
        out
    }
}

/// True when `Δy_max` at a step's midpoint is the mean of its ends' within
/// [`CLEARANCE_TOLERANCE`], or when the robot is not under the roof at all three (nothing to
/// interpolate).
fn interpolates(start: f64, middle: f64, end: f64) -> bool {
    if !(start.is_finite() && middle.is_finite() && end.is_finite()) {
        return true;
    }
    (middle - 0.5 * (start + end)).abs() <= CLEARANCE_TOLERANCE
}
