//! The studio as a user meets it: the Output Settings dialog clicked (its options change
//! what an export and the output server write, and survive a restart), and the window
//! rendered on a software Vulkan driver, the avatar moving in its screenshots.

use console::dialog::SettingsDialog;
use egui::accesskit::Toggled;
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use shapestudio::app::{headless_app, LiveOptions, Source};
use shapestudio::offline::JointFiles;
use shapestudio::studio::link::{CaptureLink, CaptureLinkPlugin, CaptureView, StudioCommand};
use shapestudio::studio::ui::start_export;
use shapewrap::sim::Motion;
use shapewrap::Subject;
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use stream::encode_request;

mod common;
use common::{run, scratch, text};

fn dialog_harness(path: PathBuf) -> Harness<'static, SettingsDialog> {
    let dialog = SettingsDialog::open(path).unwrap();
    let mut harness = Harness::new_ui_state(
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

/// The server address's text field.
fn address_field<'h>(harness: &'h Harness<'_, SettingsDialog>) -> egui_kittest::Node<'h> {
    harness
        .get_all_by_value("127.0.0.1:7000")
        .find(|n| n.accesskit_node().role() == egui::accesskit::Role::TextInput)
        .expect("the address field")
}

fn record_take(take: &Path) {
    let (ok, _, stderr) = run(&[
        "live",
        "--headless",
        "--seconds",
        "3",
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
    harness.run();
    assert!(checked(&harness, "Comma delimited") && checked(&harness, "C3D"));
    assert!(harness.state().error.is_none());
    drop(harness);

    // the next session finds the boxes as they were left, and exports with them
    let harness = dialog_harness(settings.clone());
    assert!(checked(&harness, "Comma delimited") && checked(&harness, "C3D"));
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
    let _ = std::fs::remove_dir_all(&dir);
}

fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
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
    let (commands, received) = crossbeam_channel::unbounded();
    let view = Arc::new(Mutex::new(CaptureView::default()));
    let mut capture = headless_app(LiveOptions {
        source: Source::Simulated {
            motion: Motion::Walk,
        },
        subject: Subject::default(),
        calibration_dir: None,
        poll_hz: 100.0,
        interval: 5,
        run_for: None,
        record: JointFiles::default(),
        take: None,
        remote_trigger: None,
        takes_dir: dir.join("takes"),
        trigger: None,
        stream: None,
        output_settings: Some(harness.state().settings.clone()),
    })
    .unwrap();
    capture.add_plugins(CaptureLinkPlugin(CaptureLink {
        view: view.clone(),
        commands: received,
    }));
    capture.finish();
    capture.cleanup();
    assert!(line_from(&mut capture, server).is_none(), "no server yet");

    // the box and the address, typed in, as the studio sends them on
    harness.get_by_label("Implement output server").click();
    harness.run();
    address_field(&harness).focus();
    harness.run();
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    harness.run();
    address_field(&harness).type_text(&server.to_string());
    harness.run();
    commands
        .send(StudioCommand::Settings(harness.state().settings.clone()))
        .unwrap();
    assert_eq!(harness.state().settings.server_address, server);
    let line = line_from(&mut capture, server).unwrap_or_else(|| {
        let view = view.lock().unwrap();
        panic!(
            "no line: {:?} {:?} {:?}",
            view.phase, view.stream, view.notices
        )
    });
    assert_eq!(line.split(' ').count(), 223, "GPO lines: {line}");
    let shown = view.lock().unwrap().clone();
    assert!(shown.stream.is_some(), "the studio is shown the server");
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

/// The avatar's pixels in the middle of the frame (the panels are at its sides).
fn avatar_mask(width: usize, height: usize, pixels: &[[u8; 3]]) -> Vec<bool> {
    (0..pixels.len())
        .map(|i| {
            let (x, y) = (i % width, i / width);
            let middle = x > width * 3 / 8 && x < width * 5 / 8 && y > height / 10;
            middle && is_avatar(pixels[i])
        })
        .collect()
}

#[test]
fn the_studio_window_shows_the_avatar_moving() {
    if Command::new("xvfb-run").arg("--help").output().is_err() {
        assert!(
            std::env::var_os("SHAPESTUDIO_REQUIRE_WINDOW").is_none(),
            "xvfb-run is missing (.ci/run installs xvfb and mesa-vulkan-drivers)"
        );
        eprintln!("skipped: no xvfb-run; install xvfb and mesa-vulkan-drivers as .ci/run does");
        return;
    }
    let dir = scratch("studio-window");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_shapestudio"))
        .args([
            "live",
            "--screenshot",
            &text(&dir),
            "--screenshot-at",
            "1,2.5",
        ])
        .args(["--settings", &text(&dir.join("output-settings.toml"))])
        .args(["--takes-dir", &text(&dir.join("takes")), "--seconds", "180"])
        .env("WGPU_BACKEND", "vulkan")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let shots: Vec<_> = [1, 2]
        .iter()
        .map(|k| decode(&dir.join(format!("shot-{k}.png"))))
        .collect();
    let (width, height, _) = shots[0];
    assert_eq!((width, height), (1280, 800));
    let masks: Vec<Vec<bool>> = shots
        .iter()
        .map(|(w, h, pixels)| avatar_mask(*w, *h, pixels))
        .collect();
    for ((_, _, pixels), mask) in shots.iter().zip(&masks) {
        let colours: std::collections::HashSet<[u8; 3]> = pixels.iter().copied().collect();
        assert!(
            colours.len() > 200,
            "not a blank frame: {} colours",
            colours.len()
        );
        let avatar = mask.iter().filter(|m| **m).count();
        assert!(avatar > 3000, "the avatar is shown: {avatar} pixels");
        let rows: Vec<usize> = (0..mask.len())
            .filter(|i| mask[*i])
            .map(|i| i / width)
            .collect();
        let tall = rows.iter().max().unwrap() - rows.iter().min().unwrap();
        assert!(tall > height / 4, "a standing figure: {tall} px tall");
    }
    let moved = masks[0]
        .iter()
        .zip(&masks[1])
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        moved > 500,
        "the avatar moved between the frames: {moved} pixels"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
