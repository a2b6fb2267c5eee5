//! Unit tests of the kernels: derivatives against finite differences, the banded LU
//! against a dense product, the arc formulas against quadrature.

use super::band::BandLu;
use super::dual::D2;
use super::element::{hermite, hermite_slope, hermite_stationary, side_curvatures, tangent, vertex, vertex_gap};
use super::mesh::DualCell;

fn fd_check(f: impl Fn([f64; 2]) -> D2, at: [f64; 2], tol: f64) {
    let d = f(at);
    let eps = 1e-6;
    for k in 0..2 {
        let mut p = at;
        let mut m = at;
        p[k] += eps;
        m[k] -= eps;
        let (fp, fm) = (f(p), f(m));
        let g = (fp.v - fm.v) / (2.0 * eps);
        assert!((g - d.g[k]).abs() <= tol * (1.0 + g.abs()), "gradient {k}: {g} vs {}", d.g[k]);
        for l in 0..2 {
            let h = (fp.g[l] - fm.g[l]) / (2.0 * eps);
            assert!((h - d.h[k][l]).abs() <= tol * (1.0 + h.abs()), "hessian {k}{l}: {h} vs {}", d.h[k][l]);
        }
    }
}

fn cell(hl: f64, hr: f64, kl: f64, kr: f64, eil: f64, eir: f64) -> DualCell {
    let length = 0.5 * (hl + hr);
    DualCell {
        length,
        stiffness: 0.5 * (eil * hl + eir * hr) / length,
        moment: 0.5 * (eil * kl * hl + eir * kr * hr) / length,
        h_left: hl,
        h_right: hr,
        stiffness_left: eil,
        stiffness_right: eir,
        curvature_left: kl,
        curvature_right: kr,
    }
}

#[test]
fn vertex_gap_derivatives_match_finite_differences() {
    let c = cell(0.0017, 0.0021, 1.0, 3.0, 5e-3, 6e-3);
    for at in [[-0.002, 0.001], [-0.2, 0.25], [0.05, 0.09], [0.01, 0.02]] {
        fd_check(|t| vertex_gap(&c, t, 0.03), at, 1e-6);
        fd_check(|t| tangent(&c, t), at, 1e-9);
    }
}

#[test]
fn tangent_is_exact_across_a_curvature_jump() {
    // A rod bent at k_L left of the node and k_R = k_L + (κ_R − κ_L) right of it (uniform EI,
    // continuous moment): the midpoint angles are α ∓ k h/2.
    let (h, alpha, k_l, jump) = (0.002, 0.03, 1.5, 4.0);
    let c = cell(h, h, 0.0, jump, 5e-3, 5e-3);
    let th = [alpha - k_l * h / 2.0, alpha + (k_l + jump) * h / 2.0];
    assert!((tangent(&c, th).v - alpha).abs() < 1e-15);
    let (kl, kr) = side_curvatures(&c, th);
    assert!((kl.v - k_l).abs() < 1e-12 && (kr.v - k_l - jump).abs() < 1e-12);
}

#[test]
fn vertex_is_the_lowest_point_of_the_nodes_arc() {
    // Arc through the node with tangent α = −0.001 and curvature 2: lowest at δ = −α/2.
    let h = 0.002;
    let k = 2.0;
    let alpha = -0.001;
    let c = cell(h, h, 0.0, 0.0, 1.0, 1.0);
    let th = [alpha - k * h / 2.0, alpha + k * h / 2.0];
    let (d, g) = vertex(&c, th, 0.0, 1e-9).unwrap();
    assert!((d - 0.0005).abs() < 1e-15);
    let brute = (0..=10000)
        .map(|i| {
            let u = d * i as f64 / 1e4;
            ((alpha + k * u).cos() - alpha.cos()) / -k
        })
        .fold(f64::INFINITY, f64::min);
    assert!((brute - g.v).abs() < 1e-15, "{brute} vs {}", g.v);
    assert!(vertex(&c, [0.1, 0.05], 0.0, 1e-9).is_none());
}

#[test]
fn hermite_stationary_points_are_found() {
    // p(t) = t² − t on [0,1] as a Hermite: a = 0, b = 0, p'(0) = −1, p'(1) = 1.
    let r = hermite_stationary(0.0, 0.0, -1.0, 1.0);
    assert_eq!(r.iter().flatten().count(), 1);
    let t = r.iter().flatten().next().unwrap();
    assert!((t - 0.5).abs() < 1e-14);
    assert!((hermite(0.0, 0.0, -1.0, 1.0, 0.5) + 0.25).abs() < 1e-15);
    assert!((hermite_slope(0.0, 0.0, -1.0, 1.0, 0.25) + 0.5).abs() < 1e-15);
}

#[test]
fn banded_lu_solves_an_indefinite_system_with_zero_diagonal() {
    // Any bandwidths, and the elastica's (4, 4), which has its own factorisation.
    for (n, kl, ku) in [(23, 3, 2), (23, 4, 4), (9, 4, 4)] {
        let mut a = BandLu::default();
        a.reset(n, kl, ku);
        for i in 0..n {
            for j in i.saturating_sub(kl)..=(i + ku).min(n - 1) {
                let v = if i == j {
                    if i % 3 == 1 {
                        0.0
                    } else {
                        1.0 + i as f64 * 0.1
                    }
                } else {
                    ((i * 7 + j * 3) % 5) as f64 - 2.0
                };
                a.add(i, j, v);
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).cos()).collect();
        let mut b: Vec<f64> = (0..n).map(|i| (0..n).map(|j| a.get(i, j) * x[j]).sum()).collect();
        a.factor(1e-14).unwrap();
        a.solve(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-10, "({n}, {kl}, {ku}) {i}: {} vs {}", b[i], x[i]);
        }
    }
    let mut s = BandLu::default();
    s.reset(2, 1, 1);
    s.add(0, 0, 1.0);
    s.add(0, 1, 2.0);
    s.add(1, 0, 2.0);
    s.add(1, 1, 4.0);
    assert!(s.factor(1e-12).is_err());
}

#[test]
fn flat_start_with_penalty_phases_reaches_the_same_shapes() {
    use super::{mesh::Mesh, solver, ElasticaOptions};
    let robot = crate::robot::Robot::default_robot();
    let opts = ElasticaOptions::default();
    for v in [
        [300.0, 258.0, -1292.0, 258.0, 300.0],
        [520.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 520.0, -1500.0, 520.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, -1500.0],
        [1000.0, 1000.0, -3000.0, 1000.0, 1000.0],
    ] {
        let p = robot.problem(&v).unwrap();
        let mesh = Mesh::build(&p, opts.segments).unwrap();
        let a = solver::solve(&p, &mesh, false, &opts, (None, None), solver::ColdStart::SmallSlope).unwrap();
        let b = solver::solve(&p, &mesh, false, &opts, (None, None), solver::ColdStart::Penalty).unwrap();
        let d = a.y().iter().zip(b.y()).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(d < 1e-10, "{v:?}: {d}");
        assert!(b.iterations() > a.iterations(), "{v:?}: {} vs {}", b.iterations(), a.iterations());
    }
}

#[test]
fn newton_matrix_is_the_jacobian_of_the_residual() {
    use super::shape::NodeStatus;
    use super::system::{assemble, GroundAt, Linearization, NodeAngle, NodeRow, State, Workspace};
    use super::{mesh::Mesh, solve_elastica, ElasticaOptions};
    let robot = crate::robot::Robot::default_robot();
    // Flat zones, tangent points at a curvature jump, and point loads and couples.
    let mut p = robot.problem(&[0.0, 520.0, -1500.0, 520.0, 0.0]).unwrap();
    p.point_loads.push(crate::beam::PointLoad { s: 0.23, force_down: 0.05, couple_ccw: 0.002 });
    let opts = ElasticaOptions { segments: 60, ..ElasticaOptions::default() };
    let shape = solve_elastica(&p, &opts, None).unwrap();
    let mesh = Mesh::build(&p, opts.segments).unwrap();
    let n = mesh.nodes();
    assert!(shape.status.contains(&NodeStatus::Vertex) && shape.status.contains(&NodeStatus::Contact));
    let rows: Vec<NodeRow> = shape
        .status
        .iter()
        .map(|s| if *s == NodeStatus::Contact { NodeRow::Held(0.0) } else { NodeRow::Free })
        .collect();
    let angles = vec![NodeAngle::Free; n];
    let ground = GroundAt { height: vec![0.0; n], angle: vec![0.0; n] };
    let mut state: State = shape.state.clone();
    // Off the solution, so that every term of the residual is alive.
    for (i, t) in state.theta.iter_mut().enumerate() {
        *t += 0.01 * (i as f64 * 0.7).sin();
    }
    for (i, v) in state.shear.iter_mut().enumerate() {
        *v += 0.01 * (i as f64 * 0.3).cos();
    }
    for mu in state.vertex.iter_mut().flatten() {
        *mu += 0.02;
    }
    let mut ws = Workspace::default();
    let at = Linearization { mesh: &mesh, state: &state, rows: &rows, angles: &angles, gauge: None, ground: &ground };
    assemble(&at, &mut ws);
    let (jac, base, rhs0) = (ws.lu.clone(), ws.base.clone(), ws.rhs.clone());
    let size = rhs0.len();
    let bump = |st: &mut State, k: usize, d: f64| {
        let j = base.partition_point(|&b| b <= k) - 1;
        let m = usize::from(st.vertex[j].is_some());
        match k - base[j] {
            0 => st.y[j] += d,
            1 if m == 1 => *st.vertex[j].as_mut().unwrap() += d,
            o if o == 1 + m => st.theta[j] += d,
            _ => st.shear[j] += d,
        }
    };
    let eps = 1e-7;
    let mut worst = 0.0f64;
    for k in 0..size {
        let mut sp = state.clone();
        bump(&mut sp, k, eps);
        assemble(&Linearization { state: &sp, ..at }, &mut ws);
        let mut sm = state.clone();
        bump(&mut sm, k, -eps);
        let rp = ws.rhs.clone();
        assemble(&Linearization { state: &sm, ..at }, &mut ws);
        for i in 0..size {
            // rhs = −R, so ∂R_i/∂z_k = −(rhs⁺ − rhs⁻)/2ε.
            let fd = -(rp[i] - ws.rhs[i]) / (2.0 * eps);
            let a = jac.get(i, k);
            let err = (fd - a).abs() / (1.0 + a.abs());
            worst = worst.max(err);
            assert!(err < 1e-5, "J({i}, {k}) = {a}, finite difference {fd}");
        }
    }
    assert!(worst < 1e-5);
}
