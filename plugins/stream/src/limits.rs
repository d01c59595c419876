//! Token buckets: requests per second from each source address, and bytes per second
//! to each target address, for the addresses seen most recently ([`Recent`]).

use crate::recent::Recent;
use std::net::IpAddr;
use std::time::Instant;

/// Source addresses the rate limiter keeps track of, and target addresses the byte cap
/// does; past that, the one seen least recently is forgotten (a flood of forged
/// addresses cannot grow them without bound, nor reset the sources that keep sending).
pub(crate) const MAX_TRACKED_SOURCES: usize = 4_096;

/// A token bucket of bytes: it refills at the cap a second, up to a second's worth.
pub(crate) struct Budget {
    bytes: f64,
    since: Instant,
    /// Where the next sample's datagrams start among the host's clients.
    pub next_client: usize,
}

impl Budget {
    pub fn full(cap: u64, now: Instant) -> Self {
        Budget {
            bytes: cap as f64,
            since: now,
            next_client: 0,
        }
    }

    /// How many of `wanted` datagrams of `len` bytes may go now (taken from it).
    pub fn take(&mut self, wanted: usize, len: usize, cap: u64, now: Instant) -> usize {
        let len = len.max(1) as f64;
        // a line longer than a second's worth still goes, at that average
        let room = (cap as f64).max(len);
        let refill = now.duration_since(self.since).as_secs_f64() * cap as f64;
        self.bytes = (self.bytes + refill).min(room);
        self.since = now;
        let allowed = ((self.bytes / len) as usize).min(wanted);
        self.bytes -= allowed as f64 * len;
        allowed
    }
}

/// A token bucket per source address, for the sources seen most recently.
pub(crate) struct RateLimiter {
    rate: f64,
    burst: f64,
    sources: Recent<IpAddr, (f64, Instant)>,
}

impl RateLimiter {
    pub fn new(rate: f64, burst: f64) -> Self {
        RateLimiter {
            rate,
            burst,
            sources: Recent::new(MAX_TRACKED_SOURCES),
        }
    }

    pub fn allow(&mut self, source: IpAddr, now: Instant) -> bool {
        let (tokens, since) = self.sources.touch(source, || (self.burst, now));
        *tokens = (*tokens + now.duration_since(*since).as_secs_f64() * self.rate).min(self.burst);
        *since = now;
        if *tokens >= 1.0 {
            *tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::Ipv4Addr;
    use std::time::Duration;

    #[test]
    fn a_source_that_keeps_sending_stays_limited_however_many_others_come() {
        // the old table emptied itself at 4,096 sources, giving every source a new burst
        let mut limiter = RateLimiter::new(1e-6, 1.0);
        let now = Instant::now();
        let flooder = IpAddr::from([10, 0, 0, 1]);
        assert!(limiter.allow(flooder, now));
        for k in 0..20_000u32 {
            let other = IpAddr::from(Ipv4Addr::from(0x0b00_0000 + k));
            assert!(limiter.allow(other, now), "a new source gets its burst");
            if k % 100 == 0 {
                assert!(!limiter.allow(flooder, now), "reset after {k} others");
            }
            assert!(limiter.sources.len() <= MAX_TRACKED_SOURCES);
        }
    }

    #[test]
    fn a_source_gone_quiet_is_the_one_forgotten() {
        let mut limiter = RateLimiter::new(1e-6, 1.0);
        let now = Instant::now();
        let quiet = IpAddr::from([10, 0, 0, 1]);
        assert!(limiter.allow(quiet, now));
        for k in 0..MAX_TRACKED_SOURCES as u32 - 1 {
            limiter.allow(IpAddr::from(Ipv4Addr::from(0x0b00_0000 + k)), now);
        }
        assert!(!limiter.allow(quiet, now), "still tracked");
        for k in 0..MAX_TRACKED_SOURCES as u32 {
            limiter.allow(IpAddr::from(Ipv4Addr::from(0x0c00_0000 + k)), now);
        }
        assert!(
            limiter.allow(quiet, now),
            "forgotten: the least recently seen"
        );
    }

    #[test]
    fn a_byte_budget_allows_a_seconds_worth_then_the_cap_a_second() {
        let start = Instant::now();
        let mut budget = Budget::full(10_000, start);
        assert_eq!(budget.take(100, 1_000, 10_000, start), 10);
        assert_eq!(budget.take(100, 1_000, 10_000, start), 0);
        let later = start + Duration::from_millis(500);
        assert_eq!(budget.take(100, 1_000, 10_000, later), 5);
        // never more than a second's worth saved up
        let much_later = later + Duration::from_secs(60);
        assert_eq!(budget.take(100, 1_000, 10_000, much_later), 10);
    }
}
