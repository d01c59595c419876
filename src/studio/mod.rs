//! The studio window: the capture on a thread of its own ([`link`]), and a Bevy window
//! with the scene ([`scene`]), the console's panels ([`ui`]) and scripted screenshots
//! ([`screenshots`]).

pub mod link;
pub mod scene;
pub mod screenshots;
pub mod suit_folder;
pub mod ui;

use crate::app::{headless_app, LiveOptions};
use crate::outputs::Outputs;
use anyhow::{bail, Context, Result};
use avatar::mannequin::Character;
use avatar::retarget::{BoneMap, Retarget, Rig};
use avatar::AvatarPlugin;
use bevy::asset::UnapprovedPathMode;
use bevy::camera::visibility::VisibilitySystems;
use bevy::prelude::*;
use bevy::render::RenderPlugin;
use bevy::winit::WinitSettings;
use bevy_egui::{EguiGlobalSettings, EguiPlugin, EguiPrimaryContextPass};
use capture::inspect::JointInspector;
use console::dialog::SettingsDialog;
use link::{CaptureLink, CaptureLinkPlugin, CaptureView, StudioLink};
use scene::{CharacterToShow, Characters, View};
use shapewrap::BodyModel;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// The Output Settings dialog's state (the panels edit it; an opened suit folder's
/// capture follows it).
#[derive(Resource)]
pub struct Dialog(pub SettingsDialog);

/// What the studio opens with.
pub struct StudioOptions {
    /// The capture: the simulated suit unless ports are given.
    pub live: LiveOptions,
    /// A glTF character to retarget the performer onto, beside the mannequin.
    pub avatar: Option<PathBuf>,
    /// Its bone map (a TOML file); guessed from its bone names when absent.
    pub bone_map: Option<PathBuf>,
    pub mirror: bool,
    /// The Output Settings file.
    pub settings_path: PathBuf,
    pub screenshots: Option<screenshots::ScreenshotScript>,
    pub window_size: (u32, u32),
}

/// Opens the studio; returns when its window is closed (or the capture stops).
pub fn run_studio(mut options: StudioOptions) -> Result<()> {
    let dialog = SettingsDialog::open(options.settings_path.clone())?;
    // the capture follows the dialog: the link sends it each change
    options.live.outputs = Outputs::FollowSettings(dialog.settings.clone());
    let model = BodyModel::for_subject(options.live.subject.clone(), options.live.interval);
    // the mannequin's file, in a folder of the studio's own (unique, owner-only, removed
    // when dropped) where no other user can plant files or links
    let scratch = shapewrap::sim::device::private_temp_dir("shapestudio-")
        .context("cannot make the studio's scratch folder")?;
    let characters = characters(&options, &model, scratch.path())?;
    let takes_dir = options.live.takes_dir.clone();
    // the Character panel over the user's character: its map saved where it was loaded
    // from, or next to the character
    let editor = characters
        .list
        .get(1)
        .map(|character| scene::CharacterEditor {
            rig: character.retarget.rig().clone(),
            map: character.map.clone(),
            save_to: options
                .bone_map
                .clone()
                .unwrap_or_else(|| character.file.with_extension("bonemap.toml"))
                .display()
                .to_string(),
            message: None,
        });

    let mut capture = Capture::start(options.live.clone())?;
    // checked once the capture's own options were found good, so those errors come first
    // (the window is X11's: XWayland serves it under Wayland)
    if std::env::var_os("DISPLAY").is_none() {
        drop(scratch);
        capture.stop()?;
        bail!("no X display to open the studio on (DISPLAY is not set); `shapestudio live --headless` captures without a window");
    }

    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            // a scripted screenshot must not catch a mesh whose shaders are still compiling
            .set(RenderPlugin {
                synchronous_pipeline_compilation: options.screenshots.is_some(),
                ..default()
            })
            .set(WindowPlugin {
                primary_window: Some(Window {
                    title: "shapestudio".into(),
                    resolution: options.window_size.into(),
                    ..default()
                }),
                ..default()
            })
            // characters are loaded from wherever the user keeps them
            .set(AssetPlugin {
                unapproved_path_mode: UnapprovedPathMode::Allow,
                ..default()
            }),
    )
    // the window keeps drawing when it is not focused: it is watched, not used
    .insert_resource(WinitSettings::continuous())
    .add_plugins((EguiPlugin::default(), MeshPickingPlugin, AvatarPlugin))
    // the panels get a camera of their own (`scene::spawn_scene`), over the whole window
    .insert_resource(EguiGlobalSettings {
        auto_create_primary_context: false,
        ..default()
    })
    // the pick spheres are placed on this frame's pose before they are culled and drawn
    .configure_sets(
        PostUpdate,
        avatar::AvatarSystems::Follow.before(VisibilitySystems::CheckVisibility),
    )
    .init_resource::<JointInspector>()
    .insert_resource(scene::picking_settings())
    .init_gizmo_group::<scene::OverlayGizmos>()
    .init_gizmo_group::<scene::TapeGizmos>()
    .insert_resource(shapewrap::BodyPose::homing(&model))
    .insert_resource(model)
    .insert_resource(capture.link())
    .insert_resource(characters)
    .insert_resource(View {
        mirror: options.mirror,
        tapes: true,
        grid: true,
    })
    .insert_resource(ui::Shown::default())
    .insert_resource(Dialog(dialog))
    .insert_resource(ui::TakesFolder::new(takes_dir))
    .insert_resource(suit_folder::SuitFolder::for_capture(&options.live))
    .add_systems(Startup, (scene::spawn_scene, scene::configure_gizmos))
    .add_systems(First, copy_capture_view)
    .add_systems(
        Update,
        (
            scene::orbit_camera.run_if(not(bevy_egui::input::egui_wants_any_pointer_input)),
            scene::place_camera.after(scene::orbit_camera),
            scene::apply_mirror,
            scene::draw_gizmos,
            ui::watch_takes,
            suit_folder::open_asked_suit_folder,
            stop_with_the_capture.after(suit_folder::open_asked_suit_folder),
        ),
    )
    .add_systems(EguiPrimaryContextPass, ui::panels);
    // shared with the window, which restarts it on an opened suit folder
    let running = suit_folder::RunningCapture(Arc::new(Mutex::new(capture)));
    app.insert_resource(running.clone());
    if let Some(editor) = editor {
        app.insert_resource(editor);
    }
    if let Some(script) = options.screenshots.take() {
        app.insert_resource(script)
            .add_systems(Update, screenshots::take_screenshots)
            .add_systems(
                PostUpdate,
                screenshots::write_places.after(avatar::AvatarSystems::Follow),
            );
    }
    let exit = app.run();
    drop(scratch);
    match running.0.lock() {
        Ok(mut capture) => capture.stop()?,
        Err(_) => bail!("the capture thread panicked"),
    }
    match exit {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => bail!("the studio stopped with code {code}"),
    }
}

/// The capture on its thread, the options it was started with, and the studio's end of
/// its link.
pub struct Capture {
    /// `None` once stopped.
    thread: Option<std::thread::JoinHandle<Result<()>>>,
    view: Arc<Mutex<CaptureView>>,
    commands: crossbeam_channel::Sender<link::StudioCommand>,
    stopped: Arc<AtomicBool>,
    options: LiveOptions,
}

impl Capture {
    /// Builds the headless app on a thread of its own and runs it there; returns once it
    /// is built (or with the error that stopped it).
    pub fn start(live: LiveOptions) -> Result<Capture> {
        let options = live.clone();
        // until the capture's first pose: its model's homing pose
        let model = BodyModel::for_subject(live.subject.clone(), live.interval);
        let view = Arc::new(Mutex::new(CaptureView::new(shapewrap::BodyPose::homing(
            &model,
        ))));
        let (commands, received) = crossbeam_channel::unbounded();
        let (built, built_rx) = crossbeam_channel::bounded(1);
        let link = CaptureLink {
            view: view.clone(),
            commands: received,
        };
        let stopped = Arc::new(AtomicBool::new(false));
        let stopped_here = stopped.clone();
        let thread = std::thread::Builder::new()
            .name("capture".into())
            .spawn(move || -> Result<()> {
                // the window closes when the capture ends, however it ends
                let _stopped = SetOnDrop(stopped_here);
                let mut app = match headless_app(live) {
                    Ok(app) => app,
                    Err(e) => {
                        let message = format!("{e:#}");
                        let _ = built.send(Err(e));
                        bail!(message);
                    }
                };
                app.add_plugins(CaptureLinkPlugin(link));
                let _ = built.send(Ok(()));
                match app.run() {
                    AppExit::Success => Ok(()),
                    AppExit::Error(code) => bail!("the capture stopped with code {code}"),
                }
            })
            .context("cannot start the capture thread")?;
        built_rx
            .recv()
            .context("the capture thread ended before it started")??;
        Ok(Capture {
            thread: Some(thread),
            view,
            commands,
            stopped,
            options,
        })
    }

    /// Asks the capture to stop and waits while it closes its files (and its ports).
    pub fn stop(&mut self) -> Result<()> {
        let _ = self.commands.send(link::StudioCommand::Quit);
        match self.thread.take().map(|thread| thread.join()) {
            None => Ok(()),
            Some(Ok(result)) => result,
            Some(Err(_)) => bail!("the capture thread panicked"),
        }
    }

    /// Stops this capture and starts one on `live` in its place. A capture that does not
    /// start is the error, and this one's options are started again (if they too fail,
    /// the capture is stopped, and the window closes with it).
    pub fn restart(&mut self, live: LiveOptions) -> Result<()> {
        // stopped first: the new capture may open the same ports
        if let Err(e) = self.stop() {
            warn!("the capture stopped for a restart with: {e:#}");
        }
        match Capture::start(live) {
            Ok(new) => {
                *self = new;
                Ok(())
            }
            Err(e) => {
                match Capture::start(self.options.clone()) {
                    Ok(old) => *self = old,
                    Err(again) => warn!("the capture did not start again: {again:#}"),
                }
                Err(e)
            }
        }
    }

    /// The studio's end of the link to this capture.
    pub fn link(&self) -> StudioLink {
        StudioLink {
            view: self.view.clone(),
            commands: self.commands.clone(),
            stopped: self.stopped.clone(),
        }
    }

    /// The options it was started with.
    pub fn options(&self) -> &LiveOptions {
        &self.options
    }

    /// Its options for the next restart.
    pub fn options_mut(&mut self) -> &mut LiveOptions {
        &mut self.options
    }
}

/// The mannequin, made for the performer's own proportions (so that its joints are where
/// the pose puts them), and the user's character beside it.
fn characters(options: &StudioOptions, model: &BodyModel, dir: &Path) -> Result<Characters> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mannequin = dir.join("mannequin.glb");
    let bytes = Character::mannequin().glb(model);
    std::fs::write(&mannequin, &bytes)
        .with_context(|| format!("cannot write {}", mannequin.display()))?;
    let rig = Rig::from_gltf(&bytes)?;
    let map = BoneMap::mannequin();
    let mut list = vec![CharacterToShow {
        file: mannequin,
        retarget: Retarget::new(rig, &map, model),
        map,
        x: 0.0,
    }];
    if let Some(file) = &options.avatar {
        let file = std::path::absolute(file).with_context(|| format!("{}", file.display()))?;
        let bytes =
            std::fs::read(&file).with_context(|| format!("cannot read {}", file.display()))?;
        let rig = Rig::from_gltf(&bytes)
            .with_context(|| format!("{} is not a glTF character we can use", file.display()))?;
        let map = match &options.bone_map {
            Some(path) => BoneMap::load(path)?,
            None => BoneMap::guess(&rig),
        };
        list[0].x = -0.7;
        list.push(CharacterToShow {
            file,
            retarget: Retarget::new(rig, &map, model),
            map,
            x: 0.7,
        });
    }
    Ok(Characters {
        list,
        our_hips_height_m: model.subject().standing_hip_height() / 1000.0,
    })
}

/// Sets its flag when dropped.
struct SetOnDrop(Arc<AtomicBool>);

impl Drop for SetOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// The capture's latest pose and state into the studio's world.
fn copy_capture_view(
    link: Res<StudioLink>,
    mut pose: ResMut<shapewrap::BodyPose>,
    mut shown: ResMut<ui::Shown>,
    mut inspector: ResMut<JointInspector>,
) {
    let Ok(mut view) = link.view.lock() else {
        return;
    };
    if view.pose.sequence != pose.sequence {
        pose.clone_from(&view.pose);
    }
    // the inspected joint's samples at the suit's rate, however slowly the window draws
    for (joint, sample) in view.inspected.drain(..) {
        if inspector.joint() == Some(joint) {
            inspector.push(sample);
        }
    }
    shown.0.clone_from(&view.status);
}

/// The window closes when the capture stops (Ctrl-C, or an error it printed).
fn stop_with_the_capture(link: Res<StudioLink>, mut exit: MessageWriter<AppExit>) {
    if link.stopped.load(Ordering::Relaxed) {
        exit.write(AppExit::Success);
    }
}
