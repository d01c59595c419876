//! What every parser fuzz test shares (this file is included by each crate's
//! `tests/fuzz.rs`): the case counts, a runner, a bound on what one input may allocate
//! and a watchdog for hangs.
//!
//! The short runs go with the normal test suite; the long ones are `#[ignore]`d and take
//! their count from `FUZZ_CASES` (default 1,000,000):
//! `cargo test --release -p CRATE --test fuzz -- --ignored --nocapture`.
#![allow(dead_code)]

use proptest::strategy::Strategy;
use proptest::test_runner::{Config, TestRunner};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::HashMap;
use std::fmt::Debug;
use std::sync::{Mutex, Once};
use std::thread::ThreadId;
use std::time::{Duration, Instant};

/// Inputs per parser in the normal test suite.
pub const SHORT_CASES: u32 = 2_000;

/// Inputs per parser in a long run: `FUZZ_CASES`, or a million.
pub fn long_cases() -> u32 {
    match std::env::var("FUZZ_CASES") {
        Ok(text) => text.trim().parse().expect("FUZZ_CASES is a count"),
        Err(_) => 1_000_000,
    }
}

/// Runs `test` on `cases` inputs from `strategy`. A panic in `test` (the parser's, or a
/// failed property) fails the run with the input proptest shrank it to. `test` says
/// whether the parser accepted the input, so that the count shows how far the inputs
/// reach.
pub fn fuzz<S>(name: &str, cases: u32, strategy: S, test: impl Fn(S::Value) -> bool)
where
    S: Strategy,
    S::Value: Debug,
{
    let accepted = std::sync::atomic::AtomicU64::new(0);
    let ran = std::sync::atomic::AtomicU64::new(0);
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 4_096,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    let started = Instant::now();
    if let Err(failure) = runner.run(&strategy, |value| {
        use std::sync::atomic::Ordering::Relaxed;
        ran.fetch_add(1, Relaxed);
        if test(value) {
            accepted.fetch_add(1, Relaxed);
        }
        Ok(())
    }) {
        panic!("fuzz {name}: {failure}");
    }
    println!(
        "fuzz {name}: {} inputs ({} accepted), no panic, no hang, memory bounded ({:.1} s)",
        ran.into_inner(),
        accepted.into_inner(),
        started.elapsed().as_secs_f64()
    );
}

/// How much more than its own size one input may make a parser allocate at once: a
/// parser's structures grow with what it read, never with what the input declares.
pub fn bound(input_len: usize, per_byte: usize, fixed: usize) -> usize {
    input_len * per_byte + fixed
}

/// Runs one input through `parse` on this thread. Panics (failing the case) if, at any
/// moment, it held more than `max_bytes` of new allocations; while it runs, the watchdog
/// knows the input.
pub fn bounded<T>(input: &[u8], max_bytes: usize, parse: impl FnOnce() -> T) -> T {
    watchdog_enter(input);
    let live = LIVE.with(Cell::get);
    PEAK.with(|peak| peak.set(live));
    let out = parse();
    let peak = PEAK.with(Cell::get) - live;
    watchdog_leave();
    assert!(
        peak <= max_bytes as isize,
        "{peak} bytes allocated at once for a {}-byte input (at most {max_bytes})",
        input.len()
    );
    out
}

// ---- the allocation count: bytes held by each thread, and their peak ----

struct Counting;

#[global_allocator]
static ALLOCATOR: Counting = Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn note(delta: isize) {
    // `try_with`: a thread being torn down frees memory after its locals are gone
    let _ = LIVE.try_with(|live| {
        let now = live.get() + delta;
        live.set(now);
        let _ = PEAK.try_with(|peak| {
            if now > peak.get() {
                peak.set(now)
            }
        });
    });
}

// SAFETY: every call goes straight to the system allocator with the caller's own
// arguments; the counting beside it touches only const-initialised thread-locals without
// destructors, which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            note(layout.size() as isize);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            note(layout.size() as isize);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        note(-(layout.size() as isize));
    }

    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, layout, new_size) };
        if !q.is_null() {
            note(new_size as isize - layout.size() as isize);
        }
        q
    }
}

// ---- the watchdog ----

/// An input still running after this long is a hang: the run stops with the input. Only
/// a hang detector (one input takes micro- to milliseconds), never a timing test.
const HANG: Duration = Duration::from_secs(60);

type Running = HashMap<ThreadId, (Option<Instant>, Vec<u8>)>;

static RUNNING: Mutex<Option<Running>> = Mutex::new(None);
static WATCHDOG: Once = Once::new();

fn watchdog_enter(input: &[u8]) {
    WATCHDOG.call_once(|| {
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_millis(500));
            let running = RUNNING.lock().unwrap_or_else(|e| e.into_inner());
            for (since, input) in running.iter().flat_map(|r| r.values()) {
                if since.is_some_and(|s| s.elapsed() > HANG) {
                    eprintln!(
                        "fuzz: one input has run for over {HANG:?}, a hang; the input ({} bytes): {:?}",
                        input.len(),
                        String::from_utf8_lossy(input)
                    );
                    std::process::abort();
                }
            }
        });
    });
    let mut running = RUNNING.lock().unwrap_or_else(|e| e.into_inner());
    let (since, copy) = running
        .get_or_insert_with(HashMap::new)
        .entry(std::thread::current().id())
        .or_default();
    *since = Some(Instant::now());
    copy.clear();
    copy.extend_from_slice(input);
}

fn watchdog_leave() {
    let mut running = RUNNING.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((since, _)) = running
        .as_mut()
        .and_then(|r| r.get_mut(&std::thread::current().id()))
    {
        *since = None;
    }
}

// ---- mutations of valid inputs ----

/// One change to a valid input, so that the fuzz reaches past the first check.
#[derive(Clone, Debug)]
pub enum Mutation {
    /// Flip one bit (of the byte at this fraction of the length).
    Flip(f64, u8),
    /// Set one byte.
    Set(f64, u8),
    /// Delete a run of bytes.
    Delete(f64, usize),
    /// Insert bytes.
    Insert(f64, Vec<u8>),
    /// Repeat a run of bytes.
    Repeat(f64, usize),
    /// Cut the input short.
    Truncate(f64),
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    use proptest::prelude::*;
    let at = 0.0..1.0f64;
    prop_oneof![
        4 => (at.clone(), 0u8..8).prop_map(|(a, b)| Mutation::Flip(a, b)),
        3 => (at.clone(), any::<u8>()).prop_map(|(a, b)| Mutation::Set(a, b)),
        1 => (at.clone(), 1usize..16).prop_map(|(a, n)| Mutation::Delete(a, n)),
        1 => (at.clone(), proptest::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(a, b)| Mutation::Insert(a, b)),
        1 => (at.clone(), 1usize..64).prop_map(|(a, n)| Mutation::Repeat(a, n)),
        1 => at.prop_map(Mutation::Truncate),
    ]
}

/// Up to `most` mutations (none at times: the valid input itself).
pub fn mutations(most: usize) -> impl Strategy<Value = Vec<Mutation>> {
    proptest::collection::vec(mutation(), 0..=most)
}

pub fn mutate(bytes: &mut Vec<u8>, mutations: &[Mutation]) {
    let at = |len: usize, f: f64| ((len as f64 * f) as usize).min(len);
    for m in mutations {
        let len = bytes.len();
        match m {
            Mutation::Flip(f, bit) if len > 0 => bytes[at(len - 1, *f)] ^= 1 << bit,
            Mutation::Set(f, byte) if len > 0 => bytes[at(len - 1, *f)] = *byte,
            Mutation::Delete(f, n) => {
                let start = at(len, *f);
                bytes.drain(start..(start + n).min(len));
            }
            Mutation::Insert(f, new) => {
                let start = at(len, *f);
                bytes.splice(start..start, new.iter().copied());
            }
            Mutation::Repeat(f, n) => {
                let start = at(len, *f);
                let run: Vec<u8> = bytes[start..(start + n).min(len)].to_vec();
                bytes.splice(start..start, run);
            }
            Mutation::Truncate(f) => bytes.truncate(at(len, *f)),
            _ => {}
        }
    }
}

/// A text input mutated as bytes, then read back as text as a file reader would.
pub fn mutate_text(text: &str, mutations: &[Mutation]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    mutate(&mut bytes, mutations);
    String::from_utf8_lossy(&bytes).into_owned()
}

/// A scratch folder for this thread's inputs that must be files: in memory where the
/// machine has a tmpfs, else under the temp folder.
pub fn scratch(test: &str) -> std::path::PathBuf {
    let shm = std::path::Path::new("/dev/shm");
    let base = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let dir = base.join(format!(
        "shapestudio-fuzz-{test}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    dir
}

/// Text made of what TOML files are made of, so that more of it gets past the lexer.
pub fn toml_like() -> impl Strategy<Value = String> {
    proptest::string::string_regex("[a-z_\\[\\]=0-9., \"'\n+-]{0,400}").expect("a regex")
}
