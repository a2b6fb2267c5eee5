//! The crawl simulator: the robot on the floor, driven through voltage states in
//! quasi-static sub-steps, each re-solving the shape, anchoring by friction and checking the
//! roof.
//!
//! Positions are world x of the back end (s = 0); every point of the body is at
//! `x_back + X(s)`. At each sub-step the shape moves from the previous solution to the new
//! one; contacts of both (each with half its weight, a trapezoid rule in time) vote through
//! their friction for the rigid shift that keeps the median contact stuck
//! ([`super::anchoring`]). Where the contact that sticks switches inside a sub-step (the
//! weights of its start and of its end make different contacts stick), the trapezoid blend
//! of the two motions is off by up to their difference, and the error would shrink only
//! linearly with the step: such a sub-step is bisected until the two ends agree within
//! 1 µm (at most ten times), so a few sub-steps per phase give the displacement of many.
//! Under a roof, the exact clearance of the new shape is checked
//! ([`super::clearance`]). The roof is a constraint to respect, not an obstacle the robot
//! pushes against: a collision is reported, not simulated.

use super::anchoring::{anchor, switch_jump, Anchor, Atom};
use super::clearance::shape_clearance;
use super::cycle_memory::{CycleMemory, Move, Slot, Stamp};
use super::gait::Gait;
use super::roof::{Clearance, Roof, RoofLoss};
use crate::beam::contact::ContactLoad;
use crate::beam::{Shape, ShapeProblem, SolveStats, SolverOptions};
use crate::effects::{AppliedEffect, EffectStack};
use crate::error::{Error, Result};
use crate::robot::{FrictionZone, Robot};
use crate::sim::voltage_path::PathSolver;

/// A sub-step inside which the contact that sticks switches is bisected while the shifts
/// its two ends' contact weights would choose differ by more than this (m): the error of a
/// switching move is at most that difference.
const SWITCH_TOLERANCE: f64 = 1e-6;
/// Bisections of one sub-step at most (down to 2⁻¹⁰ of it).
const MAX_REFINEMENT: u32 = 10;
/// Midpoints solved in one sub-step at most, however many switches it holds (bounds the
/// cost of a step and the memory of the cross-cycle cache; 3 000 random-voltage cycles
/// needed 23 at most).
const MAX_SPLITS: usize = 32;

/// Contact motions closer than this (m) are one motion: the anchoring's ties, the switch
/// test, and which contacts moved with the rigid shift (round-off of `x(s)`, far below the
/// micrometre of [`SWITCH_TOLERANCE`]).
const SAME_MOTION: f64 = 1e-9;
/// A run of loads of one flat contact moves as one atom when the motions of its two ends
/// agree to this (m): the zone lies flat in both shapes, so its points move together.
const RIGID_RUN: f64 = 1e-12;
/// A restored shape belongs to the robot when its length matches to this fraction.
const LENGTH_MATCH: f64 = 1e-9;

/// Settings of the simulator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrawlOptions {
    /// Sub-steps per phase (≥ 1): contact and anchoring are re-evaluated at each.
    pub substeps: usize,
    /// Near-tie share of the friction weight for the ambiguity flag.
    pub tie: f64,
    /// Shape-solver settings.
    pub solver: SolverOptions,
}

impl Default for CrawlOptions {
    fn default() -> Self {
        Self { substeps: 8, tie: 0.05, solver: SolverOptions::default() }
    }
}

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
}

/// The dynamic state of a [`Crawler`] (see [`Crawler::state`]).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct CrawlerState {
    /// Current voltages (V).
    pub voltages: Vec<f64>,
    /// World x of the back end (m).
    pub back_x: f64,
    /// Current shape.
    pub shape: Shape,
    /// The last cycle's sub-step shapes (warm starts of the next cycle).
    pub cycle_cache: Vec<(Vec<f64>, Shape)>,
    /// The last cycle's bisection midpoints, per sub-step.
    pub split_cache: Vec<Vec<(Vec<f64>, Shape)>>,
    /// Parameters of the physical effects acting (one list per effect of
    /// [`Crawler::effects`]).
    pub effect_params: Vec<Vec<f64>>,
}

/// The simulator: one robot, its current shape and position.
#[derive(Clone, Debug)]
pub struct Crawler {
    robot: Robot,
    options: CrawlOptions,
    path: PathSolver,
    problem: ShapeProblem,
    shape: Shape,
    voltages: Vec<f64>,
    back_x: f64,
    loads: Vec<ContactLoad>,
    atoms: Vec<Atom>,
    /// The last cycle's solves and moves: the next cycle's solve at the same place starts
    /// from its counterpart when that is closer than the current state (whenever the gait
    /// repeats with similar voltages), and a repeated move is taken as it is.
    memory: CycleMemory,
    /// The stored shape the current shape is, if it is one.
    here: Option<Stamp>,
    /// Physical effects acting on the robot (none: the plain model).
    effects: EffectStack,
    /// Shape buffers of sub-step ends and midpoints (reused).
    spare: Vec<Shape>,
    /// Scratch of [`switch_jump`].
    one_end: Vec<Atom>,
    /// Solves and samples so far.
    counters: CrawlCounters,
}

impl Crawler {
    /// A crawler with the robot lying flat (0 V) with its back end at `back_x`.
    pub fn new(robot: Robot, options: CrawlOptions, back_x: f64) -> Result<Self> {
        if options.substeps == 0 {
            return Err(Error::invalid("crawl substeps", "must be at least 1"));
        }
        if !(options.tie >= 0.0 && options.tie < 0.5) {
            return Err(Error::invalid("crawl tie", format!("{} must be in [0, 0.5)", options.tie)));
        }
        let zeros = vec![0.0; robot.actuator_count()];
        let problem = robot.problem(&zeros)?;
        let mut path = PathSolver::new(&robot, options.solver)?;
        let shape = path.solver_mut().solve(&problem)?;
        let mut c = Self {
            robot,
            options,
            path,
            problem,
            shape,
            voltages: zeros,
            back_x: 0.0,
            loads: Vec::new(),
            atoms: Vec::new(),
            memory: CycleMemory::default(),
            here: None,
            effects: EffectStack::default(),
            spare: Vec::new(),
            one_end: Vec::new(),
            counters: CrawlCounters::default(),
        };
        c.reset(back_x, None)?;
        Ok(c)
    }

    /// The simulator's state: what, with the robot and the options, determines every later
    /// step bit for bit (the solver's caches do not).
    pub fn state(&self) -> CrawlerState {
        let (cycle_cache, split_cache) = self.memory.shapes();
        CrawlerState {
            voltages: self.voltages.clone(),
            back_x: self.back_x,
            shape: self.shape.clone(),
            cycle_cache,
            split_cache,
            effect_params: self.effects.effects.iter().map(|e| e.params.clone()).collect(),
        }
    }

    /// Restores a state from [`Crawler::state`] of a simulator of the same robot.
    pub fn restore(&mut self, state: &CrawlerState) -> Result<()> {
        let n = self.robot.actuator_count();
        let bad_length =
            |s: &Shape| s.is_solved() && (s.length() - self.robot.length()).abs() > LENGTH_MATCH * self.robot.length();
        let cached = || state.cycle_cache.iter().chain(state.split_cache.iter().flatten());
        if state.voltages.len() != n || cached().any(|(v, _)| v.len() != n && !v.is_empty()) {
            return Err(Error::invalid("crawler state", format!("voltages are not for {n} actuators")));
        }
        if !state.shape.is_solved() || bad_length(&state.shape) || cached().any(|(_, s)| bad_length(s)) {
            return Err(Error::invalid("crawler state", "its shapes do not belong to this robot"));
        }
        crate::error::finite("crawler state back_x", state.back_x)?;
        if state.effect_params.len() != self.effects.effects.len() {
            return Err(Error::invalid(
                "crawler state",
                format!(
                    "holds {} effects, the simulator has {}",
                    state.effect_params.len(),
                    self.effects.effects.len()
                ),
            ));
        }
        let mut effects = self.effects.clone();
        for (applied, params) in effects.effects.iter_mut().zip(&state.effect_params) {
            *applied = AppliedEffect::new(applied.effect.clone(), params.clone())?;
        }
        self.effects = effects;
        self.voltages.clone_from(&state.voltages);
        self.back_x = state.back_x;
        self.shape.clone_from(&state.shape);
        self.memory.restore(&state.cycle_cache, &state.split_cache);
        self.here = None;
        // Restored shapes are never the solver's own last solution.
        self.shape.solve_id = 0;
        Ok(())
    }

    /// The physical effects acting on the robot.
    pub fn effects(&self) -> &EffectStack {
        &self.effects
    }

    /// Lets `effects` act on the robot from the next solve on (the caller checks that they
    /// need nothing the simulator lacks, e.g. with [`crate::rl::EffectsOption`]). The
    /// last cycle's shapes are forgotten: they belong to other physics. Call
    /// [`Crawler::reset`] next for a consistent state.
    pub fn set_effects(&mut self, effects: EffectStack) {
        self.effects = effects;
        self.memory.clear();
        self.here = None;
    }

    /// Puts the robot at `back_x` in the state `voltages` (flat if `None`), solved from scratch.
    pub fn reset(&mut self, back_x: f64, voltages: Option<&[f64]>) -> Result<()> {
        crate::error::finite("crawl back-end position", back_x)?;
        let v: Vec<f64> = match voltages {
            Some(v) => v.to_vec(),
            None => vec![0.0; self.robot.actuator_count()],
        };
        self.effects.build(&self.robot, &v, &mut self.problem)?;
        self.path.solver_mut().solve_cold_into(&self.problem, &mut self.shape)?;
        self.voltages = v;
        self.back_x = back_x;
        self.here = None;
        Ok(())
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The simulator settings.
    pub fn options(&self) -> &CrawlOptions {
        &self.options
    }

    /// What the simulator has cost so far (solves, factorisations, samples).
    pub fn counters(&self) -> CrawlCounters {
        CrawlCounters { factorizations: self.path.solver().factorizations(), ..self.counters }
    }

    /// The current shape.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The current voltages.
    pub fn voltages(&self) -> &[f64] {
        &self.voltages
    }

    /// World x of the back end (m).
    pub fn back_x(&self) -> f64 {
        self.back_x
    }

    /// World x of the front end (m).
    pub fn front_x(&self) -> f64 {
        self.back_x + self.shape.span()
    }

    /// The top-surface clearance of the current shape under `roof`.
    pub fn clearance(&self, roof: &Roof, loss: &RoofLoss) -> Clearance {
        shape_clearance(&self.shape, self.back_x, self.robot.thickness(), roof, loss)
    }

    /// Ramps the voltages from the current state to `target` in `substeps` sub-steps
    /// (the options' default when `None`), calling `on_step` with the record and the new
    /// shape after each. A sub-step inside which the contact that sticks switches is bisected
    /// (down to 2⁻¹⁰ of it), so `on_step` may see more records than sub-steps.
    pub fn move_to(
        &mut self,
        target: &[f64],
        substeps: Option<usize>,
        roof: Option<(&Roof, &RoofLoss)>,
        phase: usize,
        mut on_step: impl FnMut(&StepRecord, &Shape),
    ) -> Result<PhaseReport> {
        self.robot.check_voltages(target)?;
        let n = substeps.unwrap_or(self.options.substeps).max(1);
        let mut ramp =
            Ramp { start: self.voltages.clone(), target: target.to_vec(), phase, roof, substep: 0, slot: (0, 0) };
        let (back0, front0) = (self.back_x, self.front_x());
        let mut report = PhaseReport::default();
        for k in 1..=n {
            let a = k as f64 / n as f64;
            let v = ramp.at(a);
            let mut end = self.spare.pop().unwrap_or_default();
            let slot = phase * n + k - 1;
            let stamp = self.solve_at(&v, Slot::Substep(slot), &mut end)?;
            (ramp.substep, ramp.slot) = (k, (slot, 0));
            let span = ((k - 1) as f64 / n as f64, a);
            let done = self.advance(&mut ramp, span, (&mut end, stamp), 0, &mut report, &mut on_step);
            self.spare.push(end);
            done?;
        }
        report.back = self.back_x - back0;
        report.front = self.front_x() - front0;
        Ok(report)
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
        (end, end_stamp): (&mut Shape, Option<Stamp>),
        depth: u32,
        report: &mut PhaseReport,
        on_step: &mut dyn FnMut(&StepRecord, &Shape),
    ) -> Result<()> {
        let recalled = self.memory.recall(self.here, end_stamp);
        let (step, switch) = match recalled {
            Some(m) => (m.anchor, m.switch),
            None => self.anchor_move(end),
        };
        if switch.is_some_and(|jump| jump > SWITCH_TOLERANCE) && depth < MAX_REFINEMENT && ramp.slot.1 < MAX_SPLITS {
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
        let zone = match recalled {
            Some(m) => m.zone,
            None => {
                let zone = self.anchored_zone(step.shift);
                if let (Some(from), Some(to)) = (self.here, end_stamp) {
                    self.memory.remember(to, Move { from, anchor: step, switch, zone });
                }
                zone
            }
        };
        self.here = end_stamp;
        let v = ramp.at(span.1);
        self.back_x += step.shift;
        std::mem::swap(&mut self.shape, end);
        self.voltages.clone_from(&v);
        if report.anchors.last() != Some(&zone) {
            report.anchors.push(zone);
        }
        report.ambiguous |= step.ambiguous;
        report.ambiguity += step.spread;
        let clearance = ramp.roof.map(|(r, l)| self.clearance(r, l));
        if let Some(c) = clearance {
            if c.delta_max.is_finite() {
                report.worst_delta = Some(report.worst_delta.map_or(c.delta_max, |w: f64| w.max(c.delta_max)));
            }
            report.collided |= c.collided;
        }
        let record = StepRecord {
            phase: ramp.phase,
            substep: ramp.substep,
            fraction: span.1,
            voltages: v,
            back_x: self.back_x,
            front_x: self.front_x(),
            shift: step.shift,
            anchored: zone,
            ambiguous: step.ambiguous,
            clearance,
        };
        self.counters.samples += 1;
        on_step(&record, &self.shape);
        Ok(())
    }

    /// One gait cycle from the current state (normally the gait's first state).
    pub fn run_cycle(
        &mut self,
        gait: &Gait,
        roof: Option<(&Roof, &RoofLoss)>,
        mut on_step: impl FnMut(&StepRecord, &Shape),
    ) -> Result<CycleReport> {
        if gait.actuators() != self.robot.actuator_count() {
            return Err(Error::invalid(
                format!("gait '{}'", gait.name),
                format!("addresses {} actuators, the robot has {}", gait.actuators(), self.robot.actuator_count()),
            ));
        }
        let (back0, front0) = (self.back_x, self.front_x());
        let mut report = CycleReport::default();
        for k in 0..gait.phases() {
            let (_, to) = gait.phase(k);
            let p = self.move_to(to, None, roof, k, &mut on_step)?;
            report.ambiguous |= p.ambiguous;
            report.ambiguity += p.ambiguity;
            report.collided |= p.collided;
            if let Some(d) = p.worst_delta {
                report.worst_delta = Some(report.worst_delta.map_or(d, |w: f64| w.max(d)));
            }
            report.phases.push(p);
        }
        report.displacement = self.back_x - back0;
        report.front_displacement = self.front_x() - front0;
        if let (Some(d), Some((_, loss))) = (report.worst_delta, roof) {
            report.worst_loss = Some(loss.loss_of(d));
        }
        Ok(report)
    }

    /// The friction zone of the contacts that stuck in the last sub-step (those moving with
    /// the rigid shift), by the largest friction weight.
    fn anchored_zone(&self, shift: f64) -> FrictionZone {
        let mut weights = [0.0; 3];
        for a in self.atoms.iter().filter(|a| (a.dx + shift).abs() <= SAME_MOTION) {
            let i = match self.robot.friction.zone_at(a.s) {
                FrictionZone::BackFilm => 0,
                FrictionZone::Body => 1,
                FrictionZone::FrontFilm => 2,
            };
            weights[i] += a.weight;
        }
        let best = (0..3).max_by(|&a, &b| weights[a].total_cmp(&weights[b])).unwrap_or(1);
        [FrictionZone::BackFilm, FrictionZone::Body, FrictionZone::FrontFilm][best]
    }

    /// Solves the shape at `v` into `out`, from the current state, and remembers it at
    /// `slot` of the cycle for the next cycle; returns its stamp in the memory.
    fn solve_at(&mut self, v: &[f64], slot: Slot, out: &mut Shape) -> Result<Option<Stamp>> {
        self.counters.solves += 1;
        let distance = |a: &[f64]| a.iter().zip(v).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let cached = self.memory.get(slot).filter(|(cv, _)| distance(cv) < distance(&self.voltages));
        match cached {
            // The same voltages as this solve of the last cycle: the same problem, whose
            // (unique) exact solution is the remembered shape. Take it as it is.
            Some((cv, shape)) if cv == v && !shape.stats().approximate => {
                out.clone_from(shape);
                let reused =
                    SolveStats { factorizations: 0, refinements: 0, warm: true, restarted: false, ..shape.stats() };
                out.stats = reused;
                return Ok(self.memory.stamp(slot));
            }
            _ => {
                // The problem is built only here: a shape taken from the memory needs none.
                self.effects.build(&self.robot, v, &mut self.problem)?;
                let (robot, effects) = (&self.robot, &self.effects);
                self.path.solve(
                    &self.problem,
                    |v, p| effects.build(robot, v, p),
                    (&self.voltages, &self.shape),
                    cached.map(|(_, shape)| shape),
                    v,
                    out,
                )?;
            }
        }
        // Every sub-step asks for the peak (roof clearance, pictures); found now, the
        // remembered copy carries it to the next cycle.
        out.peak();
        Ok(Some(self.memory.store(slot, v, out)))
    }

    /// Anchors the move from the current shape to `new` (fills `self.atoms`). Also returns,
    /// when the contact that sticks switches inside the move (where the trapezoid weights
    /// blend two motions), the size of the jump (see [`switch_jump`]).
    fn anchor_move(&mut self, new: &Shape) -> (Anchor, Option<f64>) {
        self.atoms.clear();
        let mut old_atoms = 0;
        for from_old in [true, false] {
            let (source, old) = if from_old { (&self.shape, &self.shape) } else { (new, &self.shape) };
            source.contact_loads(&mut self.loads);
            // Loads of one contact in one friction zone move together when the contact lies
            // flat in both shapes: one atom then, checked at the group's two ends.
            let mut i = 0;
            while i < self.loads.len() {
                let (c, zone) = (self.loads[i].contact, self.robot.friction.zone_at(self.loads[i].s));
                let mut j = i + 1;
                while j < self.loads.len()
                    && self.loads[j].contact == c
                    && self.robot.friction.zone_at(self.loads[j].s) == zone
                {
                    j += 1;
                }
                let mu = self.robot.friction.mu_at(self.loads[i].s);
                let dx = |s: f64| new.x_of(s) - old.x_of(s);
                let (d0, d1) = (dx(self.loads[i].s), dx(self.loads[j - 1].s));
                if j - i > 2 && (d0 - d1).abs() <= RIGID_RUN {
                    let normal: f64 = self.loads[i..j].iter().map(|l| l.normal.max(0.0)).sum();
                    self.atoms.push(Atom { s: self.loads[i].s, weight: 0.5 * mu * normal, dx: d0 });
                } else {
                    for l in &self.loads[i..j] {
                        let d = if l.s == self.loads[i].s { d0 } else { dx(l.s) };
                        self.atoms.push(Atom { s: l.s, weight: 0.5 * mu * l.normal.max(0.0), dx: d });
                    }
                }
                i = j;
            }
            if from_old {
                old_atoms = self.atoms.len();
            }
        }
        let switch = switch_jump(&self.atoms, old_atoms, SAME_MOTION, &mut self.one_end);
        (anchor(&mut self.atoms, self.options.tie, SAME_MOTION), switch)
    }
}

/// The straight voltage ramp of one phase.
struct Ramp<'a> {
    start: Vec<f64>,
    target: Vec<f64>,
    phase: usize,
    roof: Option<(&'a Roof, &'a RoofLoss)>,
    /// The current sub-step (1-based, as in [`StepRecord::substep`]).
    substep: usize,
    /// The current sub-step's cycle slot and the number of midpoints solved in it so far.
    slot: (usize, usize),
}

impl Ramp<'_> {
    /// The voltages at ramp fraction `a` (`start + a·(target − start)`, the target up to
    /// round-off at 1).
    fn at(&self, a: f64) -> Vec<f64> {
        self.start.iter().zip(&self.target).map(|(s, t)| s + a * (t - s)).collect()
    }
}
