//! Primal–dual active-set iterations on the nodal contact states.
//!
//! Given a mesh, find which nodes touch which obstacle: free nodes below the ground (or
//! above the roof) come into contact (clamped inside the beam, by the tip at its ends),
//! contacts pulled away from the obstacle are released, beam ends switch between touching by
//! the tip and lying flat. All violations are
//! corrected at once (semismooth Newton: a handful of solves from a warm start); if that does
//! not settle, or a step leaves a rigid motion unsupported, it continues one correction at a
//! time and never releases a contact whose release left the beam unsupported.

use super::mesh::{Node, NodeContact, Side};
use super::problem::ShapeProblem;
use super::system::{ContactModel, System};
use super::tolerances::Tolerances;
use crate::error::{Error, Result};

/// What to change at a node.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Change {
    node: usize,
    to: NodeContact,
    /// Size of the violation in units of its tolerance (for choosing the worst one).
    severity: f64,
}

/// Iterates until the nodal optimality conditions hold. On success `system` holds the
/// solution of the final state; returns the number of solves.
pub fn settle(
    problem: &ShapeProblem,
    nodes: &mut [Node],
    system: &mut System,
    model: ContactModel,
    tol: &Tolerances,
    max_iterations: usize,
) -> Result<usize> {
    const ALL_AT_ONCE: usize = 8;
    let mut changes: Vec<Change> = Vec::new();
    // (node, state before, state after) of the last step, to undo it.
    let mut previous: Vec<(usize, NodeContact, NodeContact)> = Vec::new();
    let mut keep: Vec<usize> = Vec::new(); // releases that would leave the beam unsupported
    let mut one_at_a_time = false;
    for iteration in 0..max_iterations {
        // Only contact states change between iterations: the assembly can be reused.
        let solved = if iteration == 0 {
            system.solve(problem, nodes, model)
        } else {
            system.solve_contacts(problem, nodes, model)
        };
        if solved.is_err() {
            if previous.is_empty() {
                return Err(Error::NoEquilibrium(
                    "nothing holds the beam: no support and no obstacle contact can carry its load".into(),
                ));
            }
            // Undo the last step; forbid the releases it made, go one change at a time.
            for &(i, before, after) in &previous {
                if after == NodeContact::Free {
                    keep.push(i);
                }
                nodes[i].contact = before;
            }
            previous.clear();
            one_at_a_time = true;
            continue;
        }
        find_violations(nodes, system, model, tol, &keep, &mut changes);
        if changes.is_empty() {
            return Ok(iteration + 1);
        }
        if one_at_a_time || iteration >= ALL_AT_ONCE {
            let worst = changes.iter().copied().max_by(|a, b| a.severity.total_cmp(&b.severity)).unwrap();
            changes.clear();
            changes.push(worst);
        }
        previous.clear();
        for ch in &changes {
            previous.push((ch.node, nodes[ch.node].contact, ch.to));
            nodes[ch.node].contact = ch.to;
        }
    }
    Err(Error::NonConvergence(format!(
        "contact states still changing after {max_iterations} active-set iterations ({} nodes)",
        nodes.len()
    )))
}

fn find_violations(
    nodes: &[Node],
    system: &System,
    model: ContactModel,
    tol: &Tolerances,
    keep: &[usize],
    out: &mut Vec<Change>,
) {
    out.clear();
    let last = nodes.len() - 1;
    for (i, node) in nodes.iter().enumerate() {
        if node.support.is_some() {
            continue;
        }
        let end = i == 0 || i == last;
        // +1 at the back end, −1 at the front: orients one-sided slope conditions.
        let end_sign = if i == 0 { 1.0 } else { -1.0 };
        let (w, theta) = (system.u[2 * i], system.u[2 * i + 1]);
        match node.contact {
            NodeContact::Free => {
                let g = node.ground.0;
                let r = node.roof.0;
                let to = |side| if end { NodeContact::Pinned(side) } else { NodeContact::Clamped(side) };
                if w < g - tol.height {
                    out.push(Change { node: i, to: to(Side::Ground), severity: (g - w) / tol.height });
                } else if w > r + tol.height {
                    out.push(Change { node: i, to: to(Side::Roof), severity: (w - r) / tol.height });
                }
            }
            NodeContact::Pinned(side) | NodeContact::Clamped(side) => {
                let push = system.reaction(2 * i) * side.sign();
                if push < -tol.force {
                    if !keep.contains(&i) {
                        out.push(Change { node: i, to: NodeContact::Free, severity: -push / tol.force });
                    }
                    continue;
                }
                if !end || model == ContactModel::Pinned || side == Side::Roof {
                    continue;
                }
                // At an end the obstacle only stops the slope from turning into it.
                let orient = side.sign() * end_sign;
                if node.contact.is_clamped() {
                    let couple = system.reaction(2 * i + 1) * orient;
                    if couple < -tol.couple {
                        out.push(Change { node: i, to: NodeContact::Pinned(side), severity: -couple / tol.couple });
                    }
                } else {
                    let into = (theta - node.obstacle(side).1) * orient;
                    if into < -tol.slope {
                        out.push(Change { node: i, to: NodeContact::Clamped(side), severity: -into / tol.slope });
                    }
                }
            }
        }
    }
}
