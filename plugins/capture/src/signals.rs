//! [`SignalsPlugin`]: when a live capture stops. Ctrl-C (or SIGTERM) and the end of
//! `--seconds` ask the app to exit at the end of the update, so that every file is
//! completed (the joint data's frame counts, the raw take) rather than cut off.

use bevy::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Stops the app on Ctrl-C, or at [`RunUntil`].
pub struct SignalsPlugin;

impl Plugin for SignalsPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(Interrupted(interrupted_flag()))
            .init_resource::<RunUntil>()
            .add_systems(Update, stop_when_done);
    }
}

/// When the capture stops by itself (none: when interrupted).
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct RunUntil(pub Option<Instant>);

/// Set by Ctrl-C (or SIGTERM).
#[derive(Resource, Clone)]
struct Interrupted(Arc<AtomicBool>);

/// A flag that Ctrl-C sets; the handler is installed once per process.
pub fn interrupted_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = flag.clone();
        if let Err(e) = ctrlc::set_handler(move || set.store(true, Ordering::Relaxed)) {
            eprintln!("Ctrl-C will not stop cleanly: {e}");
        }
        flag
    })
    .clone()
}

fn stop_when_done(
    until: Res<RunUntil>,
    interrupted: Res<Interrupted>,
    mut exit: MessageWriter<AppExit>,
) {
    let out_of_time = until.0.is_some_and(|until| Instant::now() >= until);
    if out_of_time || interrupted.0.load(Ordering::Relaxed) {
        exit.write(AppExit::Success);
    }
}
