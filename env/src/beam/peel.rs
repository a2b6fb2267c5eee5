//! The lift-off condition of an adhesive ground.
//!
//! Without adhesion the beam leaves a flat contact zone smoothly: the edge carries no couple
//! (`w'' = g''` on the lifted side). A ground that holds the beam with an adhesion energy
//! `γ = w b` per unit length of contact (J/m) makes the equilibrium minimise
//! `Π − γ·(contact length)`; stationarity in an edge position is the peeling (Griffith)
//! condition `M²/(2 EI) = γ`: the edge carries the couple `M_a = √(2 γ EI)`, a jump of the
//! curvature to `κ_a = M_a / EI` on the lifted side, concave up. Where the beam comes off at
//! a free end, or at a jump of `EI κ` that a flat zone cannot cross, the edge stays put
//! until its couple exceeds `M_a` (peeling in, curling up at a free end) or `2 M_a` the other
//! way (a contact point at the edge with a pinned–clamped hump behind it, whose edge
//! curvature is half the couple's); a tangent point whose curvature is below `κ_a` lies down
//! into a short zone; a flat zone carries a jump of `EI κ` up to `2√3 M_a`. At γ = 0 every
//! condition is the plain one.

use super::problem::ShapeProblem;

/// The adhesion of the ground, as the couple lift-off edges must carry.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peel {
    /// Adhesion energy per unit length of contact (J/m).
    energy: f64,
}

impl Peel {
    /// The peel condition of a ground with adhesion energy `energy` per unit length (J/m).
    pub fn with_energy(energy: f64) -> Peel {
        Peel { energy }
    }

    /// The peel condition of `problem`'s ground (none without a ground).
    pub fn of(problem: &ShapeProblem) -> Peel {
        Peel { energy: problem.ground.as_ref().map_or(0.0, |g| g.adhesion()) }
    }

    /// True without adhesion (every condition is the plain one).
    #[inline]
    pub fn is_off(&self) -> bool {
        self.energy == 0.0
    }

    /// Adhesion energy per unit length of contact (J/m).
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// The couple `√(2 γ EI)` an edge of bending stiffness `ei` carries while it peels (N·m).
    #[inline]
    pub fn couple(&self, ei: f64) -> f64 {
        if self.is_off() {
            0.0
        } else {
            (2.0 * self.energy * ei).sqrt()
        }
    }

    /// The curvature jump `√(2 γ / EI)` at a peeling edge (1/m).
    #[inline]
    pub fn curvature(&self, ei: f64) -> f64 {
        if self.is_off() {
            0.0
        } else {
            (2.0 * self.energy / ei).sqrt()
        }
    }

    /// The largest jump of `EI κ` a flat zone carries across (N·m), `2√3 M_a` at the lower
    /// stiffness `ei`: a bigger one opens a bubble (the smallest has its edges at distances
    /// 1 and 2 − √3 ≈ 0.27 from the jump, both peeling). Zero without adhesion.
    pub fn held_jump(&self, ei: f64) -> f64 {
        2.0 * 3f64.sqrt() * self.couple(ei)
    }

    /// The part of the ground's couple `couple` on the end node of a zone that the adhesion
    /// does not hold, with the couple's sign, where the zone cannot move out: at a free end
    /// of the beam, or at a jump of `EI κ` it cannot cross. `inward` is +1 at a zone start,
    /// −1 at its end, `ei` the stiffness beside the edge. The end is held while the couple,
    /// inward-positive, lies in `[−2 M_a, M_a]`: above, the beam peels in (curling up at a
    /// free end); below, it touches at the edge and a hump opens behind it (a pinned–clamped
    /// hump whose edge curvature is half the couple's). Without adhesion nothing is held.
    pub fn excess(&self, couple: f64, inward: f64, ei: f64) -> f64 {
        if self.is_off() {
            return couple;
        }
        let held = if couple * inward > 0.0 { self.couple(ei) } else { 2.0 * self.couple(ei) };
        couple.signum() * (couple.abs() - held).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_peel_couple_is_the_griffith_one() {
        let p = Peel { energy: 4e-4 };
        let ei = 5e-3;
        let m = p.couple(ei);
        assert!((m * m / (2.0 * ei) - 4e-4).abs() < 1e-15);
        assert!((p.curvature(ei) * ei - m).abs() < 1e-15);
        assert_eq!(p.excess(0.5 * m, 1.0, ei), 0.0);
        assert!((p.excess(3.0 * m, 1.0, ei) - 2.0 * m).abs() < 1e-15);
        assert!((p.excess(-3.0 * m, 1.0, ei) + m).abs() < 1e-15);
        let off = Peel::default();
        assert_eq!((off.couple(ei), off.curvature(ei), off.excess(-0.3, 1.0, ei)), (0.0, 0.0, -0.3));
    }
}
