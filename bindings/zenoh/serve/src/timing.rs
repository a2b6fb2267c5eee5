//! Where a group's steps spend their time on the server, from the query's arrival in the
//! network callback to its reply handed to Zenoh: medians of log-scale histograms (a few
//! relaxed atomic adds per step), logged when the group closes (`group closed … wait_us=…
//! run_us=… reply_us=…`; `baselines/bench_remote.py` reads them).

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::time::Duration;

/// Buckets per doubling of a [`Histogram`] (a bucket spans 9 %).
const PER_OCTAVE: f64 = 8.0;
/// Buckets of a [`Histogram`]: up to 2^32 ns (4.3 s); longer lands in the last.
const BUCKETS: usize = 256;

/// A histogram of durations over logarithmic buckets.
#[derive(Debug)]
struct Histogram {
    counts: [AtomicU32; BUCKETS],
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram { counts: std::array::from_fn(|_| AtomicU32::new(0)) }
    }
}

impl Histogram {
    fn add(&self, d: Duration) {
        let ns = d.as_nanos().max(1) as f64;
        let bucket = ((ns.log2() * PER_OCTAVE) as usize).min(BUCKETS - 1);
        self.counts[bucket].fetch_add(1, Ordering::Relaxed);
    }

    /// The median (µs, to the bucket's middle; 0 if empty).
    fn median_us(&self) -> f64 {
        let counts: Vec<u64> = self.counts.iter().map(|c| u64::from(c.load(Ordering::Relaxed))).collect();
        let total: u64 = counts.iter().sum();
        let mut seen = 0;
        for (bucket, &c) in counts.iter().enumerate() {
            seen += c;
            if total > 0 && 2 * seen >= total {
                let ns = ((bucket as f64 + 0.5) / PER_OCTAVE).exp2();
                return (ns / 100.0).round() / 10.0;
            }
        }
        0.0
    }
}

/// The steps of one group: how many, how many ran inline, and the histograms of their parts.
#[derive(Debug, Default)]
pub struct StepTimes {
    steps: AtomicU64,
    inline: AtomicU64,
    /// Arrival to the start of the step: decoding, and for a queued step the hand-over to the
    /// group's thread and the wait for its turn.
    wait: Histogram,
    /// The step itself (the simulator).
    run: Histogram,
    /// Encoding the reply and handing it to Zenoh.
    reply: Histogram,
}

impl StepTimes {
    /// Records one step.
    pub fn add(&self, inline: bool, wait: Duration, run: Duration, reply: Duration) {
        self.steps.fetch_add(1, Ordering::Relaxed);
        self.inline.fetch_add(u64::from(inline), Ordering::Relaxed);
        self.wait.add(wait);
        self.run.add(run);
        self.reply.add(reply);
    }

    /// Logs the counts and medians (at info level, "group closed").
    pub fn log(&self, group: u64, reason: impl std::fmt::Debug) {
        tracing::info!(
            group,
            ?reason,
            steps = self.steps.load(Ordering::Relaxed),
            inline = self.inline.load(Ordering::Relaxed),
            wait_us = self.wait.median_us(),
            run_us = self.run.median_us(),
            reply_us = self.reply.median_us(),
            "group closed"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_lands_within_a_bucket_of_the_true_one() {
        let h = Histogram::default();
        assert_eq!(h.median_us(), 0.0);
        for us in [3, 40, 41, 42, 43, 44, 5000] {
            h.add(Duration::from_micros(us));
        }
        let m = h.median_us();
        assert!((m / 42.0 - 1.0).abs() < 0.05, "median {m} µs, the true one 42");
        let big = Histogram::default();
        big.add(Duration::from_secs(100)); // beyond the last bucket's start: counted there
        assert!(big.median_us() > 4e6);
    }
}
