//! This thread's CPU time, for the CPU-time drivers.

/// This thread's CPU time, ns, from the scheduler's statistics
/// (/proc/thread-self/schedstat, Linux; None elsewhere), so that a loaded machine does
/// not inflate a figure the way wall-clock time is inflated.
pub fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}
