//! Scripted screenshots: the window is captured at given times after the performer is
//! homed and the mannequin is on screen, then the studio closes. First, a joint's pick
//! proxy can be clicked (a mouse press and release at its place on screen, through
//! `bevy_picking` as a real click goes), so that the pictures show it inspected. What the README's picture and the
//! rendering tests use.

use super::scene::{JointProxy, Mannequin, OrbitCamera};
use super::ui::Shown;
use avatar::{Avatar, AvatarBones};
use bevy::camera::NormalizedRenderTarget;
use bevy::diagnostic::FrameCount;
use bevy::picking::pointer::{Location, PointerAction, PointerButton, PointerId, PointerInput};
use bevy::prelude::*;
use bevy::render::view::screenshot::{save_to_disk, Screenshot, ScreenshotCaptured};
use bevy::window::{PrimaryWindow, WindowRef};
use capture::inspect::JointInspector;
use console::panels::CalibrationPhase;
use shapewrap::Joint;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Resource, Clone, Debug)]
pub struct ScreenshotScript {
    /// `shot-1.png`, `shot-2.png`, … go here.
    pub dir: PathBuf,
    /// When each is taken, after homing.
    pub at: Vec<Duration>,
    /// The joint clicked once the mannequin is on screen, and how far that click has got.
    pub click: Option<Joint>,
    clicked: u8,
    tries: u8,
    taken: usize,
    /// Where the characters' places are written once this frame is posed.
    places: Option<PathBuf>,
    saved: Arc<AtomicUsize>,
    /// When the performer was homed and the mannequin on screen, and the frame then.
    ready: Option<(Instant, u32)>,
}

impl ScreenshotScript {
    pub fn new(dir: PathBuf, at: Vec<Duration>, click: Option<Joint>) -> Self {
        ScreenshotScript {
            dir,
            at,
            click,
            clicked: 0,
            tries: 0,
            taken: 0,
            places: None,
            saved: Arc::new(AtomicUsize::new(0)),
            ready: None,
        }
    }
}

/// A scripted click's steps: move, press, release, and two frames for the panel to show
/// it (the first draws its new text's glyphs blank, before the font atlas has them).
const CLICK_STEPS: u8 = 5;
/// Clicks tried before the screenshot is taken anyway.
const CLICK_TRIES: u8 = 20;

/// Frames drawn after the mannequin is ready before the first screenshot: its meshes
/// and their materials have reached the screen.
const SETTLE_FRAMES: u32 = 10;

#[allow(clippy::too_many_arguments)]
pub fn take_screenshots(
    mut commands: Commands,
    proxies: Query<(&JointProxy, &GlobalTransform)>,
    camera: Query<(&Camera, &GlobalTransform), With<OrbitCamera>>,
    window: Query<Entity, With<PrimaryWindow>>,
    mut pointer: MessageWriter<PointerInput>,
    inspector: Res<JointInspector>,
    mut script: ResMut<ScreenshotScript>,
    shown: Res<Shown>,
    mannequin: Query<(), (With<Mannequin>, With<AvatarBones>)>,
    frame: Res<FrameCount>,
    mut exit: MessageWriter<AppExit>,
) {
    if shown.0.phase != CalibrationPhase::Live || mannequin.is_empty() {
        return;
    }
    let (ready, ready_frame) = *script.ready.get_or_insert((Instant::now(), frame.0));
    if script.saved.load(Ordering::Acquire) == script.at.len() {
        exit.write(AppExit::Success);
        return;
    }
    if frame.0.wrapping_sub(ready_frame) < SETTLE_FRAMES {
        return;
    }
    if let Some(joint) = script.click {
        if script.clicked == CLICK_STEPS && inspector.joint() != Some(joint) {
            // the joint moved away between the aim and the ray cast (or another
            // joint's proxy was in front of it): aim again
            script.clicked = 0;
            script.tries += 1;
        }
    }
    let clicking = script.clicked < CLICK_STEPS && script.tries < CLICK_TRIES;
    if let Some(joint) = script.click.filter(|_| clicking) {
        let place = proxies
            .iter()
            .find(|(p, _)| p.0 == joint)
            .zip(camera.single().ok())
            .and_then(|((_, at), (camera, eye))| {
                camera.world_to_viewport(eye, at.translation()).ok()
            });
        let target = window
            .single()
            .ok()
            .and_then(|w| WindowRef::Primary.normalize(Some(w)));
        if let (Some(position), Some(window)) = (place, target) {
            let location = Location {
                target: NormalizedRenderTarget::Window(window),
                position,
            };
            // one step a frame: the pointer moves there, presses, releases
            let action = match script.clicked {
                0 => PointerAction::Move { delta: Vec2::ZERO },
                1 => PointerAction::Press(PointerButton::Primary),
                _ => PointerAction::Release(PointerButton::Primary),
            };
            pointer.write(PointerInput::new(PointerId::Mouse, location, action));
        }
        script.clicked += 1;
        return;
    }
    let Some(at) = script.at.get(script.taken).copied() else {
        return;
    };
    if ready.elapsed() < at {
        return;
    }
    script.taken += 1;
    let path = script.dir.join(format!("shot-{}.png", script.taken));
    script.places = Some(script.dir.join(format!("shot-{}.places.txt", script.taken)));
    let mut save = save_to_disk(path);
    let saved = script.saved.clone();
    commands.spawn(Screenshot::primary_window()).observe(
        move |captured: On<ScreenshotCaptured>| {
            // saved before it is counted: the studio closes once all are counted
            save(captured);
            saved.fetch_add(1, Ordering::Release);
        },
    );
}

/// Beside each screenshot, `shot-N.places.txt`: the 3-D view's place in the window
/// (`viewport X Y WIDTH HEIGHT`) and each character's joints on screen (`mannequin Head
/// X Y`, `character Head X Y`), in logical pixels, as posed in the frame the screenshot
/// shows (so, after transform propagation): what the rendering test checks the panels
/// against.
pub fn write_places(
    mut script: ResMut<ScreenshotScript>,
    camera: Query<(&Camera, &GlobalTransform), With<OrbitCamera>>,
    avatars: Query<(&Avatar, &AvatarBones, Has<Mannequin>)>,
    bones: Query<&GlobalTransform>,
) {
    let Some(path) = script.places.take() else {
        return;
    };
    let Ok((camera, eye)) = camera.single() else {
        return;
    };
    let mut text = String::new();
    if let Some(view) = camera.logical_viewport_rect() {
        let (at, size) = (view.min, view.size());
        text += &format!("viewport {} {} {} {}\n", at.x, at.y, size.x, size.y);
    }
    for (avatar, found, mannequin) in &avatars {
        let who = if mannequin { "mannequin" } else { "character" };
        for (bone, joint) in avatar.retarget.mapped() {
            let Ok(at) = bones.get(found.0[bone]) else {
                continue;
            };
            if let Ok(p) = camera.world_to_viewport(eye, at.translation()) {
                text += &format!("{who} {} {:.1} {:.1}\n", joint.name(), p.x, p.y);
            }
        }
    }
    if let Err(e) = std::fs::write(&path, text) {
        eprintln!("cannot write {}: {e}", path.display());
    }
}
