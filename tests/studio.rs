//! The studio as a user meets it: the Output Settings dialog clicked (its options change
//! what an export, the output server and the serial-port trigger do, and survive a
//! restart), and the window rendered on a software Vulkan driver: the avatar moving in
//! its screenshots, and a click on a joint picking it.

use capture::triggered_export::TakeExportNotice;
use console::dialog::SettingsDialog;
use console::panels::CalibrationPhase;
use egui::accesskit::{Role, Toggled};
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use shapestudio::app::{headless_app, LiveOptions, Source};
use shapestudio::offline::JointFiles;
use shapestudio::settings::{Format, OutputSettings};
use shapestudio::studio::link::{
    CaptureLink, CaptureLinkPlugin, CaptureView, StudioCommand, StudioNotice,
};
use shapestudio::studio::ui::start_export;
use shapewrap::sim::Motion;
use shapewrap::{Subject, SuitNotice};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use stream::encode_request;
use takes::{TakeCommand, TakeNotice};

mod common;
use common::{free_port, run, scratch, text};

fn dialog_harness(path: PathBuf) -> Harness<'static, SettingsDialog> {
    let dialog = SettingsDialog::open(path).unwrap();
    // tall enough for every option at once, as the studio's scrolled panel shows them
    let mut harness = Harness::builder()
        .with_size((800.0, 1600.0))
        .build_ui_state(
            |ui, dialog: &mut SettingsDialog| {
                dialog.show(ui);
            },
            dialog,
        );
    harness.run();
    harness
}

fn checked(harness: &Harness<'_, SettingsDialog>, label: &str) -> bool {
    harness.get_by_label(label).accesskit_node().toggled() == Some(Toggled::True)
}

/// Replaces the text of the field labelled `label`, as a user does: click into it,
/// select all, type.
fn type_into(harness: &mut Harness<'_, SettingsDialog>, label: &str, text: &str) {
    let field = |h: &Harness<'_, SettingsDialog>| {
        h.get_by_role_and_label(Role::TextInput, label)
            .accesskit_node()
            .id()
    };
    let id = field(harness);
    harness.get_by(|n| n.id() == id).focus();
    harness.run();
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    harness.run();
    harness.get_by(|n| n.id() == id).type_text(text);
    harness.run();
}

fn record_take(take: &Path) {
    record_take_for(take, 3);
}

/// A take of about `seconds` of live capture (calibration included).
fn record_take_for(take: &Path, seconds: u32) {
    let (ok, _, stderr) = run(&[
        "live",
        "--headless",
        "--seconds",
        &seconds.to_string(),
        "--take",
        &text(take),
    ]);
    assert!(ok, "{stderr}");
}

/// The first data line of a GPO file.
fn first_gpo_line(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .find(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .expect("a data line")
        .to_string()
}

#[test]
fn the_output_settings_dialog_changes_the_export_and_survives_a_restart() {
    let dir = scratch("studio-dialog");
    let settings = dir.join("output-settings.toml");
    let (before, after) = (dir.join("before"), dir.join("after"));
    record_take(&before);
    record_take(&after);

    let mut harness = dialog_harness(settings.clone());
    assert!(checked(&harness, "Global Position and Orientation"));
    assert!(!checked(&harness, "Comma delimited"));
    start_export(&before, &harness.state().settings)
        .join()
        .unwrap()
        .unwrap();
    let line = first_gpo_line(&before.join("before.txt"));
    assert!(!line.contains(','), "spaces by default: {line}");
    assert!(!before.join("before.c3d").exists());

    harness.get_by_label("Comma delimited").click();
    harness.get_by_label("C3D").click();
    harness.get_by_label("Position/Bend/Twist").click();
    harness.run();
    assert!(checked(&harness, "Comma delimited") && checked(&harness, "C3D"));
    assert!(checked(&harness, "Position/Bend/Twist"));
    assert!(harness.state().error.is_none());
    drop(harness);

    // the next session finds the boxes as they were left, and exports with them
    let harness = dialog_harness(settings.clone());
    assert!(checked(&harness, "Comma delimited") && checked(&harness, "C3D"));
    assert!(checked(&harness, "Position/Bend/Twist"));
    let samples = start_export(&after, &harness.state().settings)
        .join()
        .unwrap()
        .unwrap();
    assert!(samples > 20, "{samples} samples");
    let line = first_gpo_line(&after.join("after.txt"));
    assert_eq!(line.split(',').count(), 223, "GPO with commas: {line}");
    let bytes = std::fs::read(after.join("after.c3d")).expect("the C3D box writes a C3D file");
    let c3d = c3dio::C3d::from_bytes(&bytes).expect("a C3D file c3dio reads");
    assert_eq!(c3d.points.rows() as u64, samples);
    // the Position/Bend/Twist box writes its file too, one line a sample
    let pbt = std::fs::read_to_string(after.join("after.pbt.txt"))
        .expect("the Position/Bend/Twist box writes a PBT file");
    assert_eq!(data_lines(&pbt), samples as usize);
    assert!(!before.join("before.pbt.txt").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Lines of numbers in a joint-data text file (not its header).
fn data_lines(text: &str) -> usize {
    text.lines()
        .filter(|l| {
            l.split([' ', ','])
                .next()
                .is_some_and(|n| n.parse::<f64>().is_ok())
        })
        .count()
}

#[test]
fn an_export_from_the_studio_stops_part_way_with_complete_files() {
    let dir = scratch("studio-export-stop");
    let take = dir.join("stopped");
    // long enough that the export cannot finish between the first frames and the Stop
    record_take_for(&take, 8);
    let settings = OutputSettings::default();
    assert!(settings.checked(Format::Bvh) && settings.checked(Format::Gpo));
    let export = start_export(&take, &settings);
    // stopped soon after it starts (the Stop button beside its progress)
    while export.progress.done.load(Ordering::Relaxed) < 10 && !export.is_finished() {
        std::hint::spin_loop();
    }
    export.stop();
    let progress = export.progress.clone();
    let stopped = export.join().unwrap().unwrap();
    let (done, frames) = (
        progress.done.load(Ordering::Relaxed),
        progress.frames.load(Ordering::Relaxed),
    );
    assert!(done < frames, "stopped at raw frame {done} of {frames}");
    // complete files: the BVH reads, and each file has every sample written
    let bvh = std::fs::read(take.join("stopped.bvh")).unwrap();
    let bvh = bvh_anim::from_bytes(bvh).expect("a complete BVH");
    assert_eq!(bvh.frames().len() as u64, stopped);
    let gpo = std::fs::read_to_string(take.join("stopped.txt")).unwrap();
    assert_eq!(data_lines(&gpo) as u64, stopped);
    // shorter than the whole take's, whose progress counts every frame of it
    let export = start_export(&take, &settings);
    let progress = export.progress.clone();
    let whole = export.join().unwrap().unwrap();
    let (done, frames) = (
        progress.done.load(Ordering::Relaxed),
        progress.frames.load(Ordering::Relaxed),
    );
    assert_eq!(
        done, frames,
        "a finished export shows {done}/{frames} frames"
    );
    assert!(stopped < whole, "{stopped} of {whole} samples");
    let gpo = std::fs::read_to_string(take.join("stopped.txt")).unwrap();
    assert_eq!(data_lines(&gpo) as u64, whole);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Asks `server` for data from a fresh client while `app` runs (again every 100 ms, as
/// a client does until a server is up); the first line it gets.
fn line_from(app: &mut bevy::app::App, server: SocketAddr) -> Option<String> {
    let client = UdpSocket::bind("127.0.0.1:0").unwrap();
    client.set_nonblocking(true).unwrap();
    let SocketAddr::V4(own) = client.local_addr().unwrap() else {
        unreachable!()
    };
    let mut buffer = vec![0u8; 65_536];
    let started = Instant::now();
    let mut asked: Option<Instant> = None;
    while started.elapsed() < Duration::from_secs(3) {
        if asked.is_none_or(|at| at.elapsed() > Duration::from_millis(100)) {
            // refused while no server is up: the next try
            let _ = client.send_to(&encode_request(own), server);
            asked = Some(Instant::now());
        }
        app.update();
        if let Ok((len, _)) = client.recv_from(&mut buffer) {
            return Some(String::from_utf8_lossy(&buffer[..len]).into_owned());
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    None
}

#[test]
fn the_dialogs_output_server_box_starts_the_server_of_the_running_capture() {
    let dir = scratch("studio-server");
    let server: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
    let mut harness = dialog_harness(dir.join("output-settings.toml"));
    // the capture as the studio runs it, linked to the dialog
    let (mut capture, commands, view) = linked_capture(&harness.state().settings, &dir);
    assert!(line_from(&mut capture, server).is_none(), "no server yet");

    // the box and the address, typed in, as the studio sends them on
    harness.get_by_label("Implement output server").click();
    harness.run();
    type_into(&mut harness, "IP address and port", &server.to_string());
    commands
        .send(StudioCommand::Settings(Box::new(
            harness.state().settings.clone(),
        )))
        .unwrap();
    assert_eq!(harness.state().settings.server_address, server);
    let line = line_from(&mut capture, server).unwrap_or_else(|| {
        let view = view.lock().unwrap();
        panic!(
            "no line: {:?} {:?} {:?}",
            view.status.phase, view.status.stream, view.status.notices
        )
    });
    assert_eq!(line.split(' ').count(), 223, "GPO lines: {line}");
    let shown = view.lock().unwrap().status.clone();
    assert!(shown.stream.is_some(), "the studio is shown the server");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The capture as the studio runs it, on the simulated suit, with its end of the link.
fn linked_capture(
    settings: &OutputSettings,
    dir: &Path,
) -> (
    bevy::app::App,
    crossbeam_channel::Sender<StudioCommand>,
    Arc<Mutex<CaptureView>>,
) {
    let (commands, received) = crossbeam_channel::unbounded();
    let model = shapewrap::BodyModel::new(Subject::default(), 5);
    let view = Arc::new(Mutex::new(CaptureView::new(shapewrap::BodyPose::homing(
        &model,
    ))));
    let mut capture = headless_app(LiveOptions {
        source: Source::Simulated {
            motion: Motion::Walk,
        },
        subject: Subject::default(),
        calibration_dir: None,
        poll_hz: 100.0,
        interval: None,
        run_for: None,
        record: JointFiles::default(),
        take: None,
        remote_trigger: None,
        remote_trigger_from: None,
        takes_dir: dir.join("takes"),
        outputs: shapestudio::outputs::Outputs::FollowSettings(settings.clone()),
    })
    .unwrap();
    capture.add_plugins(CaptureLinkPlugin(CaptureLink {
        view: view.clone(),
        commands: received,
    }));
    capture.finish();
    capture.cleanup();
    (capture, commands, view)
}

/// Updates the capture until `done` holds (at most 30 s).
fn run_until(capture: &mut bevy::app::App, what: &str, mut done: impl FnMut() -> bool) {
    let started = Instant::now();
    while !done() {
        assert!(started.elapsed() < Duration::from_secs(30), "never: {what}");
        capture.update();
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn the_dialogs_serial_port_trigger_records_takes_in_the_running_capture() {
    let dir = scratch("studio-trigger");
    let mut line = shapewrap::sim::SimTriggerLine::start(&dir.join("trigger")).unwrap();
    let base = dir.join("shot");
    let mut harness = dialog_harness(dir.join("output-settings.toml"));
    let (mut capture, commands, view) = linked_capture(&harness.state().settings, &dir);
    run_until(&mut capture, "homed", || {
        view.lock().unwrap().status.phase == CalibrationPhase::Live
    });

    harness.get_by_label("Serial Port Triggered").click();
    harness.run();
    harness.get_by_label("Triggered Output Properties").click();
    harness.run();
    type_into(&mut harness, "Trigger port", &text(line.path()));
    type_into(&mut harness, "Base file name", &text(&base));
    harness
        .get_by_label("Save Cartesian data after each file")
        .click();
    harness.run();
    let settings = harness.state().settings.clone();
    assert!(settings.serial_port_triggered && settings.trigger.stop_on_second_transition);
    assert!(
        settings.trigger.save_cartesian,
        "the Save Cartesian box was not ticked"
    );
    assert_eq!(settings.trigger.port.as_deref(), Some(line.path()));
    commands
        .send(StudioCommand::Settings(Box::new(settings)))
        .unwrap();
    for _ in 0..50 {
        capture.update();
    }
    // a trigger starts shot1, the next one stops it; its GPO file follows
    let take = dir.join("shot1");
    line.pulse().unwrap();
    run_until(&mut capture, "shot1 recording", || {
        take.join("take.toml").exists()
    });
    for _ in 0..100 {
        capture.update();
        std::thread::sleep(Duration::from_millis(2));
    }
    line.pulse().unwrap();
    let gpo = take.join("shot1.txt");
    run_until(&mut capture, "shot1.txt written", || {
        std::fs::read_to_string(&gpo).is_ok_and(|t| t.lines().count() > 10)
    });
    // the window is told the trigger is on, and (the export's notice) that the take's
    // joint data is written
    let told = |wanted: &dyn Fn(&StudioNotice) -> bool| {
        view.lock().unwrap().status.notices.iter().any(wanted)
    };
    run_until(&mut capture, "shot1's joint data told", || {
        told(&|n| {
            matches!(n, StudioNotice::TakeExport(TakeExportNotice::Exported { take: t, samples })
                if *t == take && *samples > 0)
        })
    });
    assert!(
        told(&|n| matches!(
            n,
            StudioNotice::Take(TakeNotice::Triggered { base: b, port: Some(p) })
                if *b == base && p == line.path()
        )),
        "{:?}",
        view.lock().unwrap().status.notices
    );
    let take = takes::Take::open(&take).unwrap();
    assert_eq!(take.tapes.len(), 8);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_transport_and_calibration_buttons_reach_the_running_capture() {
    let dir = scratch("studio-transport");
    let harness = dialog_harness(dir.join("output-settings.toml"));
    let (mut capture, commands, view) = linked_capture(&harness.state().settings, &dir);
    let phase = || view.lock().unwrap().status.phase.clone();
    run_until(&mut capture, "homed", || phase() == CalibrationPhase::Live);

    // the record button, then stop: a take, shown as recording meanwhile
    let take = dir.join("takes").join("take-1");
    let send = |c: StudioCommand| commands.send(c).unwrap();
    send(StudioCommand::Take(TakeCommand::StartRecording(
        take.clone(),
    )));
    run_until(&mut capture, "recording shown", || {
        view.lock().unwrap().status.transport.recording.as_deref() == Some(take.as_path())
    });
    for _ in 0..200 {
        capture.update();
        std::thread::sleep(Duration::from_millis(1));
    }
    send(StudioCommand::Take(TakeCommand::Stop));
    run_until(&mut capture, "recording stopped", || {
        view.lock().unwrap().status.transport.recording.is_none()
    });
    let recorded = takes::Take::open(&take).unwrap();
    assert_eq!(recorded.tapes.len(), 8);

    // stopped, the take just recorded is open (the manual: "a raw data file will be open
    // if one has been recorded"), so the other buttons work: its timeline shows its
    // frames; play moves along it
    run_until(&mut capture, "the recorded take open", || {
        let view = view.lock().unwrap();
        let open = view.status.transport.playing.as_ref();
        open.is_some_and(|p| p.take == take)
    });
    let frames = view
        .lock()
        .unwrap()
        .status
        .transport
        .playing
        .as_ref()
        .unwrap()
        .frames;
    assert!(frames > 10, "{frames} frames on the timeline");
    send(StudioCommand::Take(TakeCommand::Play));
    run_until(&mut capture, "playing", || {
        let view = view.lock().unwrap();
        view.status
            .transport
            .playing
            .as_ref()
            .and_then(|p| p.position)
            > Some(5)
    });
    // record works with the take open (it is closed first), and its stop opens the new one
    let second = dir.join("takes").join("take-2");
    send(StudioCommand::Take(TakeCommand::StartRecording(
        second.clone(),
    )));
    run_until(&mut capture, "recording the second take", || {
        let view = view.lock().unwrap();
        let transport = &view.status.transport;
        transport.recording.as_deref() == Some(second.as_path()) && transport.playing.is_none()
    });
    for _ in 0..50 {
        capture.update();
        std::thread::sleep(Duration::from_millis(1));
    }
    send(StudioCommand::Take(TakeCommand::Stop));
    run_until(&mut capture, "the second take open", || {
        let view = view.lock().unwrap();
        let open = view.status.transport.playing.as_ref();
        open.is_some_and(|p| p.take == second)
    });
    send(StudioCommand::Take(TakeCommand::Close));
    // the notices about the take go with it
    let about_take = |view: &CaptureView| {
        view.status
            .notices
            .iter()
            .filter(|n| n.take_dir() == Some(second.as_path()))
            .cloned()
            .collect::<Vec<_>>()
    };
    assert!(!about_take(&view.lock().unwrap()).is_empty());
    run_until(&mut capture, "the closed take's notices cleared", || {
        let view = view.lock().unwrap();
        view.status.transport.playing.is_none() && about_take(&view).is_empty()
    });

    // "Home in 5 s": the countdown shows, homing is captured again at its end
    send(StudioCommand::HomeIn(Duration::from_secs(1)));
    run_until(&mut capture, "counting down", || {
        matches!(phase(), CalibrationPhase::CountingDown { .. })
    });
    run_until(&mut capture, "homed again", || {
        phase() == CalibrationPhase::Live
    });
    run_until(&mut capture, "homing captured again", || {
        let view = view.lock().unwrap();
        view.status
            .notices
            .back()
            .is_some_and(|n| matches!(n, StudioNotice::Suit(SuitNotice::HomingCaptured { .. })))
    });
    let _ = std::fs::remove_dir_all(&dir);
}

/// A PNG's size and RGB pixels, read by the `png` crate.
fn decode(path: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().unwrap();
    let mut bytes = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut bytes).unwrap();
    let channels = info.color_type.samples();
    let pixels = bytes[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width as usize, info.height as usize, pixels)
}

/// The mannequin's warm clay (and the joints' yellow proxies) against the studio's grey
/// and blue-grey floor, grid and background.
fn is_avatar(p: [u8; 3]) -> bool {
    let [r, _, b] = p.map(i32::from);
    r > 60 && r > b + 8
}

/// Where the studio drew a screenshot's characters: its 3-D view (the window's area
/// the panels leave free) and each character's joints on screen, as it wrote them beside
/// the picture (`shot-N.places.txt`).
struct Places {
    /// Left, top, right, bottom (logical pixels).
    view: [f32; 4],
    /// (character, joint, x, y).
    joints: Vec<(String, String, f32, f32)>,
}

fn places(path: &Path) -> Places {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut view = None;
    let mut joints = Vec::new();
    for line in text.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let number = |k: usize| -> f32 { words[k].parse().unwrap() };
        match words.as_slice() {
            ["viewport", ..] => {
                let (x, y) = (number(1), number(2));
                view = Some([x, y, x + number(3), y + number(4)]);
            }
            [who, joint, _, _] => {
                joints.push((who.to_string(), joint.to_string(), number(2), number(3)))
            }
            _ => panic!("{}: {line}", path.display()),
        }
    }
    Places {
        view: view.expect("the 3-D view's place"),
        joints,
    }
}

/// The avatars' pixels in the 3-D view.
fn avatar_mask(width: usize, pixels: &[[u8; 3]], view: [f32; 4]) -> Vec<bool> {
    (0..pixels.len())
        .map(|i| {
            let (x, y) = ((i % width) as f32, (i / width) as f32);
            let inside = x >= view[0] && x < view[2] && y >= view[1] && y < view[3];
            inside && is_avatar(pixels[i])
        })
        .collect()
}

/// Joints that must be seen on every character.
const SEEN: [&str; 9] = [
    "Head",
    "Neck",
    "Hips",
    "LeftWrist",
    "RightWrist",
    "LeftElbow",
    "RightElbow",
    "LeftAnkle",
    "RightAnkle",
];

/// No panel covers a character: each of its main joints is inside the 3-D view, and
/// the character's pixels are drawn round it (a panel over it would hide them).
fn assert_uncovered(shot: &str, width: usize, mask: &[bool], places: &Places) {
    let [left, top, right, bottom] = places.view;
    for (who, joint, x, y) in &places.joints {
        if !SEEN.contains(&joint.as_str()) {
            continue;
        }
        let inside = *x > left + 4.0 && *x < right - 4.0 && *y > top + 4.0 && *y < bottom - 4.0;
        assert!(
            inside,
            "{shot}: {who}'s {joint} at {x} {y}, outside the 3-D view {:?}",
            places.view
        );
        let (cx, cy) = (*x as i64, *y as i64);
        let near = (-6..=6i64)
            .flat_map(|dy| (-6..=6i64).map(move |dx| (cx + dx, cy + dy)))
            .filter(|(px, py)| mask[*py as usize * width + *px as usize])
            .count();
        assert!(
            near >= 8,
            "{shot}: {who}'s {joint} at {x} {y} is hidden: {near} of its pixels"
        );
    }
}

/// Runs the studio under Xvfb on the simulated suit playing `motion`, with `extra`
/// options; its standard output, and each screenshot's mask of avatar pixels (checked:
/// a figure, in view and uncovered).
fn render(dir: &Path, motion: &str, at: &str, extra: &[&str]) -> (String, Vec<Vec<bool>>) {
    render_at(dir, (1280, 800), motion, at, extra)
}

/// [`render`] in a window of `size` (the default, 1280×800, or a smaller one); the 3-D
/// view keeps most of the window's width beside the side panels.
fn render_at(
    dir: &Path,
    size: (usize, usize),
    motion: &str,
    at: &str,
    extra: &[&str],
) -> (String, Vec<Vec<bool>>) {
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_shapestudio"))
        .args(["live", "--motion", motion, "--screenshot", &text(dir)])
        .args(["--screenshot-at", at])
        .args(["--window-size", &format!("{}x{}", size.0, size.1)])
        .args(extra)
        .args(["--settings", &text(&dir.join("output-settings.toml"))])
        .args(["--takes-dir", &text(&dir.join("takes")), "--seconds", "180"])
        .env("WGPU_BACKEND", "vulkan")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    let masks = (1..=at.split(',').count())
        .map(|k| {
            let shot = format!("{motion} shot-{k}");
            let (width, height, pixels) = decode(&dir.join(format!("shot-{k}.png")));
            assert_eq!((width, height), size);
            let colours: std::collections::HashSet<[u8; 3]> = pixels.iter().copied().collect();
            assert!(
                colours.len() > 200,
                "not a blank frame: {} colours",
                colours.len()
            );
            let places = places(&dir.join(format!("shot-{k}.places.txt")));
            // the side panels at their first widths leave the view most of the window:
            // 720 of 1280 points, 464 of 1024
            let [left, top, right, bottom] = places.view;
            assert!(
                right - left >= width as f32 - 2.0 * 290.0 && top == 0.0,
                "{shot}: the 3-D view {:?} in {width}×{height}",
                places.view
            );
            assert!(
                bottom - top >= height as f32 - 200.0,
                "{shot}: the transport below the view is no taller than its rows: {:?}",
                places.view
            );
            let mask = avatar_mask(width, &pixels, places.view);
            let avatar = mask.iter().filter(|m| **m).count();
            assert!(
                avatar > 3000,
                "{shot}: the avatar is shown: {avatar} pixels"
            );
            let rows: Vec<usize> = (0..mask.len())
                .filter(|i| mask[*i])
                .map(|i| i / width)
                .collect();
            let tall = rows.iter().max().unwrap() - rows.iter().min().unwrap();
            assert!(tall > height / 5, "{shot}: a figure: {tall} px tall");
            assert_uncovered(&shot, width, &mask, &places);
            mask
        })
        .collect();
    (stdout, masks)
}

/// Pixels where one mask has the avatar and the other not.
fn differing(a: &[bool], b: &[bool]) -> usize {
    a.iter().zip(b).filter(|(a, b)| a != b).count()
}

#[test]
fn the_studio_window_shows_the_avatar_moving_and_picks_a_clicked_joint() {
    if Command::new("xvfb-run").arg("--help").output().is_err() {
        assert!(
            std::env::var_os("SHAPESTUDIO_REQUIRE_WINDOW").is_none(),
            "xvfb-run is missing (.ci/run installs xvfb and mesa-vulkan-drivers)"
        );
        eprintln!("skipped: no xvfb-run; install xvfb and mesa-vulkan-drivers as .ci/run does");
        return;
    }
    // kept after the test, to look at: target/tmp/studio-screenshots/{walk,squat}
    let shots = Path::new(env!("CARGO_TARGET_TMPDIR")).join("studio-screenshots");
    let (walk_dir, squat_dir) = (shots.join("walk"), shots.join("squat"));
    for dir in [&walk_dir, &squat_dir] {
        let _ = std::fs::remove_dir_all(dir);
        std::fs::create_dir_all(dir).unwrap();
    }
    // the head clicked: the Joint panel is shown, and must not cover the head
    let (stdout, walk) = render(&walk_dir, "walk", "1,2.5", &["--screenshot-click", "Head"]);
    // the click on the head's proxy, picked by bevy_picking, reached the inspector
    assert!(stdout.contains("inspecting Head"), "{stdout}");
    // beside a user's character (Mixamo-named, made as `make-mannequin --mixamo` does),
    // with its Character panel, in mirror mode: neither is covered
    let mixamo = squat_dir.join("mixamo.glb");
    let model = shapewrap::BodyModel::new(Subject::default(), 5);
    std::fs::write(
        &mixamo,
        avatar::mannequin::Character::mixamo_test().glb(&model),
    )
    .unwrap();
    let (_, squat) = render(
        &squat_dir,
        "squat",
        "1.5",
        &["--avatar", &text(&mixamo), "--mirror"],
    );
    // a small window: the 3-D view between the side panels still shows both characters
    // whole (the camera stands back as far as the narrower view needs)
    let small_dir = shots.join("small");
    let _ = std::fs::remove_dir_all(&small_dir);
    std::fs::create_dir_all(&small_dir).unwrap();
    render_at(
        &small_dir,
        (1024, 768),
        "walk",
        "1",
        &[
            "--avatar",
            &text(&mixamo),
            "--screenshot-click",
            "LeftWrist",
        ],
    );
    let moved = differing(&walk[0], &walk[1]);
    assert!(
        moved > 500,
        "the avatar walked between the frames: {moved} pixels"
    );
    let other = differing(&walk[1], &squat[0]);
    assert!(other > 500, "a squat is not a walk: {other} pixels");
}

/// The Suit panel's Open suit folder: the capture, on the simulated suit, restarted on a
/// suit folder's tapes found on their ports (the simulator's ptys, probed as "also
/// probe" asks), and the panel shows each tape on its port; a folder whose tapes answer
/// on no port keeps the running capture and says why.
#[test]
fn an_opened_suit_folder_restarts_the_capture_on_its_tapes() {
    use common::sim::simulate;
    use console::panels::{suit_folder_panel, SuitFolderForm, SuitFolderView};
    use shapestudio::studio::suit_folder::open_suit_folder;
    use shapestudio::studio::Capture;
    use shapewrap::sim::SIM_SERIALS;
    use shapewrap::BodyPart;

    let dir = scratch("studio-suit-folder");
    let mut capture = Capture::start(LiveOptions {
        source: Source::Simulated {
            motion: Motion::Walk,
        },
        subject: Subject::default(),
        calibration_dir: None,
        poll_hz: 100.0,
        interval: None,
        run_for: None,
        // the first capture's joint data, which a restart must leave as it was
        record: JointFiles {
            files: [(Format::Gpo, dir.join("first.txt"))].into(),
            ..JointFiles::default()
        },
        take: None,
        remote_trigger: None,
        remote_trigger_from: None,
        takes_dir: dir.join("takes"),
        outputs: shapestudio::outputs::Outputs::None,
    })
    .unwrap();
    let parts_shown = |capture: &Capture| capture.link().view.lock().unwrap().status.parts.clone();
    let wait_for = |capture: &Capture, what: &str, done: &dyn Fn(&Capture) -> bool| {
        let started = Instant::now();
        while !done(capture) {
            assert!(started.elapsed() < Duration::from_secs(30), "never: {what}");
            std::thread::sleep(Duration::from_millis(10));
        }
    };
    wait_for(&capture, "the simulated suit shown", &|c| {
        parts_shown(c).len() == 8
    });

    let parts = [BodyPart::LeftArm, BodyPart::Back];
    let sim = simulate(&parts, &dir.join("ports"));
    let suit = sim.calibration.clone();

    // the tapes answer on no port probed: the simulated suit goes on
    let view = open_suit_folder(&mut capture, &suit, std::slice::from_ref(&sim.silent));
    assert!(view.failed.is_some(), "{view:?}");
    assert!(view.tapes.is_empty(), "{view:?}");
    assert_eq!(view.in_use, None);
    assert!(!capture.link().stopped.load(Ordering::Relaxed));
    assert_eq!(parts_shown(&capture).len(), 8);

    // found on the ptys: the capture runs on them, from the suit folder
    let mut probe: Vec<PathBuf> = sim.tapes.iter().map(|(_, p)| p.clone()).collect();
    probe.push(sim.silent.clone());
    let view = open_suit_folder(&mut capture, &suit, &probe);
    assert_eq!(view.failed, None, "{view:?}");
    assert_eq!(view.in_use.as_deref(), Some(suit.as_path()));
    let mut found: Vec<_> = view
        .tapes
        .iter()
        .map(|t| (t.part, t.port.clone(), t.serial))
        .collect();
    found.sort();
    let mut expected: Vec<_> = sim
        .tapes
        .iter()
        .map(|(part, pty)| (*part, pty.clone(), Some(SIM_SERIALS[part.index()])))
        .collect();
    expected.sort();
    assert_eq!(found, expected);
    assert_eq!(
        capture.options().calibration_dir.as_deref(),
        Some(suit.as_path())
    );
    // the first capture completed its file as it stopped; the new one writes none
    assert!(capture.options().record.files.is_empty());
    let first = std::fs::read(dir.join("first.txt")).expect("the first capture's GPO");
    wait_for(&capture, "the suit's tapes connected", &|c| {
        let view = c.link().view.lock().unwrap().status.clone();
        let mut shown = view.parts.clone();
        shown.sort();
        shown == parts && parts.iter().all(|p| view.statuses.get(*p).connected)
    });
    assert!(!capture.link().stopped.load(Ordering::Relaxed));
    assert_eq!(std::fs::read(dir.join("first.txt")).unwrap(), first);

    // the panel shows the folder in use and each tape on its port
    let mut harness = Harness::new_ui_state(
        |ui, (form, view): &mut (SuitFolderForm, SuitFolderView)| {
            suit_folder_panel(ui, form, view);
        },
        (SuitFolderForm::default(), view),
    );
    harness.run();
    harness.get_by_label(&format!("suit folder in use: {}", suit.display()));
    for (part, pty) in &sim.tapes {
        harness.get_by_label(&format!(
            "{}  {}  tape {}",
            part.name(),
            pty.display(),
            SIM_SERIALS[part.index()]
        ));
    }
    capture.stop().unwrap();
    drop(sim);
    let _ = std::fs::remove_dir_all(&dir);
}
