//! Snapshots of an environment as bytes: everything that determines its future bit for bit
//! (the task's dynamic state, the random stream, the episode flags), so a model-based
//! controller can branch the simulation and come back. A snapshot restores only into an
//! environment of the same task and options; malformed or foreign bytes are an error that
//! leaves the environment untouched.
//!
//! Format: the 8 bytes `IWSNAP03`, then a bincode encoding of [`EnvSnapshot`].

use crate::beam::Shape;
use crate::error::{Error, Result};
use crate::sim::course::{Course, RoofFamily};
use crate::sim::crawl::CrawlerState;
use crate::sim::roof::Roof;
use bincode::Options;
use serde::{Deserialize, Serialize};

/// The leading bytes of a snapshot (format version 1).
pub const MAGIC: &[u8; 8] = b"IWSNAP03";

/// The largest snapshot decoded (bytes): far above a real one (tens of kB), so damaged
/// length fields cannot make the decoder allocate without bound.
pub const MAX_SNAPSHOT_BYTES: u64 = 64 << 20;

/// The bincode settings of the format: fixed-width integers, bounded size.
fn codec() -> impl Options {
    bincode::DefaultOptions::new().with_fixint_encoding().with_limit(MAX_SNAPSHOT_BYTES)
}

/// A course as stored in a snapshot.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CourseState {
    name: String,
    vertices: Vec<(f64, f64)>,
    family: RoofFamily,
    start_x: f64,
    finish_x: f64,
}

impl CourseState {
    /// The stored form of `course`.
    pub fn of(course: &Course) -> CourseState {
        CourseState {
            name: course.roof.name().to_string(),
            vertices: course.roof.vertices().to_vec(),
            family: course.family,
            start_x: course.start_x,
            finish_x: course.finish_x,
        }
    }

    /// The course back, its roof validated.
    pub fn to_course(&self) -> Result<Course> {
        let roof =
            if self.vertices.is_empty() { Roof::open() } else { Roof::new(self.name.clone(), self.vertices.clone())? };
        crate::error::finite("snapshot course start", self.start_x)?;
        crate::error::finite("snapshot course finish", self.finish_x)?;
        Ok(Course {
            roof: roof.with_name(self.name.clone()),
            family: self.family,
            start_x: self.start_x,
            finish_x: self.finish_x,
        })
    }
}

/// The dynamic state of each task.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum TaskState {
    /// `RoofCrawl`.
    RoofCrawl {
        /// The simulator.
        crawler: CrawlerState,
        /// The course.
        course: CourseState,
        /// Previous action (action units).
        previous_action: Vec<f64>,
        /// Last cycle's displacement (m).
        last_displacement: f64,
        /// Last cycle's `Δy_max` (m), if a roof was overhead.
        last_delta: Option<f64>,
        /// The most arched sub-step of the last cycle (voltages, back-end x).
        arched: (Vec<f64>, f64),
    },
    /// `Gait`.
    Gait {
        /// The simulator.
        crawler: CrawlerState,
        /// The course.
        course: CourseState,
        /// Last phase's back and front displacement (m).
        last: (f64, f64),
        /// Phases since reset.
        phase: usize,
    },
    /// `TargetShape`.
    TargetShape {
        /// Current voltages (V).
        voltages: Vec<f64>,
        /// Current shape.
        shape: Shape,
        /// Target voltages (V).
        target_voltages: Vec<f64>,
        /// Target heights at the samples (m).
        target: Vec<f64>,
        /// Target shape.
        target_shape: Shape,
    },
}

/// Everything a snapshot holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EnvSnapshot {
    /// The task and options of the environment it was taken from (Debug form), checked on
    /// restore.
    pub fingerprint: String,
    /// Random stream state.
    pub rng: [u64; 4],
    /// Reset at least once.
    pub started: bool,
    /// Episode terminated.
    pub ended: bool,
    /// Steps in the current episode.
    pub episode_steps: u64,
    /// The last observation.
    pub last_obs: Vec<f32>,
    /// The task's state.
    pub task: TaskState,
}

impl EnvSnapshot {
    /// Encodes with the magic prefix.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        // Serialising plain data to a Vec cannot fail.
        out.extend(codec().serialize(self).expect("snapshot data serialises"));
        out
    }

    /// Decodes bytes from [`EnvSnapshot::to_bytes`], checking every shape it holds.
    pub fn from_bytes(bytes: &[u8]) -> Result<EnvSnapshot> {
        let body = bytes.strip_prefix(MAGIC.as_slice()).ok_or_else(|| {
            Error::invalid("snapshot", "does not start with IWSNAP03: not an inchworm environment state")
        })?;
        let snap: EnvSnapshot = codec()
            .deserialize(body)
            .map_err(|e| Error::invalid("snapshot", format!("is damaged or truncated: {e}")))?;
        match &snap.task {
            TaskState::RoofCrawl { crawler, .. } | TaskState::Gait { crawler, .. } => {
                check_shape(&crawler.shape)?;
                crawler
                    .cycle_cache
                    .iter()
                    .chain(crawler.split_cache.iter().flatten())
                    .try_for_each(|(_, s)| check_shape(s))?;
            }
            TaskState::TargetShape { shape, target_shape, .. } => {
                check_shape(shape)?;
                check_shape(target_shape)?;
            }
        }
        Ok(snap)
    }
}

/// A decoded shape is usable: consistent array sizes, increasing finite nodes.
fn check_shape(shape: &Shape) -> Result<()> {
    if !shape.is_solved() {
        return Ok(()); // an empty cache slot
    }
    let n = shape.nodes.len();
    let sizes_ok = n >= 2
        && shape.elements.len() == n - 1
        && shape.polys.len() == n - 1
        && shape.contraction_polys.len() == n - 1
        && shape.reactions.len() == n
        && shape.contraction_at_node.len() == n;
    let nodes_ok = shape.nodes.windows(2).all(|w| w[0].s < w[1].s) && shape.nodes.iter().all(|nd| nd.s.is_finite());
    if !(sizes_ok && nodes_ok && shape.length.is_finite() && shape.length > 0.0) {
        return Err(Error::invalid("snapshot", "holds an inconsistent shape"));
    }
    Ok(())
}

/// A copy of `shape` safe to hand to a solver after restoring: its solve id cleared, so it
/// is never mistaken for the solver's own last solution.
pub fn restored_shape(shape: &Shape) -> Shape {
    let mut s = shape.clone();
    s.solve_id = 0;
    s
}
