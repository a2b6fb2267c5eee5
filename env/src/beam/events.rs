//! Checking a placed structure against the full optimality conditions, and the structural
//! change each kind of violation calls for.
//!
//! At the exact solution: nothing dips into an obstacle; every reaction pushes; a contact
//! point curves away from the obstacle (`w'' ≥ g''`); a beam tip does not turn into it; a
//! flat zone carries no couple inside, at its edges or at a free end; and no zone straddles a
//! jump in `EI κ`. On an adhesive ground ([`super::peel`]) edges carry the peel couple, free
//! ends hold couples up to it and points curve away by at least the peel curvature. Each
//! violation maps to one change of the structure, applied one at a time by the solver (most
//! severe first) and followed by a new Newton placement.

use super::features::{Feature, Structure};
use super::mesh::{Node, Side};
use super::newton::bend_at;
use super::placed::Placed;
use super::problem::ShapeProblem;
use super::system::System;
use super::tolerances::Tolerances;

/// A structural change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Change {
    /// A new contact point where the beam dips into an obstacle.
    AddPoint { s: f64, side: Side },
    /// Drop feature `index` (a point that pulls).
    Remove { index: usize },
    /// Replace point `index` by a short zone (the beam curves into the ground there).
    Flatten { index: usize, half: f64 },
    /// Replace zone `index` by a point at its middle (it shrank to nothing).
    Contract { index: usize },
    /// Zone `index` loses the stretch `[cut_from, cut_to]`; the remaining parts, if longer
    /// than the merge gap, stay zones. With `point_at`, a contact point stays there.
    Cut { index: usize, cut_from: f64, cut_to: f64, point_at: Option<f64> },
    /// Replace the tip at a beam end (`at` = 0 or L) by a short zone lying flat there.
    EndFlat { index: usize, length: f64 },
    /// Replace features `index` and `index + 1` (close neighbours) by one zone over both.
    Unify { index: usize },
}

/// A violation with its severity (in units of its tolerance) and remedy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// How badly the condition fails, in tolerances.
    pub severity: f64,
    /// What to do about it.
    pub change: Change,
}

/// The deepest dip of element `e` into the obstacle on `side` beyond `allowed` (m), with its
/// place on the element (0…1); `None` when the element stays clear.
fn penetration(nodes: &[Node], system: &System, e: usize, side: Side, allowed: f64) -> Option<(f64, f64)> {
    let ((ga, da), (gb, db)) = (nodes[e].obstacle(side), nodes[e + 1].obstacle(side));
    if !ga.is_finite() || !gb.is_finite() {
        return None;
    }
    let h = system.elements[e].h;
    let gap = system.element_shape(e).sub(&super::element::local_shape(&[ga, da, gb, db], h, 0.0));
    // Cheap exclusion first: the Bernstein bound of the gap.
    let clear = match side {
        Side::Ground => gap.lower_bound_on_unit() >= -allowed,
        Side::Roof => gap.upper_bound_on_unit() <= allowed,
    };
    if clear {
        return None;
    }
    let (t, depth) = match side {
        Side::Ground => {
            let (t, v) = gap.min_on_unit();
            (t, -v)
        }
        Side::Roof => gap.max_on_unit(),
    };
    (depth > allowed).then_some((t, depth))
}

/// A floor under a load that divides (N/m): a weightless element gives an infinite feature
/// height (a change worth making), never a NaN.
const LOAD_FLOOR: f64 = 1e-300;
/// Severity of a zone that shrank below half the merge gap: contracting it to a point goes
/// before every other change.
const VANISHED_ZONE_SEVERITY: f64 = 1e6;
/// A sag is unified slightly ahead of the penetration that revealed it.
const SAG_PRECEDENCE: f64 = 1.01;
/// Neighbours closer than this (m) rank as touching when unifications are ordered by
/// closeness (no division by a zero gap).
const TOUCHING_GAP: f64 = 1e-12;

/// Finds every violated condition of the placed and solved structure. Violations are pushed
/// to `out`, most severe first.
pub fn violations(problem: &ShapeProblem, placed: &Placed<'_>, out: &mut Vec<Violation>) {
    out.clear();
    penetrations(placed, out);
    for (index, (f, &(first, end))) in placed.structure.features.iter().zip(placed.map).enumerate() {
        match *f {
            Feature::Point { side, s } => {
                point_violations(problem, placed, PointAt { index, node: first, side, s }, out);
            }
            Feature::Zone { start, end: end_s } => {
                zone_violations(problem, placed, &ZoneAt { index, first, end, start, end_s }, out);
            }
        }
    }
    sags(placed.structure, out);
    out.sort_by(|a, b| b.severity.total_cmp(&a.severity));
}

/// Penetration of either obstacle, at nodes and between them.
fn penetrations(placed: &Placed<'_>, out: &mut Vec<Violation>) {
    let (nodes, system, tol) = (placed.nodes, placed.system, placed.tol);
    for (e, d) in system.elements.iter().enumerate() {
        if d.resting.is_some() {
            continue;
        }
        for side in [Side::Ground, Side::Roof] {
            if let Some((t, depth)) = penetration(nodes, system, e, side, tol.height) {
                let s = nodes[e].s + t * d.h;
                out.push(Violation { severity: depth / tol.height, change: Change::AddPoint { s, side } });
            }
        }
    }
}

/// A contact point of the structure: its feature index, node, obstacle and arc length.
#[derive(Clone, Copy)]
struct PointAt {
    index: usize,
    node: usize,
    side: Side,
    s: f64,
}

/// A point must push, a tip must not turn into the obstacle, and an interior point must
/// curve away from the ground (by the peel curvature on an adhesive one).
fn point_violations(problem: &ShapeProblem, placed: &Placed<'_>, point: PointAt, out: &mut Vec<Violation>) {
    let (system, tol) = (placed.system, placed.tol);
    let PointAt { index: fi, node: i, side, s } = point;
    let last = placed.last();
    let push = system.reaction(2 * i) * side.sign();
    if push < -tol.force {
        out.push(Violation { severity: -push / tol.force, change: Change::Remove { index: fi } });
        return;
    }
    if i == 0 || i == last {
        tip_violation(placed, point, out);
        return;
    }
    let nodes = placed.nodes;
    let bend = 0.5 * (bend_at(nodes, system, i - 1, i, side) + bend_at(nodes, system, i, i, side));
    let flatten = curving_in(placed, point, bend).or_else(|| peel_deficit(placed, point, bend));
    if let Some(severity) = flatten {
        let l = problem.length;
        let h_near = system.elements[i - 1].h.min(system.elements[i].h);
        let half = tol.merge_gap.min(0.25 * h_near).min(s).min(l - s);
        out.push(Violation { severity, change: Change::Flatten { index: fi, half } });
    }
}

/// A tip must not turn into the obstacle: one that does on the ground lies down flat.
fn tip_violation(placed: &Placed<'_>, point: PointAt, out: &mut Vec<Violation>) {
    let (system, tol, last) = (placed.system, placed.tol, placed.last());
    let PointAt { index: fi, node: i, side, .. } = point;
    let orient = side.sign() * if i == 0 { 1.0 } else { -1.0 };
    let into = (system.u[2 * i + 1] - placed.nodes[i].obstacle(side).1) * orient;
    if side == Side::Ground && into < -tol.slope {
        let inner = if i == 0 { 0 } else { last - 1 };
        let length = (0.25 * system.elements[inner].h).min(tol.merge_gap);
        out.push(Violation { severity: -into / tol.slope, change: Change::EndFlat { index: fi, length } });
    }
}

/// A point curving into the ground (w'' < g'') dips in beside itself, over a stretch that
/// shrinks with the cube of w'': the true contact is a zone, but one that matters only where
/// the dip is deeper than the height tolerance. `bend` is `w'' − g''` at the point. The
/// severity of flattening it, if it does.
fn curving_in(placed: &Placed<'_>, point: PointAt, bend: f64) -> Option<f64> {
    let (nodes, system, tol) = (placed.nodes, placed.system, placed.tol);
    let PointAt { node: i, side, .. } = point;
    if side == Side::Ground && bend < 0.0 {
        let depth = [i - 1, i]
            .into_iter()
            .filter_map(|e| penetration(nodes, system, e, side, tol.height))
            .fold(0.0, |m: f64, (_, d)| m.max(d));
        if depth > tol.height {
            return Some(depth / tol.height);
        }
    }
    None
}

/// On an adhesive ground a point curving away by less than the peel curvature lies down into
/// a short zone, whose edges peel at exactly that curvature; resolved where the missing
/// couple would lift the beam by a feature height. The severity of flattening it, if so.
fn peel_deficit(placed: &Placed<'_>, point: PointAt, bend: f64) -> Option<f64> {
    let (system, tol, peel) = (placed.system, placed.tol, placed.peel);
    let PointAt { node: i, side, .. } = point;
    if side != Side::Ground || peel.is_off() {
        return None;
    }
    let el = &system.elements[i];
    let deficit = (el.ei * (peel.curvature(el.ei) - bend)).max(0.0);
    let height = deficit * deficit / (24.0 * el.q.max(LOAD_FLOOR) * el.ei);
    (height > tol.feature_height).then(|| height / tol.feature_height)
}

/// A flat zone of the structure: its feature index, first and last node, and extent (m).
struct ZoneAt {
    index: usize,
    first: usize,
    end: usize,
    start: f64,
    end_s: f64,
}

impl ZoneAt {
    fn len(&self) -> f64 {
        self.end_s - self.start
    }
}

/// A zone must be longer than half the merge gap, straddle no jump in `EI κ` it cannot hold,
/// push with every node and carry no wrong couple at its edges.
fn zone_violations(problem: &ShapeProblem, placed: &Placed<'_>, zone: &ZoneAt, out: &mut Vec<Violation>) {
    if zone.len() < 0.5 * placed.tol.merge_gap && zone.first > 0 && zone.end < placed.last() {
        out.push(Violation { severity: VANISHED_ZONE_SEVERITY, change: Change::Contract { index: zone.index } });
        return;
    }
    jump_cuts(problem, placed, zone, out);
    pulling_nodes(placed, zone, out);
    for (k, inward) in [(zone.first, 1.0), (zone.end, -1.0)] {
        edge_couple(placed, zone, k, inward, out);
    }
}

/// A jump in EIκ inside the zone needs a couple from the ground.
fn jump_cuts(problem: &ShapeProblem, placed: &Placed<'_>, zone: &ZoneAt, out: &mut Vec<Violation>) {
    let (tol, peel) = (placed.tol, placed.peel);
    let (start, zone_end) = (zone.start, zone.end_s);
    for &j in placed.jumps {
        if j > start + tol.min_gap && j < zone_end - tol.min_gap {
            let c = problem.cells[problem.cell_at(j - tol.min_gap)];
            let d = problem.cells[problem.cell_at(j + tol.min_gap)];
            let couple = d.stiffness * d.curvature - c.stiffness * c.curvature;
            // An adhesive ground holds a small jump flat (the force pair pulls on it); the
            // zone's edges still stop at the jump.
            if couple.abs() <= peel.held_jump(c.stiffness.min(d.stiffness)) {
                continue;
            }
            let q = c.load.max(d.load).max(LOAD_FLOOR);
            // The lift it causes is about C² / (96 q EI) high.
            let height = couple * couple / (96.0 * q * c.stiffness.min(d.stiffness));
            if height <= tol.feature_height {
                continue;
            }
            let lift = (2.0 * couple.abs() / q).sqrt();
            // The ground would have to apply the couple as a force pair; the pulling half is
            // impossible, so the beam lifts there: on the left for a counter-clockwise couple,
            // on the right for a clockwise one.
            let (from, to) = if couple > 0.0 { (j - lift, j) } else { (j, j + lift) };
            out.push(Violation {
                severity: height / tol.feature_height,
                change: Change::Cut {
                    index: zone.index,
                    cut_from: from.max(start),
                    cut_to: to.min(zone_end),
                    point_at: None,
                },
            });
        }
    }
}

/// Reactions of the zone's nodes must push.
fn pulling_nodes(placed: &Placed<'_>, zone: &ZoneAt, out: &mut Vec<Violation>) {
    let (tol, last) = (placed.tol, placed.last());
    let (first, end) = (zone.first, zone.end);
    for k in first..=end {
        let push = placed.system.reaction(2 * k);
        // On an adhesive ground an edge may pull on the beam (the force at the tip of the
        // peel front); only its couple decides ([`edge_couple`]).
        let edge = (k == first && first > 0) || (k == end && end < last);
        if edge && !placed.peel.is_off() {
            continue;
        }
        if push < -tol.force {
            let s = placed.nodes[k].s;
            let half = (0.5 * tol.merge_gap).max(0.25 * zone.len().min(4.0 * tol.merge_gap));
            out.push(Violation {
                severity: -push / tol.force,
                change: Change::Cut { index: zone.index, cut_from: s - half, cut_to: s + half, point_at: None },
            });
        }
    }
}

/// The couple at the zone's edge node `k` (`inward` +1 at its start, −1 at its end) beyond
/// what the ground holds there: nothing without adhesion; on an adhesive ground, at a free
/// end or a jump the part it does not hold, at a lift-off edge the residual from the peel
/// couple. `None` when an adhesive edge has no lifted element to read (a NaN).
fn unheld_couple(placed: &Placed<'_>, k: usize, inward: f64, free_end: bool) -> Option<f64> {
    let (system, peel) = (placed.system, placed.peel);
    let couple = system.reaction(2 * k + 1);
    if peel.is_off() {
        return Some(couple);
    }
    let beside = |e: Option<usize>| e.and_then(|e| system.elements.get(e)).map(|d| d.ei);
    let (zone_side, lifted_side) = if inward > 0.0 { (Some(k), k.checked_sub(1)) } else { (k.checked_sub(1), Some(k)) };
    let ei = beside(if free_end { zone_side } else { lifted_side }).unwrap_or(f64::NAN);
    let unheld = if free_end || placed.jump_at(placed.nodes[k].s) {
        peel.excess(couple, inward, ei)
    } else {
        couple - inward * peel.couple(ei)
    };
    (!unheld.is_nan()).then_some(unheld)
}

/// Its free-end couple must vanish; an edge held at a jump must not be pushed outward.
fn edge_couple(placed: &Placed<'_>, zone: &ZoneAt, k: usize, inward: f64, out: &mut Vec<Violation>) {
    let (system, tol, last) = (placed.system, placed.tol, placed.last());
    let free_end = (k == 0 && inward > 0.0) || (k == last && inward < 0.0);
    let s = placed.nodes[k].s;
    let Some(couple) = unheld_couple(placed, k, inward, free_end) else { return };
    if couple.abs() <= tol.couple {
        return;
    }
    let zone_el = &system.elements[if inward > 0.0 { k } else { k - 1 }];
    let q = zone_el.q.max(LOAD_FLOOR);
    // Height of the hump or curl that resolving the couple would give.
    let height = couple * couple / (24.0 * q * zone_el.ei);
    let at_jump = placed.jump_at(s);
    if height <= tol.feature_height && (free_end || at_jump) {
        return;
    }
    // Lift the zone over `a` from the edge inward, leaving a contact point at the edge or not.
    let cut = |a: f64, point_at: Option<f64>| Violation {
        severity: couple.abs() / tol.couple,
        change: Change::Cut {
            index: zone.index,
            cut_from: s.min(s + inward * a),
            cut_to: s.max(s + inward * a),
            point_at,
        },
    };
    let zone_len = zone.len();
    if free_end {
        if couple * inward > 0.0 {
            // The end curls up off the ground over √(2|C|/q).
            out.push(cut((2.0 * couple.abs() / q).sqrt().min(zone_len), None));
        } else {
            // The end curls down: it touches by its tip, the zone starts a floor-beam hump
            // length further in.
            out.push(cut((2.0 * (couple.abs() / q).sqrt()).min(zone_len), Some(s)));
        }
        return;
    }
    // An edge held at a jump in EIκ with a couple pushing it outward cannot grow: it becomes
    // a contact point followed by a lifted hump. Newton moves an edge by C / (R + k a)
    // inward-positive along `inward` for the start edge; outward means the couple's sign
    // opposes `inward`.
    let outward = couple * inward < 0.0;
    if at_jump && outward {
        out.push(cut((2.0 * (couple.abs() / q).sqrt()).min(zone_len), Some(s)));
    }
}

/// A beam sagging into the ground between two neighbouring ground contacts that both curve
/// into it (points to flatten, or zones) lies flat from one to the other: one zone over both
/// is the change, ahead of a new point in the middle (which would only split the sag in two).
fn sags(structure: &Structure, out: &mut Vec<Violation>) {
    let features = &structure.features;
    let flattening = |out: &[Violation], i: usize| {
        matches!(features[i], Feature::Zone { .. })
            || out.iter().any(|v| matches!(v.change, Change::Flatten { index, .. } if index == i))
    };
    for k in 0..out.len() {
        let (Change::AddPoint { s, side: Side::Ground }, severity) = (out[k].change, out[k].severity) else {
            continue;
        };
        let Some(i) = features.iter().rposition(|f| f.end() < s) else { continue };
        let flanked = features.get(i + 1).is_some_and(|f| f.start() > s)
            && features[i].side() == Side::Ground
            && features[i + 1].side() == Side::Ground;
        if flanked && flattening(out, i) && flattening(out, i + 1) {
            out.push(Violation { severity: SAG_PRECEDENCE * severity, change: Change::Unify { index: i } });
        }
    }
}

/// When placement stalls with no condition violated, close neighbours are usually pieces of
/// one flat zone that Newton cannot bring together: suggests unifying each pair of ground
/// features closer than `reach`, nearest first.
pub fn unifications(structure: &Structure, reach: f64, out: &mut Vec<Violation>) {
    for (i, w) in structure.features.windows(2).enumerate() {
        let gap = w[1].start() - w[0].end();
        if gap < reach && w[0].side() == Side::Ground && w[1].side() == Side::Ground {
            out.push(Violation { severity: reach / gap.max(TOUCHING_GAP), change: Change::Unify { index: i } });
        }
    }
    out.sort_by(|a, b| b.severity.total_cmp(&a.severity));
}

/// Applies `change` to a copy of `from` into `to` and normalises it.
pub fn apply(from: &Structure, change: Change, length: f64, tol: &Tolerances, to: &mut Structure) {
    to.features.clear();
    to.features.extend_from_slice(&from.features);
    match change {
        Change::AddPoint { s, side } => {
            // Penetration right next to a contact: that contact is too small; extend it.
            let near = to
                .features
                .iter()
                .position(|f| f.side() == side && s > f.start() - tol.merge_gap && s < f.end() + tol.merge_gap);
            match near {
                Some(i) if side == Side::Ground => {
                    let f = to.features[i];
                    to.features[i] = Feature::Zone { start: f.start().min(s), end: f.end().max(s) };
                }
                _ => to.features.push(Feature::Point { s, side }),
            }
        }
        Change::Remove { index } => {
            to.features.remove(index);
        }
        Change::Flatten { index, half } => {
            let s = to.features[index].start();
            to.features[index] = Feature::Zone { start: (s - half).max(0.0), end: (s + half).min(length) };
        }
        Change::Contract { index } => {
            let f = to.features[index];
            to.features[index] = Feature::Point { s: 0.5 * (f.start() + f.end()), side: Side::Ground };
        }
        Change::EndFlat { index, length: a } => {
            let s = to.features[index].start();
            to.features[index] = if s < 0.5 * length {
                Feature::Zone { start: 0.0, end: a }
            } else {
                Feature::Zone { start: length - a, end: length }
            };
        }
        Change::Unify { index } => {
            let (a, b) = (to.features[index], to.features[index + 1]);
            to.features[index] = Feature::Zone { start: a.start(), end: b.end() };
            to.features.remove(index + 1);
        }
        Change::Cut { index, cut_from, cut_to, point_at } => {
            let f = to.features.remove(index);
            let (a, b) = (f.start(), f.end());
            if cut_from - a >= tol.merge_gap {
                to.features.push(Feature::Zone { start: a, end: cut_from });
            }
            if b - cut_to >= tol.merge_gap {
                to.features.push(Feature::Zone { start: cut_to, end: b });
            }
            if let Some(p) = point_at {
                to.features.push(Feature::Point { s: p, side: Side::Ground });
            }
        }
    }
    to.normalize(tol.merge_gap.min(2.0 * tol.min_gap).max(tol.min_gap));
}
