//! The twin's camera: frames of the true shape with the camera's measurement map, noise,
//! latency, dropped and late frames, and blackouts — delivered in capture order, the newest
//! delivered frame being what the robot "sees".

use crate::beam::Shape;
use crate::effects::EffectStack;
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::plant::MeasuredProfile;
use std::collections::VecDeque;
use std::sync::Arc;

/// What the twin's camera truly has in front of it when it takes a frame (what a
/// [`FrameSource`] renders and measures).
#[derive(Clone, Debug, PartialEq)]
pub struct TrueView<'a> {
    /// Capture time (s since the session started).
    pub t_s: f64,
    /// World x of the back end (m).
    pub back_x: f64,
    /// The underside in world coordinates (m), back end first, densely sampled.
    pub underside: &'a [(f64, f64)],
    /// The strip's thickness (m).
    pub thickness: f64,
}

/// What a vision pipeline measured in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionMeasurement {
    /// World x of the back end (m).
    pub back_x: f64,
    /// The underside, body frame (x from the back end, height above the floor; m), back end
    /// first.
    pub points: Vec<(f64, f64)>,
}

/// A camera made of a renderer and a vision pipeline: replaces the twin camera's direct
/// sampling of the shape (and its noise and measurement map) by what the pipeline measures
/// in a rendered frame. Latency, dropped and late frames still apply.
pub trait FrameSource: Send + Sync {
    /// Measures the frame of `view`; errors stop the ramp that took it.
    fn measure(&self, view: &TrueView<'_>) -> Result<VisionMeasurement>;
}

/// A shared [`FrameSource`] (cloned with the twin).
#[derive(Clone)]
pub(crate) struct SharedSource(pub Arc<dyn FrameSource>);

impl std::fmt::Debug for SharedSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FrameSource")
    }
}

/// How the twin's camera sees (all zero: a perfect camera without delay).
#[derive(Clone, Debug, PartialEq)]
pub struct CameraOptions {
    /// Frames per second: one frame per sample of a ramp.
    pub frame_rate_hz: f64,
    /// Points of the underside per frame (evenly spaced in arc length).
    pub points: usize,
    /// Standard deviation of each point's x and y (m).
    pub noise_m: f64,
    /// Standard deviation of the measured back-end position (m).
    pub position_noise_m: f64,
    /// Delay from capture to delivery (s).
    pub latency_s: f64,
    /// Probability that a frame never arrives.
    pub drop_probability: f64,
    /// Probability that a frame arrives `late_extra_s` later than the others.
    pub late_probability: f64,
    /// The extra delay of a late frame (s).
    pub late_extra_s: f64,
    /// Intervals of the session clock `(from, to)` (s) in which no frame arrives.
    pub blackouts: Vec<(f64, f64)>,
}

impl Default for CameraOptions {
    /// 20 frames/s, 64 points, noise-free, no delay, nothing dropped.
    fn default() -> Self {
        CameraOptions {
            frame_rate_hz: 20.0,
            points: 64,
            noise_m: 0.0,
            position_noise_m: 0.0,
            latency_s: 0.0,
            drop_probability: 0.0,
            late_probability: 0.0,
            late_extra_s: 0.2,
            blackouts: Vec::new(),
        }
    }
}

impl CameraOptions {
    /// Errors name the first setting that is out of range.
    pub fn validate(&self) -> Result<()> {
        let positive = [("frame_rate_hz", self.frame_rate_hz)];
        let non_negative = [
            ("noise_m", self.noise_m),
            ("position_noise_m", self.position_noise_m),
            ("latency_s", self.latency_s),
            ("late_extra_s", self.late_extra_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(format!("camera {name}"), format!("{v} must be positive")));
            }
        }
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(format!("camera {name}"), format!("{v} must be ≥ 0")));
            }
        }
        for (name, p) in [("drop_probability", self.drop_probability), ("late_probability", self.late_probability)] {
            if !(0.0..=1.0).contains(&p) {
                return Err(Error::invalid(format!("camera {name}"), format!("{p} must lie in 0 … 1")));
            }
        }
        if self.points < 2 {
            return Err(Error::invalid("camera points", format!("{} must be at least 2", self.points)));
        }
        Ok(())
    }
}

/// One camera frame: what the camera reports about the robot at its capture time.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame number (increasing with capture time; dropped frames leave gaps).
    pub seq: u64,
    /// Capture time (s since the session started).
    pub t_s: f64,
    /// World x of the back end (m).
    pub back_x: f64,
    /// The underside, body frame (x from the back end, height above the floor; m).
    pub profile: MeasuredProfile,
}

impl Frame {
    /// World x of the front end (m).
    pub fn front_x(&self) -> f64 {
        use crate::plant::Profile;
        self.back_x + self.profile.span()
    }
}

/// A frame on its way, with its delivery time.
#[derive(Clone, Debug)]
struct InFlight {
    deliver_s: f64,
    frame: Frame,
}

/// The camera of the twin.
#[derive(Clone, Debug)]
pub(crate) struct Camera {
    options: CameraOptions,
    /// Effects whose measurement map the camera applies.
    effects: EffectStack,
    rng: Rng,
    next_seq: u64,
    in_flight: VecDeque<InFlight>,
    /// The newest frame delivered.
    current: Frame,
    dropped: u64,
    /// A vision pipeline in place of direct sampling, with the strip's thickness (m).
    source: Option<(SharedSource, f64)>,
}

impl Camera {
    /// A camera with `options`, mapping through `effects`' measurement channel, drawing its
    /// noise from `rng`, having seen `shape` at `back_x` at time 0.
    pub fn new(options: CameraOptions, effects: EffectStack, rng: Rng, shape: &Shape, back_x: f64) -> Result<Camera> {
        options.validate()?;
        let mut camera = Camera {
            options,
            effects,
            rng,
            next_seq: 0,
            in_flight: VecDeque::new(),
            current: Frame {
                seq: 0,
                t_s: 0.0,
                back_x,
                profile: MeasuredProfile::new(vec![(0.0, 0.0), (1.0, 0.0)], 1.0)?,
            },
            dropped: 0,
            source: None,
        };
        camera.restart(shape, back_x)?;
        Ok(camera)
    }

    /// A new session: nothing in flight, a first frame of `shape` delivered at time 0.
    pub fn restart(&mut self, shape: &Shape, back_x: f64) -> Result<()> {
        self.in_flight.clear();
        self.next_seq = 0;
        self.current = self.capture(shape, back_x, 0.0)?;
        Ok(())
    }

    /// The effects whose measurement map applies from now on.
    pub fn set_effects(&mut self, effects: EffectStack) {
        self.effects = effects;
    }

    /// Measures every later frame with `source` (a strip `thickness` m thick).
    pub fn set_source(&mut self, source: Arc<dyn FrameSource>, thickness: f64) {
        self.source = Some((SharedSource(source), thickness));
    }

    /// The frame period (s).
    pub fn period_s(&self) -> f64 {
        1.0 / self.options.frame_rate_hz
    }

    /// The newest delivered frame.
    pub fn current(&self) -> &Frame {
        &self.current
    }

    /// Frames lost so far (dropped or in a blackout).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Takes a frame of `shape` at `back_x` at time `t_s` and sends it on its way.
    pub fn shoot(&mut self, shape: &Shape, back_x: f64, t_s: f64) -> Result<()> {
        let frame = self.capture(shape, back_x, t_s)?;
        let blacked_out = self.options.blackouts.iter().any(|&(a, b)| t_s >= a && t_s < b);
        let dropped = self.options.drop_probability > 0.0 && self.rng.uniform() < self.options.drop_probability;
        if blacked_out || dropped {
            self.dropped += 1;
            return Ok(());
        }
        let late = self.options.late_probability > 0.0 && self.rng.uniform() < self.options.late_probability;
        let deliver_s = t_s + self.options.latency_s + if late { self.options.late_extra_s } else { 0.0 };
        self.in_flight.push_back(InFlight { deliver_s, frame });
        Ok(())
    }

    /// Delivers every frame due by `now_s`; a late frame older than the current one is
    /// discarded as it arrives (the robot keeps its newest view).
    pub fn deliver(&mut self, now_s: f64) {
        let mut k = 0;
        while k < self.in_flight.len() {
            if self.in_flight[k].deliver_s <= now_s + 1e-12 {
                let f = self.in_flight.remove(k).expect("index in range").frame;
                if f.t_s >= self.current.t_s {
                    self.current = f;
                }
            } else {
                k += 1;
            }
        }
    }

    /// The frame the camera makes of `shape` at `back_x` at `t_s` (not yet delivered).
    fn capture(&mut self, shape: &Shape, back_x: f64, t_s: f64) -> Result<Frame> {
        if let Some((source, thickness)) = &self.source {
            let underside = crate::render::robot_scene::profile(shape, back_x);
            let view = TrueView { t_s, back_x, underside: &underside, thickness: *thickness };
            let measured = source.0.measure(&view)?;
            let seq = self.next_seq;
            self.next_seq += 1;
            if !measured.back_x.is_finite() {
                return Err(Error::invalid("vision measurement back_x", format!("{} is not finite", measured.back_x)));
            }
            let profile = MeasuredProfile::new(measured.points, shape.length())?;
            return Ok(Frame { seq, t_s, back_x: measured.back_x, profile });
        }
        let n = self.options.points;
        let l = shape.length();
        let maps = self.effects.maps_measurements();
        let mut points = Vec::with_capacity(n);
        for k in 0..n {
            let s = l * k as f64 / (n - 1) as f64;
            let x = shape.x_of(s);
            let y = if maps {
                let height_at_x = |u: f64| shape.height(crate::diagnose::s_at_x(shape, u));
                self.effects.measure(x, &height_at_x)
            } else {
                shape.height(s)
            };
            points.push((x + self.noise(self.options.noise_m), y + self.noise(self.options.noise_m)));
        }
        let seq = self.next_seq;
        self.next_seq += 1;
        let back_x = back_x + self.noise(self.options.position_noise_m);
        Ok(Frame { seq, t_s, back_x, profile: MeasuredProfile::new(points, l)? })
    }

    fn noise(&mut self, sigma: f64) -> f64 {
        if sigma > 0.0 {
            sigma * self.rng.normal()
        } else {
            0.0
        }
    }
}
