//! CPU time for the benchmarks: on a machine shared with other jobs, wall time measures the
//! neighbours as much as the code.

/// CPU seconds used so far by the live threads of this process (Linux schedstat, nanoseconds),
/// for multi-threaded work such as rayon's. The kernel updates these counters only at scheduler
/// ticks (every few milliseconds), so intervals must be long; a thread that has exited no longer
/// counts.
pub fn process_cpu_seconds() -> f64 {
    let mut ns = 0u64;
    for task in std::fs::read_dir("/proc/self/task").into_iter().flatten().flatten() {
        if let Ok(text) = std::fs::read_to_string(task.path().join("schedstat")) {
            ns += text.split_whitespace().next().and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
        }
    }
    ns as f64 * 1e-9
}

/// CPU time of the calling thread, nanoseconds (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`,
/// precise to the nanosecond, unlike schedstat): for single-threaded code timed in short runs.
pub fn thread_cpu_ns() -> u64 {
    #[repr(C)]
    struct Timespec {
        seconds: i64,
        nanoseconds: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, time: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec { seconds: 0, nanoseconds: 0 };
    // SAFETY: libc's clock_gettime (std links libc on Linux) writes one timespec to a valid pointer.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    t.seconds as u64 * 1_000_000_000 + t.nanoseconds as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::hint::black_box;
    use std::time::Duration;

    /// Spins until this thread has used `ns` of CPU time.
    fn spin(ns: u64) {
        let start = thread_cpu_ns();
        let mut x = 0u64;
        while thread_cpu_ns() - start < ns {
            x = black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
    }

    #[test]
    fn thread_time_counts_work_and_not_sleep() {
        let start = thread_cpu_ns();
        std::thread::sleep(Duration::from_millis(200));
        assert!(thread_cpu_ns() - start < 50_000_000, "a sleep used {} ns of CPU", thread_cpu_ns() - start);
        let start = thread_cpu_ns();
        spin(50_000_000);
        let used = thread_cpu_ns() - start;
        assert!((50_000_000..100_000_000).contains(&used), "{used} ns");
    }

    #[test]
    fn process_time_counts_the_other_threads() {
        let (done, wait) = std::sync::mpsc::channel();
        let (release, hold) = std::sync::mpsc::channel::<()>();
        let start = process_cpu_seconds();
        // The worker stays alive until measured: an exited thread leaves /proc/self/task.
        let worker = std::thread::spawn(move || {
            spin(300_000_000);
            done.send(()).unwrap();
            hold.recv().unwrap();
        });
        wait.recv().unwrap();
        let used = process_cpu_seconds() - start;
        release.send(()).unwrap();
        worker.join().unwrap();
        assert!(used >= 0.2, "the worker's 0.3 s of CPU counted {used} s");
    }
}
