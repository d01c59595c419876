//! The continuous clients, by target address: who is admitted, who is dropped, and what
//! each published sample goes to (those that renewed in time, as many of each
//! address's as its byte budget allows).

use crate::limits::{Budget, MAX_TRACKED_SOURCES};
use crate::recent::Recent;
use std::collections::HashMap;
use std::net::{Ipv4Addr, SocketAddrV4};
use std::time::{Duration, Instant};

/// The continuous clients, by target address, and the byte budgets of target
/// addresses.
#[derive(Default)]
pub(crate) struct Clients {
    /// Each address's ports and when each last asked.
    hosts: HashMap<Ipv4Addr, HashMap<u16, Instant>>,
    count: usize,
    budgets: Option<Recent<Ipv4Addr, Budget>>,
}

/// Why a new continuous client was not admitted.
pub(crate) enum Refused {
    /// The server has `max_clients` already.
    Full,
    /// Its address has `per_host` already.
    HostFull,
}

impl Clients {
    /// Continuous clients now.
    pub fn count(&self) -> usize {
        self.count
    }

    /// `target` asked (again) at `now`: a new client is admitted unless the server has
    /// `max_clients` or its address `per_host`; a known one is renewed.
    pub fn admit(
        &mut self,
        target: SocketAddrV4,
        now: Instant,
        max_clients: usize,
        per_host: usize,
    ) -> Result<(), Refused> {
        let ports = self.hosts.get(target.ip());
        let known = ports.is_some_and(|ports| ports.contains_key(&target.port()));
        if !known {
            if self.count >= max_clients {
                return Err(Refused::Full);
            }
            if ports.map_or(0, HashMap::len) >= per_host {
                return Err(Refused::HostFull);
            }
            self.count += 1;
        }
        self.hosts
            .entry(*target.ip())
            .or_default()
            .insert(target.port(), now);
        Ok(())
    }

    pub fn remove_port(&mut self, target: SocketAddrV4) -> usize {
        let Some(ports) = self.hosts.get_mut(target.ip()) else {
            return 0;
        };
        let removed = usize::from(ports.remove(&target.port()).is_some());
        if ports.is_empty() {
            self.hosts.remove(target.ip());
        }
        self.count -= removed;
        removed
    }

    pub fn remove_host(&mut self, ip: Ipv4Addr) -> usize {
        let removed = self.hosts.remove(&ip).map_or(0, |ports| ports.len());
        self.count -= removed;
        removed
    }

    /// Drops those that did not renew within `timeout`: how many.
    pub fn expire(&mut self, now: Instant, timeout: Duration) -> usize {
        let before = self.count;
        self.hosts.retain(|_, ports| {
            ports.retain(|_, renewed| now.duration_since(*renewed) < timeout);
            !ports.is_empty()
        });
        self.count = self.hosts.values().map(HashMap::len).sum();
        before - self.count
    }

    /// The byte budget of `ip`, under a cap of `cap` bytes a second.
    pub fn budget(&mut self, ip: Ipv4Addr, cap: u64, now: Instant) -> &mut Budget {
        self.budgets
            .get_or_insert_with(|| Recent::new(MAX_TRACKED_SOURCES))
            .touch(ip, || Budget::full(cap, now))
    }

    /// The clients a sample of `len` bytes goes to now, under `cap` bytes a second per
    /// address if there is one, and how many were left out for it (throttled).
    pub fn targets(
        &mut self,
        len: usize,
        cap: Option<u64>,
        now: Instant,
    ) -> (Vec<SocketAddrV4>, u64) {
        let mut targets = Vec::with_capacity(self.count);
        let Some(cap) = cap else {
            for (ip, ports) in &self.hosts {
                targets.extend(ports.keys().map(|&port| SocketAddrV4::new(*ip, port)));
            }
            return (targets, 0);
        };
        let budgets = self
            .budgets
            .get_or_insert_with(|| Recent::new(MAX_TRACKED_SOURCES));
        let mut throttled = 0;
        for (ip, ports) in &self.hosts {
            let budget = budgets.touch(*ip, || Budget::full(cap, now));
            let allowed = budget.take(ports.len(), len, cap, now);
            throttled += (ports.len() - allowed) as u64;
            // the datagrams the cap allows go round the host's clients, rather than
            // always to the same ones
            let start = budget.next_client % ports.len().max(1);
            budget.next_client = start + allowed;
            targets.extend(
                ports
                    .keys()
                    .cycle()
                    .skip(start)
                    .take(allowed)
                    .map(|&port| SocketAddrV4::new(*ip, port)),
            );
        }
        (targets, throttled)
    }
}
