//! The structure stage of a cold start: which regions touch.
//!
//! From the beam lying flat on the ground, active-set iterations on the nodal obstacle
//! problem (heights bounded at nodes, slopes free: a convex QP with a unique solution) find
//! the contacts to within a mesh spacing. Runs of three or more touching nodes are flat
//! zones, single ones contact points; a pair is a contact point between the two when the beam
//! dips sharply there, a short zone when it sags no more than an element under its own
//! weight between two pins.

use super::active_set::settle;
use super::features::{Feature, Structure};
use super::mesh::{Node, NodeContact, Side};
use super::problem::ShapeProblem;
use super::system::{ContactModel, System};
use super::tolerances::Tolerances;
use crate::error::Result;

/// Solves the nodal obstacle problem on `nodes` (base nodes) and reads the structure off it.
/// The active-set iterations start from the beam lying flat, or, with `start`, from the
/// nodes inside its features touching (a nearby solution's structure: the problem is convex
/// without adhesion, so the start only decides how many iterations it takes).
pub fn find_structure(
    problem: &ShapeProblem,
    nodes: &mut [Node],
    system: &mut System,
    tol: &Tolerances,
    max_iterations: usize,
    start: Option<&Structure>,
) -> Result<Structure> {
    match start {
        Some(structure) => touch_inside(structure, nodes),
        None if problem.ground.is_some() => {
            for n in nodes.iter_mut() {
                if n.support.is_none() {
                    n.contact = NodeContact::Pinned(Side::Ground);
                }
            }
        }
        None => nodes.iter_mut().for_each(|n| n.contact = NodeContact::Free),
    }
    settle(problem, nodes, system, ContactModel::Pinned, tol, max_iterations)?;
    let mut features = Vec::new();
    let n = nodes.len();
    let mut i = 0;
    while i < n {
        let Some(side) = nodes[i].contact.side() else {
            i += 1;
            continue;
        };
        let mut j = i;
        while j + 1 < n && nodes[j + 1].contact.side() == Some(side) {
            j += 1;
        }
        if side == Side::Roof || j == i {
            for k in i..=j {
                features.push(Feature::Point { s: nodes[k].s, side });
            }
        } else if j == i + 1 {
            let fa = system.u[2 * i + 1] - nodes[i].ground.1;
            let fb = system.u[2 * j + 1] - nodes[j].ground.1;
            let d = &system.elements[i];
            let sag = d.q.abs() * d.h * d.h / (12.0 * d.ei);
            if fa < -tol.slope && fb > tol.slope && (fb - fa) / d.h > 4.0 * sag {
                features.push(Feature::Point { s: nodes[i].s + d.h * (-fa) / (fb - fa), side });
            } else {
                features.push(Feature::Zone { start: nodes[i].s, end: nodes[j].s });
            }
        } else {
            features.push(Feature::Zone { start: nodes[i].s, end: nodes[j].s });
        }
        i = j + 1;
    }
    let mut s = Structure { features };
    s.normalize(tol.min_gap);
    Ok(s)
}

/// Pins the unsupported nodes inside a feature of `structure` (a zone's span, the node
/// nearest a point) to its obstacle and frees the others.
fn touch_inside(structure: &Structure, nodes: &mut [Node]) {
    for n in nodes.iter_mut() {
        n.contact = NodeContact::Free;
    }
    for f in &structure.features {
        let touching = NodeContact::Pinned(f.side());
        match *f {
            Feature::Point { s, .. } => {
                let i = super::mesh::nearest(nodes, s);
                nodes[i].contact = touching;
            }
            Feature::Zone { start, end } => {
                for n in nodes.iter_mut().filter(|n| n.s >= start && n.s <= end) {
                    n.contact = touching;
                }
            }
        }
    }
    for n in nodes.iter_mut().filter(|n| n.support.is_some()) {
        n.contact = NodeContact::Free;
    }
}

#[cfg(test)]
mod tests {
    use crate::beam::{Shape, ShapeSolver, SolverOptions};
    use crate::robot::Robot;

    /// A cold solve whose structure stages start from a nearby shape's contacts finds the
    /// shape the cold solve from flat finds; with the option off it is the cold solve from
    /// flat, bit for bit. (Its cost is measured, not asserted: on these shapes the first
    /// stage settles from flat as fast; the saving is on the finer stages.)
    #[test]
    fn cold_solve_near_a_shape_finds_the_same_shape() {
        let robot = Robot::default_robot();
        let voltages = [[520.0, 520.0, -1500.0, 520.0, 520.0], [-300.0, 400.0, -1000.0, 200.0, 500.0]];
        for options in [SolverOptions::default(), SolverOptions { cold_from_current: false, ..Default::default() }] {
            let mut solver = ShapeSolver::new(options).unwrap();
            for v in voltages {
                let near_v: Vec<f64> = v.iter().map(|x| 0.9 * x).collect();
                let near = solver.solve(&robot.problem(&near_v).unwrap()).unwrap();
                let problem = robot.problem(&v).unwrap();
                let (mut flat, mut from_near) = (Shape::default(), Shape::default());
                solver.solve_cold_into(&problem, &mut flat).unwrap();
                solver.solve_cold_near(&problem, &near, &mut from_near).unwrap();
                let (a, b) = (flat.stats(), from_near.stats());
                assert!(!a.approximate && !b.approximate, "{a:?} {b:?}");
                for i in 0..=100 {
                    let s = robot.length() * i as f64 / 100.0;
                    let (wa, wb) = (flat.height(s), from_near.height(s));
                    if options.cold_from_current {
                        assert!((wa - wb).abs() < 1e-9, "{v:?} at s = {s}: {wa} vs {wb}");
                    } else {
                        assert_eq!(wa.to_bits(), wb.to_bits(), "{v:?} at s = {s}");
                    }
                }
            }
        }
    }
}
