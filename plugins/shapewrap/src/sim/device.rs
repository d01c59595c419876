//! The simulated suit on pseudo-terminals: one pty per tape, answering each poll byte
//! with one frame, exactly as a tape does, or, for the tapes in
//! [`SimConfig::old_protocol`], each LED group's poll byte with that group's block, as a
//! 57600-baud tape does (§4.2). Each tape's port is reached through a stable
//! symbolic link (`<dir>/<part>`, e.g. `/tmp/shapestudio-sim-Xq3b9Z/left-arm`, in a
//! folder of the suit's own that only its user can enter) that any serial program can
//! open; unplugging a tape closes its pty and removes the link, plugging it back makes a
//! new pty behind the same link.

use super::motion::Motion;
use super::performer::SimPerformer;
use super::voice::{old_tape, Reading, Said, Voice, OLD_BAUD};
use crate::protocol::Protocol;
use crate::reader::PortConfig;
use crate::skeleton::BodyPart;
use crate::subject::Subject;
use serialport::{SerialPort, TTYPort};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How the simulated performer's time advances.
#[derive(Clone, Debug, PartialEq)]
pub enum SimClock {
    /// Wall-clock time since the current motion started.
    Realtime,
    /// Each tape's n-th frame (its n-th poll; a 57600-baud tape's n-th first-group poll)
    /// is sample n of the script at `rate_hz`, whatever the timing: deterministic, for
    /// tests and offline work. After the script the last sample is held.
    Lockstep {
        rate_hz: f32,
        script: Vec<(Motion, usize)>,
    },
}

#[derive(Clone, Debug)]
pub struct SimConfig {
    pub parts: Vec<BodyPart>,
    pub subject: Subject,
    /// Chooses the performer's suit fit and the tapes' factory calibration.
    pub seed: u64,
    pub clock: SimClock,
    /// The motion a realtime clock starts with.
    pub motion: Motion,
    /// Standard deviation of Gaussian noise added to every count (0: none).
    pub noise_counts: f32,
    /// Probability that a response carries a burst of garbage bytes (0: never).
    pub garbage: f64,
    /// Answer no faster than this baud rate lets a real tape (None: as fast as possible);
    /// a 57600-baud tape no faster than its own line either.
    pub pace_baud: Option<u32>,
    /// The tapes that speak the older 57600-baud protocol (§4.2: a poll per LED group,
    /// no header, serial number or checksum) instead of the 115200-baud one. Their
    /// readers must be told so: [`SimSuit::port_configs`] does.
    pub old_protocol: Vec<BodyPart>,
    /// Where the port links go; `None`: a new folder of the suit's own (unique, owner-only,
    /// removed with the suit), so that no other user can plant links or files in it.
    pub link_dir: Option<PathBuf>,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            parts: BodyPart::ALL.to_vec(),
            subject: Subject::default(),
            seed: 1,
            clock: SimClock::Realtime,
            motion: Motion::Idle,
            noise_counts: 0.0,
            garbage: 0.0,
            pace_baud: Some(115_200),
            old_protocol: Vec::new(),
            link_dir: None,
        }
    }
}

struct Shared {
    performer: SimPerformer,
    config: SimConfig,
    link_dir: PathBuf,
    motion: Mutex<(Motion, Instant)>,
    trigger: AtomicBool,
    polls: AtomicU64,
    /// Per tape, by [`BodyPart::index`]: whole frames sent, and bytes heard that asked for
    /// nothing it answers.
    frames: [AtomicU64; BodyPart::ALL.len()],
    unanswered: [AtomicU64; BodyPart::ALL.len()],
}

struct Device {
    part: BodyPart,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Device {
    fn halt(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// A running simulated suit.
pub struct SimSuit {
    shared: Arc<Shared>,
    devices: Vec<Device>,
    /// The suit's own link folder, when it made one: removed (with what was written into
    /// it, e.g. calibration files) when the suit is dropped, after the links.
    own_dir: Option<tempfile::TempDir>,
}

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("cannot create a pseudo-terminal for the simulated {part} tape: {source}")]
    Pty {
        part: BodyPart,
        source: serialport::Error,
    },
    #[error("cannot make the port link {path}: {source}")]
    Link { path: PathBuf, source: io::Error },
    #[error("the simulated {0} tape is already plugged in")]
    AlreadyPlugged(BodyPart),
}

impl SimSuit {
    /// Starts one pty per configured tape.
    pub fn start(config: SimConfig) -> Result<SimSuit, SimError> {
        let (link_dir, own_dir) = match &config.link_dir {
            Some(dir) => {
                std::fs::create_dir_all(dir).map_err(|source| SimError::Link {
                    path: dir.clone(),
                    source,
                })?;
                (dir.clone(), None)
            }
            None => {
                let dir =
                    private_temp_dir("shapestudio-sim-").map_err(|source| SimError::Link {
                        path: std::env::temp_dir().join("shapestudio-sim-*"),
                        source,
                    })?;
                (dir.path().to_path_buf(), Some(dir))
            }
        };
        let shared = Arc::new(Shared {
            performer: SimPerformer::new(config.subject.clone(), config.seed),
            motion: Mutex::new((config.motion, Instant::now())),
            config,
            link_dir,
            trigger: AtomicBool::new(false),
            polls: AtomicU64::new(0),
            frames: Default::default(),
            unanswered: Default::default(),
        });
        let mut suit = SimSuit {
            shared,
            devices: Vec::new(),
            own_dir,
        };
        for part in suit.shared.config.parts.clone() {
            suit.plug(part)?;
        }
        Ok(suit)
    }

    pub fn performer(&self) -> &SimPerformer {
        &self.shared.performer
    }

    pub fn parts(&self) -> &[BodyPart] {
        &self.shared.config.parts
    }

    /// The folder of the port links.
    pub fn link_dir(&self) -> &Path {
        &self.shared.link_dir
    }

    /// The stable path of a tape's port.
    pub fn port_path(&self, part: BodyPart) -> PathBuf {
        self.link_dir().join(part.name())
    }

    /// Every tape's port, as `(part, path)`.
    pub fn ports(&self) -> Vec<(BodyPart, PathBuf)> {
        self.parts()
            .iter()
            .map(|p| (*p, self.port_path(*p)))
            .collect()
    }

    /// Every tape's port, as the readers take them: each with its tape's protocol.
    pub fn port_configs(&self) -> Vec<PortConfig> {
        self.ports()
            .into_iter()
            .map(|(part, path)| PortConfig::new(part, path).with_protocol(self.protocol(part)))
            .collect()
    }

    /// The protocol a tape speaks: for a 57600-baud tape, with the serial number and
    /// sensor count its settings would give.
    pub fn protocol(&self, part: BodyPart) -> Protocol {
        if !self.shared.config.old_protocol.contains(&part) {
            return Protocol::New115200;
        }
        Protocol::Old57600(old_tape(&self.shared.performer, part))
    }

    /// Writes each tape's factory files into `dir`, a suit folder: its `.mst` and the
    /// calibration file it names (`tape-<serial>.mst`, `tape-<serial>.cal`).
    pub fn write_calibrations(
        &self,
        dir: &Path,
    ) -> Result<(), crate::vendor::container::VendorFileError> {
        for part in self.parts() {
            self.performer().tape(*part).write_into(dir)?;
        }
        Ok(())
    }

    /// Switches a realtime clock to another motion, starting it from its beginning.
    pub fn set_motion(&self, motion: Motion) {
        *self.shared.motion.lock().unwrap() = (motion, Instant::now());
    }

    pub fn motion(&self) -> Motion {
        self.shared.motion.lock().unwrap().0
    }

    /// Holds the tapes' external trigger input high or low.
    pub fn set_trigger(&self, high: bool) {
        self.shared.trigger.store(high, Ordering::Relaxed);
    }

    /// Polls answered by all tapes so far (a 57600-baud tape answers a poll per LED
    /// group).
    pub fn polls_answered(&self) -> u64 {
        self.shared.polls.load(Ordering::Relaxed)
    }

    /// Frames a tape has sent so far, garbled or not (a 57600-baud tape's: each with all
    /// its groups asked for and answered).
    pub fn frames_sent(&self, part: BodyPart) -> u64 {
        self.shared.frames[part.index()].load(Ordering::Relaxed)
    }

    /// Bytes a tape has heard that asked for nothing it answers: another protocol's
    /// polls, or a 57600-baud group's poll out of turn.
    pub fn unanswered_bytes(&self, part: BodyPart) -> u64 {
        self.shared.unanswered[part.index()].load(Ordering::Relaxed)
    }

    /// Pulls a tape's cable: its pty closes and its link disappears.
    pub fn unplug(&mut self, part: BodyPart) {
        if let Some(i) = self.devices.iter().position(|d| d.part == part) {
            let mut device = self.devices.remove(i);
            device.halt();
            let _ = std::fs::remove_file(self.port_path(part));
        }
    }

    /// Plugs a tape back in: a new pty behind the same link.
    pub fn plug(&mut self, part: BodyPart) -> Result<(), SimError> {
        if self.devices.iter().any(|d| d.part == part) {
            return Err(SimError::AlreadyPlugged(part));
        }
        // The reader opens the slave by its path; the simulator's own slave handle (which
        // holds no lock) stays open so that the master never sees a hang-up between readers.
        let (master, slave) = TTYPort::pair().map_err(|source| SimError::Pty { part, source })?;
        let slave_path = slave.name().expect("a pty slave has a name");
        let link = self.port_path(part);
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&slave_path, &link).map_err(|source| SimError::Link {
            path: link.clone(),
            source,
        })?;
        let stop = Arc::new(AtomicBool::new(false));
        let shared = self.shared.clone();
        let thread_stop = stop.clone();
        let thread = std::thread::Builder::new()
            .name(format!("sim-{part}"))
            .spawn(move || serve(part, master, slave, shared, thread_stop))
            .expect("spawning a simulator thread");
        self.devices.push(Device {
            part,
            stop,
            thread: Some(thread),
        });
        Ok(())
    }
}

impl Drop for SimSuit {
    fn drop(&mut self) {
        for part in self.parts().to_vec() {
            self.unplug(part);
        }
        // a folder given in the config is removed if it is left empty; the suit's own
        // goes with `own_dir` (removing it here would free its name while it is held)
        if self.own_dir.is_none() {
            let _ = std::fs::remove_dir(self.link_dir());
        }
    }
}

/// One tape: answer every poll byte until told to stop.
fn serve(
    part: BodyPart,
    mut master: TTYPort,
    _slave: TTYPort,
    shared: Arc<Shared>,
    stop: Arc<AtomicBool>,
) {
    // a tape answers on its own processor, whatever keeps the host busy: the simulated
    // one as nearly as the host allows (at normal priority where it does not)
    let _ = crate::reader::raise_thread_priority();
    let config = &shared.config;
    let old = config.old_protocol.contains(&part);
    let mut voice = Voice::new(
        shared.performer.calibration(part).serial,
        old.then(|| old_tape(&shared.performer, part)),
        config.seed ^ ((part.index() as u64 + 1) * 7919),
        config.noise_counts,
        config.garbage,
    );
    let pace_baud = match old {
        true => config.pace_baud.map(|b| b.min(OLD_BAUD)),
        false => config.pace_baud,
    };
    // what the tape measures at its n-th sample
    let mut measure = |sample: u64| {
        let (motion, t) = match &config.clock {
            SimClock::Realtime => {
                let (motion, since) = *shared.motion.lock().unwrap();
                (motion, since.elapsed().as_secs_f32())
            }
            SimClock::Lockstep { rate_hz, script } => script_sample(script, sample, *rate_hz),
        };
        Reading {
            counts: shared.performer.counts(part, motion, t),
            trigger: shared.trigger.load(Ordering::Relaxed),
        }
    };
    let _ = master.set_timeout(Duration::from_millis(20));
    let mut buf = [0u8; 64];
    let mut out = Vec::with_capacity(256);
    while !stop.load(Ordering::Relaxed) {
        let n = match master.read(&mut buf) {
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::TimedOut => continue,
            Err(_) => {
                std::thread::sleep(Duration::from_millis(20));
                continue;
            }
        };
        for &byte in &buf[..n] {
            out.clear();
            match voice.answer(byte, &mut out, &mut measure) {
                Said::Nothing => {
                    shared.unanswered[part.index()].fetch_add(1, Ordering::Relaxed);
                    continue;
                }
                Said::Part => {}
                Said::Frame => {
                    shared.frames[part.index()].fetch_add(1, Ordering::Relaxed);
                }
            }
            if let Some(baud) = pace_baud.filter(|b| *b > 0) {
                // ten bits a byte on the wire: 8 data, start and stop
                std::thread::sleep(Duration::from_secs_f64(
                    out.len() as f64 * 10.0 / baud as f64,
                ));
            }
            if master.write_all(&out).is_err() {
                return;
            }
            shared.polls.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// The motion and time of sample `n` of a lockstep script.
pub fn script_sample(script: &[(Motion, usize)], n: u64, rate_hz: f32) -> (Motion, f32) {
    let mut left = n as usize;
    for (motion, samples) in script {
        if left < *samples {
            return (*motion, left as f32 / rate_hz);
        }
        left -= samples;
    }
    match script.last() {
        Some((motion, samples)) => (*motion, samples.saturating_sub(1) as f32 / rate_hz),
        None => (Motion::Homing, 0.0),
    }
}

/// A new folder in the temp folder for this process alone: a random name after `prefix`,
/// made by `mkdir` (which fails on anything already there, a planted link included), mode
/// 0700 so that no other user can plant files or links in it; removed, with what is in
/// it, when the returned guard is dropped.
pub fn private_temp_dir(prefix: &str) -> io::Result<tempfile::TempDir> {
    use std::os::unix::fs::PermissionsExt;
    tempfile::Builder::new()
        .prefix(prefix)
        .permissions(std::fs::Permissions::from_mode(0o700))
        .tempdir()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_play_in_order_and_hold_the_end() {
        let script = [(Motion::Flat, 2), (Motion::Walk, 3)];
        assert_eq!(script_sample(&script, 0, 100.0), (Motion::Flat, 0.0));
        assert_eq!(script_sample(&script, 2, 100.0), (Motion::Walk, 0.0));
        assert_eq!(script_sample(&script, 4, 100.0), (Motion::Walk, 0.02));
        assert_eq!(script_sample(&script, 99, 100.0), (Motion::Walk, 0.02));
    }

    #[test]
    fn private_temp_dirs_are_new_owner_only_and_never_a_planted_name() {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        // the studio's scratch folder was `shapestudio-<pid>`: plant it as a link
        let planted = std::env::temp_dir().join(format!("shapestudio-{}", std::process::id()));
        let _ = std::fs::remove_file(&planted);
        std::os::unix::fs::symlink("/", &planted).unwrap();
        let dirs = [
            private_temp_dir("shapestudio-").unwrap(),
            private_temp_dir("shapestudio-").unwrap(),
        ];
        assert_ne!(dirs[0].path(), dirs[1].path());
        for dir in &dirs {
            assert_ne!(dir.path(), planted);
            assert!(dir.path().starts_with(std::env::temp_dir()));
            let meta = std::fs::symlink_metadata(dir.path()).unwrap();
            assert!(meta.is_dir());
            assert_eq!(meta.permissions().mode() & 0o777, 0o700);
            assert_eq!(meta.uid(), unsafe { libc::geteuid() });
        }
        let kept = dirs[0].path().to_path_buf();
        std::fs::write(kept.join("mannequin.glb"), b"x").unwrap();
        drop(dirs);
        assert!(!kept.exists(), "removed with its guard, contents and all");
        assert_eq!(std::fs::read_link(&planted).unwrap(), Path::new("/"));
        std::fs::remove_file(&planted).unwrap();
    }

    #[test]
    fn each_suit_makes_a_fresh_owner_only_folder_and_uses_no_planted_one() {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        // what a local user could plant at the names the folders once had: a folder of
        // their own with a link to their own "tape", and a link to a folder of theirs
        let pid = std::process::id();
        let planted = std::env::temp_dir().join(format!("shapestudio-sim-{pid}"));
        let theirs = std::env::temp_dir().join(format!("shapestudio-sim-theirs-{pid}"));
        let planted_link = std::env::temp_dir().join(format!("shapestudio-sim-{pid}-1"));
        for dir in [&planted, &theirs] {
            let _ = std::fs::remove_dir_all(dir);
            std::fs::create_dir_all(dir).unwrap();
        }
        let _ = std::fs::remove_file(&planted_link);
        std::fs::write(theirs.join("impostor"), b"").unwrap();
        std::os::unix::fs::symlink(theirs.join("impostor"), planted.join("back")).unwrap();
        std::os::unix::fs::symlink(&theirs, &planted_link).unwrap();

        let config = || SimConfig {
            parts: vec![BodyPart::Back],
            pace_baud: None,
            ..SimConfig::default()
        };
        let suits = [
            SimSuit::start(config()).unwrap(),
            SimSuit::start(config()).unwrap(),
        ];
        let dirs: Vec<PathBuf> = suits
            .iter()
            .map(|s| s.port_path(BodyPart::Back).parent().unwrap().to_path_buf())
            .collect();
        assert_ne!(dirs[0], dirs[1], "each start has a folder of its own");
        for dir in &dirs {
            assert!(dir != &planted && dir != &planted_link, "{}", dir.display());
            assert!(!dir.starts_with(&theirs), "{}", dir.display());
            let meta = std::fs::symlink_metadata(dir).unwrap();
            assert!(
                meta.is_dir(),
                "{} is a real folder, not a link",
                dir.display()
            );
            assert_eq!(
                meta.permissions().mode() & 0o777,
                0o700,
                "{}",
                dir.display()
            );
            assert_eq!(meta.uid(), unsafe { libc::geteuid() });
        }
        // the planted files were left alone, and nothing went into them
        assert_eq!(
            std::fs::read_link(planted.join("back")).unwrap(),
            theirs.join("impostor")
        );
        assert_eq!(std::fs::read_dir(&theirs).unwrap().count(), 1);
        drop(suits);
        for dir in &dirs {
            assert!(!dir.exists(), "{} is removed with its suit", dir.display());
        }
        let _ = std::fs::remove_file(&planted_link);
        let _ = std::fs::remove_dir_all(&planted);
        let _ = std::fs::remove_dir_all(&theirs);
    }
}
