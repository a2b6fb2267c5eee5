//! Local geometry of the staggered discretisation.
//!
//! Straight segments of fixed length carry the tangent angle `θ_e` of their midpoint; the
//! nodes between them carry the heights. Near node `j` the rod is reconstructed as circular
//! arcs through the node with its tangent `α_j` and the curvature of each side (from the
//! discrete bending moment); the lowest point of that arc relative to the ground, a closed
//! form in the two segment angles, is what the tangent-point contact constrains.

use super::dual::D2;
use super::mesh::DualCell;

/// The tangent at node `j` from the two segment angles around it, `(θ_{j−1}, θ_j)`.
///
/// The bending moment at the node is `M = EI̅ c − (EIκ)̅` (dual-cell means, `c` the discrete
/// curvature); on each side the rod then curves at `k = κ_side + M / EI_side`, so the
/// tangent is `θ_{j−1} + k_L h_{j−1}/2` from the left and `θ_j − k_R h_j/2` from the right
/// (equal for a uniform section; their mean otherwise). At a curvature jump this is
/// second-order accurate where plain interpolation of the midpoint angles is not.
pub fn tangent(cell: &DualCell, theta: [f64; 2]) -> D2 {
    let (kl, kr) = side_curvatures(cell, theta);
    let left = D2::affine(1.0, 0.0, 0.0, theta) + kl.scale(0.5 * cell.h_left);
    let right = D2::affine(0.0, 1.0, 0.0, theta) + kr.scale(-0.5 * cell.h_right);
    (left + right).scale(0.5)
}

/// Curvatures just left and right of the node, `κ_side + M / EI_side`.
pub fn side_curvatures(cell: &DualCell, theta: [f64; 2]) -> (D2, D2) {
    let c = D2::affine(-1.0 / cell.length, 1.0 / cell.length, 0.0, theta);
    let moment = c.scale(cell.stiffness).offset(-cell.moment);
    let kl = moment.scale(1.0 / cell.stiffness_left).offset(cell.curvature_left);
    let kr = moment.scale(1.0 / cell.stiffness_right).offset(cell.curvature_right);
    (kl, kr)
}

/// The lowest point near node `j` relative to a ground line of angle `φ` through the
/// node, on the arc of the node's tangent and of the curvature on the side where that
/// point lies: `(δ, m)` with `δ = −(α − φ)/k` its arc-length offset from the node and
/// `m = −2 sin²((α − φ)/2) / (k cos φ)` the vertical gap there relative to the node, with
/// derivatives in `(θ_{j−1}, θ_j)`. `None` unless that side curves up (`k > min_curvature`).
pub fn vertex(cell: &DualCell, theta: [f64; 2], phi: f64, min_curvature: f64) -> Option<(f64, D2)> {
    let alpha = tangent(cell, theta).offset(-phi);
    let (kl, kr) = side_curvatures(cell, theta);
    let k = if alpha.v > 0.0 { kl } else { kr };
    if !(k.v > min_curvature) {
        return None;
    }
    Some((-alpha.v / k.v, gap_on_arc(alpha, k, phi)))
}

/// The gap formula of [`vertex`] without the validity check (the caller keeps `k > 0`).
pub fn vertex_gap(cell: &DualCell, theta: [f64; 2], phi: f64) -> D2 {
    let alpha = tangent(cell, theta).offset(-phi);
    let (kl, kr) = side_curvatures(cell, theta);
    gap_on_arc(alpha, if alpha.v > 0.0 { kl } else { kr }, phi)
}

fn gap_on_arc(alpha: D2, k: D2, phi: f64) -> D2 {
    (alpha.scale(0.5).sin().square() * k.recip()).scale(-2.0 / phi.cos())
}

/// Cubic Hermite interpolation on one segment: value at local `τ ∈ [0, 1]` from the end
/// values `a, b` and end derivatives (per unit `τ`) `da, db`.
pub fn hermite(a: f64, b: f64, da: f64, db: f64, t: f64) -> f64 {
    let t2 = t * t;
    let t3 = t2 * t;
    (1.0 - 3.0 * t2 + 2.0 * t3) * a + (t - 2.0 * t2 + t3) * da + (3.0 * t2 - 2.0 * t3) * b + (t3 - t2) * db
}

/// Derivative in `τ` of [`hermite`].
pub fn hermite_slope(a: f64, b: f64, da: f64, db: f64, t: f64) -> f64 {
    let t2 = t * t;
    (-6.0 * t + 6.0 * t2) * a + (1.0 - 4.0 * t + 3.0 * t2) * da + (6.0 * t - 6.0 * t2) * b + (3.0 * t2 - 2.0 * t) * db
}

/// Local coordinates in `(0, 1)` where the Hermite cubic has a stationary point.
pub fn hermite_stationary(a: f64, b: f64, da: f64, db: f64) -> [Option<f64>; 2] {
    // p'(t) = A t² + B t + C.
    let qa = 6.0 * a + 3.0 * da - 6.0 * b + 3.0 * db;
    let qb = -6.0 * a - 4.0 * da + 6.0 * b - 2.0 * db;
    let qc = da;
    let inside = |t: f64| if t > 0.0 && t < 1.0 { Some(t) } else { None };
    let scale = qa.abs().max(qb.abs()).max(qc.abs());
    if scale == 0.0 {
        return [None, None];
    }
    if qa.abs() <= 1e-12 * scale {
        return if qb != 0.0 { [inside(-qc / qb), None] } else { [None, None] };
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return [None, None];
    }
    let r = disc.sqrt();
    // Stable roots: q = −(B + sign(B) √disc)/2, t₁ = q/A, t₂ = C/q.
    let q = -0.5 * (qb + qb.signum() * r);
    let t1 = q / qa;
    let t2 = if q != 0.0 { qc / q } else { t1 };
    [inside(t1), inside(t2)]
}
