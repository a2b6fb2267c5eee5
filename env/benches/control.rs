//! Model-based control benchmarks, one core: `cargo bench -p inchworm --bench control`.
//! The target-shape controller on the paper's arch (gradient and BO), and the roof planner's
//! cost per decision: repeated at one place, crawling the paper's step roof (the planner's
//! own predicted stride moves it on), and by Bayesian optimisation.

use criterion::{criterion_group, criterion_main, Criterion};
use inchworm::control::roof_shifted;
use inchworm::control::BayesOptions;
use inchworm::control::GaussNewtonOptions;
use inchworm::control::{
    Method, PlannerMethod, RoofPlanner, RoofPlannerOptions, ShapeModel, Target, TargetShapeController,
};
use inchworm::robot::Robot;
use inchworm::sim::Roof;
use std::hint::black_box;

fn target_shape_benches(c: &mut Criterion) {
    let robot = Robot::default_robot();
    let v = [300.0, 258.0, -1292.0, 258.0, 300.0];
    let span = robot.solve_shape(&v).unwrap().span();
    let xs: Vec<f64> = (0..41).map(|i| span * i as f64 / 40.0).collect();
    let target = Target::of_voltages(&mut ShapeModel::new(&robot).unwrap(), &v, &xs).unwrap();
    let mut gradient =
        TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), None).unwrap();
    c.bench_function("target shape, gradient, paper arch", |b| {
        b.iter(|| black_box(gradient.solve(&target).unwrap().mse))
    });
    let mut bayes = TargetShapeController::new(&robot, Method::Bayes(BayesOptions::default()), None).unwrap();
    let mut group = c.benchmark_group("slow");
    group.sample_size(10);
    group.bench_function("target shape, BO 100 evaluations, paper arch", |b| {
        b.iter(|| black_box(bayes.solve(&target).unwrap().mse))
    });
    group.finish();
}

fn roof_benches(c: &mut Criterion) {
    let robot = Robot::default_robot();
    let roof = Roof::step(0.55, 0.95, 1.6, 0.014, 0.009).unwrap();
    let mut planner = RoofPlanner::new(&robot, RoofPlannerOptions::default()).unwrap();
    let under_low = roof_shifted(&roof, -1.2).unwrap();
    planner.plan(&under_low).unwrap();
    c.bench_function("roof plan, gradient, the same roof as the last decision", |b| {
        b.iter(|| black_box(planner.plan(&under_low).unwrap().theta))
    });
    let mut x = 0.0;
    c.bench_function("roof plan, gradient, crawling the paper step roof", |b| {
        b.iter(|| {
            let plan = planner.plan(&roof_shifted(&roof, -x).unwrap()).unwrap();
            x = if x > 1.6 { 0.0 } else { x + plan.displacement };
            black_box(plan.theta)
        })
    });
    let method = PlannerMethod::Bayes(BayesOptions { evaluations: 12, initial: 4, candidates: 500, seed: 0 });
    let mut bayes = RoofPlanner::new(&robot, RoofPlannerOptions { method, ..RoofPlannerOptions::default() }).unwrap();
    let mut group = c.benchmark_group("slow");
    group.sample_size(20);
    group.bench_function("roof plan, BO 12 evaluations, under the low part", |b| {
        b.iter(|| black_box(bayes.plan(&under_low).unwrap().theta))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_millis(500));
    targets = target_shape_benches, roof_benches
}
criterion_main!(benches);
