//! A plant that is not the simulator: a closed-form kinematic stand-in, for testing what sits
//! above the boundary (tasks, controllers, servers, interlocks, logs) without the physics,
//! and for checking that nothing above the boundary reaches into the simulator.
//!
//! Its rules, simple enough to predict by hand:
//! - **Shape.** The strip lies in a symmetric arch `y = h·sin²(π t)` (t from 0 at the back end
//!   to 1 at the front, scaled to the strip's arc length), of height `h = gain · mean |V|`.
//! - **Anchoring.** An end whose actuator is driven (`V ≠ 0`) curls up and slides; the other end
//!   sticks. If the back actuator is driven the front end sticks, otherwise the back end does.
//! - **Motion.** When the span (front x − back x) changes by `Δ`, the sliding end moves by it:
//!   the back end by `−Δ` when the front sticks, the front end by `+Δ` when the back sticks.
//!
//! So the forward gait (curl back, arch, swap the curl, relax) moves the robot forward by the
//! arch's contraction per cycle, like the real one. Clearances come from the arch's polyline
//! (the top surface `thickness` above it) with [`RoofLoss::evaluate`].

use super::{check_command, ramp_voltages, MeasuredProfile, Plant, PlantInfo, PlantState, Profile, Ramp, Sample};
use crate::error::{Error, Result};
use crate::robot::VoltageLimits;
use crate::sim::crawl::PhaseReport;
use crate::sim::roof::{Roof, RoofLoss};

/// Points of the arch's polyline.
const ARCH_POINTS: usize = 65;

/// The kinematic test double (see the module documentation).
#[derive(Clone, Debug)]
pub struct ScriptedPlant {
    info: PlantInfo,
    /// Arch height per mean volt (m/V).
    gain: f64,
    /// Samples per ramp by default.
    samples: usize,
    voltages: Vec<f64>,
    back_x: f64,
    profile: MeasuredProfile,
}

impl ScriptedPlant {
    /// A double of a robot with `actuators` actuators, arc length `length` (m), command
    /// `limits`, an arch of `gain` m per mean volt, lying flat with its back end at 0.
    pub fn new(actuators: usize, length: f64, limits: VoltageLimits, gain: f64) -> Result<ScriptedPlant> {
        if actuators == 0 || !(length > 0.0 && length.is_finite()) || !(gain.is_finite() && gain >= 0.0) {
            return Err(Error::invalid(
                "scripted plant",
                format!(
                    "needs actuators ≥ 1, a positive length and gain ≥ 0 (got {actuators}, {length} m, {gain} m/V)"
                ),
            ));
        }
        let info = PlantInfo {
            name: "scripted".into(),
            actuators,
            limits,
            length,
            thickness: 0.0004,
            measured: true,
            snapshots: true,
            slew_limit: None,
        };
        let voltages = vec![0.0; actuators];
        let profile = arch(length, 0.0)?;
        Ok(ScriptedPlant { info, gain, samples: 4, voltages, back_x: 0.0, profile })
    }

    /// A double shaped like the default robot: 5 actuators, 0.5 m, −1500 … +500 V, and an
    /// arch of 1.4 cm at the paper's first arch (300, 258, −1292, 258, 300 V: a mean of 481.6 V).
    pub fn default_robot() -> ScriptedPlant {
        let limits = VoltageLimits { min: -1500.0, max: 500.0 };
        ScriptedPlant::new(5, 0.5, limits, 0.014 / 481.6).expect("valid constants")
    }

    fn height_of(&self, v: &[f64]) -> f64 {
        self.gain * v.iter().map(|x| x.abs()).sum::<f64>() / v.len() as f64
    }

    /// Moves to the shape at voltages `v`, sliding the end that does not stick.
    fn move_to_voltages(&mut self, v: &[f64]) -> Result<f64> {
        let old_span = self.profile.span();
        self.profile = arch(self.info.length, self.height_of(v))?;
        let change = self.profile.span() - old_span;
        let shift = if v[0] != 0.0 { -change } else { 0.0 };
        self.back_x += shift;
        self.voltages.clear();
        self.voltages.extend_from_slice(v);
        Ok(shift)
    }

    fn clearance(&self, roof: &Roof, loss: &RoofLoss) -> crate::sim::roof::Clearance {
        let mut top = self.profile.polyline(self.back_x, ARCH_POINTS);
        top.iter_mut().for_each(|p| p.1 += self.info.thickness);
        loss.evaluate(roof, &top)
    }
}

/// The arch of height `h` (m) of a strip of arc length `length`, as measured points.
fn arch(length: f64, h: f64) -> Result<MeasuredProfile> {
    // x from the small-slope contraction of y = h sin²(πt): ∫ ½ y'² ds = (π h)² / (4 L).
    let span = length - (std::f64::consts::PI * h).powi(2) / (4.0 * length);
    let points = (0..ARCH_POINTS)
        .map(|k| {
            let t = k as f64 / (ARCH_POINTS - 1) as f64;
            (span * t, h * (std::f64::consts::PI * t).sin().powi(2))
        })
        .collect();
    MeasuredProfile::new(points, length)
}

impl Plant for ScriptedPlant {
    fn info(&self) -> PlantInfo {
        self.info.clone()
    }

    fn voltages(&self) -> &[f64] {
        &self.voltages
    }

    fn back_x(&self) -> f64 {
        self.back_x
    }

    fn front_x(&self) -> f64 {
        self.back_x + self.profile.span()
    }

    fn profile(&self) -> &dyn Profile {
        &self.profile
    }

    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        check_command(&self.info, ramp.target)?;
        let n = ramp.samples.unwrap_or(self.samples).max(1);
        let start = self.voltages.clone();
        let (back0, front0) = (self.back_x, self.front_x());
        let mut report = PhaseReport::default();
        let mut v = Vec::with_capacity(start.len());
        for k in 1..=n {
            let fraction = k as f64 / n as f64;
            ramp_voltages(&start, ramp.target, fraction, &mut v);
            self.move_to_voltages(&v)?;
            let clearance = ramp.roof.map(|(roof, loss)| self.clearance(roof, loss));
            if let Some(c) = clearance.filter(|c| c.delta_max.is_finite()) {
                report.worst_delta = Some(report.worst_delta.map_or(c.delta_max, |w| w.max(c.delta_max)));
                report.collided |= c.collided;
            }
            on_sample(&Sample {
                phase: ramp.phase,
                fraction,
                voltages: &self.voltages,
                back_x: self.back_x,
                front_x: self.front_x(),
                clearance,
                profile: &self.profile,
                time_s: None,
            });
        }
        report.back = self.back_x - back0;
        report.front = self.front_x() - front0;
        Ok(report)
    }

    fn reset(&mut self, back_x: f64) -> Result<()> {
        crate::error::finite("scripted plant back_x", back_x)?;
        self.voltages.iter_mut().for_each(|v| *v = 0.0);
        self.profile = arch(self.info.length, 0.0)?;
        self.back_x = back_x;
        Ok(())
    }

    fn snapshot(&self) -> Result<PlantState> {
        Ok(PlantState::Scripted { voltages: self.voltages.clone(), back_x: self.back_x })
    }

    fn restore(&mut self, state: &PlantState) -> Result<()> {
        let PlantState::Scripted { voltages, back_x } = state else {
            return Err(Error::invalid("plant state", "is not a scripted plant's"));
        };
        check_command(&self.info, voltages)?;
        self.profile = arch(self.info.length, self.height_of(voltages))?;
        self.voltages.clone_from(voltages);
        self.back_x = crate::error::finite("plant state back_x", *back_x)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::gait::Gait;

    #[test]
    fn the_forward_gait_moves_the_double_by_its_arch_contraction() {
        let mut plant = ScriptedPlant::default_robot();
        let gait = Gait::forward(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
        for k in 0..gait.phases() {
            plant.ramp(Ramp::to(gait.phase(k).1).phase(k), &mut |_| {}).unwrap();
        }
        // Curling the back end and arching with it curled pull the back end forward (the
        // front sticks) by the arch's contraction; swapping the curl and relaxing, with the
        // back stuck, move only the front.
        let contraction = |v: &[f64]| 0.5 - arch(0.5, plant.height_of(v)).unwrap().span();
        let want = contraction(&[300.0, 258.0, -1292.0, 258.0, 0.0]);
        assert!((plant.back_x() - want).abs() < 1e-12, "{} vs {want}", plant.back_x());
        assert!(want > 5e-4, "a visible stride: {want}");
        assert_eq!(plant.voltages(), &[0.0; 5]);
    }

    #[test]
    fn a_low_roof_is_a_collision_of_the_double() {
        let mut plant = ScriptedPlant::default_robot();
        let roof = Roof::new("low", vec![(-1.0, 0.008), (2.0, 0.008)]).unwrap();
        let loss = RoofLoss::default();
        let mut worst = f64::NEG_INFINITY;
        let r = plant
            .ramp(Ramp::to(&[300.0, 258.0, -1292.0, 258.0, 300.0]).under(Some((&roof, &loss))), &mut |s| {
                worst = worst.max(s.clearance.unwrap().delta_max)
            })
            .unwrap();
        assert!(r.collided && r.worst_delta == Some(worst));
        // 1.4 cm arch + 0.4 mm thickness against a safety line at 0.7 cm.
        assert!((worst - (0.014 + 0.0004 - 0.007)).abs() < 1e-4, "{worst}");
    }
}
