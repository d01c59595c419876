//! The capture's thread: the app updated as soon as a tape's frame arrives, every
//! schedule run on that one thread (single-threaded executors), at a raised priority
//! where the system allows it.

use bevy::app::AppExit;
use bevy::prelude::*;
use shapewrap::{SuitInput, SuitNotice};
use std::time::Duration;

/// Runs every schedule of `app` with the single-threaded executor, so that each system
/// runs on the thread that calls `update()`. The root crate enables Bevy's
/// `multi_threaded` (the studio window needs it), under which the systems would run on
/// the shared compute task pool at normal priority (in the studio, behind rendering
/// tasks): the capture thread's raised priority ([`run_on_frames`]) would reach none of
/// them. The pipeline is a chain of small systems, which gain nothing from the pool.
/// Schedules added afterwards keep the default executor: call it again after them.
pub fn run_schedules_on_this_thread(app: &mut App) {
    use bevy::ecs::schedule::{Schedules, SingleThreadedExecutor};
    let mut schedules = app.world_mut().resource_mut::<Schedules>();
    for (_, schedule) in schedules.iter_mut() {
        schedule.set_executor(SingleThreadedExecutor::new());
    }
}

/// Whether the capture's thread runs at a raised priority (`Err`: why not).
#[derive(Resource, Clone, Debug)]
pub struct CapturePriority(pub Result<shapewrap::reader::Raised, String>);

/// Longest wait between updates when no frame comes.
const IDLE_WAIT: Duration = Duration::from_millis(5);

/// Runs the app, updating as soon as a tape's frame arrives (or every `IDLE_WAIT`
/// without one), so that a frame reaches the solve, the files and the network within a
/// fraction of a millisecond rather than after a fixed sleep.
pub fn run_on_frames(mut app: App) -> AppExit {
    // the thread that updates: each frame is solved, recorded and sent from here
    let priority = shapewrap::reader::raise_thread_priority();
    if let Err(why) = &priority {
        app.world_mut()
            .write_message(SuitNotice::CaptureThreadPriority {
                why: why.to_string(),
            });
    }
    app.insert_resource(CapturePriority(priority));
    while app.plugins_state() == bevy::app::PluginsState::Adding {
        bevy::tasks::tick_global_task_pools_on_main_thread();
    }
    app.finish();
    app.cleanup();
    // again, for the schedules of plugins added after `headless_app` (the studio's link)
    run_schedules_on_this_thread(&mut app);
    update_on_frames(&mut app)
}

/// The loop of [`run_on_frames`], on an app that is ready to update, until it exits.
pub fn update_on_frames(app: &mut App) -> AppExit {
    let frames = app.world().resource::<SuitInput>().0.events().clone();
    loop {
        let mut select = crossbeam_channel::Select::new();
        select.recv(&frames);
        let ready = select.ready_timeout(IDLE_WAIT).is_ok();
        if ready && frames.is_empty() {
            // ready with nothing in it: the readers are gone
            std::thread::sleep(IDLE_WAIT);
        }
        app.update();
        if let Some(exit) = app.should_exit() {
            return exit;
        }
    }
}
