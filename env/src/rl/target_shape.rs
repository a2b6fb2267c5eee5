//! `TargetShape`: the paper's shape task — find the voltages that give a target profile.
//!
//! Each step sets all actuator voltages at once and solves the robot's equilibrium shape on
//! the ground (from the previous shape, along the voltage path between them).
//!
//! - **Action**: `Box(−1, 1, (n,), float32)`, the voltages of the n actuators, mapped so that
//!   0 is 0 V, +1 the highest and −1 the lowest command voltage.
//! - **Observation** (float32, bounded): the target's heights at `profile_samples` (21) evenly
//!   spaced points along the strip (cm, clipped to [0, 5]); the current shape's heights at the
//!   same points; the current voltages in action units (n); the current shape error (cm²,
//!   clipped to [0, 10]).
//! - **Reward**: `−e / e₀`, with `e` the mean squared height error over the samples (cm²) and
//!   `e₀ = error_scale_cm2` (0.1 cm²).
//! - **Termination**: `e ≤ success_error_cm2` (0.001 cm², an RMS error of 0.3 mm; success) or a
//!   failure of the shape solver (`sim_unstable`).
//! - **Truncation**: at `max_episode_steps` (20 when made with `gymnasium.make`).
//! - **Targets** (option `targets`): `paper`, the five arched states of the paper's forward
//!   gait at the paper's voltages (300, 258, −1292, 258, 300) V — (V1,0,0,0,0),
//!   (V1,V2,V3,V4,0), (V1,…,V5), (0,V2,V3,V4,V5), (0,0,0,0,V5); `random`, the shapes of voltages
//!   drawn uniformly within the command limits (reachable by construction); `mixed` (default),
//!   either with equal probability. Episodes start flat (0 V).

use super::action::action_of;
use super::config::{count, positive, EnvConfig, TargetSet};
use super::observation::{profile_positions, ObservationLayout, Positions, PROFILE_CLIP_CM};
use super::registry::TaskKind;
use super::snapshot::{check_shape, restored_shape, TaskState};
use super::task::{StepOutcome, Task};
use crate::beam::{Shape, ShapeProblem, SolverOptions};
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::render::robot_scene;
use crate::render::scene::{Curve, Scene};
use crate::robot::{Robot, VoltageLimits};
use crate::sim::voltage_path::PathSolver;
use serde::{Deserialize, Serialize};

/// The paper's voltages (V).
pub const PAPER_VOLTAGES: [f64; 5] = [300.0, 258.0, -1292.0, 258.0, 300.0];

/// Clip of the observed shape error (cm²).
const ERROR_CLIP_CM2: f32 = 10.0;

/// The paper's five arched states at voltages `v`.
pub fn paper_targets(v: &[f64; 5]) -> [[f64; 5]; 5] {
    let [v1, v2, v3, v4, v5] = *v;
    [
        [v1, 0.0, 0.0, 0.0, 0.0],
        [v1, v2, v3, v4, 0.0],
        [v1, v2, v3, v4, v5],
        [0.0, v2, v3, v4, v5],
        [0.0, 0.0, 0.0, 0.0, v5],
    ]
}

/// The dynamic state of a `TargetShape` task (in snapshots).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct TargetShapeState {
    voltages: Vec<f64>,
    shape: Shape,
    target_voltages: Vec<f64>,
    target: Vec<f64>,
    target_shape: Shape,
}

/// The `TargetShape` task.
#[derive(Clone, Debug)]
pub struct TargetShape {
    robot: Robot,
    solver: PathSolver,
    problem: ShapeProblem,
    targets: TargetSet,
    samples: usize,
    success_error: f64,
    error_scale: f64,
    layout: ObservationLayout,
    voltages: Vec<f64>,
    next_voltages: Vec<f64>,
    shape: Shape,
    next: Shape,
    target_voltages: Vec<f64>,
    target: Vec<f64>,
    target_shape: Shape,
    heights: Vec<f64>,
    error: f64,
}

impl TargetShape {
    /// A `TargetShape` task with `config`'s options.
    pub fn new(config: &EnvConfig) -> Result<TargetShape> {
        let robot = config.load_robot()?;
        let targets = config.targets.unwrap_or(TargetSet::Mixed);
        if targets != TargetSet::Random && robot.actuator_count() != 5 {
            return Err(Error::invalid(
                "option 'targets'",
                format!("the paper's targets need 5 actuators, robot '{}' has {}", robot.name, robot.actuator_count()),
            ));
        }
        let samples = count("profile_samples", config.profile_samples, 21, 2, 256)?;
        let n = robot.actuator_count();
        let mut layout = ObservationLayout::new();
        let positions = Positions::ArcLength(profile_positions(robot.length(), samples));
        layout
            .vector(
                "target_height_cm",
                samples,
                (0.0, PROFILE_CLIP_CM),
                "cm",
                "the target profile's height above the floor at evenly spaced arc lengths",
            )
            .at(positions.clone())
            .vector(
                "height_cm",
                samples,
                (0.0, PROFILE_CLIP_CM),
                "cm",
                "the current profile's height at the same arc lengths",
            )
            .at(positions)
            .vector("voltage", n, (-1.0, 1.0), "action", "the voltages applied now, in action units")
            .scalar("shape_error_cm2", (0.0, ERROR_CLIP_CM2), "cm²", "the mean squared height error over the samples");
        let zeros = vec![0.0; n];
        Ok(TargetShape {
            solver: PathSolver::new(&robot, SolverOptions::default())?,
            problem: robot.problem(&zeros)?,
            targets,
            samples,
            success_error: 1e-4 * positive("success_error_cm2", config.success_error_cm2, 1e-3)?,
            error_scale: 1e-4 * positive("error_scale_cm2", config.error_scale_cm2, 0.1)?,
            layout,
            voltages: zeros.clone(),
            next_voltages: zeros.clone(),
            shape: Shape::default(),
            next: Shape::default(),
            target_voltages: zeros,
            target: vec![0.0; samples],
            target_shape: Shape::default(),
            heights: vec![0.0; samples],
            error: 0.0,
            robot,
        })
    }

    /// The voltages of the current target (V).
    pub fn target_voltages(&self) -> &[f64] {
        &self.target_voltages
    }

    /// The current shape.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// Heights of `shape` at the sample points into `out` (m).
    fn sample(&self, shape: &Shape, out: &mut [f64]) {
        let l = shape.length();
        for (k, o) in out.iter_mut().enumerate() {
            *o = shape.height(l * k as f64 / (self.samples - 1) as f64);
        }
    }

    fn observe(&self, obs: &mut [f32]) {
        let m = self.samples;
        for (o, h) in obs[..m].iter_mut().zip(&self.target) {
            *o = (100.0 * h) as f32;
        }
        for (o, h) in obs[m..2 * m].iter_mut().zip(&self.heights) {
            *o = (100.0 * h) as f32;
        }
        let limits = self.robot.limits;
        for (o, &v) in obs[2 * m..].iter_mut().zip(&self.voltages) {
            *o = action_of(&limits, v) as f32;
        }
        obs[2 * m + self.voltages.len()] = (1e4 * self.error) as f32;
        self.layout.space().clamp(obs);
    }

    fn update_error(&mut self) {
        let mut heights = std::mem::take(&mut self.heights);
        self.sample(&self.shape, &mut heights);
        self.heights = heights;
        let n = self.samples as f64;
        self.error = self.heights.iter().zip(&self.target).map(|(h, t)| (h - t) * (h - t)).sum::<f64>() / n;
    }
}

impl Task for TargetShape {
    fn kind(&self) -> TaskKind {
        TaskKind::TargetShape
    }

    fn observation_layout(&self) -> &ObservationLayout {
        &self.layout
    }

    fn action_len(&self) -> usize {
        self.robot.actuator_count()
    }

    fn voltage_limits(&self) -> VoltageLimits {
        self.robot.limits
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut [f32]) -> Result<()> {
        let paper = match self.targets {
            TargetSet::Paper => true,
            TargetSet::Random => false,
            TargetSet::Mixed => rng.below(2) == 0,
        };
        self.target_voltages = if paper {
            paper_targets(&PAPER_VOLTAGES)[rng.below(5) as usize].to_vec()
        } else {
            let l = self.robot.limits;
            (0..self.robot.actuator_count()).map(|_| rng.range(l.min, l.max)).collect()
        };
        self.robot.cells_into(&self.target_voltages, &mut self.problem.cells)?;
        self.solver.solver_mut().solve_cold_into(&self.problem, &mut self.target_shape)?;
        let mut target = std::mem::take(&mut self.target);
        self.sample(&self.target_shape, &mut target);
        self.target = target;
        self.voltages.iter_mut().for_each(|v| *v = 0.0);
        self.robot.cells_into(&self.voltages, &mut self.problem.cells)?;
        self.solver.solver_mut().solve_cold_into(&self.problem, &mut self.shape)?;
        self.update_error();
        self.observe(obs);
        Ok(())
    }

    fn step(&mut self, voltages: &[f64], obs: &mut [f32]) -> Result<StepOutcome> {
        self.next_voltages.clear();
        self.next_voltages.extend_from_slice(voltages);
        self.robot.cells_into(voltages, &mut self.problem.cells)?;
        let robot = &self.robot;
        self.solver.solve(
            &self.problem,
            |v, p| robot.cells_into(v, &mut p.cells),
            (&self.voltages, &self.shape),
            None,
            voltages,
            &mut self.next,
        )?;
        std::mem::swap(&mut self.shape, &mut self.next);
        std::mem::swap(&mut self.voltages, &mut self.next_voltages);
        self.update_error();
        self.observe(obs);
        let success = self.error <= self.success_error;
        Ok(StepOutcome {
            reward: -self.error / self.error_scale,
            terminated: success,
            success,
            collided: false,
            sim_unstable: false,
            displacement: f64::NAN,
            delta_max: f64::NAN,
            shape_error: self.error,
            max_slope: self.shape.max_slope(),
            fidelity: crate::sim::Fidelity::SmallSlope,
        })
    }

    fn state(&self) -> Result<TaskState> {
        TaskState::encode(
            TaskKind::TargetShape,
            &TargetShapeState {
                voltages: self.voltages.clone(),
                shape: self.shape.clone(),
                target_voltages: self.target_voltages.clone(),
                target: self.target.clone(),
                target_shape: self.target_shape.clone(),
            },
        )
    }

    fn restore(&mut self, state: &TaskState) -> Result<()> {
        let TargetShapeState { voltages, shape, target_voltages, target, target_shape } =
            &state.decode(TaskKind::TargetShape)?;
        check_shape(shape)?;
        check_shape(target_shape)?;
        let n = self.robot.actuator_count();
        if voltages.len() != n || target_voltages.len() != n || target.len() != self.samples {
            return Err(Error::invalid("snapshot", "is of a TargetShape environment with other options"));
        }
        let length = self.robot.length();
        if [shape, target_shape].iter().any(|s| !s.is_solved() || (s.length() - length).abs() > 1e-9 * length) {
            return Err(Error::invalid("snapshot", "its shapes do not belong to this robot"));
        }
        self.voltages.clone_from(voltages);
        self.shape = restored_shape(shape);
        self.target_voltages.clone_from(target_voltages);
        self.target.clone_from(target);
        self.target_shape = restored_shape(target_shape);
        self.update_error();
        Ok(())
    }

    fn scene(&self) -> Scene {
        let target = Curve::new("target", robot_scene::profile(&self.target_shape, 0.0)).dashed();
        Scene::new("TargetShape")
            .with_ground(0.0)
            .with_styled_curve(target)
            .with_curve("robot", robot_scene::profile(&self.shape, 0.0))
    }
}
