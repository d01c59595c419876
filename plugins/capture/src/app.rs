//! The headless live app: [`LiveOptions`] made into the resources the
//! [`CapturePlugins`] work on, with `MinimalPlugins`, run on the capture's thread
//! ([`crate::runner`]). Each job is started by a function of its own, in the order
//! [`headless_app`] lists them: the source of the tapes ([`Source::start`]), the
//! joint-data files, the remote trigger, the outputs, then the tapes' readers
//! ([`crate::session::SessionTapes::start_reading`]).

use crate::export_queue::ExportQueue;
use crate::follow_settings::{follow_outputs, FollowSettingsPlugin, FollowedRemoteSources};
use crate::group::CapturePlugins;
use crate::joint_files::JointFiles;
use crate::offline::export_quietly;
use crate::outputs::{after_trigger_export, stream_options, trigger_options, Outputs};
use crate::runner::{run_on_frames, run_schedules_on_this_thread};
use crate::session::TakeToRecord;
use crate::signals::RunUntil;
use crate::status::StatusClock;
use crate::triggered_export::AfterTakeExport;
use anyhow::{bail, Context, Result};
use bevy::app::{AppExit, ScheduleRunnerPlugin};
use bevy::prelude::*;
use settings::OutputSettings;
use shapewrap::{BodyModel, BodyPart, Subject};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use takes::remote::{AllowedSources, RemoteTrigger};
use takes::{RemoteTakes, Takes};

pub use crate::session::Source;

#[derive(Clone, Debug)]
pub struct LiveOptions {
    pub source: Source,
    pub subject: Subject,
    pub calibration_dir: Option<PathBuf>,
    pub poll_hz: f64,
    pub interval: Option<u32>,
    pub run_for: Option<Duration>,
    /// Joint data recorded from homing on.
    pub record: JointFiles,
    /// A raw take recorded from homing on, into this new folder.
    pub take: Option<PathBuf>,
    /// Takes started and stopped by an optical system's UDP packets received here,
    /// recorded into `takes_dir/<Name>`.
    pub remote_trigger: Option<SocketAddr>,
    /// The sources the remote trigger takes packets from (`--remote-trigger-from`); none:
    /// the Output Settings' `remote_trigger_from` (followed as it changes when the
    /// capture follows them), else this host's addresses and interface subnets
    /// ([`takes::remote::SourceFilter::default_for`]).
    pub remote_trigger_from: Option<AllowedSources>,
    pub takes_dir: PathBuf,
    /// The output server and serial-port triggered recording (armed once homing is
    /// captured): none, fixed, or following the studio's Output Settings.
    pub outputs: Outputs,
}

/// Builds the headless live app. Each job starts in turn, and the first that cannot
/// start stops the build with its error (nothing after it has started).
pub fn headless_app(options: LiveOptions) -> Result<App> {
    let LiveOptions {
        source,
        subject,
        calibration_dir,
        poll_hz,
        interval,
        run_for,
        record,
        take,
        remote_trigger,
        remote_trigger_from,
        takes_dir,
        outputs,
    } = options;
    refuse_existing_take(take.as_deref())?;
    let started = Instant::now();
    let mut app = App::new();
    app.add_plugins(MinimalPlugins.set(ScheduleRunnerPlugin::run_loop(Duration::from_millis(5))));
    let tapes = source.start(&mut app, &subject, calibration_dir)?;
    let model = BodyModel::for_subject(subject, interval);
    let parts = tapes.parts();
    app.insert_resource(record.open_recording(&model, &parts, poll_hz)?);
    if let Some(address) = remote_trigger {
        start_remote_trigger(&mut app, address, remote_trigger_from, &outputs, takes_dir)?;
    }
    let following = matches!(outputs, Outputs::FollowSettings(_));
    start_outputs(&mut app, outputs, &model, &parts, poll_hz)?;
    tapes.start_reading(&mut app, poll_hz, started);
    app.insert_resource(model)
        .insert_resource(Takes::new(poll_hz))
        .insert_resource(TakeToRecord(take))
        .insert_resource(StatusClock { started })
        .insert_resource(RunUntil(
            run_for.and_then(|limit| started.checked_add(limit)),
        ))
        .insert_resource(ExportQueue::new(export_quietly));
    let plugins = CapturePlugins.build();
    app.add_plugins(if following {
        plugins
    } else {
        plugins.disable::<FollowSettingsPlugin>()
    });
    app.set_runner(run_on_frames);
    run_schedules_on_this_thread(&mut app);
    Ok(app)
}

/// Takes are never overwritten: a take asked for must be a new folder.
fn refuse_existing_take(take: Option<&Path>) -> Result<()> {
    if let Some(take) = take.filter(|take| take.exists()) {
        bail!(
            "{}: the take already exists; takes are never overwritten",
            take.display()
        );
    }
    Ok(())
}

/// The remote trigger listening on `address`, its takes going into `takes_dir`. It
/// takes packets from the sources `chosen` on the command line, else those the Output
/// Settings name (followed as they change, when the capture follows the settings).
fn start_remote_trigger(
    app: &mut App,
    address: SocketAddr,
    chosen: Option<AllowedSources>,
    outputs: &Outputs,
    takes_dir: PathBuf,
) -> Result<()> {
    let settings: Option<&OutputSettings> = match outputs {
        Outputs::None => None,
        Outputs::Fixed(settings) | Outputs::FollowSettings(settings) => Some(settings),
    };
    let allowed = chosen.or_else(|| settings?.remote_trigger_from);
    let trigger = RemoteTrigger::start(address, allowed)
        .with_context(|| format!("cannot listen for capture packets on {address}"))?;
    println!(
        "listening for CaptureStart/CaptureStop on {} from {}; takes go to {}",
        trigger.address(),
        trigger.allowed(),
        takes_dir.display()
    );
    app.insert_resource(RemoteTakes::new(trigger, takes_dir));
    if chosen.is_none() && matches!(outputs, Outputs::FollowSettings(_)) {
        // the command line's choice stands; otherwise the dialog's field is followed
        app.insert_resource(FollowedRemoteSources(allowed));
    }
    Ok(())
}

/// The output server and the serial-port trigger, for a suit of `parts` at `rate_hz`:
/// fixed ones start now, and either failing stops the build; followed ones are left to
/// the [`FollowSettingsPlugin`], which starts what the settings ask for.
fn start_outputs(
    app: &mut App,
    outputs: Outputs,
    model: &BodyModel,
    parts: &[BodyPart],
    rate_hz: f64,
) -> Result<()> {
    match outputs {
        Outputs::None => {}
        Outputs::Fixed(settings) => {
            if let Some(stream) = stream_options(&settings) {
                stream.start_in(app.world_mut(), model, parts, rate_hz)?;
            }
            if let Some(trigger) = trigger_options(&settings) {
                let trigger = trigger
                    .start()
                    .context("cannot arm the serial-port trigger")?;
                app.insert_resource(trigger)
                    .insert_resource(AfterTakeExport(after_trigger_export(&settings)));
            }
        }
        Outputs::FollowSettings(settings) => follow_outputs(app, settings, parts, rate_hz),
    }
    Ok(())
}

/// Builds and runs the headless live app until it stops.
pub fn run_headless(options: LiveOptions) -> Result<()> {
    match headless_app(options)?.run() {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => bail!("stopped with code {code}"),
    }
}
