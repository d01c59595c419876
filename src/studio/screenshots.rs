//! Scripted screenshots: the window is captured at given times after the performer is
//! homed and the mannequin is on screen, then the studio closes. What the README's
//! picture and the rendering tests use.

use super::scene::Mannequin;
use super::ui::Shown;
use avatar::AvatarBones;
use bevy::diagnostic::FrameCount;
use bevy::prelude::*;
use bevy::render::view::screenshot::{save_to_disk, Screenshot, ScreenshotCaptured};
use console::panels::CalibrationPhase;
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
    taken: usize,
    saved: Arc<AtomicUsize>,
    /// When the performer was homed and the mannequin on screen, and the frame then.
    ready: Option<(Instant, u32)>,
}

impl ScreenshotScript {
    pub fn new(dir: PathBuf, at: Vec<Duration>) -> Self {
        ScreenshotScript {
            dir,
            at,
            taken: 0,
            saved: Arc::new(AtomicUsize::new(0)),
            ready: None,
        }
    }
}

/// Frames drawn after the mannequin is ready before the first screenshot: its meshes
/// and their materials have reached the screen.
const SETTLE_FRAMES: u32 = 10;

pub fn take_screenshots(
    mut commands: Commands,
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
    let Some(at) = script.at.get(script.taken).copied() else {
        return;
    };
    if ready.elapsed() < at || frame.0.wrapping_sub(ready_frame) < SETTLE_FRAMES {
        return;
    }
    script.taken += 1;
    let path = script.dir.join(format!("shot-{}.png", script.taken));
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
