//! N environments stepped in parallel (rayon), with gymnasium 1.x's autoreset modes and
//! time limit, bit-identical for any number of threads: every sub-environment has its own
//! random stream (sub-env i seeded with `seed + i`) and nothing is reduced across them.
//!
//! Semantics, as `gymnasium.vector.SyncVectorEnv` over time-limited single environments:
//! - **NextStep** (default): an episode that ended at step t is reset at step t+1, whose action
//!   for it is ignored; that step returns the reset observation, reward 0 and both flags false.
//! - **SameStep**: the ending step returns the reset observation; the episode's last
//!   observation is kept as the final observation (with a mask).
//! - **Disabled**: nothing resets by itself; stepping an ended sub-environment is an error,
//!   and `reset` with a mask resets the chosen ones.
//!
//! Truncation: with `max_episode_steps = m`, the m-th step of an episode is truncated (and
//! may also be terminated), as gymnasium's `TimeLimit`.

use super::config::{EnvConfig, TaskKind};
use super::single::Env;
use super::task::StepOutcome;
use crate::error::{Error, Result};
use rayon::prelude::*;

/// When ended sub-environments reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AutoresetMode {
    /// On the step after the one that ended the episode (gymnasium's default).
    NextStep,
    /// On the step that ended the episode.
    SameStep,
    /// Only when asked, by a masked reset.
    Disabled,
}

impl AutoresetMode {
    /// The mode of gymnasium's name (`"NextStep"`, `"SameStep"`, `"Disabled"`).
    pub fn from_name(name: &str) -> Result<AutoresetMode> {
        match name {
            "NextStep" | "next_step" => Ok(AutoresetMode::NextStep),
            "SameStep" | "same_step" => Ok(AutoresetMode::SameStep),
            "Disabled" | "disabled" => Ok(AutoresetMode::Disabled),
            other => Err(Error::invalid("autoreset_mode", format!("'{other}' is not NextStep, SameStep or Disabled"))),
        }
    }
}

/// Where a batched step writes (one row per sub-environment).
pub struct Batch<'a> {
    /// Observations, `num_envs × obs_len`.
    pub obs: &'a mut [f32],
    /// Rewards.
    pub rewards: &'a mut [f64],
    /// Terminated flags.
    pub terminated: &'a mut [bool],
    /// Truncated flags.
    pub truncated: &'a mut [bool],
}

/// Per sub-environment state besides the environment itself.
#[derive(Clone, Debug, Default)]
struct Slot {
    /// The episode ended on the last step (NextStep: reset on the next; Disabled: must be
    /// reset by a mask).
    ended: bool,
    outcome: StepOutcome,
    /// SameStep: the step ended the episode and `final_obs` holds its last observation.
    has_final: bool,
}

/// The native vector environment.
#[derive(Debug)]
pub struct VecEnv {
    envs: Vec<Env>,
    slots: Vec<Slot>,
    final_obs: Vec<f32>,
    mode: AutoresetMode,
    max_episode_steps: Option<u64>,
    obs_len: usize,
    action_len: usize,
    pool: Option<rayon::ThreadPool>,
}

impl VecEnv {
    /// `num_envs` environments of `kind` with `config`'s options; `threads` worker threads
    /// (`None`: rayon's global pool, one per core).
    pub fn new(
        kind: TaskKind,
        config: &EnvConfig,
        num_envs: usize,
        mode: AutoresetMode,
        max_episode_steps: Option<u64>,
        threads: Option<usize>,
    ) -> Result<VecEnv> {
        if num_envs == 0 || num_envs > 65_536 {
            return Err(Error::invalid("num_envs", format!("{num_envs} must be in 1..=65536")));
        }
        if max_episode_steps == Some(0) {
            return Err(Error::invalid("max_episode_steps", "must be at least 1 (or None for no limit)"));
        }
        let pool = match threads {
            None => None,
            Some(0) => return Err(Error::invalid("num_threads", "must be at least 1")),
            Some(t) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| Error::invalid("num_threads", format!("cannot start {t} threads: {e}")))?,
            ),
        };
        let first = Env::new(kind, config)?;
        let (obs_len, action_len) = (first.observation_space().len(), first.action_len());
        let mut envs = vec![first; num_envs];
        // Clones share the first one's entropy seed: give each its own stream.
        for env in envs.iter_mut().skip(1) {
            env.seed(super::single::entropy_seed());
        }
        Ok(VecEnv {
            slots: vec![Slot::default(); num_envs],
            final_obs: vec![0.0; num_envs * obs_len],
            envs,
            mode,
            max_episode_steps,
            obs_len,
            action_len,
            pool,
        })
    }

    /// Number of sub-environments.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Observation length of one sub-environment.
    pub fn obs_len(&self) -> usize {
        self.obs_len
    }

    /// Action length of one sub-environment.
    pub fn action_len(&self) -> usize {
        self.action_len
    }

    /// The autoreset mode.
    pub fn mode(&self) -> AutoresetMode {
        self.mode
    }

    /// The sub-environments.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// The step limit.
    pub fn max_episode_steps(&self) -> Option<u64> {
        self.max_episode_steps
    }

    /// What the last step reported per sub-environment (for optional infos).
    pub fn outcomes(&self) -> impl Iterator<Item = &StepOutcome> {
        self.slots.iter().map(|s| &s.outcome)
    }

    /// SameStep: the sub-environments whose last step ended an episode, and their final
    /// observations (`num_envs × obs_len`; rows of the others are stale).
    pub fn final_observations(&self) -> (Vec<bool>, &[f32]) {
        (self.slots.iter().map(|s| s.has_final).collect(), &self.final_obs)
    }

    /// Resets the sub-environments selected by `mask` (all if `None`), each reseeded with
    /// its entry of `seeds` when given (`None` entries continue their stream). Writes their
    /// observations into the rows of `obs` (`num_envs × obs_len`); other rows are untouched.
    pub fn reset(&mut self, seeds: Option<&[Option<u64>]>, mask: Option<&[bool]>, obs: &mut [f32]) -> Result<()> {
        let n = self.num_envs();
        self.check_rows("observation buffer", obs.len(), self.obs_len)?;
        if let Some(s) = seeds {
            if s.len() != n {
                return Err(Error::invalid("seeds", format!("{} seeds for {n} environments", s.len())));
            }
        }
        if let Some(m) = mask {
            if m.len() != n {
                return Err(Error::invalid("reset_mask", format!("has {} entries for {n} environments", m.len())));
            }
            if !m.iter().any(|&b| b) {
                return Err(Error::invalid("reset_mask", "must select at least one environment"));
            }
        }
        let d = self.obs_len;
        let work = |(i, ((env, slot), row)): (usize, ((&mut Env, &mut Slot), &mut [f32]))| -> Result<()> {
            if mask.is_some_and(|m| !m[i]) {
                return Ok(());
            }
            env.reset(seeds.and_then(|s| s[i]), row)?;
            *slot = Slot::default();
            Ok(())
        };
        let items = self.envs.iter_mut().zip(self.slots.iter_mut()).zip(obs.chunks_mut(d)).enumerate();
        let results: Vec<Result<()>> = map_in_order(&self.pool, items, work);
        results.into_iter().collect()
    }

    /// Steps every sub-environment with its row of `actions` (`num_envs × action_len`),
    /// resetting per the autoreset mode. Every action row is checked before anything is
    /// stepped, so a bad one leaves the batch untouched.
    pub fn step(&mut self, actions: &[f32], out: Batch<'_>) -> Result<()> {
        let (n, a) = (self.num_envs(), self.action_len);
        self.check_rows("actions", actions.len(), a)?;
        self.check_rows("observation buffer", out.obs.len(), self.obs_len)?;
        if out.rewards.len() != n || out.terminated.len() != n || out.truncated.len() != n {
            return Err(Error::invalid("step buffers", format!("rewards and flags need {n} entries each")));
        }
        for (i, (env, slot)) in self.envs.iter().zip(&self.slots).enumerate() {
            let resets = slot.ended && self.mode == AutoresetMode::NextStep;
            if slot.ended && self.mode == AutoresetMode::Disabled {
                return Err(Error::invalid(
                    format!("environment {i}"),
                    "its episode has ended and autoreset is disabled: reset it with a reset_mask first",
                ));
            }
            if !resets {
                env.check_action(&actions[i * a..(i + 1) * a])
                    .map_err(|e| Error::invalid(format!("environment {i}"), e))?;
            }
        }
        let (mode, limit, d) = (self.mode, self.max_episode_steps, self.obs_len);
        let items = self
            .envs
            .iter_mut()
            .zip(self.slots.iter_mut())
            .zip(out.obs.chunks_mut(d))
            .zip(self.final_obs.chunks_mut(d))
            .zip(actions.chunks(a))
            .zip(out.rewards.iter_mut().zip(out.terminated.iter_mut().zip(out.truncated.iter_mut())))
            .enumerate();
        let work = |(_, (((((env, slot), obs), final_obs), action), (reward, (terminated, truncated)))): (usize, _)| {
            let row = Row { obs, final_obs, action, reward, terminated, truncated };
            step_one(env, slot, row, (mode, limit))
        };
        let results: Vec<Result<()>> = map_in_order(&self.pool, items, work);
        results.into_iter().collect()
    }

    /// A snapshot of sub-environment `index` (see [`Env::snapshot`]).
    pub fn snapshot(&self, index: usize) -> Result<Vec<u8>> {
        self.env(index)?.snapshot()
    }

    /// Restores a snapshot into sub-environment `index`; its episode has ended (and will
    /// autoreset, or must be reset) if the snapshot's had, by termination or time limit.
    /// Returns the restored observation.
    pub fn restore(&mut self, index: usize, bytes: &[u8]) -> Result<&[f32]> {
        self.env(index)?;
        let env = &mut self.envs[index];
        env.restore(bytes)?;
        let truncated = self.max_episode_steps.is_some_and(|m| env.episode_steps() >= m);
        self.slots[index] = Slot { ended: env.ended() || truncated, ..Slot::default() };
        Ok(env.last_observation())
    }

    fn env(&self, index: usize) -> Result<&Env> {
        self.envs.get(index).ok_or_else(|| {
            Error::invalid("environment index", format!("{index} is out of range ({} environments)", self.envs.len()))
        })
    }

    fn check_rows(&self, what: &str, len: usize, row: usize) -> Result<()> {
        let n = self.num_envs();
        if len != n * row {
            return Err(Error::invalid(what, format!("has {len} entries, expected {n} × {row} = {}", n * row)));
        }
        Ok(())
    }
}

/// One sub-environment's share of a batched step.
struct Row<'a> {
    obs: &'a mut [f32],
    final_obs: &'a mut [f32],
    action: &'a [f32],
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
}

/// Steps (or autoresets) one sub-environment under the autoreset `mode` and step `limit`.
fn step_one(env: &mut Env, slot: &mut Slot, row: Row<'_>, (mode, limit): (AutoresetMode, Option<u64>)) -> Result<()> {
    slot.has_final = false;
    if slot.ended && mode == AutoresetMode::NextStep {
        env.reset(None, row.obs)?;
        *slot = Slot::default();
        (*row.reward, *row.terminated, *row.truncated) = (0.0, false, false);
        return Ok(());
    }
    let outcome = env.step(row.action, row.obs)?;
    slot.outcome = outcome;
    *row.reward = outcome.reward;
    *row.terminated = outcome.terminated;
    *row.truncated = limit.is_some_and(|m| env.episode_steps() >= m);
    slot.ended = *row.terminated || *row.truncated;
    if slot.ended && mode == AutoresetMode::SameStep {
        row.final_obs.copy_from_slice(row.obs);
        env.reset(None, row.obs)?;
        let outcome = slot.outcome;
        *slot = Slot { outcome, has_final: true, ..Slot::default() };
    }
    Ok(())
}

/// Runs `f` on `pool` (or the global pool).
fn run<T: Send>(pool: &Option<rayon::ThreadPool>, f: impl FnOnce() -> T + Send) -> T {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// Maps `f` over `items` in order: on the calling thread for a single environment (a pool
/// would only add a hand-off to a worker and its wake-up, which a remote step pays after every
/// round trip), else in parallel on `pool` (or the global pool).
fn map_in_order<I, R>(pool: &Option<rayon::ThreadPool>, items: I, f: impl Fn(I::Item) -> R + Sync + Send) -> Vec<R>
where
    I: Iterator,
    I::Item: Send,
    R: Send,
{
    let items: Vec<I::Item> = items.collect();
    if items.len() <= 1 {
        return items.into_iter().map(f).collect();
    }
    run(pool, || items.into_par_iter().with_min_len(1).map(f).collect())
}
