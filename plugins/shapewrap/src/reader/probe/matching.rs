//! The probe's answers against the suit's tapes: each tape on the one port that answers
//! with its serial number (an old tape: the one port that answers as its size, where it
//! is the suit's only old tape of that size), and what keeps a tape from its port.

use super::{Answer, Probed};
use crate::protocol::{Protocol, ProtocolError};
use crate::reader::PortConfig;
use crate::skeleton::BodyPart;
use crate::vendor::tape_settings::TapeSettings;
use std::fmt;
use std::path::{Path, PathBuf};

/// A port the readers are to read, and the suit tape it was found for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlacedTape {
    pub port: PortConfig,
    /// The tape's `.mst`; `None` for a `--port` whose part no `.mst` is for.
    pub mst: Option<PathBuf>,
    /// The tape's serial number (an old tape's from its `.mst`).
    pub serial: Option<u16>,
}

/// What keeps a tape from its port, or a port from its tape.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FindProblem {
    /// No port answered with the tape's serial number (or as its size, an old tape).
    NotFound {
        mst: PathBuf,
        serial: u16,
        part: BodyPart,
    },
    /// A port answers with a serial number no `.mst` has.
    UnknownSerial { path: PathBuf, serial: u16 },
    /// More than one port answers with the serial number of one tape: it is put on none.
    SameSerial { serial: u16, paths: Vec<PathBuf> },
    /// More than one `.mst` has this serial number: none of them is placed.
    SerialInTwoFiles { serial: u16, msts: Vec<PathBuf> },
    /// The `.mst` has no `tapetype`, or one that names no body part: the tape is not
    /// placed (a `--port` gives its part).
    NoBodyPart { mst: PathBuf, tapetype: Option<i32> },
    /// More than one `.mst` is for this body part: none of them is placed.
    SamePart { part: BodyPart, msts: Vec<PathBuf> },
    /// The tape is not read from a port (baud rate 0: played back from its data file).
    NotSerial { mst: PathBuf, error: ProtocolError },
    /// The tape on the port sends another number of sensors than its `.mst` says; it is
    /// placed all the same, and its readings will say so.
    SensorsDiffer {
        mst: PathBuf,
        path: PathBuf,
        serial: u16,
        mst_sensors: usize,
        sensors: usize,
    },
    /// The tape answers at another baud rate than its `.mst` says (a 57600-baud `.mst`
    /// for a tape whose 115200-baud frames name it); it is read as it answers.
    BaudDiffers {
        mst: PathBuf,
        path: PathBuf,
        serial: u16,
        baud: u32,
    },
    /// A 57600-baud tape of `sensors` sensors answers, and its frames carry no serial
    /// number: it may be any of `candidates` (or another port answers as the same one).
    OldTapeAmbiguous {
        path: PathBuf,
        sensors: usize,
        candidates: Vec<u16>,
    },
    /// A 57600-baud tape answers as a size no old tape of the suit left has.
    UnknownOldTape { path: PathBuf, sensors: usize },
}

impl FindProblem {
    /// Whether a tape of the suit is left without its port.
    pub fn leaves_a_tape_out(&self) -> bool {
        matches!(
            self,
            FindProblem::NotFound { .. }
                | FindProblem::SameSerial { .. }
                | FindProblem::SerialInTwoFiles { .. }
                | FindProblem::SamePart { .. }
                | FindProblem::OldTapeAmbiguous { .. }
        )
    }
}

fn list(paths: &[PathBuf]) -> String {
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    names.join(", ")
}

impl fmt::Display for FindProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FindProblem::NotFound { mst, serial, part } => write!(
                f,
                "{part} tape {serial} ({}) answers on no port",
                mst.display()
            ),
            FindProblem::UnknownSerial { path, serial } => write!(
                f,
                "{}: tape {serial} answers, and no .mst of the suit has that serial number",
                path.display()
            ),
            FindProblem::SameSerial { serial, paths } => write!(
                f,
                "tape {serial} answers on {} ports, {}: it is put on none of them",
                paths.len(),
                list(paths)
            ),
            FindProblem::SerialInTwoFiles { serial, msts } => write!(
                f,
                "{} all have serial number {serial}: none of them is used",
                list(msts)
            ),
            FindProblem::NoBodyPart {
                mst,
                tapetype: None,
            } => write!(
                f,
                "{} has no tapetype: which body part the tape is on is not known \
                 (give its port with --port PART=PATH, or add the lines \
                 `[shapestudio]` and `part left-hand` to it, naming its part)",
                mst.display()
            ),
            FindProblem::NoBodyPart {
                mst,
                tapetype: Some(n),
            } => write!(
                f,
                "{}: tapetype {n} names no body part (give its port with --port PART=PATH)",
                mst.display()
            ),
            FindProblem::SamePart { part, msts } => write!(
                f,
                "{} are all for the {part}: none of them is used",
                list(msts)
            ),
            FindProblem::NotSerial { mst, error } => write!(f, "{}: {error}", mst.display()),
            FindProblem::SensorsDiffer {
                mst,
                path,
                serial,
                mst_sensors,
                sensors,
            } => write!(
                f,
                "{}: tape {serial} sends {sensors} sensors, but {} says it has {mst_sensors}",
                path.display(),
                mst.display()
            ),
            FindProblem::BaudDiffers {
                mst,
                path,
                serial,
                baud,
            } => write!(
                f,
                "{}: tape {serial} answers at {baud} baud, not at the baud rate of {}",
                path.display(),
                mst.display()
            ),
            FindProblem::OldTapeAmbiguous {
                path,
                sensors,
                candidates,
            } => {
                let serials: Vec<String> = candidates.iter().map(u16::to_string).collect();
                write!(
                    f,
                    "{}: a 57600-baud tape of {sensors} sensors answers, which may be tape {}: \
                     its frames carry no serial number to tell (give its port with --port PART=PATH)",
                    path.display(),
                    serials.join(" or ")
                )
            }
            FindProblem::UnknownOldTape { path, sensors } => write!(
                f,
                "{}: a 57600-baud tape of {sensors} sensors answers, and no old tape of the \
                 suit left has that many",
                path.display()
            ),
        }
    }
}

/// The suit's tapes on their ports, and the problems.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Matched {
    /// By body part.
    pub placed: Vec<PlacedTape>,
    pub problems: Vec<FindProblem>,
}

impl Matched {
    /// The readers' ports ([`crate::reader::SuitReader::start`]).
    pub fn port_configs(&self) -> Vec<PortConfig> {
        self.placed.iter().map(|p| p.port.clone()).collect()
    }

    /// The tape placed on this port, if any.
    pub fn on_port(&self, path: &Path) -> Option<&PlacedTape> {
        self.placed.iter().find(|p| p.port.path == path)
    }

    /// Whether every tape of the suit has its port.
    pub fn complete(&self) -> bool {
        !self.problems.iter().any(FindProblem::leaves_a_tape_out)
    }
}

/// A tape that can be placed: read from a port, its serial and part its own.
struct Wanted<'a> {
    tape: &'a TapeSettings,
    part: BodyPart,
    protocol: Protocol,
    /// Placed, or already reported as not placed.
    settled: bool,
}

/// Each of the suit's `tapes` on its port among the `probed`, `overrides` (`--port
/// PART=PATH`) first: their part's tape goes on their port, and what answers there is
/// not looked at.
pub fn match_tapes(tapes: &[TapeSettings], probed: &[Probed], overrides: &[PortConfig]) -> Matched {
    let mut problems = Vec::new();
    let mut wanted = wanted_tapes(tapes, &mut problems);
    let mut placed = Vec::new();
    let place = |w: &mut Wanted, path: &Path, protocol: Protocol| {
        w.settled = true;
        PlacedTape {
            port: PortConfig::new(w.part, path).with_protocol(protocol),
            mst: Some(w.tape.path.clone()),
            serial: Some(w.tape.serial),
        }
    };
    for o in overrides {
        match wanted.iter_mut().find(|w| w.part == o.part) {
            Some(w) => {
                let protocol = w.protocol;
                placed.push(place(w, &o.path, protocol));
            }
            None => placed.push(PlacedTape {
                port: o.clone(),
                mst: None,
                serial: None,
            }),
        }
    }
    let answers: Vec<&Probed> = probed
        .iter()
        .filter(|p| !overrides.iter().any(|o| o.path == p.path))
        .collect();

    // 115200 baud: by serial number
    let mut by_serial: Vec<(u16, usize, Vec<PathBuf>)> = Vec::new();
    for p in &answers {
        if let Answer::Tape {
            serial, sensors, ..
        } = p.answer
        {
            match by_serial.iter_mut().find(|(s, ..)| *s == serial) {
                Some((.., paths)) => paths.push(p.path.clone()),
                None => by_serial.push((serial, sensors, vec![p.path.clone()])),
            }
        }
    }
    for (serial, sensors, paths) in by_serial {
        let Some(w) = wanted.iter_mut().find(|w| w.tape.serial == serial) else {
            if !tapes.iter().any(|t| t.serial == serial) {
                problems.extend(
                    paths
                        .into_iter()
                        .map(|path| FindProblem::UnknownSerial { path, serial }),
                );
            }
            continue; // else a tape already reported
        };
        if w.settled {
            continue; // given its port by hand
        }
        if paths.len() > 1 {
            w.settled = true;
            problems.push(FindProblem::SameSerial { serial, paths });
            continue;
        }
        let (mst, path) = (w.tape.path.clone(), paths[0].clone());
        if sensors != w.tape.sensors {
            problems.push(FindProblem::SensorsDiffer {
                mst: mst.clone(),
                path: path.clone(),
                serial,
                mst_sensors: w.tape.sensors,
                sensors,
            });
        }
        if w.protocol != Protocol::New115200 {
            problems.push(FindProblem::BaudDiffers {
                mst,
                path: path.clone(),
                serial,
                baud: Protocol::New115200.baud(),
            });
        }
        placed.push(place(w, &path, Protocol::New115200));
    }

    // 57600 baud: by size, where only one old tape of the suit has it
    let mut by_size: Vec<(usize, Vec<PathBuf>)> = Vec::new();
    for p in &answers {
        if let Answer::OldTape { sensors, .. } = p.answer {
            match by_size.iter_mut().find(|(s, _)| *s == sensors) {
                Some((_, paths)) => paths.push(p.path.clone()),
                None => by_size.push((sensors, vec![p.path.clone()])),
            }
        }
    }
    for (sensors, paths) in by_size {
        let mut candidates: Vec<&mut Wanted> = wanted
            .iter_mut()
            .filter(|w| {
                !w.settled && matches!(w.protocol, Protocol::Old57600(t) if t.sensors() == sensors)
            })
            .collect();
        match (candidates.as_mut_slice(), paths.as_slice()) {
            ([], _) => problems.extend(
                paths
                    .into_iter()
                    .map(|path| FindProblem::UnknownOldTape { path, sensors }),
            ),
            ([w], [path]) => {
                let protocol = w.protocol;
                placed.push(place(w, path, protocol));
            }
            (candidates, _) => {
                let serials: Vec<u16> = candidates.iter().map(|w| w.tape.serial).collect();
                for w in candidates.iter_mut() {
                    w.settled = true;
                }
                problems.extend(paths.into_iter().map(|path| FindProblem::OldTapeAmbiguous {
                    path,
                    sensors,
                    candidates: serials.clone(),
                }));
            }
        }
    }

    for w in wanted.iter().filter(|w| !w.settled) {
        problems.push(FindProblem::NotFound {
            mst: w.tape.path.clone(),
            serial: w.tape.serial,
            part: w.part,
        });
    }
    placed.sort_by_key(|p| p.port.part);
    Matched { placed, problems }
}

/// The tapes that can be placed, the others reported: not read from a port, a serial
/// number or a body part that more than one `.mst` has, no body part.
fn wanted_tapes<'a>(tapes: &'a [TapeSettings], problems: &mut Vec<FindProblem>) -> Vec<Wanted<'a>> {
    let files_with = |keep: &dyn Fn(&TapeSettings) -> bool| -> Vec<PathBuf> {
        tapes
            .iter()
            .filter(|t| keep(t))
            .map(|t| t.path.clone())
            .collect()
    };
    let mut wanted = Vec::new();
    for tape in tapes {
        let protocol = match Protocol::for_tape(tape) {
            Ok(protocol) => protocol,
            Err(error) => {
                problems.push(FindProblem::NotSerial {
                    mst: tape.path.clone(),
                    error,
                });
                continue;
            }
        };
        let twins = files_with(&|t| t.serial == tape.serial);
        if twins.len() > 1 {
            if twins[0] == tape.path {
                problems.push(FindProblem::SerialInTwoFiles {
                    serial: tape.serial,
                    msts: twins,
                });
            }
            continue;
        }
        let Some(part) = tape.body_part else {
            problems.push(FindProblem::NoBodyPart {
                mst: tape.path.clone(),
                tapetype: tape.tapetype,
            });
            continue;
        };
        let twins = files_with(&|t| t.body_part == Some(part));
        if twins.len() > 1 {
            if twins[0] == tape.path {
                problems.push(FindProblem::SamePart { part, msts: twins });
            }
            continue;
        }
        wanted.push(Wanted {
            tape,
            part,
            protocol,
            settled: false,
        });
    }
    wanted
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::OldTape;
    use crate::vendor::container::Document;
    use crate::vendor::tape_settings::{tapetype_of, SettingsFile};

    /// A tape's settings as its `.mst` says them; `tapetype` as written (None: no line).
    fn mst(
        name: &str,
        serial: u16,
        sensors: usize,
        baud: u32,
        tapetype: Option<i32>,
    ) -> TapeSettings {
        let mut text = format!(
            "[settings]\ncalibration file {name}.cal\ncom port COM3\nserial number {serial}\n\
             direct read 1\ninterp interval 2\nnum regions {}\nbend only 0\nlength (mm) 480\n\
             number of sensors {sensors}\nbaud rate {baud}\n",
            sensors / 2
        );
        if let Some(n) = tapetype {
            text += &format!("tapetype {n}\n");
        }
        let path = PathBuf::from(format!("/suit/{name}.mst"));
        SettingsFile::from_document(&path, Document::parse(text))
            .unwrap()
            .settings
    }

    fn tape(part: BodyPart, serial: u16) -> TapeSettings {
        mst(part.name(), serial, 32, 115200, tapetype_of(part))
    }

    fn old(part: BodyPart, serial: u16, sensors: usize) -> TapeSettings {
        mst(part.name(), serial, sensors, 57600, tapetype_of(part))
    }

    fn answer(path: &str, answer: Answer) -> Probed {
        Probed {
            path: PathBuf::from(path),
            answer,
        }
    }

    fn new_tape(path: &str, serial: u16) -> Probed {
        answer(
            path,
            Answer::Tape {
                serial,
                sensors: 32,
                protocol: Protocol::New115200,
            },
        )
    }

    fn old_tape(path: &str, sensors: usize) -> Probed {
        // what the probe says: the matching counts the candidates itself
        answer(
            path,
            Answer::OldTape {
                sensors,
                candidates: vec![],
            },
        )
    }

    fn on(matched: &Matched, part: BodyPart) -> Option<(&Path, Protocol)> {
        let placed = matched.placed.iter().find(|p| p.port.part == part)?;
        Some((placed.port.path.as_path(), placed.port.protocol))
    }

    #[test]
    fn each_tape_goes_on_the_port_that_answers_with_its_serial() {
        let tapes = [
            tape(BodyPart::LeftArm, 5101),
            tape(BodyPart::Back, 5105),
            tape(BodyPart::Head, 5106),
        ];
        let probed = [
            new_tape("/dev/ttyUSB2", 5106),
            answer("/dev/ttyS0", Answer::Nothing),
            new_tape("/dev/ttyUSB0", 5105),
            new_tape("/dev/ttyUSB1", 5101),
            answer("/dev/ttyS1", Answer::Garbage { bytes: 7 }),
        ];
        let matched = match_tapes(&tapes, &probed, &[]);
        assert_eq!(matched.problems, []);
        assert!(matched.complete());
        let ports = matched.port_configs();
        assert_eq!(
            ports,
            [
                PortConfig::new(BodyPart::LeftArm, "/dev/ttyUSB1"),
                PortConfig::new(BodyPart::Back, "/dev/ttyUSB0"),
                PortConfig::new(BodyPart::Head, "/dev/ttyUSB2"),
            ]
        );
        let placed = matched.on_port(Path::new("/dev/ttyUSB0")).unwrap();
        assert_eq!(placed.mst.as_deref(), Some(Path::new("/suit/back.mst")));
        assert_eq!(placed.serial, Some(5105));
        assert_eq!(matched.on_port(Path::new("/dev/ttyS0")), None);
    }

    #[test]
    fn a_tape_on_no_port_and_a_serial_of_no_mst_are_reported() {
        let tapes = [tape(BodyPart::LeftArm, 5101), tape(BodyPart::Back, 5105)];
        let probed = [
            new_tape("/dev/ttyUSB0", 5105),
            new_tape("/dev/ttyUSB1", 7777),
        ];
        let matched = match_tapes(&tapes, &probed, &[]);
        assert_eq!(
            matched.problems,
            [
                FindProblem::UnknownSerial {
                    path: "/dev/ttyUSB1".into(),
                    serial: 7777
                },
                FindProblem::NotFound {
                    mst: "/suit/left-arm.mst".into(),
                    serial: 5101,
                    part: BodyPart::LeftArm
                },
            ]
        );
        assert!(!matched.complete());
        assert!(!matched.problems[0].leaves_a_tape_out());
        assert_eq!(
            matched.port_configs(),
            [PortConfig::new(BodyPart::Back, "/dev/ttyUSB0")]
        );
    }

    #[test]
    fn a_serial_on_two_ports_puts_its_tape_on_neither() {
        let tapes = [tape(BodyPart::Back, 5105), tape(BodyPart::Head, 5106)];
        let probed = [
            new_tape("/dev/ttyUSB0", 5105),
            new_tape("/dev/ttyUSB1", 5106),
            new_tape("/dev/ttyUSB2", 5105),
        ];
        let matched = match_tapes(&tapes, &probed, &[]);
        assert_eq!(
            matched.problems,
            [FindProblem::SameSerial {
                serial: 5105,
                paths: vec!["/dev/ttyUSB0".into(), "/dev/ttyUSB2".into()]
            }]
        );
        assert!(!matched.complete(), "the back has no port");
        assert_eq!(on(&matched, BodyPart::Back), None);
        assert!(on(&matched, BodyPart::Head).is_some());
    }

    #[test]
    fn files_that_cannot_be_placed_are_reported_once_each() {
        let tapes = [
            mst("glove", 2107, 16, 115200, None),
            mst("odd", 2108, 16, 115200, Some(9)),
            tape(BodyPart::Back, 5105),
            mst("spare-back", 5200, 32, 115200, tapetype_of(BodyPart::Back)),
            tape(BodyPart::Head, 5106),
            tape(BodyPart::LeftArm, 5106),
            mst("playback", 5300, 32, 0, tapetype_of(BodyPart::RightLeg)),
        ];
        let probed = [
            new_tape("/dev/ttyUSB0", 2107),
            new_tape("/dev/ttyUSB1", 5105),
            new_tape("/dev/ttyUSB2", 5106),
        ];
        let matched = match_tapes(&tapes, &probed, &[]);
        assert_eq!(
            matched.problems,
            [
                FindProblem::NoBodyPart {
                    mst: "/suit/glove.mst".into(),
                    tapetype: None
                },
                FindProblem::NoBodyPart {
                    mst: "/suit/odd.mst".into(),
                    tapetype: Some(9)
                },
                FindProblem::SamePart {
                    part: BodyPart::Back,
                    msts: vec!["/suit/back.mst".into(), "/suit/spare-back.mst".into()]
                },
                FindProblem::SerialInTwoFiles {
                    serial: 5106,
                    msts: vec!["/suit/head.mst".into(), "/suit/left-arm.mst".into()]
                },
                FindProblem::NotSerial {
                    mst: "/suit/playback.mst".into(),
                    error: ProtocolError::Playback
                },
            ]
        );
        // the glove's serial is the suit's: no unknown serial; nothing is placed
        assert_eq!(matched.placed, []);
        assert!(!matched.complete());
        let benign = [
            &matched.problems[0],
            &matched.problems[1],
            &matched.problems[4],
        ];
        assert!(benign.iter().all(|p| !p.leaves_a_tape_out()));
    }

    #[test]
    fn a_port_given_by_hand_wins_for_its_part() {
        let tapes = [
            tape(BodyPart::Back, 5105),
            tape(BodyPart::Head, 5106),
            old(BodyPart::LeftLeg, 3003, 24),
        ];
        let probed = [
            new_tape("/dev/ttyUSB0", 5105),
            new_tape("/dev/ttyUSB1", 5106),
            old_tape("/dev/ttyUSB2", 24),
        ];
        let overrides = [
            // the back where the head answers: that port is the back's now
            PortConfig::new(BodyPart::Back, "/dev/ttyUSB1"),
            // a part no .mst is for, as given
            PortConfig::new(BodyPart::RightLeg, "/dev/ttyACM0"),
            PortConfig::new(BodyPart::LeftLeg, "/dev/ttyACM1"),
        ];
        let matched = match_tapes(&tapes, &probed, &overrides);
        let old_leg = Protocol::Old57600(OldTape::new(24, 3003).unwrap());
        assert_eq!(
            matched.problems,
            [
                FindProblem::UnknownOldTape {
                    path: "/dev/ttyUSB2".into(),
                    sensors: 24
                },
                FindProblem::NotFound {
                    mst: "/suit/head.mst".into(),
                    serial: 5106,
                    part: BodyPart::Head
                },
            ]
        );
        assert_eq!(
            on(&matched, BodyPart::Back),
            Some((Path::new("/dev/ttyUSB1"), Protocol::New115200))
        );
        assert_eq!(
            on(&matched, BodyPart::LeftLeg),
            Some((Path::new("/dev/ttyACM1"), old_leg)),
            "the protocol of its .mst"
        );
        let right_leg = matched.on_port(Path::new("/dev/ttyACM0")).unwrap();
        assert_eq!((right_leg.mst.as_ref(), right_leg.serial), (None, None));
        assert_eq!(matched.placed.len(), 3);
    }

    #[test]
    fn an_old_tape_is_matched_only_where_it_is_its_size_alone() {
        let tapes = [
            old(BodyPart::LeftArm, 1001, 24),
            old(BodyPart::RightArm, 1002, 16),
            old(BodyPart::LeftLeg, 1003, 16),
        ];
        let probed = [old_tape("/dev/ttyS4", 16), old_tape("/dev/ttyS5", 24)];
        let matched = match_tapes(&tapes, &probed, &[]);
        assert_eq!(
            on(&matched, BodyPart::LeftArm),
            Some((
                Path::new("/dev/ttyS5"),
                Protocol::Old57600(OldTape::new(24, 1001).unwrap())
            ))
        );
        assert_eq!(
            matched.problems,
            [FindProblem::OldTapeAmbiguous {
                path: "/dev/ttyS4".into(),
                sensors: 16,
                candidates: vec![1002, 1003]
            }]
        );
        assert!(!matched.complete());
        // with one of them given by hand, the other is the only one of its size left
        let overrides = [PortConfig::new(BodyPart::RightArm, "/dev/ttyS9")];
        let matched = match_tapes(&tapes, &probed, &overrides);
        assert_eq!(matched.problems, []);
        assert_eq!(
            on(&matched, BodyPart::LeftLeg).unwrap().0,
            Path::new("/dev/ttyS4")
        );
        // two ports answering as the one tape of a size: neither is taken for it
        let two = [old_tape("/dev/ttyS5", 24), old_tape("/dev/ttyS6", 24)];
        let matched = match_tapes(&tapes[..1], &two, &[]);
        assert_eq!(matched.placed, []);
        assert!(matches!(
            &matched.problems[..],
            [
                FindProblem::OldTapeAmbiguous { candidates: a, .. },
                FindProblem::OldTapeAmbiguous { candidates: b, .. },
            ] if a == &[1001] && b == &[1001]
        ));
    }

    #[test]
    fn a_tape_unlike_its_files_is_placed_and_reported() {
        let tapes = [tape(BodyPart::Back, 5105), old(BodyPart::Head, 5106, 32)];
        let probed = [
            answer(
                "/dev/ttyUSB0",
                Answer::Tape {
                    serial: 5105,
                    sensors: 48,
                    protocol: Protocol::New115200,
                },
            ),
            new_tape("/dev/ttyUSB1", 5106),
        ];
        let matched = match_tapes(&tapes, &probed, &[]);
        assert!(matched.complete());
        assert_eq!(
            matched.problems,
            [
                FindProblem::SensorsDiffer {
                    mst: "/suit/back.mst".into(),
                    path: "/dev/ttyUSB0".into(),
                    serial: 5105,
                    mst_sensors: 32,
                    sensors: 48
                },
                FindProblem::BaudDiffers {
                    mst: "/suit/head.mst".into(),
                    path: "/dev/ttyUSB1".into(),
                    serial: 5106,
                    baud: 115200
                },
            ]
        );
        assert_eq!(
            on(&matched, BodyPart::Head),
            Some((Path::new("/dev/ttyUSB1"), Protocol::New115200)),
            "read as it answers"
        );
    }

    #[test]
    fn problems_say_what_and_where() {
        let text = FindProblem::NotFound {
            mst: "/suit/head.mst".into(),
            serial: 5106,
            part: BodyPart::Head,
        }
        .to_string();
        assert_eq!(text, "head tape 5106 (/suit/head.mst) answers on no port");
        let text = FindProblem::OldTapeAmbiguous {
            path: "/dev/ttyS4".into(),
            sensors: 16,
            candidates: vec![1002, 1003],
        }
        .to_string();
        assert!(text.contains("may be tape 1002 or 1003"), "{text}");
    }
}
