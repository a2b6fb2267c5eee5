//! The crawl simulator behind the plant boundary: a phase ramp is [`Crawler::move_to`] (its
//! sub-steps, bisected where the sticking contact switches, are the samples), the profile is
//! the solved shape of the simulator's fidelity (the elastica where it solved one), snapshots are the simulator's bit-exact state.

use super::{check_command, Plant, PlantInfo, PlantState, Profile, Ramp, Sample};
use crate::effects::EffectStack;
use crate::error::{Error, Result};
use crate::sim::crawl::{Crawler, PhaseReport};

impl Plant for Crawler {
    fn info(&self) -> PlantInfo {
        let robot = self.robot();
        PlantInfo {
            name: "simulator".into(),
            actuators: robot.actuator_count(),
            limits: robot.limits,
            length: robot.length(),
            thickness: robot.thickness(),
            measured: false,
            snapshots: true,
            slew_limit: None,
        }
    }

    fn voltages(&self) -> &[f64] {
        Crawler::voltages(self)
    }

    fn back_x(&self) -> f64 {
        Crawler::back_x(self)
    }

    fn front_x(&self) -> f64 {
        Crawler::front_x(self)
    }

    fn profile(&self) -> &dyn Profile {
        self.crawl_shape().profile()
    }

    fn model_profile(&self, voltages: &[f64]) -> Option<Box<dyn Profile>> {
        self.robot().solve_shape(voltages).ok().map(|shape| Box::new(shape) as Box<dyn Profile>)
    }

    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        check_command(&Plant::info(self), ramp.target)?;
        self.move_to_shapes(ramp.target, ramp.samples, ramp.roof, ramp.phase, |record, shape| {
            on_sample(&Sample {
                phase: record.phase,
                fraction: record.fraction,
                voltages: &record.voltages,
                back_x: record.back_x,
                front_x: record.front_x,
                clearance: record.clearance,
                profile: shape.profile(),
                time_s: None,
            })
        })
    }

    fn reset(&mut self, back_x: f64) -> Result<()> {
        Crawler::reset(self, back_x, None)
    }

    fn set_effects(&mut self, effects: EffectStack) -> Result<()> {
        Crawler::set_effects(self, effects);
        Ok(())
    }

    fn snapshot(&self) -> Result<PlantState> {
        Ok(PlantState::Simulator(Box::new(self.state())))
    }

    fn restore(&mut self, state: &PlantState) -> Result<()> {
        match state {
            PlantState::Simulator(s) => Crawler::restore(self, s),
            _ => Err(Error::invalid("plant state", "is not a simulator's")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;
    use crate::sim::crawl::CrawlOptions;
    use crate::sim::gait::Gait;

    #[test]
    fn ramps_through_the_plant_are_the_simulators_phases() {
        let robot = Robot::default_robot();
        let gait = Gait::forward(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
        let mut direct = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
        let mut plant: Box<dyn Plant> = Box::new(direct.clone());
        let report = direct.run_cycle(&gait, None, |_, _| {}).unwrap();
        let mut samples = 0;
        for k in 0..gait.phases() {
            plant.ramp(Ramp::to(gait.phase(k).1).phase(k), &mut |_| samples += 1).unwrap();
        }
        assert_eq!(plant.back_x(), direct.back_x(), "bit-identical to run_cycle");
        assert!(report.displacement > 1e-3 && samples >= 5 * 8);
        assert_eq!(plant.profile().peak(), direct.shape().peak());
    }

    #[test]
    fn the_plant_refuses_commands_outside_the_limits_and_snapshots_round_trip() {
        let mut plant = Crawler::new(Robot::default_robot(), CrawlOptions::default(), 0.1).unwrap();
        let e = plant.command(&[520.0, 0.0, 0.0, 0.0, 0.0]).unwrap_err().to_string();
        assert!(e.contains("V1") && e.contains("limits"), "{e}");
        assert!(plant.command(&[0.0; 4]).is_err());
        let saved = plant.snapshot().unwrap();
        plant.command(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
        let moved = plant.profile().peak();
        Plant::restore(&mut plant, &saved).unwrap();
        assert_eq!(plant.voltages(), &[0.0; 5]);
        plant.command(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
        assert_eq!(plant.profile().peak(), moved);
    }
}
