//! The adhesive ground against closed forms: a strip peeled off the floor by a lifted end
//! and a pre-curved strip whose ends curl up against the adhesion, each with the peel
//! condition (curvature jump √(2 w b / EI) at the lift-off edge); energy stationarity of the
//! robot's shapes in the contact length; w = 0 giving the old shapes exactly; and the
//! effect's parameter checks.

use inchworm::beam::{
    Cell, ContactKind, ObstacleProfile, Shape, ShapeProblem, ShapeSolver, SolverOptions, Support, SupportKind,
};
use inchworm::effects::{AppliedEffect, EffectStack, ShotContext};
use inchworm::robot::Robot;

const EI: f64 = 5.0382e-3;
const Q: f64 = 0.47083;
/// w b of 0.02 J/m² over a 20 mm strip (J/m).
const GAMMA: f64 = 4e-4;

fn solver() -> ShapeSolver {
    ShapeSolver::new(SolverOptions::default()).unwrap()
}

fn strip(length: f64, kappa: f64, gamma: f64) -> ShapeProblem {
    let cells = vec![Cell { start: 0.0, end: length, stiffness: EI, curvature: kappa, load: Q }];
    let mut p = ShapeProblem::on_flat_ground(length, cells).unwrap();
    p.ground = Some(ObstacleProfile::flat(0.0).unwrap().with_adhesion(gamma).unwrap());
    p
}

/// The lift-off edges of `shape`: (arc length, +1 if the lifted side is before it).
fn edges(shape: &Shape) -> Vec<(f64, f64)> {
    let l = shape.length();
    let mut out = Vec::new();
    for c in shape.contacts().into_iter().filter(|c| c.kind == ContactKind::Zone) {
        if c.start > 0.0 {
            out.push((c.start, 1.0));
        }
        if c.end < l {
            out.push((c.end, -1.0));
        }
    }
    out
}

/// A strip lying on the floor, its back end held at height `h` by a pin: the lifted length
/// `a` solves `EI h = M_a a²/3 + q a⁴/24` (moment `M(s) = P s − q s²/2` with `M(a) = M_a`),
/// and the shape is `w(s) = ∫ₛᵃ (t − s) M(t)/EI dt`.
#[test]
fn a_strip_peeled_by_its_lifted_end_matches_the_closed_form() {
    let (l, h) = (0.5, 0.005);
    for gamma in [0.0, GAMMA, 4.0 * GAMMA] {
        let ma = (2.0 * gamma * EI).sqrt();
        // a² from the quadratic (q/24) x² + (M_a/3) x − EI h = 0.
        let (qa, qb, qc) = (Q / 24.0, ma / 3.0, -EI * h);
        let a = ((-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa)).sqrt();
        let p_force = ma / a + Q * a / 2.0;
        let mut problem = strip(l, 0.0, gamma);
        problem.supports.push(Support { s: 0.0, kind: SupportKind::Pinned, height: h, slope: 0.0 });
        let shape = solver().solve(&problem).unwrap();
        assert!(!shape.stats().approximate, "{:?}", shape.stats());
        let contacts = shape.contacts();
        let zone = contacts.last().unwrap();
        assert!((zone.start - a).abs() < 1e-7, "w b {gamma}: lift-off at {} vs {a}", zone.start);
        assert!((zone.end - l).abs() < 1e-12);
        let w = |s: f64| {
            // ∫ₛᵃ (t − s)(P t − q t²/2) dt / EI
            let f =
                |t: f64| p_force * (t * t * t / 3.0 - s * t * t / 2.0) - Q * (t.powi(4) / 8.0 - s * t * t * t / 6.0);
            (f(a) - f(s)) / EI
        };
        for k in 0..=40 {
            let s = a * k as f64 / 40.0;
            assert!((shape.height(s) - w(s)).abs() < 1e-9, "s {s}: {} vs {}", shape.height(s), w(s));
        }
        // The curvature jumps to √(2 w b / EI) at the edge, and the pin carries P.
        let kappa_a = ma / EI;
        assert!((shape.curvature(a - 1e-9) - kappa_a).abs() < 1e-5 * kappa_a.max(1.0));
        assert!(shape.curvature(a + 1e-9).abs() < 1e-9);
        assert!((shape.point_reactions()[0].0 - p_force).abs() < 1e-8, "{:?}", shape.point_reactions()[0]);
    }
}

/// A uniformly pre-curved strip (κ > 0 curls its ends up): each end curls over
/// `a = √(2 (EI κ − M_a) / q)` with tip height `κ a²/2 − q a⁴/(8 EI)`; below `EI κ = M_a`
/// the adhesion holds it flat.
#[test]
fn curled_ends_lift_off_against_the_adhesion() {
    let l = 0.5;
    let ma = (2.0 * GAMMA * EI).sqrt();
    for kappa in [1.0, 2.0, 2.5] {
        let a = (2.0 * (EI * kappa - ma) / Q).sqrt();
        let tip = kappa * a * a / 2.0 - Q * a.powi(4) / (8.0 * EI);
        let shape = solver().solve(&strip(l, kappa, GAMMA)).unwrap();
        let c = shape.contacts();
        assert_eq!(c.len(), 1, "κ {kappa}: {c:?}");
        assert!((c[0].start - a).abs() < 1e-7 && (c[0].end - (l - a)).abs() < 1e-7, "κ {kappa}: {c:?} vs {a}");
        assert!((shape.height(0.0) - tip).abs() < 1e-9 && (shape.height(l) - tip).abs() < 1e-9);
        assert!((shape.curvature(a - 1e-9) - ma / EI).abs() < 1e-4);
    }
    // Held flat: the end couple EI κ is less than M_a.
    let kappa = 0.9 * ma / EI;
    let shape = solver().solve(&strip(l, kappa, GAMMA)).unwrap();
    let c = shape.contacts();
    assert!(c.len() == 1 && c[0].start == 0.0 && c[0].end == l, "{c:?}");
    assert!(shape.peak().0.abs() < 1e-12);
}

/// The robot with adhesion: every lift-off edge away from a jump of EI κ has the peel
/// curvature on its lifted side.
#[test]
fn the_robots_lift_off_edges_peel() {
    let robot = Robot::default_robot();
    let stack = EffectStack::new(vec![AppliedEffect::parse("adhesion:energy_j_per_m2=0.02").unwrap()]);
    let cases: [[f64; 5]; 5] = [
        [300.0, 258.0, -1292.0, 258.0, 300.0],
        [520.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 520.0, -1500.0, 520.0, 0.0],
        [0.0, 0.0, -1500.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, -1500.0],
    ];
    let mut problem = robot.problem(&cases[0]).unwrap();
    let mut solver = solver();
    for v in cases {
        stack.problem_into(&robot, &v, &ShotContext::default(), &mut problem).unwrap();
        let shape = solver.solve(&problem).unwrap();
        assert!(!shape.stats().approximate, "{v:?}: {:?}", shape.stats());
        let ei = robot.segments[0].stiffness;
        let kappa_a = (2.0 * 0.02 * robot.width / ei).sqrt();
        for (s, before) in edges(&shape) {
            let at_jump = problem.cells.iter().any(|c| (c.end - s).abs() < 1e-5);
            if at_jump {
                continue;
            }
            let lifted = shape.curvature(s - before * 1e-9);
            let flat = shape.curvature(s + before * 1e-9);
            assert!(
                (lifted - flat - kappa_a).abs() < 1e-4,
                "{v:?} edge at {s}: curvature {lifted} lifted, {flat} on the ground, κ_a {kappa_a}"
            );
        }
    }
}

/// The energy with the adhesion term, `Π − γ·(contact length)`, of the lifted-end strip as a
/// function of where it lifts off (the lifted stretch solved as a span pinned at the lift and
/// clamped flat at the edge): stationary and least where the solver puts the edge.
#[test]
fn the_lift_off_edge_makes_the_energy_stationary() {
    let (l, h) = (0.5, 0.005);
    let span_energy = |a: f64| {
        let cells = vec![Cell { start: 0.0, end: a, stiffness: EI, curvature: 0.0, load: Q }];
        let mut p = ShapeProblem::on_flat_ground(a, cells).unwrap();
        p.ground = None;
        p.supports = vec![
            Support { s: 0.0, kind: SupportKind::Pinned, height: h, slope: 0.0 },
            Support { s: a, kind: SupportKind::Clamped, height: 0.0, slope: 0.0 },
        ];
        let shape = solver().solve(&p).unwrap();
        // Composite Simpson on a fine grid (the shape is a quartic per element).
        let n = 4000;
        let f = |s: f64| 0.5 * EI * shape.curvature(s).powi(2) + Q * shape.height(s);
        let dx = a / n as f64;
        let mut sum = f(0.0) + f(a);
        for k in 1..n {
            sum += if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * dx);
        }
        sum * dx / 3.0
    };
    for gamma in [GAMMA, 4.0 * GAMMA] {
        let energy = |a: f64| span_energy(a) - gamma * (l - a);
        let mut problem = strip(l, 0.0, gamma);
        problem.supports.push(Support { s: 0.0, kind: SupportKind::Pinned, height: h, slope: 0.0 });
        let a = solver().solve(&problem).unwrap().contacts().last().unwrap().start;
        let d = 1e-3;
        let (e0, em, ep) = (energy(a), energy(a - d), energy(a + d));
        let slope = (ep - em) / (2.0 * d);
        assert!(slope.abs() < 1e-3 * gamma, "w b {gamma}: dE/da {slope} at a = {a}");
        assert!(e0 < em && e0 < ep, "w b {gamma}: not a minimum: {em} {e0} {ep}");
        // Without the adhesion term the same edge is not stationary: the term is what holds it.
        let plain = (span_energy(a + d) - span_energy(a - d)) / (2.0 * d);
        assert!((plain + gamma).abs() < 1e-3 * gamma, "w b {gamma}: dΠ/da {plain}");
    }
}

/// w = 0 is the plain model exactly, through the effect and through the ground.
#[test]
fn zero_adhesion_gives_the_plain_shapes_exactly() {
    let robot = Robot::default_robot();
    let stack = EffectStack::new(vec![AppliedEffect::parse("adhesion:energy_j_per_m2=0").unwrap()]);
    let mut rng = inchworm::math::Rng::seed_from_u64(11);
    let mut problem = robot.problem(&[0.0; 5]).unwrap();
    let (mut plain, mut sticky) = (solver(), solver());
    for _ in 0..60 {
        let v: Vec<f64> = (0..5).map(|_| rng.range(-1500.0, 500.0)).collect();
        let base = robot.problem(&v).unwrap();
        stack.problem_into(&robot, &v, &ShotContext::default(), &mut problem).unwrap();
        problem.ground = Some(problem.ground.take().unwrap().with_adhesion(0.0).unwrap());
        let (a, b) = (plain.solve(&base).unwrap(), sticky.solve(&problem).unwrap());
        for k in 0..=100 {
            let s = 0.005 * k as f64;
            assert_eq!(a.height(s).to_bits(), b.height(s).to_bits(), "{v:?} at s = {s}");
        }
        assert_eq!(a.contacts(), b.contacts());
    }
}

/// The parameter: negative and non-finite energies are refused, naming it.
#[test]
fn bad_adhesion_energies_are_refused() {
    let robot = Robot::default_robot();
    let mut problem = robot.problem(&[0.0; 5]).unwrap();
    let ctx = ShotContext::default();
    let negative = EffectStack::new(vec![AppliedEffect::parse("adhesion:energy_j_per_m2=-0.01").unwrap()]);
    let e = negative.problem_into(&robot, &[0.0; 5], &ctx, &mut problem).unwrap_err().to_string();
    assert!(e.contains("energy_j_per_m2") && e.contains("negative"), "{e}");
    assert!(AppliedEffect::parse("adhesion:energy_j_per_m2=NaN").is_err());
    let effect = inchworm::effects::by_name("adhesion").unwrap();
    for bad in [f64::NAN, f64::INFINITY] {
        let e = effect.problem(&[bad], &robot, &ctx, &mut problem).unwrap_err().to_string();
        assert!(e.contains("energy_j_per_m2"), "{e}");
    }
    assert!(ObstacleProfile::flat(0.0).unwrap().with_adhesion(-1.0).is_err());
    assert!(ObstacleProfile::flat(0.0).unwrap().with_adhesion(f64::NAN).is_err());
}

/// Random voltages on a plausibly sticky floor: the exact search settles for nearly all
/// (the rest fall back to the approximate nodal solution, which ignores the adhesion).
#[test]
fn random_shapes_on_a_sticky_floor_are_mostly_exact() {
    let robot = Robot::default_robot();
    let stack = EffectStack::new(vec![AppliedEffect::parse("adhesion:energy_j_per_m2=0.02").unwrap()]);
    let mut rng = inchworm::math::Rng::seed_from_u64(3);
    let mut problem = robot.problem(&[0.0; 5]).unwrap();
    let mut solver = solver();
    let mut approximate = 0;
    for _ in 0..200 {
        let v: Vec<f64> = (0..5).map(|_| rng.range(-1500.0, 500.0)).collect();
        stack.problem_into(&robot, &v, &ShotContext::default(), &mut problem).unwrap();
        let shape = solver.solve(&problem).unwrap();
        approximate += shape.stats().approximate as usize;
        assert!(shape.peak().0 >= -1e-9 && shape.total_load() > 0.0);
    }
    assert!(approximate <= 4, "{approximate} of 200 approximate");
}
