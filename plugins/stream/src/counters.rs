//! What the output server has done, counted by its threads (the requests thread and
//! the senders) for the status line and the tests.

use std::sync::atomic::{AtomicU64, Ordering};

/// What the server has done, for the status line and the tests.
#[derive(Debug, Default)]
pub struct ServerCounters {
    pub requests: AtomicU64,
    pub malformed: AtomicU64,
    /// Requests naming another host than their source, refused.
    pub refused_forwarding: AtomicU64,
    pub rate_limited: AtomicU64,
    /// New continuous clients refused because the cap was reached.
    pub refused_full: AtomicU64,
    /// New continuous clients refused because their address had as many as it may.
    pub refused_host_full: AtomicU64,
    /// Continuous clients dropped because their address answered "unreachable".
    pub unreachable: AtomicU64,
    pub expired: AtomicU64,
    pub datagrams: AtomicU64,
    /// Datagrams not sent because their address had been sent its bytes for now.
    pub throttled: AtomicU64,
    pub send_errors: AtomicU64,
    /// Samples not sent because the sender threads were behind.
    pub samples_dropped: AtomicU64,
}

impl ServerCounters {
    pub fn get(counter: &AtomicU64) -> u64 {
        counter.load(Ordering::Relaxed)
    }

    /// The requests refused, by reason, in the words the status line uses.
    pub fn refusals(&self) -> [(&'static str, u64); 5] {
        let get = Self::get;
        [
            ("malformed", get(&self.malformed)),
            ("naming another host", get(&self.refused_forwarding)),
            ("rate-limited", get(&self.rate_limited)),
            ("server full", get(&self.refused_full)),
            ("host full", get(&self.refused_host_full)),
        ]
    }
}
