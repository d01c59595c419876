//! A table of at most so many entries that, when full, forgets the entry seen least
//! recently to make room for a new one. A flood of new keys (forged source addresses)
//! then pushes out only entries that have gone quiet: a key that keeps being seen keeps
//! its entry, however many others come and go.

use std::collections::{BTreeMap, HashMap};
use std::hash::Hash;

pub(crate) struct Recent<K, V> {
    capacity: usize,
    /// Each entry and when it was last seen (a count of touches).
    entries: HashMap<K, (V, u64)>,
    /// The keys by when they were last seen, oldest first.
    order: BTreeMap<u64, K>,
    clock: u64,
}

impl<K: Copy + Eq + Hash, V> Recent<K, V> {
    pub fn new(capacity: usize) -> Self {
        Recent {
            capacity: capacity.max(1),
            entries: HashMap::new(),
            order: BTreeMap::new(),
            clock: 0,
        }
    }

    /// The entry for `key`, seen now; a new one from `make` if there is none, for which
    /// the least recently seen entry is forgotten when the table is full.
    pub fn touch(&mut self, key: K, make: impl FnOnce() -> V) -> &mut V {
        self.clock += 1;
        let now = self.clock;
        if let Some((_, seen)) = self.entries.get_mut(&key) {
            self.order.remove(seen);
            *seen = now;
        } else {
            if self.entries.len() >= self.capacity {
                if let Some((_, oldest)) = self.order.pop_first() {
                    self.entries.remove(&oldest);
                }
            }
            self.entries.insert(key, (make(), now));
        }
        self.order.insert(now, key);
        &mut self.entries.get_mut(&key).expect("just inserted").0
    }

    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    #[cfg(test)]
    pub fn contains(&self, key: &K) -> bool {
        self.entries.contains_key(key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_table_forgets_the_least_recently_seen_one_at_a_time() {
        let mut table = Recent::new(3);
        for key in [1, 2, 3] {
            *table.touch(key, || 0) += key;
        }
        // 1 seen again: 2 is now the oldest
        *table.touch(1, || 0) += 10;
        table.touch(4, || 0);
        assert!(!table.contains(&2));
        assert!(table.contains(&1) && table.contains(&3) && table.contains(&4));
        assert_eq!(*table.touch(1, || 0), 11, "kept with its value");
        table.touch(5, || 0);
        assert!(!table.contains(&3), "then the next oldest");
        assert_eq!(table.len(), 3);
    }

    #[test]
    fn a_key_seen_between_a_flood_of_new_ones_is_never_forgotten() {
        let mut table = Recent::new(4_096);
        *table.touch(0u32, || 0) = 7;
        for key in 1..100_000u32 {
            table.touch(key, || 0);
            if key % 1_000 == 0 {
                assert_eq!(*table.touch(0, || 0), 7, "after {key} others");
            }
            assert!(table.len() <= 4_096);
        }
    }
}
