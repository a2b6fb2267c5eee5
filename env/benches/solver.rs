//! Shape-solver benchmarks (small-slope and elastica) at the default resolution, one core:
//! `cargo bench -p inchworm --bench solver`.

use criterion::{criterion_group, criterion_main, Criterion};
use inchworm::beam::{Shape, ShapeSolver, SolverOptions};
use inchworm::elastica::{solve_elastica, ElasticaOptions};
use inchworm::math::BandedMatrix;
use inchworm::robot::Robot;
use std::hint::black_box;

const ARCH: [f64; 5] = [300.0, 258.0, -1292.0, 258.0, 300.0];

fn solver_benches(c: &mut Criterion) {
    let robot = Robot::default_robot();
    let problem = robot.problem(&ARCH).unwrap();
    let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();

    c.bench_function("shape/cold (300,258,-1292,258,300)", |b| {
        b.iter(|| black_box(solver.solve(black_box(&problem)).unwrap()))
    });

    let mut shape = solver.solve(&problem).unwrap();
    c.bench_function("shape/warm, same voltages", |b| {
        b.iter(|| solver.solve_into(black_box(&problem), &mut shape).unwrap())
    });

    // A gait sub-step: the arch ramped by 1/8 of the way between two states per solve.
    let ramp = gait_ramp(&robot, 8, 0.0);
    let mut shape = Shape::default();
    let mut k = 0;
    c.bench_function("shape/warm, gait sub-step (1/8 ramp)", |b| {
        b.iter(|| {
            solver.solve_into(&ramp[k % ramp.len()], &mut shape).unwrap();
            k += 1;
        })
    });

    // A small voltage change with the contact structure unchanged: the second half of the
    // same ramp in steps of 1/64, as `examples/warm_profile` walks it.
    let ramp = gait_ramp(&robot, 64, 0.5);
    let mut k = 0;
    c.bench_function("shape/warm, small voltage change (1/64 ramp)", |b| {
        b.iter(|| {
            solver.solve_into(&ramp[k % ramp.len()], &mut shape).unwrap();
            k += 1;
        })
    });

    // The floor: one factorisation + solve of a banded system of the default mesh's size.
    let n = 2 * (shape.nodes().len());
    let mut m = BandedMatrix::default();
    c.bench_function(&format!("floor/banded LDLT factor+solve, n = {n}"), |b| {
        b.iter(|| {
            m.reset(n);
            for i in 0..n {
                m.add_lower(i, i, 4.0);
                if i > 0 {
                    m.add_lower(i, i - 1, -1.0);
                }
            }
            m.factor(1e-13).unwrap();
            let mut x = vec![1.0; n];
            m.solve(&mut x);
            black_box(x)
        })
    });
}

/// The problems of the gait ramp (520,0,0,0,0) → (520,520,−1500,520,0) from fraction `from`
/// to 1 and back, in steps of `1 / steps`.
fn gait_ramp(robot: &Robot, steps: usize, from: f64) -> Vec<inchworm::beam::ShapeProblem> {
    let states = [[520.0, 0.0, 0.0, 0.0, 0.0], [520.0, 520.0, -1500.0, 520.0, 0.0]];
    let n = ((1.0 - from) * steps as f64).round() as usize;
    (0..2 * n)
        .map(|k| {
            let a = from + if k < n { k } else { 2 * n - k } as f64 / steps as f64;
            let v: Vec<f64> = (0..5).map(|i| states[0][i] + a * (states[1][i] - states[0][i])).collect();
            robot.problem(&v).unwrap()
        })
        .collect()
}

/// The geometrically exact (elastica) solver on the paper's arch: cold, warm-started from a
/// solution 5 V away, and re-solved from its own solution.
fn elastica_benches(c: &mut Criterion) {
    let robot = Robot::default_robot();
    let opts = ElasticaOptions::default();
    let problem = robot.problem(&ARCH).unwrap();
    let near = solve_elastica(&robot.problem(&[305.0, 255.0, -1285.0, 260.0, 298.0]).unwrap(), &opts, None).unwrap();
    let same = solve_elastica(&problem, &opts, None).unwrap();
    c.bench_function("elastica/cold (300,258,-1292,258,300)", |b| {
        b.iter(|| black_box(solve_elastica(black_box(&problem), &opts, None).unwrap()))
    });
    c.bench_function("elastica/warm from 5 V away", |b| {
        b.iter(|| black_box(solve_elastica(black_box(&problem), &opts, Some(&near)).unwrap()))
    });
    c.bench_function("elastica/re-solve from its own solution", |b| {
        b.iter(|| black_box(solve_elastica(black_box(&problem), &opts, Some(&same)).unwrap()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_millis(500));
    targets = solver_benches, elastica_benches
}
criterion_main!(benches);
