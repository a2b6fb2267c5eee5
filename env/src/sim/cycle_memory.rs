//! The last gait cycle, remembered for the next.
//!
//! A policy that repeats its gait solves the same shapes every cycle. The simulator keeps
//! every solve of the last cycle by its place in the cycle (a [`Slot`]): the next cycle's
//! solve at the same place starts from it when it is closer than the current state, and
//! takes it as it is when the voltages are the very same (the problem is then the same, and
//! its solution unique). It also remembers how each anchored move went (its anchoring, by
//! the two shapes it went between: the moves committed, and those an adaptive phase
//! anchored only to estimate its error), and a move between two shapes taken as they are
//! is taken as it went last time.
//!
//! Every stored shape gets a fresh *generation*; a remembered move names the generations of
//! its two ends, so it can never be applied to shapes that were solved again since.

use super::anchoring::Anchor;
use super::fidelity::CrawlShape;
use crate::robot::FrictionZone;

/// Which solve of a cycle a shape is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// The end of sub-step `k` of the cycle (`phase · substeps + k − 1`).
    Substep(usize),
    /// The `i`-th midpoint solved while bisecting sub-step `k` (fixed steps), or the `i`-th
    /// solve of phase `k` (adaptive steps, which have no fixed sub-step ends).
    Split(usize, usize),
}

/// A stored shape: its slot and generation.
pub type Stamp = (Slot, u64);

/// Shapes with the voltages they were solved at.
pub type Solved = Vec<(Vec<f64>, CrawlShape)>;

/// How an anchored move went: enough to commit it again without anchoring it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    /// The stored shape the move started from.
    pub from: Stamp,
    /// The anchoring of the move.
    pub anchor: Anchor,
    /// The jump of the sticking contact inside it, if any (see `switch_jump`).
    pub switch: Option<f64>,
    /// The friction zone that stuck.
    pub zone: FrictionZone,
}

/// One remembered solve.
#[derive(Clone, Debug, Default)]
struct Entry {
    voltages: Vec<f64>,
    shape: CrawlShape,
    generation: u64,
    /// The anchored moves that ended at this shape (of its generation), one per start.
    arrivals: Vec<Move>,
}

/// The solves and moves of the last cycle.
#[derive(Clone, Debug, Default)]
pub struct CycleMemory {
    substeps: Vec<Entry>,
    splits: Vec<Vec<Entry>>,
    generations: u64,
}

impl CycleMemory {
    fn entry(&self, slot: Slot) -> Option<&Entry> {
        match slot {
            Slot::Substep(k) => self.substeps.get(k),
            Slot::Split(k, i) => self.splits.get(k).and_then(|s| s.get(i)),
        }
    }

    fn entry_mut(&mut self, slot: Slot) -> &mut Entry {
        let (list, i) = match slot {
            Slot::Substep(k) => (&mut self.substeps, k),
            Slot::Split(k, i) => {
                if self.splits.len() <= k {
                    self.splits.resize(k + 1, Vec::new());
                }
                (&mut self.splits[k], i)
            }
        };
        if list.len() <= i {
            list.resize(i + 1, Entry::default());
        }
        &mut list[i]
    }

    /// The shape solved at `slot` in the last cycle, with its voltages.
    pub fn get(&self, slot: Slot) -> Option<(&[f64], &CrawlShape)> {
        self.entry(slot).filter(|e| e.shape.small.is_solved()).map(|e| (e.voltages.as_slice(), &e.shape))
    }

    /// The stamp of the shape stored at `slot`.
    pub fn stamp(&self, slot: Slot) -> Option<Stamp> {
        self.entry(slot).filter(|e| e.shape.small.is_solved()).map(|e| (slot, e.generation))
    }

    /// Stores `shape`, solved at `voltages`, at `slot`; returns its stamp.
    pub fn store(&mut self, slot: Slot, voltages: &[f64], shape: &CrawlShape) -> Stamp {
        self.generations += 1;
        let generation = self.generations;
        let e = self.entry_mut(slot);
        e.voltages.clear();
        e.voltages.extend_from_slice(voltages);
        e.shape.clone_from(shape);
        e.generation = generation;
        e.arrivals.clear();
        (slot, generation)
    }

    /// The remembered move from the shape `from` to the shape `to`, if both are still the
    /// ones it was made between.
    pub fn recall(&self, from: Option<Stamp>, to: Option<Stamp>) -> Option<Move> {
        let (from, (slot, generation)) = (from?, to?);
        let e = self.entry(slot).filter(|e| e.generation == generation)?;
        e.arrivals.iter().find(|m| m.from == from).copied()
    }

    /// Remembers `m`, a move anchored to the shape `to` (replacing the one from the same
    /// start, if any).
    pub fn remember(&mut self, to: Stamp, m: Move) {
        let e = self.entry_mut(to.0);
        if e.generation == to.1 {
            match e.arrivals.iter_mut().find(|a| a.from == m.from) {
                Some(a) => *a = m,
                None => e.arrivals.push(m),
            }
        }
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.substeps.clear();
        self.splits.clear();
    }

    /// The stored shapes, for the simulator's state: sub-step ends, and midpoints per
    /// sub-step.
    pub fn shapes(&self) -> (Solved, Vec<Solved>) {
        let pair = |e: &Entry| (e.voltages.clone(), e.shape.clone());
        (self.substeps.iter().map(pair).collect(), self.splits.iter().map(|s| s.iter().map(pair).collect()).collect())
    }

    /// Replaces the memory with stored shapes from [`CycleMemory::shapes`] (no moves
    /// remembered; every shape gets a fresh generation).
    pub fn restore(&mut self, substeps: &[(Vec<f64>, CrawlShape)], splits: &[Solved]) {
        self.clear();
        for (k, (v, s)) in substeps.iter().enumerate() {
            self.store(Slot::Substep(k), v, s);
        }
        for (k, list) in splits.iter().enumerate() {
            for (i, (v, s)) in list.iter().enumerate() {
                self.store(Slot::Split(k, i), v, s);
            }
        }
        // Restored shapes are never the solver's own last solution.
        for e in self.substeps.iter_mut().chain(self.splits.iter_mut().flatten()) {
            e.shape.small.solve_id = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solved() -> CrawlShape {
        CrawlShape {
            small: crate::robot::Robot::default_robot().solve_shape(&[0.0; 5]).unwrap(),
            exact: None,
            slope: 0.0,
        }
    }

    fn a_move(from: Stamp) -> Move {
        let anchor = Anchor { shift: 1e-4, s: 0.4, ambiguous: false, spread: 0.0, group: (0.4, 1.0) };
        Move { from, anchor, switch: None, zone: FrictionZone::FrontFilm }
    }

    #[test]
    fn a_move_is_recalled_only_between_the_same_shapes() {
        let (mut m, shape) = (CycleMemory::default(), solved());
        let a = m.store(Slot::Substep(0), &[0.0; 5], &shape);
        let b = m.store(Slot::Substep(1), &[1.0; 5], &shape);
        m.remember(b, a_move(a));
        assert_eq!(m.recall(Some(a), Some(b)), Some(a_move(a)));
        assert_eq!(m.recall(None, Some(b)), None);
        // Moves from two starts to one end are both remembered, each by its start.
        let c = m.store(Slot::Split(0, 0), &[0.5; 5], &shape);
        m.remember(b, a_move(c));
        assert_eq!(m.recall(Some(c), Some(b)), Some(a_move(c)));
        assert_eq!(m.recall(Some(a), Some(b)), Some(a_move(a)));
        // Solving the start again invalidates the move; so does solving the end again.
        let a2 = m.store(Slot::Substep(0), &[0.0; 5], &shape);
        assert_eq!(m.recall(Some(a2), Some(b)), None);
        m.remember(b, a_move(a2));
        let b2 = m.store(Slot::Substep(1), &[1.0; 5], &shape);
        assert_eq!(m.recall(Some(a2), Some(b2)), None);
        // A restored memory holds the shapes but no moves.
        let (subs, splits) = m.shapes();
        m.restore(&subs, &splits);
        assert!(m.get(Slot::Substep(1)).is_some());
        assert_eq!(m.recall(m.stamp(Slot::Substep(0)), m.stamp(Slot::Substep(1))), None);
    }
}
