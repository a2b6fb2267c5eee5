//! A group's mailbox: the bounded queue of its requests and the rule of who runs them. A
//! group is an actor, its requests run one at a time in arrival order; a step that reaches an
//! idle group (nothing running, nothing queued) whose last step took at most the inline budget
//! runs at once in the network callback that brought it, answered from there (the bare
//! round trip's path: no hand-over to another thread); everything else waits in the queue
//! for the group's own thread. A request that waited past the request timeout is answered
//! with a timeout error unprocessed (its client has given up); a closed group answers what is
//! still queued with the reason it closed, and its thread ends once nothing runs.

use crate::group::{answer, CloseReason, Group, GroupShared, Job};
use crate::timing::StepTimes;
use inchworm_wire::{ErrorCode, Request, WireError};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// What [`Mailbox::last_step_ns`] holds before the first step: no step is known to be cheap.
const UNMEASURED: u64 = u64::MAX;

/// Locks a mutex, recovering the data if a thread panicked while holding it.
pub fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The queue and whether a request is being run.
struct Queue {
    jobs: VecDeque<Job>,
    running: bool,
    open: bool,
}

/// How a mailbox schedules (from the server's limits).
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    /// Most queued requests; more are refused as busy.
    pub capacity: usize,
    /// A queued request older than this is answered with a timeout error.
    pub request_timeout: Duration,
    /// A step of an idle group runs inline if the group's last step took at most this
    /// (zero: never inline).
    pub inline_budget: Duration,
}

/// A group's mailbox, shared by the network callbacks and the group's thread.
pub struct Mailbox {
    shared: Arc<GroupShared>,
    schedule: Schedule,
    queue: Mutex<Queue>,
    /// Wakes the group's thread: a request was queued, a run ended with requests queued, or
    /// the group closed.
    wake: Condvar,
    group: Mutex<Group>,
    /// How long the group's last step took (ns), [`UNMEASURED`] before the first.
    last_step_ns: AtomicU64,
    times: StepTimes,
}

impl Mailbox {
    /// The mailbox of `group`.
    pub fn new(group: Group, shared: Arc<GroupShared>, schedule: Schedule) -> Mailbox {
        Mailbox {
            shared,
            schedule,
            queue: Mutex::new(Queue { jobs: VecDeque::new(), running: false, open: true }),
            wake: Condvar::new(),
            group: Mutex::new(group),
            last_step_ns: AtomicU64::new(UNMEASURED),
            times: StepTimes::default(),
        }
    }

    /// Takes a request from a network callback: runs it here if it may run inline, else
    /// queues it for the group's thread; a closed group or a full queue answers at once.
    pub fn submit(&self, job: Job) {
        let mut queue = lock(&self.queue);
        if !queue.open {
            drop(queue);
            return answer(&job.query, &job.header, Err(self.shared.close_reason().error(self.shared.id)));
        }
        if !queue.running && queue.jobs.is_empty() && self.may_run_inline(&job.request) {
            queue.running = true;
            drop(queue);
            self.run(&job, true);
            self.finish_run();
            return;
        }
        if queue.jobs.len() >= self.schedule.capacity {
            drop(queue);
            let e = WireError::general(
                ErrorCode::Busy,
                format!("group {} has {} requests queued", self.shared.id, self.schedule.capacity),
            );
            return answer(&job.query, &job.header, Err(e));
        }
        queue.jobs.push_back(job);
        if !queue.running {
            self.wake.notify_one();
        }
    }

    /// True for a step whose group's last step fitted the inline budget.
    fn may_run_inline(&self, request: &Request) -> bool {
        let last = self.last_step_ns.load(Ordering::Relaxed);
        matches!(request, Request::Step { .. })
            && last != UNMEASURED
            && Duration::from_nanos(last) <= self.schedule.inline_budget
    }

    /// Ends a run: wakes the group's thread if requests queued meanwhile or the group closed.
    fn finish_run(&self) {
        let mut queue = lock(&self.queue);
        queue.running = false;
        if !queue.jobs.is_empty() || !queue.open {
            self.wake.notify_one();
        }
    }

    /// Runs one request (the queue marks it running) and answers it.
    fn run(&self, job: &Job, inline: bool) {
        let started = Instant::now();
        let waited = started.duration_since(job.arrived);
        let reason = self.shared.close_reason();
        let result = if reason != CloseReason::Open {
            Err(reason.error(self.shared.id))
        } else if !inline && waited > self.schedule.request_timeout {
            Err(WireError::general(
                ErrorCode::Timeout,
                format!(
                    "the request waited {:.1} s for its turn (limit {:.1} s)",
                    waited.as_secs_f64(),
                    self.schedule.request_timeout.as_secs_f64()
                ),
            ))
        } else {
            self.shared.touch();
            let result = lock(&self.group).handle_guarded(&self.shared, &job.header, &job.request);
            if matches!(job.request, Request::Step { .. }) && result.is_ok() {
                let took = u64::try_from(started.elapsed().as_nanos()).unwrap_or(UNMEASURED - 1);
                self.last_step_ns.store(took, Ordering::Relaxed);
            }
            result
        };
        let handled = Instant::now();
        answer(&job.query, &job.header, result);
        if matches!(job.request, Request::Step { .. }) {
            self.times.add(inline, waited, handled - started, handled.elapsed());
        }
    }

    /// Marks the group closed and wakes its thread, which answers what is queued with the
    /// close reason and ends once nothing runs.
    pub fn close(&self) {
        lock(&self.queue).open = false;
        self.wake.notify_one();
    }

    /// The group's thread: runs queued requests in order until the group is closed, drained
    /// and idle.
    pub fn serve(&self) {
        loop {
            let job = {
                let mut queue = lock(&self.queue);
                loop {
                    if !queue.running {
                        if let Some(job) = queue.jobs.pop_front() {
                            queue.running = true;
                            break job;
                        }
                        if !queue.open {
                            return self.times.log(self.shared.id, self.shared.close_reason());
                        }
                    }
                    queue = self.wake.wait(queue).unwrap_or_else(|poisoned| poisoned.into_inner());
                }
            };
            self.run(&job, false);
            lock(&self.queue).running = false;
        }
    }
}
