//! The headless live app: [`LiveOptions`] made into the resources the
//! [`CapturePlugins`] work on (the suit's readers, the body model, the joint-data files,
//! the remote trigger, the outputs), with `MinimalPlugins`, run on the capture's thread
//! ([`crate::runner`]).

use crate::export_queue::ExportQueue;
use crate::follow_settings::{FollowSettingsPlugin, FollowedRemoteSources, StreamedSuit};
use crate::group::CapturePlugins;
use crate::joint_files::JointFiles;
use crate::offline::export_quietly;
use crate::outputs::{after_trigger_export, stream_options, trigger_options, Outputs};
use crate::runner::{run_on_frames, run_schedules_on_this_thread};
use crate::session::{SessionOptions, SimulatedSuit, TakeToRecord};
use crate::signals::RunUntil;
use crate::status::StatusClock;
use crate::triggered_export::AfterTakeExport;
use anyhow::{bail, Context, Result};
use bevy::app::{AppExit, ScheduleRunnerPlugin};
use bevy::prelude::*;
use export::JointRecording;
use shapewrap::reader::{PortConfig, ReaderConfig, SuitReader};
use shapewrap::sim::{Motion, SimConfig, SimSuit};
use shapewrap::{BodyModel, BodyPart, CalibrationDir, Subject, SuitInput};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use takes::remote::{AllowedSources, RemoteTrigger};
use takes::{RemoteTakes, Takes};

/// Where the tapes' data comes from.
#[derive(Clone, Debug)]
pub enum Source {
    /// The built-in simulated suit on pseudo-terminals, calibrated automatically
    /// (flat offsets, then homing), then playing `motion`.
    Simulated { motion: Motion },
    /// Real tapes; homing is captured `home_after` the start.
    Ports {
        ports: Vec<PortConfig>,
        home_after: Duration,
    },
}

#[derive(Clone, Debug)]
pub struct LiveOptions {
    pub source: Source,
    pub subject: Subject,
    pub calibration_dir: Option<PathBuf>,
    pub poll_hz: f64,
    pub interval: u32,
    pub run_for: Option<Duration>,
    /// Joint data recorded from homing on.
    pub record: JointFiles,
    /// A raw take recorded from homing on, into this new folder.
    pub take: Option<PathBuf>,
    /// Takes started and stopped by an optical system's UDP packets received here,
    /// recorded into `takes_dir/<Name>`.
    pub remote_trigger: Option<std::net::SocketAddr>,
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

/// Builds the headless live app.
pub fn headless_app(options: LiveOptions) -> Result<App> {
    if let Some(take) = options.take.as_ref().filter(|take| take.exists()) {
        bail!(
            "{}: the take already exists; takes are never overwritten",
            take.display()
        );
    }
    let started = Instant::now();
    let mut app = App::new();
    app.add_plugins(MinimalPlugins.set(ScheduleRunnerPlugin::run_loop(Duration::from_millis(5))));
    let reader_config = ReaderConfig {
        poll_hz: options.poll_hz,
        ..ReaderConfig::default()
    };
    let (ports, calibration_dir, home_after, motion) = match options.source {
        Source::Simulated { motion } => {
            let sim = SimSuit::start(SimConfig {
                subject: options.subject.clone(),
                motion: Motion::Flat,
                ..SimConfig::default()
            })?;
            let dir = options
                .calibration_dir
                .clone()
                .unwrap_or_else(|| sim.port_path(BodyPart::Back).with_file_name("calibration"));
            sim.write_calibrations(&dir)
                .context("writing the simulated tapes' calibration files")?;
            println!(
                "simulated suit: {} tapes, calibration in {}",
                sim.parts().len(),
                dir.display()
            );
            let ports = sim.port_configs();
            app.insert_resource(SimulatedSuit(sim));
            (ports, Some(dir), Duration::ZERO, motion)
        }
        Source::Ports { ports, home_after } => (
            ports,
            options.calibration_dir.clone(),
            home_after,
            Motion::Idle,
        ),
    };
    if calibration_dir.is_none() {
        bail!("real tapes need --calibration-dir: the folder of their tape-<serial>.toml files");
    }
    let model = BodyModel::new(options.subject, options.interval);
    let parts: Vec<BodyPart> = ports.iter().map(|p: &PortConfig| p.part).collect();
    let mut recording = JointRecording::new(options.poll_hz);
    for (writer, path) in options.record.open(&model, &parts, options.poll_hz)? {
        recording.add(writer, path);
    }
    let settings = match &options.outputs {
        Outputs::None => None,
        Outputs::Fixed(settings) | Outputs::FollowSettings(settings) => Some(settings),
    };
    let following = matches!(options.outputs, Outputs::FollowSettings(_));
    if let Some(address) = options.remote_trigger {
        let allowed = options
            .remote_trigger_from
            .or_else(|| settings?.remote_trigger_from);
        let trigger = RemoteTrigger::start(address, allowed)
            .with_context(|| format!("cannot listen for capture packets on {address}"))?;
        println!(
            "listening for CaptureStart/CaptureStop on {} from {}; takes go to {}",
            trigger.address(),
            trigger.allowed(),
            options.takes_dir.display()
        );
        app.insert_resource(RemoteTakes::new(trigger, options.takes_dir.clone()));
        if options.remote_trigger_from.is_none() && following {
            // the command line's choice stands; otherwise the dialog's field is followed
            app.insert_resource(FollowedRemoteSources(allowed));
        }
    }
    match options.outputs {
        Outputs::None => {}
        Outputs::Fixed(settings) => {
            if let Some(stream) = stream_options(&settings) {
                stream.start_in(app.world_mut(), &model, &parts, options.poll_hz)?;
            }
            if let Some(trigger) = trigger_options(&settings) {
                let trigger = trigger
                    .start()
                    .context("cannot arm the serial-port trigger")?;
                app.insert_resource(trigger)
                    .insert_resource(AfterTakeExport(after_trigger_export(&settings)));
            }
        }
        Outputs::FollowSettings(settings) => {
            app.insert_resource(settings).insert_resource(StreamedSuit {
                parts: parts.clone(),
                rate_hz: options.poll_hz,
            });
        }
    }
    let reader = SuitReader::start(ports, reader_config);
    app.set_runner(run_on_frames);
    app.insert_resource(model)
        .insert_resource(recording)
        .insert_resource(Takes::new(options.poll_hz))
        .insert_resource(SuitInput(reader))
        .insert_resource(CalibrationDir(calibration_dir))
        .insert_resource(SessionOptions {
            homing_at: started + home_after,
            motion,
        })
        .insert_resource(TakeToRecord(options.take))
        .insert_resource(StatusClock { started })
        .insert_resource(RunUntil(
            options.run_for.and_then(|limit| started.checked_add(limit)),
        ))
        .insert_resource(ExportQueue::new(export_quietly));
    let plugins = CapturePlugins.build();
    app.add_plugins(if following {
        plugins
    } else {
        plugins.disable::<FollowSettingsPlugin>()
    });
    run_schedules_on_this_thread(&mut app);
    Ok(app)
}

/// Builds and runs the headless live app until it stops.
pub fn run_headless(options: LiveOptions) -> Result<()> {
    match headless_app(options)?.run() {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => bail!("stopped with code {code}"),
    }
}
