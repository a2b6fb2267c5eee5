//! Friction anchoring during a quasi-static change of shape (MODEL.md, "Friction,
//! anchoring and the gait").
//!
//! While the shape changes, each contact point `i` slides horizontally by
//! `Δx_i = ΔX(s_i) + Δu₀`: `ΔX` is the change of its distance from the back end, `Δu₀` the
//! rigid shift of the whole robot. Coulomb friction makes `Δu₀` minimise
//! `Σ μ_i N_i |Δx_i|`, so `Δu₀ = −(weighted median of ΔX(s_i), weights μ_i N_i)`: the median
//! contact sticks. With two contact groups, the one with the larger `μN` anchors. When the
//! weights on either side of the median are nearly equal and the candidate motions differ,
//! the anchor is *ambiguous*: a small change of friction would pick the other one.

use super::fidelity::Geometry;
use crate::beam::contact::ContactLoad;
use crate::robot::Friction;

/// One piece of the normal-force distribution: where it acts, its friction weight `μ N`, and
/// how far that material point moves relative to the back end during the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Atom {
    /// Arc length (m).
    pub s: f64,
    /// `μ N` (N).
    pub weight: f64,
    /// `ΔX(s)` (m).
    pub dx: f64,
}

/// The outcome of anchoring one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// The rigid shift `Δu₀` of the robot (m): the back end moves by this much.
    pub shift: f64,
    /// Arc length of the contact that sticks (m).
    pub s: f64,
    /// True if a near-tie in `μ N` would change the motion.
    pub ambiguous: bool,
    /// How much the shift would change if the near-tie went the other way (m): the spread
    /// of the motions within the tie band around the median. 0 when unambiguous.
    pub spread: f64,
    /// The friction weight of the group that sticks with the median (every contact moving
    /// with it within `eps`), per arc length of its heaviest member: `(s, weight)`.
    pub group: (f64, f64),
}

/// Anchors a step from its atoms (reordered in place). `tie` is the share of the total weight
/// within which the median counts as a near-tie (e.g. 0.05); motions closer than `eps` (m)
/// count as equal. With no weight at all nothing can hold the robot: the shift is 0 and the
/// result is ambiguous.
pub fn anchor(atoms: &mut [Atom], tie: f64, eps: f64) -> Anchor {
    for a in atoms.iter_mut() {
        if !(a.weight > 0.0) {
            a.weight = 0.0; // a pulling or NaN weight carries no friction
        }
    }
    let total: f64 = atoms.iter().map(|a| a.weight).sum();
    if atoms.is_empty() || !(total > 0.0) {
        return Anchor { shift: 0.0, s: 0.0, ambiguous: true, spread: 0.0, group: (0.0, 0.0) };
    }
    atoms.sort_by(|a, b| a.dx.total_cmp(&b.dx));
    let at = |fraction: f64| -> &Atom {
        let target = fraction * total;
        let mut acc = 0.0;
        for a in atoms.iter() {
            acc += a.weight;
            if acc >= target {
                return a;
            }
        }
        &atoms[atoms.len() - 1]
    };
    let median = *at(0.5);
    let (lo, hi) = (at(0.5 - tie).dx, at(0.5 + tie).dx);
    let spread = if (hi - lo).abs() > eps { (hi - lo).abs() } else { 0.0 };
    // The contacts moving with the median stick together; name the group by its heaviest.
    let mut group = (median.s, 0.0);
    let mut heaviest = 0.0;
    for a in atoms.iter().filter(|a| (a.dx - median.dx).abs() <= eps) {
        group.1 += a.weight;
        if a.weight > heaviest {
            heaviest = a.weight;
            group.0 = a.s;
        }
    }
    Anchor { shift: -median.dx, s: median.s, ambiguous: spread > 0.0, spread, group }
}

/// How much the contact that sticks switches inside a move. `atoms[..old]` carry the
/// weights of the move's start, the rest those of its end (the same motions, as the
/// simulator builds them). Returns the distance (m) between the motions the start's weights
/// alone and the end's alone make stick, when it exceeds `eps`: the most the trapezoid
/// blend of the two can be off. `None` when both ends anchor the same motion or one end
/// carries no weight. `scratch` is a reused buffer.
pub fn switch_jump(atoms: &[Atom], old: usize, eps: f64, scratch: &mut Vec<Atom>) -> Option<f64> {
    let mut one_end =
        |start: bool| -> Option<f64> {
            scratch.clear();
            scratch.extend(atoms.iter().enumerate().map(|(i, a)| Atom {
                weight: if (i < old) == start && a.weight > 0.0 { a.weight } else { 0.0 },
                ..*a
            }));
            let total: f64 = scratch.iter().map(|a| a.weight).sum();
            (total > 0.0).then(|| anchor(scratch, 0.0, eps).shift)
        };
    let jump = (one_end(true)? - one_end(false)?).abs();
    (jump > eps).then_some(jump)
}

/// Contact motions closer than this (m) are one motion: the anchoring's ties, the switch
/// test, and which contacts moved with the rigid shift (round-off of `x(s)`, far below the
/// micrometre of the simulator's switch tolerance).
pub const SAME_MOTION: f64 = 1e-9;
/// A run of loads of one flat contact moves as one atom when the motions of its two ends
/// agree to this (m): the zone lies flat in both shapes, so its points move together.
const RIGID_RUN: f64 = 1e-12;

/// The atoms of a move from the shape `old` to the shape `new` (both of one model): the
/// contact loads of `old`, then those of `new`, each with half its friction weight (a
/// trapezoid rule in time) and the motion `x_new(s) − x_old(s)` of its material point.
/// Fills `atoms` (and uses `loads` as scratch); returns how many atoms come from `old`.
pub(crate) fn move_atoms(
    (old, new): (&dyn Geometry, &dyn Geometry),
    friction: &Friction,
    loads: &mut Vec<ContactLoad>,
    atoms: &mut Vec<Atom>,
) -> usize {
    atoms.clear();
    let mut old_atoms = 0;
    for from_old in [true, false] {
        if from_old {
            old.loads(loads)
        } else {
            new.loads(loads)
        }
        // Loads of one contact in one friction zone move together when the contact lies
        // flat in both shapes: one atom then, checked at the group's two ends.
        let mut i = 0;
        while i < loads.len() {
            let (c, zone) = (loads[i].contact, friction.zone_at(loads[i].s));
            let mut j = i + 1;
            while j < loads.len() && loads[j].contact == c && friction.zone_at(loads[j].s) == zone {
                j += 1;
            }
            let mu = friction.mu_at(loads[i].s);
            let dx = |s: f64| new.x_at(s) - old.x_at(s);
            let (d0, d1) = (dx(loads[i].s), dx(loads[j - 1].s));
            if j - i > 2 && (d0 - d1).abs() <= RIGID_RUN {
                let normal: f64 = loads[i..j].iter().map(|l| l.normal.max(0.0)).sum();
                atoms.push(Atom { s: loads[i].s, weight: 0.5 * mu * normal, dx: d0 });
            } else {
                for l in &loads[i..j] {
                    let d = if l.s == loads[i].s { d0 } else { dx(l.s) };
                    atoms.push(Atom { s: l.s, weight: 0.5 * mu * l.normal.max(0.0), dx: d });
                }
            }
            i = j;
        }
        if from_old {
            old_atoms = atoms.len();
        }
    }
    old_atoms
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heavier_group_sticks() {
        // Back film (μ 4, N 0.1) moving +1 mm, front film (μ 4, N 0.13) not moving.
        let mut atoms = vec![Atom { s: 0.01, weight: 0.4, dx: 1e-3 }, Atom { s: 0.49, weight: 0.52, dx: 0.0 }];
        let a = anchor(&mut atoms, 0.05, 1e-9);
        assert_eq!(a.shift, 0.0);
        assert_eq!(a.s, 0.49);
        assert!(!a.ambiguous);
        let mut atoms = vec![Atom { s: 0.01, weight: 0.6, dx: 1e-3 }, Atom { s: 0.49, weight: 0.52, dx: 0.0 }];
        let a = anchor(&mut atoms, 0.05, 1e-9);
        assert_eq!(a.shift, -1e-3);
        assert_eq!(a.s, 0.01);
    }

    #[test]
    fn a_near_tie_is_flagged() {
        let mut atoms = vec![Atom { s: 0.01, weight: 0.50, dx: 1e-3 }, Atom { s: 0.49, weight: 0.51, dx: 0.0 }];
        assert!(anchor(&mut atoms, 0.05, 1e-9).ambiguous);
        // Equal motions are never ambiguous, whatever the weights.
        let mut atoms = vec![Atom { s: 0.01, weight: 0.50, dx: 0.0 }, Atom { s: 0.49, weight: 0.51, dx: 0.0 }];
        assert!(!anchor(&mut atoms, 0.05, 1e-9).ambiguous);
    }

    #[test]
    fn a_switch_inside_a_move_is_measured() {
        // Back group heavier at the start, front group at the end: the blend is off by up
        // to the difference of their motions.
        let atoms = [
            Atom { s: 0.01, weight: 0.6, dx: 1e-3 },
            Atom { s: 0.49, weight: 0.4, dx: 0.0 },
            Atom { s: 0.01, weight: 0.2, dx: 1e-3 },
            Atom { s: 0.49, weight: 0.8, dx: 0.0 },
        ];
        let jump = switch_jump(&atoms, 2, 1e-9, &mut Vec::new()).unwrap();
        assert!((jump - 1e-3).abs() < 1e-15);
        // The same group heavier at both ends: no switch.
        let same = [atoms[0], atoms[1], Atom { weight: 0.7, ..atoms[2] }, Atom { weight: 0.3, ..atoms[3] }];
        assert!(switch_jump(&same, 2, 1e-9, &mut Vec::new()).is_none());
        // An end without contact weight cannot tell.
        let lifted = [atoms[0], atoms[1], Atom { weight: 0.0, ..atoms[2] }, Atom { weight: -1.0, ..atoms[3] }];
        assert!(switch_jump(&lifted, 2, 1e-9, &mut Vec::new()).is_none());
    }

    #[test]
    fn nothing_to_hold_on_to() {
        let mut atoms: Vec<Atom> = vec![];
        let a = anchor(&mut atoms, 0.05, 1e-9);
        assert!(a.ambiguous && a.shift == 0.0);
    }
}
