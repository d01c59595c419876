//! The triggered-recording state machine ([`TriggeredTakes`]): triggers and the frames
//! taken in go in, [`TriggerAction`]s come out. The first trigger starts a raw recording;
//! it closes at whichever checked [`StopRules`] rule comes first. Each take is a new
//! folder `BASE1`, `BASE2`, … numbered on from the last one there, or, appending, every
//! trigger adds to `BASE`. No I/O but reading the folder's names: the ECS systems
//! (`systems.rs`) carry the actions out.

use shapewrap::reader::ReceivedFrame;
use shapewrap::BodyPart;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// When a triggered take closes: at whichever checked rule comes first, as the
/// manual's Triggered Output Properties say ("after N samples (if checked), after a
/// time limit (if checked) or after a second low pulse (if checked)").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StopRules {
    /// After this many samples (frames of a tape).
    pub samples: Option<u64>,
    /// After this long.
    pub time: Option<Duration>,
    /// At the next trigger ("2nd high to low transition on RX line").
    pub second_pulse: bool,
}

impl StopRules {
    /// Only the next trigger closes the take (the default).
    pub const SECOND_PULSE: StopRules = StopRules {
        samples: None,
        time: None,
        second_pulse: true,
    };

    /// The rules as applied: with none checked a take could never close, so the next
    /// trigger closes it.
    pub fn effective(self) -> StopRules {
        if self.samples.is_none() && self.time.is_none() {
            StopRules {
                second_pulse: true,
                ..self
            }
        } else {
            self
        }
    }
}

impl Default for StopRules {
    fn default() -> Self {
        StopRules::SECOND_PULSE
    }
}

/// The Triggered Output Properties.
#[derive(Clone, Debug, PartialEq)]
pub struct TriggerSettings {
    pub stop: StopRules,
    /// Every trigger adds to the take `base` instead of making `base1`, `base2`, …
    pub append: bool,
    pub base: PathBuf,
    /// The tapes' external-trigger input counts as a trigger too.
    pub from_tapes: bool,
}

/// What a trigger asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum TriggerAction {
    /// Record into this take: a new one, or (appending) the existing one added to.
    Start(PathBuf),
    Stop,
    /// The trigger cannot start a take: why.
    Refused(TriggerError),
}

/// Why triggered recording cannot begin.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum TriggerError {
    #[error(
        "{}: the highest take number there is {}, the last a take can have; \
         choose another base name or move those takes away (the next trigger looks again)",
        base.display(),
        u32::MAX
    )]
    NumbersUsedUp { base: PathBuf },
}

/// The triggered-recording state machine: triggers and frames in, actions out.
pub struct TriggeredTakes {
    settings: TriggerSettings,
    /// The recording's start and frames per tape, while one runs.
    recording: Option<(Instant, [u64; BodyPart::ALL.len()])>,
    tape_trigger: [bool; BodyPart::ALL.len()],
    /// The next take's number; none once `u32::MAX` was used.
    next_number: Option<u32>,
}

impl TriggeredTakes {
    /// Refuses numbered takes when `BASE4294967295` is there already: numbers would
    /// wrap and takes collide.
    pub fn new(settings: TriggerSettings) -> Result<Self, TriggerError> {
        let next_number = first_free_number(&settings.base);
        if next_number.is_none() && !settings.append {
            return Err(TriggerError::NumbersUsedUp {
                base: settings.base.clone(),
            });
        }
        Ok(TriggeredTakes {
            settings: TriggerSettings {
                stop: settings.stop.effective(),
                ..settings
            },
            recording: None,
            tape_trigger: [false; BodyPart::ALL.len()],
            next_number,
        })
    }

    pub fn settings(&self) -> &TriggerSettings {
        &self.settings
    }

    pub fn is_recording(&self) -> bool {
        self.recording.is_some()
    }

    /// A trigger arrived.
    pub fn pulse(&mut self, now: Instant) -> Option<TriggerAction> {
        match self.recording {
            None => {
                let dir = if self.settings.append {
                    self.settings.base.clone()
                } else {
                    // used up: look again (the takes may have been moved away since)
                    if self.next_number.is_none() {
                        self.next_number = first_free_number(&self.settings.base);
                    }
                    let Some(number) = self.next_number else {
                        return Some(TriggerAction::Refused(TriggerError::NumbersUsedUp {
                            base: self.settings.base.clone(),
                        }));
                    };
                    self.next_number = number.checked_add(1);
                    numbered(&self.settings.base, number)
                };
                self.recording = Some((now, [0; BodyPart::ALL.len()]));
                Some(TriggerAction::Start(dir))
            }
            Some(_) if self.settings.stop.second_pulse => self.stop(),
            Some(_) => None,
        }
    }

    /// The frames the pipeline took in this update: tape triggers, and the stop rules.
    pub fn frames(&mut self, received: &[ReceivedFrame], now: Instant) -> Vec<TriggerAction> {
        let mut actions = Vec::new();
        for frame in received {
            // the tapes' inputs are one line wired to all of them: a trigger is the
            // first tape seeing it go high
            let was_high = self.tape_trigger.iter().any(|h| *h);
            let i = frame.part.index();
            self.tape_trigger[i] = frame.frame.inputs.trigger;
            if let Some((_, frames)) = &mut self.recording {
                frames[i] += 1;
            }
            if frame.frame.inputs.trigger && !was_high && self.settings.from_tapes {
                actions.extend(self.pulse(now));
            }
        }
        if let Some((since, frames)) = &self.recording {
            let stop = self.settings.stop;
            let samples = stop.samples.is_some_and(|n| frames.iter().any(|f| *f >= n));
            let time = stop
                .time
                .is_some_and(|limit| now.saturating_duration_since(*since) >= limit);
            if samples || time {
                actions.extend(self.stop());
            }
        }
        actions
    }

    /// The recording ended for another reason (the user stopped it).
    pub fn stopped(&mut self) {
        self.recording = None;
    }

    fn stop(&mut self) -> Option<TriggerAction> {
        self.recording.take().map(|_| TriggerAction::Stop)
    }
}

/// `base` with a number: `takes/shot` and 3 make `takes/shot3`.
pub fn numbered(base: &Path, number: u32) -> PathBuf {
    let mut name = base.file_name().unwrap_or_default().to_os_string();
    name.push(number.to_string());
    base.with_file_name(name)
}

/// One past the highest number already taken: numbers stay consecutive across runs.
/// None when `u32::MAX` is taken.
fn first_free_number(base: &Path) -> Option<u32> {
    let (Some(parent), Some(stem)) = (base.parent(), base.file_name()) else {
        return Some(1);
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    let stem = stem.to_string_lossy();
    let highest = std::fs::read_dir(parent)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|entry| {
            let name = entry.file_name().to_string_lossy().into_owned();
            name.strip_prefix(stem.as_ref())?.parse::<u32>().ok()
        })
        .max()
        .unwrap_or(0);
    highest.checked_add(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::protocol::{DecodeStats, TapeFrame};

    fn frame(part: BodyPart, trigger: bool) -> ReceivedFrame {
        let mut frame = TapeFrame::new(5001, &[0; 32]);
        frame.inputs.trigger = trigger;
        ReceivedFrame {
            part,
            frame,
            received: Instant::now(),
            decode: DecodeStats::default(),
        }
    }

    fn settings(stop: StopRules, append: bool, base: &Path) -> TriggerSettings {
        TriggerSettings {
            stop,
            append,
            base: base.to_path_buf(),
            from_tapes: true,
        }
    }

    /// An empty folder of this test's own.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("trigger-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn rules(samples: Option<u64>, time: Option<Duration>, second_pulse: bool) -> StopRules {
        StopRules {
            samples,
            time,
            second_pulse,
        }
    }

    #[test]
    fn numbered_takes_continue_from_the_highest_there() {
        let dir = &scratch("numbers");
        std::fs::create_dir_all(dir.join("shot2")).unwrap();
        std::fs::create_dir_all(dir.join("shot7")).unwrap();
        std::fs::create_dir_all(dir.join("other9")).unwrap();
        let base = dir.join("shot");
        let mut machine =
            TriggeredTakes::new(settings(StopRules::SECOND_PULSE, false, &base)).unwrap();
        let now = Instant::now();
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("shot8")))
        );
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("shot9")))
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn the_last_take_number_is_refused_not_wrapped() {
        let dir = &scratch("last-number");
        std::fs::create_dir_all(dir.join("take4294967295")).unwrap();
        let base = dir.join("take");
        let error = TriggeredTakes::new(settings(StopRules::SECOND_PULSE, false, &base));
        let error = error.err().expect("no number is left");
        assert_eq!(error, TriggerError::NumbersUsedUp { base: base.clone() });
        // the message names the number that is used up
        assert_eq!(
            error.to_string(),
            format!(
                "{}: the highest take number there is 4294967295, the last a take can have; \
                 choose another base name or move those takes away (the next trigger looks \
                 again)",
                base.display()
            )
        );
        // appending needs no number
        assert!(TriggeredTakes::new(settings(StopRules::SECOND_PULSE, true, &base)).is_ok());

        // the last number is used, then the next trigger is refused
        std::fs::remove_dir(dir.join("take4294967295")).unwrap();
        std::fs::create_dir_all(dir.join("take4294967294")).unwrap();
        let mut machine =
            TriggeredTakes::new(settings(StopRules::SECOND_PULSE, false, &base)).unwrap();
        let now = Instant::now();
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("take4294967295")))
        );
        // as the recorder makes it
        std::fs::create_dir_all(dir.join("take4294967295")).unwrap();
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Refused(TriggerError::NumbersUsedUp {
                base: base.clone()
            }))
        );
        assert!(!machine.is_recording());
        // still there: refused again; moved away: the next trigger numbers on from
        // what is left
        assert!(matches!(
            machine.pulse(now),
            Some(TriggerAction::Refused(_))
        ));
        std::fs::remove_dir(dir.join("take4294967295")).unwrap();
        std::fs::remove_dir(dir.join("take4294967294")).unwrap();
        std::fs::create_dir_all(dir.join("take12")).unwrap();
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("take13")))
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn stop_rules() {
        let base = PathBuf::from("/nowhere/take");
        let now = Instant::now();
        let arm = BodyPart::LeftArm;

        let mut samples =
            TriggeredTakes::new(settings(rules(Some(3), None, false), true, &base)).unwrap();
        assert_eq!(samples.pulse(now), Some(TriggerAction::Start(base.clone())));
        assert_eq!(
            samples.pulse(now),
            None,
            "a trigger while recording is not a stop here"
        );
        assert!(samples
            .frames(&[frame(arm, false), frame(arm, false)], now)
            .is_empty());
        assert_eq!(
            samples.frames(&[frame(arm, false)], now),
            vec![TriggerAction::Stop]
        );
        assert_eq!(
            samples.pulse(now),
            Some(TriggerAction::Start(base.clone())),
            "appends"
        );

        let two_seconds = Some(Duration::from_secs(2));
        let mut time =
            TriggeredTakes::new(settings(rules(None, two_seconds, false), true, &base)).unwrap();
        time.pulse(now);
        assert!(time
            .frames(&[], now + Duration::from_millis(1999))
            .is_empty());
        assert_eq!(
            time.frames(&[], now + Duration::from_secs(2)),
            vec![TriggerAction::Stop]
        );

        // the tapes' trigger bit: its rising edges are triggers
        let mut tapes =
            TriggeredTakes::new(settings(StopRules::SECOND_PULSE, true, &base)).unwrap();
        assert_eq!(
            tapes.frames(&[frame(arm, true), frame(arm, true)], now),
            vec![TriggerAction::Start(base.clone())]
        );
        assert!(tapes.frames(&[frame(arm, false)], now).is_empty());
        assert_eq!(
            tapes.frames(&[frame(arm, true)], now),
            vec![TriggerAction::Stop]
        );
    }

    #[test]
    fn any_checked_stop_rule_closes_the_take() {
        let base = PathBuf::from("/nowhere/take");
        let now = Instant::now();
        let arm = BodyPart::LeftArm;
        let hour = Some(Duration::from_secs(3600));

        // samples and the second pulse: the pulse comes first
        let mut machine =
            TriggeredTakes::new(settings(rules(Some(100), None, true), true, &base)).unwrap();
        machine.pulse(now);
        assert!(machine.frames(&[frame(arm, false)], now).is_empty());
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));
        // … and the samples come first
        machine.pulse(now);
        for _ in 0..99 {
            assert!(machine.frames(&[frame(arm, false)], now).is_empty());
        }
        assert_eq!(
            machine.frames(&[frame(arm, false)], now),
            vec![TriggerAction::Stop]
        );

        // samples and time: whichever comes first
        let mut machine =
            TriggeredTakes::new(settings(rules(Some(3), hour, false), true, &base)).unwrap();
        machine.pulse(now);
        let three = [frame(arm, false), frame(arm, false), frame(arm, false)];
        assert_eq!(machine.frames(&three, now), vec![TriggerAction::Stop]);
        let second = Some(Duration::from_secs(1));
        let mut machine =
            TriggeredTakes::new(settings(rules(Some(1000), second, false), true, &base)).unwrap();
        machine.pulse(now);
        assert!(machine.frames(&three, now).is_empty());
        assert_eq!(
            machine.frames(&three, now + Duration::from_secs(1)),
            vec![TriggerAction::Stop]
        );

        // time and the second pulse
        let mut machine =
            TriggeredTakes::new(settings(rules(None, hour, true), true, &base)).unwrap();
        machine.pulse(now);
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));

        // none checked: the second pulse, or a take could never close
        let mut machine =
            TriggeredTakes::new(settings(rules(None, None, false), true, &base)).unwrap();
        machine.pulse(now);
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));
    }
}
