//! Raising a thread's scheduling priority, for the threads that must run on time: each
//! tape's reader, and the capture's update.

use std::io;

/// The real-time priority the reader threads (and the capture thread) ask for: low
/// (of 1 to 99), above every ordinary thread and below the system's own real-time ones.
pub const RAISED_RT_PRIORITY: i32 = 10;

/// The niceness asked for where the real-time class is not allowed.
pub const RAISED_NICE: i32 = -10;

/// How [`raise_thread_priority`] raised a thread.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Raised {
    /// `SCHED_RR` at [`RAISED_RT_PRIORITY`].
    RealTime,
    /// Niceness [`RAISED_NICE`].
    Nice,
}

/// Raises the calling thread's scheduling priority, for threads that must run on time
/// (a tape's poll, the capture's update) while a build, a renderer or a game engine
/// keeps the cores busy. On Linux: `SCHED_RR` at a low real-time priority, which runs
/// the thread as soon as it wakes, ahead of every ordinary thread (measured by
/// `benches/load.rs`: a niceness of -10 still left 50 to 90 Hz of 100 under 4 to 8
/// busy processes, the real-time class kept 100 Hz). These threads sleep between polls
/// and frames, and the kernel's real-time throttling keeps a share of every second for
/// the rest even if one looped. With `SCHED_RESET_ON_FORK`, so that the threads and
/// processes it starts do not inherit the class. Where the real-time class is not allowed
/// (`CAP_SYS_NICE` or `RLIMIT_RTPRIO`), niceness [`RAISED_NICE`] (`RLIMIT_NICE`);
/// where neither is, an error saying so, and the thread runs at normal priority.
pub fn raise_thread_priority() -> Result<Raised, String> {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param {
            sched_priority: RAISED_RT_PRIORITY,
        };
        // reset on fork: threads and processes started from a raised thread (a task
        // pool, a child) run at normal priority unless they raise themselves
        let policy = libc::SCHED_RR | libc::SCHED_RESET_ON_FORK;
        // SAFETY: `param` is a valid sched_param that outlives the call; pid 0 is the
        // calling thread.
        if unsafe { libc::sched_setscheduler(0, policy, &param) } == 0 {
            return Ok(Raised::RealTime);
        }
        let real_time = io::Error::last_os_error();
        // SAFETY: gettid takes nothing and cannot fail.
        let tid = unsafe { libc::gettid() };
        // SAFETY: plain integers (PRIO_PROCESS with a thread id sets that thread alone
        // on Linux); no memory of ours is touched.
        if unsafe { libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, RAISED_NICE) } == 0 {
            return Ok(Raised::Nice);
        }
        Err(format!(
            "normal priority: neither real-time ({real_time}) nor nice {RAISED_NICE} ({}) \
             is permitted; CAP_SYS_NICE, or an RLIMIT_RTPRIO of {RAISED_RT_PRIORITY}, \
             allows it",
            io::Error::last_os_error()
        ))
    }
    #[cfg(not(target_os = "linux"))]
    {
        Err("normal priority: raising a thread's priority is done on Linux only".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_os = "linux")]
    #[test]
    fn threads_started_from_a_raised_thread_do_not_inherit_the_real_time_class() {
        std::thread::spawn(|| {
            if raise_thread_priority() != Ok(Raised::RealTime) {
                // not permitted here (no CAP_SYS_NICE nor RLIMIT_RTPRIO): nothing to check
                return;
            }
            // SAFETY: pid 0 is the calling thread; no memory is touched
            let raised = unsafe { libc::sched_getscheduler(0) };
            assert_eq!(raised, libc::SCHED_RR | libc::SCHED_RESET_ON_FORK);
            let child = std::thread::spawn(|| {
                // SAFETY: as above
                unsafe { libc::sched_getscheduler(0) }
            })
            .join()
            .unwrap();
            assert_eq!(child, libc::SCHED_OTHER, "the child thread's policy");
        })
        .join()
        .unwrap();
    }
}
