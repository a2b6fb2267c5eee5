//! Bit-identity fingerprint of the solvers and the simulator, for refactors that must not
//! change a single bit: `fingerprint [scale]` prints one FNV-1a hash per section (beam solves
//! cold, warm and from `try_warm`, with roofs, adhesion, point loads and supports;
//! sensitivities; elastica solves cold and warm; crawl rollouts with random gaits under
//! roofs and with every library effect; environment rollouts of every task) and one over
//! all. Compare the output before and after a change; a differing section says where to
//! look. `scale` (default 1) multiplies the number of cases; `fingerprint SCALE SECTION`
//! runs one section (for a profiler: `valgrind --tool=callgrind … fingerprint 1 elastica`).
//!
//! `cargo run --release --example fingerprint`
use inchworm::beam::{
    ObstacleProfile, PointLoad, Shape, ShapeProblem, ShapeSolver, SolverOptions, Support, SupportKind,
};
use inchworm::effects::{library, AppliedEffect, EffectStack};
use inchworm::elastica::{solve_elastica, ElasticaOptions, ElasticaShape};
use inchworm::math::Rng;
use inchworm::rl::{Env, EnvConfig, TaskKind};
use inchworm::robot::Robot;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler};
use inchworm::sim::{Roof, RoofLoss};

/// FNV-1a over everything fed to it.
struct Hash(u64);

static OK: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
static FAILED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
/// Shapes seen that were warm, restarted, stopped short of the strict tolerances, approximate.
static PATHS: [std::sync::atomic::AtomicUsize; 4] = [const { std::sync::atomic::AtomicUsize::new(0) }; 4];

impl Hash {
    fn new() -> Hash {
        Hash(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= x as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }
    fn text(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }
    fn shape(&mut self, s: &Shape) {
        let st = s.stats();
        for (k, flag) in
            [st.warm, st.restarted, st.residual_shift > 0.0 && !st.approximate, st.approximate].iter().enumerate()
        {
            PATHS[k].fetch_add(*flag as usize, std::sync::atomic::Ordering::Relaxed);
        }
        self.bytes(&bincode::serialize(s).expect("a shape serialises"));
    }
    fn result<T>(&mut self, r: &inchworm::Result<T>, ok: impl FnOnce(&mut Hash, &T)) {
        match r {
            Ok(t) => {
                OK.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                ok(self, t)
            }
            Err(e) => {
                FAILED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                self.text(&format!("error {e}"))
            }
        }
    }
    fn elastica(&mut self, e: &ElasticaShape) {
        self.f64s(e.s());
        self.f64s(e.x());
        self.f64s(e.y());
        self.f64s(e.theta());
        self.text(&format!("{:?} {:?} {} {}", e.reactions(), e.contacts(), e.iterations(), e.was_warm()));
    }
}

fn random_voltages(robot: &Robot, rng: &mut Rng) -> Vec<f64> {
    (0..robot.actuator_count()).map(|_| rng.range(robot.limits.min, robot.limits.max)).collect()
}

/// A random arch: the outer actuators up, the middle one down, as the gaits use them.
fn random_arch(robot: &Robot, rng: &mut Rng) -> Vec<f64> {
    (0..5).map(|k| rng.range(0.0, 1.0) * if k == 2 { robot.limits.min } else { robot.limits.max }).collect()
}

/// A random variant of the robot's problem at `v`: a roof, adhesion, a point load or a
/// support, chosen by `kind`.
fn variant(robot: &Robot, v: &[f64], kind: u64, rng: &mut Rng) -> ShapeProblem {
    let mut p = robot.problem(v).expect("voltages within limits");
    let l = p.length;
    match kind {
        1 => p.roof = Some(ObstacleProfile::flat(rng.range(0.004, 0.02)).unwrap()),
        2 => {
            let gamma = rng.range(0.0, 0.02) * 0.02;
            p.ground = Some(ObstacleProfile::flat(0.0).unwrap().with_adhesion(gamma).unwrap());
        }
        3 => p.point_loads.push(PointLoad {
            s: rng.range(0.0, l),
            force_down: rng.range(-0.05, 0.1),
            couple_ccw: rng.range(-0.002, 0.002),
        }),
        4 => {
            let kind = if rng.below(2) == 0 { SupportKind::Pinned } else { SupportKind::Clamped };
            p.supports.push(Support { s: rng.range(0.0, 0.2 * l), kind, height: rng.range(0.0, 0.01), slope: 0.0 });
        }
        5 => {
            let knots: Vec<f64> = (0..=8).map(|k| l * k as f64 / 8.0).collect();
            let values: Vec<f64> = knots.iter().map(|_| rng.range(-0.001, 0.001)).collect();
            p.ground = Some(ObstacleProfile::from_samples(knots, values).unwrap());
        }
        _ => {}
    }
    p
}

fn beam(scale: usize) -> u64 {
    let robot = Robot::default_robot();
    let mut h = Hash::new();
    let mut rng = Rng::seed_from_u64(1);
    let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
    let mut chain = Shape::default();
    let mut v = random_voltages(&robot, &mut rng);
    for i in 0..200 * scale {
        let kind = (i % 6) as u64;
        let p = variant(&robot, &v, kind, &mut rng);
        h.result(&solver.solve(&p), |h, s| h.shape(s));
        // A random walk: warm solves from the chain's last shape.
        let r = solver.solve_into(&p, &mut chain);
        h.result(&r, |h, _| h.shape(&chain));
        let mut out = Shape::default();
        h.result(&solver.try_warm(&p, &chain, &mut out), |h, &ok| {
            h.text(&format!("{ok}"));
            if ok {
                h.shape(&out);
            }
        });
        let mut cold = Shape::default();
        h.result(&solver.solve_cold_into(&p, &mut cold), |h, _| h.shape(&cold));
        for x in v.iter_mut() {
            *x = (*x + rng.range(-150.0, 150.0)).clamp(robot.limits.min, robot.limits.max);
        }
        if i % 17 == 0 {
            v = random_voltages(&robot, &mut rng);
        }
    }
    h.0
}

fn sensitivities(scale: usize) -> u64 {
    let robot = Robot::default_robot();
    let mut h = Hash::new();
    let mut rng = Rng::seed_from_u64(2);
    let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
    for i in 0..60 * scale {
        let v = random_voltages(&robot, &mut rng);
        let p = variant(&robot, &v, [0, 2, 3][i % 3], &mut rng);
        let Ok(shape) = solver.solve(&p) else { continue };
        for k in 0..robot.actuator_count() {
            let r = solver.sensitivity(&shape, &robot.voltage_perturbation(k));
            h.result(&r, |h, s| {
                h.f64s(&s.nodal);
                h.f64s(&[s.height(&shape, 0.1), s.slope(&shape, 0.3), s.contraction(&shape), s.peak_height(&shape)]);
            });
        }
    }
    h.0
}

fn elastica(scale: usize) -> u64 {
    let robot = Robot::default_robot();
    let mut h = Hash::new();
    let mut rng = Rng::seed_from_u64(3);
    let options = ElasticaOptions::default();
    let coarse = ElasticaOptions { segments: 80, ..options };
    let mut warm: Option<ElasticaShape> = None;
    let mut v = random_voltages(&robot, &mut rng);
    for i in 0..30 * scale {
        let p = variant(&robot, &v, [0, 3, 4, 5][i % 4], &mut rng);
        let cold = solve_elastica(&p, &coarse, None);
        h.result(&cold, |h, s| h.elastica(s));
        let next = solve_elastica(&p, &options, warm.as_ref());
        h.result(&next, |h, s| h.elastica(s));
        warm = next.ok();
        for x in v.iter_mut() {
            *x = (*x + rng.range(-300.0, 300.0)).clamp(robot.limits.min, robot.limits.max);
        }
    }
    h.0
}

fn roofs(rng: &mut Rng) -> Vec<(Roof, RoofLoss)> {
    let loss = RoofLoss::default();
    vec![
        (Roof::open(), loss),
        (Roof::step(0.05, 0.3, 1.0, 0.02, rng.range(0.009, 0.014)).unwrap(), loss),
        (Roof::slanted(0.0, 0.025, 1.0, 0.01).unwrap(), loss),
        (Roof::sinusoidal(0.0, 1.0, 0.016, 0.004, 0.2, rng.range(0.0, 6.0)).unwrap(), loss),
    ]
}

fn crawl_rollout(h: &mut Hash, crawler: &mut Crawler, gait: &Gait, roof: &(Roof, RoofLoss), cycles: usize) {
    for _ in 0..cycles {
        let under = if roof.0.is_open() { None } else { Some((&roof.0, &roof.1)) };
        let report = crawler.run_cycle(gait, under, |record, shape| {
            h.text(&format!("{record:?}"));
            h.shape(shape);
        });
        h.result(&report, |h, r| h.text(&format!("{r:?}")));
    }
    h.shape(crawler.shape());
    h.f64s(&[crawler.back_x(), crawler.front_x()]);
}

fn crawl(scale: usize) -> u64 {
    let robot = Robot::default_robot();
    let mut h = Hash::new();
    let mut rng = Rng::seed_from_u64(4);
    for i in 0..12 * scale {
        let substeps = [8, 3, 16][i % 3];
        let options = CrawlOptions { substeps, ..CrawlOptions::default() };
        let mut crawler = Crawler::new(robot.clone(), options, 0.0).unwrap();
        let gait = if i % 2 == 0 {
            Gait::forward(&random_arch(&robot, &mut rng)).unwrap()
        } else {
            let states = (0..4).map(|_| random_voltages(&robot, &mut rng)).collect();
            Gait::custom("random", states).unwrap()
        };
        let all = roofs(&mut rng);
        crawl_rollout(&mut h, &mut crawler, &gait, &all[i % all.len()], 3);
    }
    h.0
}

fn effects(scale: usize) -> u64 {
    let robot = Robot::default_robot();
    let mut h = Hash::new();
    let mut rng = Rng::seed_from_u64(5);
    for effect in library() {
        let params: Vec<f64> = effect.info().params.iter().map(|p| p.plausible).collect();
        h.text(&effect.info().name);
        let applied = AppliedEffect::new(effect.clone(), params).unwrap();
        let mut crawler = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
        crawler.set_effects(EffectStack::new(vec![applied]));
        for _ in 0..scale {
            let gait = Gait::forward(&random_arch(&robot, &mut rng)).unwrap();
            let all = roofs(&mut rng);
            crawl_rollout(&mut h, &mut crawler, &gait, &all[rng.below(all.len() as u64) as usize], 2);
        }
    }
    // Adhesion strong enough to change the contacts.
    let strong = AppliedEffect::parse("adhesion:energy_j_per_m2=0.2").unwrap();
    let mut crawler = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    crawler.set_effects(EffectStack::new(vec![strong]));
    for _ in 0..2 * scale {
        let gait = Gait::forward(&random_arch(&robot, &mut rng)).unwrap();
        crawl_rollout(&mut h, &mut crawler, &gait, &(Roof::open(), RoofLoss::default()), 2);
    }
    h.0
}

fn environments(scale: usize) -> u64 {
    let mut h = Hash::new();
    let configs = ["{}", r#"{"effects": ["adhesion:energy_j_per_m2=0.02"]}"#, r#"{"substeps": 3}"#];
    for kind in [TaskKind::RoofCrawl, TaskKind::Gait, TaskKind::TargetShape] {
        for (c, text) in configs.iter().enumerate() {
            let cfg = EnvConfig::from_json(text).unwrap();
            let Ok(mut env) = Env::new(kind, &cfg) else {
                h.text("no env");
                continue;
            };
            let mut obs = vec![0.0f32; env.observation_space().len()];
            let mut rng = Rng::seed_from_u64(6 + c as u64);
            h.result(&env.reset(Some(c as u64 + 1), &mut obs), |_, _| {});
            for _ in 0..40 * scale {
                let a: Vec<f32> = (0..env.action_len()).map(|_| rng.range(-1.0, 1.0) as f32).collect();
                let out = env.step(&a, &mut obs);
                h.result(&out, |h, o| h.text(&format!("{o:?}")));
                for x in &obs {
                    h.bytes(&x.to_bits().to_le_bytes());
                }
                if out.map_or(true, |o| o.terminated) || env.episode_steps() >= 25 {
                    h.result(&env.reset(None, &mut obs), |_, _| {});
                }
            }
            h.bytes(&env.snapshot().expect("a simulator environment can be saved"));
        }
    }
    h.0
}

/// One section of the fingerprint: its hash at a scale.
type Section = fn(usize) -> u64;

fn main() {
    let scale: usize = std::env::args().nth(1).map(|a| a.parse().expect("scale: a count")).unwrap_or(1);
    let only = std::env::args().nth(2);
    let sections: [(&str, Section); 6] = [
        ("beam", beam),
        ("sensitivity", sensitivities),
        ("elastica", elastica),
        ("crawl", crawl),
        ("effects", effects),
        ("environments", environments),
    ];
    use std::sync::atomic::Ordering::SeqCst;
    let mut all = Hash::new();
    for (name, section) in sections {
        if only.as_ref().is_some_and(|o| o != name) {
            continue;
        }
        let t = std::time::Instant::now();
        let hash = section(scale);
        all.bytes(&hash.to_le_bytes());
        let (ok, failed) = (OK.swap(0, SeqCst), FAILED.swap(0, SeqCst));
        let paths: Vec<usize> = PATHS.iter().map(|p| p.swap(0, SeqCst)).collect();
        println!(
            "{name:<14} {hash:016x}   ({:.1} s, {ok} results, {failed} errors; shapes warm/restarted/short/approximate {paths:?})",
            t.elapsed().as_secs_f64()
        );
    }
    println!("{:<14} {:016x}", "all", all.0);
}
