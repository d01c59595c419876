//! The whole chain without hardware: a simulated suit on pseudo-terminals, real serial
//! reads, decoding, the vendor's calibration files and maths (the simulator makes its
//! counts through their inverse), kinematics and the body model, against the
//! simulator's true skeleton.

use shapewrap::body::TapeAngles;
use shapewrap::calibration::{FlatCapture, RegionAngles, TapeCalibration};
use shapewrap::reader::{ReaderConfig, ReaderEvent, SuitReader};
use shapewrap::sim::{script_sample, Motion, SimClock, SimConfig, SimSuit};
use shapewrap::{BodyModel, BodyPart, BodyPose, Joint, Subject};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

const RATE: f32 = 100.0;
const FLAT: usize = 10;
const HOMING: usize = 10;
const PER_MOTION: usize = 400;

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn every_joint_follows_the_simulated_performer() {
    let mut script = vec![(Motion::Flat, FLAT), (Motion::Homing, HOMING)];
    let motions: Vec<Motion> = Motion::LIBRARY.to_vec();
    script.extend(motions.iter().map(|m| (*m, PER_MOTION)));
    let total: usize = script.iter().map(|(_, n)| n).sum();
    let sim = SimSuit::start(SimConfig {
        clock: SimClock::Lockstep {
            rate_hz: RATE,
            script: script.clone(),
        },
        pace_baud: None,
        link_dir: Some(temp_dir("closed-loop-ports")),
        ..SimConfig::default()
    })
    .expect("simulated suit");

    // the factory files (a suit folder of .mst and calibration files), as a user would
    // have them
    let cal_dir = temp_dir("closed-loop-cal");
    sim.write_calibrations(&cal_dir).unwrap();

    let ports = sim.port_configs();
    let reader = SuitReader::start(
        ports,
        ReaderConfig {
            poll_hz: 0.0,
            ..ReaderConfig::default()
        },
    );
    let mut frames: BTreeMap<BodyPart, Vec<shapewrap::protocol::TapeFrame>> = BTreeMap::new();
    let deadline = Instant::now() + Duration::from_secs(240);
    while frames.len() < 8 || frames.values().any(|f| f.len() < total) {
        assert!(
            Instant::now() < deadline,
            "frames so far: {:?}",
            frames.values().map(Vec::len).collect::<Vec<_>>()
        );
        match reader.events().recv_timeout(Duration::from_secs(5)) {
            Ok(ReaderEvent::Frame(f)) => frames.entry(f.part).or_default().push(f.frame),
            Ok(ReaderEvent::Disconnected { part, reason }) => {
                // before the first open the link may not be readable yet; never after
                assert!(!frames.contains_key(&part), "{part}: {reason}");
            }
            Ok(ReaderEvent::Connected { .. }) => {}
            Err(e) => panic!("no frames: {e}"),
        }
    }
    drop(reader);
    let performer = sim.performer();

    // the sample index is in every extended frame's counter
    for (part, list) in &frames {
        for (n, frame) in list.iter().enumerate() {
            if let Some(counter) = frame.counter {
                assert_eq!(counter as usize, n % 65536, "{part} frame {n}");
            }
        }
    }

    // flat-offset capture, then homing, the way a session starts
    let mut calibrations: BTreeMap<BodyPart, TapeCalibration> = BTreeMap::new();
    for (part, list) in &frames {
        let mut cal = TapeCalibration::load_for(&cal_dir, list[0].serial).unwrap();
        let truth = cal.flat().to_vec();
        assert!(cal.set_flat(vec![0; truth.len()]));
        let mut capture = FlatCapture::default();
        for frame in &list[..FLAT] {
            capture.add(frame.counts());
        }
        assert!(capture.apply_to(&mut cal));
        assert_eq!(cal.flat(), truth, "{part}: flat capture");
        calibrations.insert(*part, cal);
    }
    // the suit mixes what real suits have: tapes of 8, 16, 24, 32 and 48 sensors, uneven
    // regions, bend-only gloves (one of one sensor per region)
    let sensors: std::collections::BTreeSet<usize> =
        calibrations.values().map(|c| c.sensors()).collect();
    assert_eq!(sensors.into_iter().collect::<Vec<_>>(), [8, 16, 24, 32, 48]);
    let kinds: Vec<_> = calibrations.values().map(|c| c.maths().kind()).collect();
    use shapewrap::vendor::coefficients::TapeKind;
    for kind in [
        TapeKind::Paired,
        TapeKind::BendOnlyPaired,
        TapeKind::OneSensorPerRegion,
    ] {
        assert!(kinds.contains(&kind), "{kind:?}");
    }
    assert!(calibrations.values().all(|c| {
        let lengths = &c.settings.settings.region_lengths;
        lengths.iter().any(|l| (l - lengths[0]).abs() > 1.0)
    }));
    let decode = |n: usize| -> Vec<Vec<RegionAngles>> {
        BodyPart::ALL
            .iter()
            .map(|p| calibrations[p].angles(frames[p][n].counts()).unwrap())
            .collect()
    };
    // each tape's layout from its files (its .mst and link file), as the studio fits it
    let mut model = BodyModel::new(Subject::default(), 5);
    for (part, cal) in &calibrations {
        model.fit_files(*part, cal).unwrap();
    }
    let homing = decode(FLAT + HOMING - 1);
    model.capture_homing(&std::array::from_fn(|i| Some(&homing[i][..])));

    let mut pose = BodyPose::homing(&model);
    let mut report = Vec::new();
    for (m, motion) in motions.iter().enumerate() {
        let (mut max, mut sum, mut count, mut worst) = (0f32, 0f64, 0usize, Joint::Hips);
        let start = FLAT + HOMING + m * PER_MOTION;
        for n in start..start + PER_MOTION {
            let (script_motion, t) = script_sample(&script, n as u64, RATE);
            assert_eq!(script_motion, *motion);
            let sample = decode(n);
            let angles: TapeAngles = std::array::from_fn(|i| Some(&sample[i][..]));
            model.solve(&angles, &mut pose);
            let truth = performer.truth(*motion, t);
            for joint in Joint::ALL {
                let d = (pose.position(*joint) - truth.position(*joint)).length();
                if d > max {
                    max = d;
                    worst = *joint;
                }
                sum += d as f64;
                count += 1;
            }
        }
        let mean = sum / count as f64;
        report.push(format!(
            "{motion:>9}: max {max:.3} mm ({worst}), mean {mean:.4} mm"
        ));
        assert!(max <= 5.0, "{motion}: max {max} mm at {worst}");
        assert!(mean <= 1.0, "{motion}: mean {mean} mm");
    }
    println!(
        "closed loop, {} joints, {PER_MOTION} samples per motion, quantised counts:",
        Joint::ALL.len()
    );
    for line in report {
        println!("  {line}");
    }
    let _ = std::fs::remove_dir_all(cal_dir);
}
