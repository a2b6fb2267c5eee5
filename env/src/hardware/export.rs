//! A session log as measurements (`FORMAT.md`): one shot per frame, so `inchworm diagnose`
//! runs on a real session.

use super::log::{LogRecord, ReadLog};
use crate::error::{Error, Result};
use crate::measure::{Measurements, Point, Session, Shot};

/// Which frames of a log become shots.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportOptions {
    /// Every frame (`true`), or only those at the end of a ramp, where the voltages were held
    /// (`false`, the default: the shape is quasi-static there).
    pub all_frames: bool,
    /// The share of the shots, in time order, that go to the training file; the rest (a
    /// later time block of the same sessions) to the test file.
    pub train_fraction: f64,
    /// Keep every `stride`-th selected frame.
    pub stride: usize,
}

impl Default for ExportOptions {
    /// Ramp ends only, half and half, every frame.
    fn default() -> Self {
        ExportOptions { all_frames: false, train_fraction: 0.5, stride: 1 }
    }
}

/// The shots of `log` split into a training and a later test block. Each reset starts a new
/// session (the voltage history restarts at 0 V). Errors if the log holds no frame.
pub fn log_to_measurements(log: &ReadLog, options: &ExportOptions) -> Result<(Measurements, Measurements)> {
    if !(options.train_fraction > 0.0 && options.train_fraction < 1.0) || options.stride == 0 {
        return Err(Error::invalid(
            "export options",
            format!("train_fraction {} must lie in (0, 1), stride ≥ 1", options.train_fraction),
        ));
    }
    let mut shots: Vec<(usize, Shot)> = Vec::new();
    // A reset starts a new session once the current one has frames.
    let mut session = 0usize;
    let mut volts: Option<(Vec<f64>, f64)> = None;
    let mut selected = 0usize;
    for record in &log.records {
        match record {
            LogRecord::Session(s) if s.event == "reset" && shots.last().is_some_and(|(k, _)| *k == session) => {
                session += 1
            }
            LogRecord::Command(c) => volts = Some((c.voltages.clone(), c.fraction)),
            LogRecord::Frame(f) => {
                let Some((v, fraction)) = &volts else { continue };
                if !options.all_frames && *fraction < 1.0 {
                    continue;
                }
                selected += 1;
                if !(selected - 1).is_multiple_of(options.stride) {
                    continue;
                }
                // The measurement types are SI (m); the log is in mm.
                let points =
                    f.points_mm.iter().map(|p| Point { x: 1e-3 * p[0], y: 1e-3 * p[1], sigma: None }).collect();
                let shot =
                    Shot { shot: shots.len() as i64, time_s: f.t_s, volts: v.clone(), temperature_c: None, points };
                shots.push((session, shot));
            }
            _ => {}
        }
    }
    if shots.len() < 2 {
        return Err(Error::invalid("session log", format!("has {} usable frames, at least 2 needed", shots.len())));
    }
    let cut = ((shots.len() as f64 * options.train_fraction).round() as usize).clamp(1, shots.len() - 1);
    let test = shots.split_off(cut);
    Ok((measurements(shots), measurements(test)))
}

/// Shots grouped by session (`session1`, `session2`, … in order).
fn measurements(shots: Vec<(usize, Shot)>) -> Measurements {
    let mut sessions: Vec<Session> = Vec::new();
    let mut current = None;
    for (s, shot) in shots {
        if current != Some(s) {
            sessions.push(Session { name: format!("session{}", s + 1), shots: Vec::new() });
            current = Some(s);
        }
        sessions.last_mut().expect("pushed").shots.push(shot);
    }
    Measurements { sessions, warnings: Vec::new() }
}
