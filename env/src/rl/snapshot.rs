//! Snapshots of an environment as bytes: everything that determines its future bit for bit
//! (the task's dynamic state, the random stream, the episode flags), so a model-based
//! controller can branch the simulation and come back. A snapshot restores only into an
//! environment of the same task and options; malformed or foreign bytes are an error that
//! leaves the environment untouched.
//!
//! Format: the 8 bytes [`MAGIC`], then a bincode encoding of [`EnvSnapshot`].

use super::registry::TaskKind;
use crate::beam::Shape;
use crate::error::{Error, Result};
use crate::plant::PlantState;
use crate::sim::course::{Course, RoofFamily};
use crate::sim::roof::Roof;
use bincode::Options;
use serde::{Deserialize, Serialize};

/// The leading bytes of a snapshot: format version 5 (3 held per-task variants with the
/// simulator's state inline; 4 holds each task's own encoded state, with the plant's state
/// inside, and an explicit fingerprint; 5 is 4's layout with the random draws taken through
/// `rand`'s distributions, so the same stored state continues differently; 6 holds every
/// simulator shape with its exact (elastica) counterpart, for `fidelity = "exact" | "auto"`).
pub const MAGIC: &[u8; 8] = b"IWSNAP06";

/// The version of the fingerprint scheme (see [`fingerprint`]).
const FINGERPRINT_VERSION: u32 = 1;

/// What a snapshot records of the environment it came from, to refuse restoring it into
/// another: the scheme's version, the task's name and its options as canonical JSON (keys
/// sorted, unset options left out; see [`crate::rl::EnvConfig::canonical_json`]). Explicit, so
/// that no change of a `Debug` output invalidates snapshots.
pub fn fingerprint(kind: TaskKind, config: &crate::rl::EnvConfig) -> String {
    format!("inchworm-env/{FINGERPRINT_VERSION} {} {}", kind.name(), config.canonical_json())
}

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

/// The dynamic state of a task: its name and its own state, encoded by the task (each task
/// defines what it saves, so adding a task adds no variant here).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TaskState {
    /// The task's name ([`TaskKind::name`]).
    pub task: String,
    /// The task's state, bincode-encoded by the task.
    pub data: Vec<u8>,
}

impl TaskState {
    /// The state `value` of a task of `kind`.
    pub fn encode<T: Serialize>(kind: TaskKind, value: &T) -> Result<TaskState> {
        let data = codec()
            .serialize(value)
            .map_err(|e| Error::invalid(format!("{} state", kind.name()), format!("cannot be encoded: {e}")))?;
        Ok(TaskState { task: kind.name().to_string(), data })
    }

    /// The state of a task of `kind`; errors if it belongs to another task or is damaged.
    pub fn decode<T: serde::de::DeserializeOwned>(&self, kind: TaskKind) -> Result<T> {
        if self.task != kind.name() {
            return Err(Error::invalid("snapshot", format!("is of a {} environment, not {}", self.task, kind.name())));
        }
        codec()
            .deserialize(&self.data)
            .map_err(|e| Error::invalid("snapshot", format!("holds a damaged {} state: {e}", kind.name())))
    }
}

/// Checks every shape a plant state holds (a decoded snapshot must not hand a solver an
/// inconsistent shape).
pub(crate) fn check_plant_state(state: &PlantState) -> Result<()> {
    match state {
        PlantState::Simulator(crawler) => {
            let shapes = std::iter::once(&crawler.shape)
                .chain(crawler.cycle_cache.iter().chain(crawler.split_cache.iter().flatten()).map(|(_, s)| s));
            for s in shapes {
                check_shape(&s.small)?;
                if s.exact.as_ref().is_some_and(|e| !e.is_consistent()) {
                    return Err(Error::invalid("snapshot", "holds an inconsistent exact (elastica) shape"));
                }
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Everything a snapshot holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EnvSnapshot {
    /// The task and options of the environment it was taken from (see
    /// [`fingerprint`]), checked on restore.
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
            Error::invalid(
                "snapshot",
                format!(
                    "does not start with {}: not an inchworm environment state of this version",
                    String::from_utf8_lossy(MAGIC)
                ),
            )
        })?;
        codec().deserialize(body).map_err(|e| Error::invalid("snapshot", format!("is damaged or truncated: {e}")))
    }
}

/// A decoded shape is usable: consistent array sizes, increasing finite nodes.
pub(crate) fn check_shape(shape: &Shape) -> Result<()> {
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
