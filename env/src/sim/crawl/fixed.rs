//! Fixed sub-steps along a phase's ramp ([`super::PhaseSteps::Fixed`]): `n` equal
//! sub-steps, each solved warm from the last and bisected while the contact that sticks
//! switches inside it by more than [`SWITCH_TOLERANCE`].

use super::{Crawler, Ramp, MAX_REFINEMENT, MAX_SPLITS, SWITCH_TOLERANCE};
use crate::error::Result;
use crate::sim::cycle_memory::{Slot, Stamp};
use crate::sim::fidelity::CrawlShape;
use crate::sim::report::{PhaseReport, StepRecord};

impl Crawler {
    /// The phase of `ramp` in `n` equal sub-steps, each bisected where needed.
    pub(super) fn ramp_in_substeps(
        &mut self,
        ramp: &mut Ramp<'_>,
        n: usize,
        report: &mut PhaseReport,
        on_step: &mut dyn FnMut(&StepRecord, &CrawlShape),
    ) -> Result<()> {
        for k in 1..=n {
            let a = k as f64 / n as f64;
            let v = ramp.at(a);
            let mut end = self.spare.pop().unwrap_or_default();
            let slot = ramp.phase * n + k - 1;
            let done = self.solve_at(&v, Slot::Substep(slot), &mut end).and_then(|stamp| {
                (ramp.substep, ramp.slot) = (k, (slot, 0));
                let span = ((k - 1) as f64 / n as f64, a);
                self.advance(ramp, span, (&mut end, stamp), 0, report, on_step)
            });
            self.spare.push(end);
            done?;
        }
        Ok(())
    }

    /// Moves from the current state (at ramp fraction `span.0`) to `end`, the solved shape
    /// at `span.1` (with its stamp in the cycle memory): anchors and commits the move, or,
    /// when the sticking contact switches inside it, solves its midpoint and moves in two
    /// halves. A move remembered from the last cycle between the same two shapes is
    /// committed as it went then.
    fn advance(
        &mut self,
        ramp: &mut Ramp<'_>,
        span: (f64, f64),
        (end, end_stamp): (&mut CrawlShape, Option<Stamp>),
        depth: u32,
        report: &mut PhaseReport,
        on_step: &mut dyn FnMut(&StepRecord, &CrawlShape),
    ) -> Result<()> {
        let went = self.anchored(end, end_stamp, &ramp.at(span.1))?;
        if went.switch.is_some_and(|jump| jump > SWITCH_TOLERANCE) && depth < MAX_REFINEMENT && ramp.slot.1 < MAX_SPLITS
        {
            let middle = 0.5 * (span.0 + span.1);
            let v = ramp.at(middle);
            let mut mid = self.spare.pop().unwrap_or_default();
            let slot = Slot::Split(ramp.slot.0, ramp.slot.1);
            ramp.slot.1 += 1;
            let first = self
                .solve_at(&v, slot, &mut mid)
                .and_then(|stamp| self.advance(ramp, (span.0, middle), (&mut mid, stamp), depth + 1, report, on_step));
            self.spare.push(mid);
            first?;
            return self.advance(ramp, (middle, span.1), (end, end_stamp), depth + 1, report, on_step);
        }
        self.commit(ramp, span.1, (end, end_stamp), went, None, report, on_step);
        Ok(())
    }
}
