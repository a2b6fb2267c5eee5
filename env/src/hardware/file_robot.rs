//! A recorded session played back as a plant: [`FileRobot`]. Each ramp it is sent must be
//! the session's next ramp (the same target, within 1 µV); it answers with the samples and
//! frames the session recorded. A controller replayed against a log reproduces it exactly,
//! or the robot names the first ramp where it diverged (a regression test of a controller).

use super::log::{read_log, FrameRecord, LogRecord, RampRecord, SessionRecord};
use crate::error::{Error, Result};
use crate::plant::{Clock, MeasuredProfile, Plant, PlantInfo, Profile, Ramp, Sample};
use crate::robot::VoltageLimits;
use crate::sim::crawl::PhaseReport;
use crate::sim::roof::Clearance;
use std::path::Path;

/// Tolerance on a ramp's target against the recorded one (V).
const TARGET_TOLERANCE_V: f64 = 1e-6;

/// One recorded ramp with its samples.
#[derive(Clone, Debug)]
struct RecordedRamp {
    ramp: RampRecord,
    /// Commanded voltages, fraction and frame of each sample.
    samples: Vec<(Vec<f64>, f64, FrameRecord)>,
}

/// A recorded session as a plant (see the [module documentation](self)).
#[derive(Clone, Debug)]
pub struct FileRobot {
    info: PlantInfo,
    ramps: Vec<RecordedRamp>,
    next: usize,
    voltages: Vec<f64>,
    back_x: f64,
    frame_s: f64,
    profile: MeasuredProfile,
}

/// The profile of a logged frame (m).
fn profile_of(frame: &FrameRecord, length: f64) -> Result<MeasuredProfile> {
    MeasuredProfile::new(frame.points_mm.iter().map(|p| (1e-3 * p[0], 1e-3 * p[1])).collect(), length)
}

/// The clearance of a recorded `Δy_max` (m); where it occurred was not recorded, and the
/// loss is `|Δy_max|` (the collision offset `c` belongs to the task, not the log).
fn recorded_clearance(delta_max: f64) -> Clearance {
    Clearance { delta_max, x_at: f64::NAN, collided: delta_max > 0.0, loss: delta_max.abs() }
}

impl FileRobot {
    /// The session recorded in the log at `path`.
    pub fn open(path: &Path) -> Result<FileRobot> {
        let log = read_log(path)?;
        let mut session: Option<SessionRecord> = None;
        let mut ramps: Vec<RecordedRamp> = Vec::new();
        let mut command: Option<(Vec<f64>, f64)> = None;
        for record in log.records {
            match record {
                LogRecord::Session(s) => {
                    session.get_or_insert(s);
                }
                LogRecord::Ramp(r) => ramps.push(RecordedRamp { ramp: r, samples: Vec::new() }),
                LogRecord::Command(c) => command = Some((c.voltages, c.fraction)),
                LogRecord::Frame(f) => {
                    if let (Some(r), Some((v, fraction))) = (ramps.last_mut(), command.take()) {
                        r.samples.push((v, fraction, f));
                    }
                }
                _ => {}
            }
        }
        let s = session.ok_or_else(|| Error::file(path.display(), "holds no session record"))?;
        let length = 1e-3 * s.length_mm;
        let info = PlantInfo {
            name: format!("file robot ({})", path.display()),
            actuators: s.actuators,
            limits: VoltageLimits { min: s.limits_v[0], max: s.limits_v[1] },
            length,
            thickness: 1e-3 * s.thickness_mm,
            measured: true,
            snapshots: false,
            slew_limit: None,
        };
        let flat = MeasuredProfile::new(vec![(0.0, 0.0), (length, 0.0)], length)?;
        Ok(FileRobot {
            info,
            ramps,
            next: 0,
            voltages: vec![0.0; s.actuators],
            back_x: 1e-3 * s.back_x_mm,
            frame_s: s.t_s,
            profile: flat,
        })
    }

    /// Recorded ramps not yet played.
    pub fn remaining(&self) -> usize {
        self.ramps.len() - self.next
    }
}

impl Plant for FileRobot {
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

    fn clock(&self) -> Option<Clock> {
        Some(Clock { now_s: self.frame_s, frame_s: Some(self.frame_s), period_s: 0.05 })
    }

    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        let k = self.next;
        let recorded = self.ramps.get(k).cloned().ok_or_else(|| {
            Error::invalid(format!("{} ramp {}", self.info.name, k + 1), "the session ended: no more recorded ramps")
        })?;
        let diverged = recorded.ramp.target.len() != ramp.target.len()
            || recorded.ramp.target.iter().zip(ramp.target).any(|(a, b)| (a - b).abs() > TARGET_TOLERANCE_V);
        if diverged {
            return Err(Error::invalid(
                format!("{} ramp {}", self.info.name, k + 1),
                format!("commands {:?} V, the session commanded {:?} V", ramp.target, recorded.ramp.target),
            ));
        }
        self.next += 1;
        let (back0, front0) = (self.back_x, self.front_x());
        let mut report = PhaseReport::default();
        for (v, fraction, frame) in &recorded.samples {
            self.profile = profile_of(frame, self.info.length)?;
            self.voltages.clone_from(v);
            self.back_x = 1e-3 * frame.back_x_mm;
            self.frame_s = frame.t_s;
            let clearance = frame.delta_max_mm.map(|d| recorded_clearance(1e-3 * d));
            if let Some(c) = clearance {
                report.worst_delta = Some(report.worst_delta.map_or(c.delta_max, |w| w.max(c.delta_max)));
                report.collided |= c.collided;
            }
            on_sample(&Sample {
                phase: recorded.ramp.phase,
                fraction: *fraction,
                voltages: v,
                back_x: self.back_x,
                front_x: 1e-3 * frame.front_x_mm,
                clearance,
                profile: &self.profile,
                time_s: Some(frame.t_s),
            });
        }
        report.back = self.back_x - back0;
        report.front = self.front_x() - front0;
        Ok(report)
    }

    fn reset(&mut self, back_x: f64) -> Result<()> {
        // A recorded reset is where the robot lay; another position cannot be replayed.
        crate::error::finite("file robot back_x", back_x)?;
        self.voltages.iter_mut().for_each(|v| *v = 0.0);
        self.back_x = back_x;
        Ok(())
    }
}
