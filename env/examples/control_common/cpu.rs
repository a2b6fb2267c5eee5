//! This thread's CPU time, for costs measured on a machine shared with other jobs (where
//! wall time includes waiting for a core). Linux only; `None` elsewhere.

/// User + system CPU seconds of the calling thread (10 ms resolution).
pub fn thread_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let fields: Vec<&str> = stat.rsplit(')').next()?.split_whitespace().collect();
    let ticks = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}
