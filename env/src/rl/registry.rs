//! The tasks by name: one table says what each task is called, which options it takes and how
//! it is built over the simulator. Adding a task is a local change: write its module (a type
//! implementing [`Task`] + `Clone`), add a variant to [`TaskKind`] and one row to [`TABLE`].
//! Everything else — option checks, environments, vector envs, snapshots, the Python
//! bindings and the servers — reads this table.

use super::config::EnvConfig;
use super::gait_task::GaitTask;
use super::roof_crawl::RoofCrawl;
use super::target_shape::TargetShape;
use super::task::Task;
use crate::error::{Error, Result};

/// The tasks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TaskKind {
    /// One step = one gait cycle under a roof course; the action sets the arch voltages.
    RoofCrawl,
    /// One step = one quasi-static phase; the action is the next five voltages.
    Gait,
    /// One step = one shape; the reward is minus the error to a target profile.
    TargetShape,
}

/// The options every task takes.
const COMMON_OPTIONS: [&str; 4] = ["robot", "substeps", "phase_tolerance_um", "tie"];

/// The options of the crawling tasks (a course, a reward from displacement and roof loss).
const CRAWL_OPTIONS: [&str; 11] = [
    "effects",
    "fidelity",
    "course",
    "margin_mm",
    "displacement_scale_cm",
    "loss_weight",
    "loss_scale_cm",
    "loss_cap_cm",
    "collision_penalty",
    "roof_samples",
    "lookahead",
];

/// One row of the table.
struct Entry {
    kind: TaskKind,
    name: &'static str,
    /// Options beyond [`COMMON_OPTIONS`].
    options: &'static [&'static [&'static str]],
    build: fn(&EnvConfig) -> Result<BoxedTask>,
}

fn boxed<T: Task + Clone + Sync + 'static>(task: T) -> BoxedTask {
    BoxedTask(Box::new(task))
}

/// The table (see the module documentation).
const TABLE: [Entry; 3] = [
    Entry {
        kind: TaskKind::RoofCrawl,
        name: "RoofCrawl",
        options: &[&CRAWL_OPTIONS, &["action_mode"]],
        build: |c| RoofCrawl::new(c).map(boxed),
    },
    Entry {
        kind: TaskKind::Gait,
        name: "Gait",
        options: &[&CRAWL_OPTIONS, &["profile_samples"]],
        build: |c| GaitTask::new(c).map(boxed),
    },
    Entry {
        kind: TaskKind::TargetShape,
        name: "TargetShape",
        options: &[&["profile_samples", "targets", "success_error_cm2", "error_scale_cm2"]],
        build: |c| TargetShape::new(c).map(boxed),
    },
];

impl TaskKind {
    fn entry(self) -> &'static Entry {
        TABLE.iter().find(|e| e.kind == self).expect("every task has a row")
    }

    /// Every task, in the table's order.
    pub fn all() -> impl Iterator<Item = TaskKind> {
        TABLE.iter().map(|e| e.kind)
    }

    /// The task's name as in the environment ids (`inchworm/RoofCrawl-v0`, …).
    pub fn name(self) -> &'static str {
        self.entry().name
    }

    /// The task of a name (as in [`TaskKind::name`]).
    pub fn from_name(name: &str) -> Result<TaskKind> {
        TABLE.iter().find(|e| e.name == name).map(|e| e.kind).ok_or_else(|| {
            let names: Vec<&str> = TABLE.iter().map(|e| e.name).collect();
            Error::invalid("task", format!("'{name}' is not one of {}", names.join(", ")))
        })
    }

    /// True if the task takes the option `key`.
    pub fn takes_option(self, key: &str) -> bool {
        COMMON_OPTIONS.contains(&key) || self.entry().options.iter().any(|group| group.contains(&key))
    }

    /// The options the task takes.
    pub fn options(self) -> Vec<&'static str> {
        COMMON_OPTIONS.iter().chain(self.entry().options.iter().flat_map(|g| g.iter())).copied().collect()
    }

    /// The task over the simulator with `config`'s options.
    pub fn build(self, config: &EnvConfig) -> Result<BoxedTask> {
        config.check_applies_to(self)?;
        (self.entry().build)(config)
    }
}

/// A task of any kind, over the simulator (what environments hold).
pub struct BoxedTask(Box<dyn CloneTask>);

/// A [`Task`] that can be cloned behind a box.
trait CloneTask: Task + Sync {
    fn clone_box(&self) -> Box<dyn CloneTask>;
}

impl<T: Task + Clone + Sync + 'static> CloneTask for T {
    fn clone_box(&self) -> Box<dyn CloneTask> {
        Box::new(self.clone())
    }
}

impl Clone for BoxedTask {
    fn clone(&self) -> Self {
        BoxedTask(self.0.clone_box())
    }
}

impl std::fmt::Debug for BoxedTask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "BoxedTask({})", self.0.kind().name())
    }
}

impl std::ops::Deref for BoxedTask {
    type Target = dyn Task;
    fn deref(&self) -> &Self::Target {
        // Upcast from the cloneable task to the task.
        &*self.0 as &dyn Task
    }
}

impl std::ops::DerefMut for BoxedTask {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut *self.0 as &mut dyn Task
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_tasks() {
        for kind in TaskKind::all() {
            assert_eq!(TaskKind::from_name(kind.name()).unwrap(), kind);
        }
        let e = TaskKind::from_name("Swim").unwrap_err().to_string();
        assert!(e.contains("RoofCrawl, Gait, TargetShape"), "{e}");
    }

    #[test]
    fn every_option_of_the_config_belongs_to_some_task() {
        let keys = EnvConfig::keys();
        for key in &keys {
            assert!(TaskKind::all().any(|k| k.takes_option(key)), "option '{key}' is taken by no task");
        }
        for kind in TaskKind::all() {
            for key in kind.options() {
                assert!(keys.iter().any(|k| k == key), "{} lists '{key}', which is not an option", kind.name());
            }
        }
    }
}
