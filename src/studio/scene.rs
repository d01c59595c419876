//! The 3-D scene: lights, the floor and its grid, the orbit camera, the characters (our
//! mannequin, and beside it a user's glTF character retargeted), the reconstructed tapes
//! drawn over the mannequin, and a pick proxy on each joint.

use super::link::{StudioCommand, StudioLink};
use avatar::mannequin::tape_lines;
use avatar::mirror::mirror_point;
use avatar::retarget::{BoneMap, Retarget, Rig};
use avatar::space::gltf_point;
use avatar::{Avatar, OnJoint};
use bevy::camera::visibility::RenderLayers;
use bevy::camera::CameraOutputMode;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;
use bevy::render::render_resource::BlendState;
use bevy_egui::PrimaryEguiContext;
use capture::inspect::JointInspector;
use shapewrap::{BodyPart, BodyPose, Joint};
use std::path::PathBuf;

/// A character to show: its glTF file (loaded by Bevy's glTF loader) and how it follows.
pub struct CharacterToShow {
    pub file: PathBuf,
    pub retarget: Retarget,
    pub map: BoneMap,
    /// Where it stands (m, along the floor's X).
    pub x: f32,
}

/// The characters, until the scene spawns them.
#[derive(Resource)]
pub struct Characters {
    pub list: Vec<CharacterToShow>,
    pub our_hips_height_m: f32,
}

/// What the viewer chose to see.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct View {
    pub mirror: bool,
    /// The reconstructed tapes drawn over the mannequin.
    pub tapes: bool,
    pub grid: bool,
}

/// The first character: the mannequin the tapes and pick proxies belong to.
#[derive(Component)]
pub struct Mannequin;

/// The user's character (`--avatar`), whose bone map can be edited.
#[derive(Component)]
pub struct UserCharacter;

/// The user's character's rig and bone map, as the Character panel edits them.
#[derive(Resource)]
pub struct CharacterEditor {
    pub rig: Rig,
    pub map: BoneMap,
    /// Where Save map writes.
    pub save_to: String,
    pub message: Option<String>,
}

/// A joint's pick proxy: skinned meshes pick in their bind pose, so a click is caught by
/// a small sphere that follows the joint.
#[derive(Component)]
pub struct JointProxy(pub Joint);

/// The orbit camera: it turns round `focus`.
#[derive(Component)]
pub struct OrbitCamera {
    pub focus: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
}

impl OrbitCamera {
    /// Where it is, `fit` times farther than `distance` (see [`fit_to_width`]).
    fn transform(&self, fit: f32) -> Transform {
        let rotation = Quat::from_euler(EulerRot::YXZ, self.yaw, self.pitch, 0.0);
        Transform::from_translation(self.focus + rotation * Vec3::Z * self.distance * fit)
            .looking_at(self.focus, Vec3::Y)
    }
}

/// How wide (m) the characters stand with their tapes, at the camera's focus: the
/// mannequin alone, or with the user's character beside it.
const SCENE_WIDTH_M: [f32; 2] = [1.9, 3.1];

/// How much farther the camera must stand than `distance` for `width` metres to fit
/// across a view of this `aspect` (width / height) with this vertical field of view:
/// 1 when the view is wide enough (the characters' height is what fits then), more in
/// a narrow view, so that nothing is cut off at its sides.
pub fn fit_to_width(distance: f32, fov_y: f32, aspect: f32, width: f32) -> f32 {
    let across = 2.0 * distance * (fov_y / 2.0).tan() * aspect.max(0.01);
    (width / across).max(1.0)
}

pub fn spawn_scene(
    mut commands: Commands,
    mut characters: ResMut<Characters>,
    view: Res<View>,
    assets: Res<AssetServer>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let orbit = OrbitCamera {
        focus: Vec3::new(0.0, 0.9, 0.0),
        yaw: 0.0,
        pitch: -0.12,
        distance: 3.7,
    };
    commands.spawn((
        Camera3d::default(),
        orbit.transform(1.0),
        orbit,
        MeshPickingCamera,
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 9_000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(3.0, 6.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 400.0,
        ..default()
    });
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(12.0, 12.0))),
        MeshMaterial3d(materials.add(Color::srgb(0.16, 0.17, 0.2))),
    ));
    // the panels' own camera, over the whole window after the 3-D one (which draws in
    // the area the panels leave free): nothing but them on it
    commands.spawn((
        PrimaryEguiContext,
        Camera2d,
        RenderLayers::none(),
        Camera {
            order: 1,
            output_mode: CameraOutputMode::Write {
                blend_state: Some(BlendState::ALPHA_BLENDING),
                clear_color: ClearColorConfig::None,
            },
            clear_color: ClearColorConfig::Custom(Color::NONE),
            ..default()
        },
    ));
    let height = characters.our_hips_height_m;
    let mut mannequin = None;
    for (k, character) in characters.list.drain(..).enumerate() {
        let mut avatar = Avatar::new(character.retarget, height);
        avatar.mirror = view.mirror;
        let mut entity = commands.spawn((
            Transform::from_xyz(character.x, 0.0, 0.0),
            Visibility::default(),
            avatar,
            WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset(character.file))),
        ));
        if k == 0 {
            entity.insert(Mannequin);
            mannequin = Some(entity.id());
        } else {
            entity.insert(UserCharacter);
        }
    }
    let proxy_mesh = meshes.add(Sphere::new(0.035));
    let proxy_material = materials.add(StandardMaterial {
        base_color: Color::srgba(1.0, 0.85, 0.2, 0.35),
        alpha_mode: AlphaMode::Blend,
        unlit: true,
        ..default()
    });
    let Some(mannequin) = mannequin else {
        return;
    };
    for joint in Joint::ALL {
        commands
            .spawn((
                JointProxy(*joint),
                // on the mannequin's joint as drawn in the same frame (mirrored too)
                OnJoint {
                    avatar: mannequin,
                    joint: *joint,
                },
                // only the proxies are picked (see `picking_settings`)
                Pickable::default(),
                Mesh3d(proxy_mesh.clone()),
                MeshMaterial3d(proxy_material.clone()),
                Transform::from_xyz(0.0, -10.0, 0.0),
            ))
            .observe(
                |click: On<Pointer<Click>>,
                 proxies: Query<&JointProxy>,
                 mut inspector: ResMut<JointInspector>,
                 link: Res<StudioLink>| {
                    if let Ok(proxy) = proxies.get(click.entity) {
                        println!("inspecting {}", proxy.0.name());
                        inspector.select(Some(proxy.0));
                        link.send(StudioCommand::Inspect(Some(proxy.0)));
                    }
                },
            );
    }
}

/// Only entities marked `Pickable` (the joint proxies) are picked: the characters' skins
/// would catch every click in their bind pose, over the joints inside them.
pub fn picking_settings() -> MeshPickingSettings {
    MeshPickingSettings {
        require_markers: true,
        ..default()
    }
}

/// Drawn over everything: the selected joint, inside the body.
#[derive(Default, Reflect, GizmoConfigGroup)]
pub struct OverlayGizmos;

/// The tapes: they lie on the body's surface or beside it, so they are drawn a little in
/// front of what is at their depth (the body they lie on) but hidden behind what is well
/// in front of them (the other character).
#[derive(Default, Reflect, GizmoConfigGroup)]
pub struct TapeGizmos;

pub fn configure_gizmos(mut store: ResMut<GizmoConfigStore>) {
    let (config, _) = store.config_mut::<OverlayGizmos>();
    config.depth_bias = -1.0;
    config.line.width = 3.0;
    let (config, _) = store.config_mut::<TapeGizmos>();
    // a tape 4 m away shows through up to about 30 cm of body in front of it
    config.depth_bias = -0.02;
    config.line.width = 3.0;
}

/// The floor grid and, on request, each tape's solved shape over the mannequin: the
/// fibre from the joint it is clamped to, with its own region lengths and mounting, so
/// it runs beside the bones it measures rather than along their axes.
pub fn draw_gizmos(
    mut gizmos: Gizmos,
    mut overlay: Gizmos<OverlayGizmos>,
    mut tapes: Gizmos<TapeGizmos>,
    view: Res<View>,
    pose: Res<BodyPose>,
    mannequin: Query<&Transform, With<Mannequin>>,
    inspector: Res<JointInspector>,
) {
    if view.grid {
        gizmos.grid(
            Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
            UVec2::splat(12),
            Vec2::splat(0.5),
            LinearRgba::gray(0.4),
        );
    }
    let Ok(root) = mannequin.single() else {
        return;
    };
    if let Some(joint) = inspector.joint() {
        // where this frame's pose puts it (mirrored, on the other side), as the
        // mannequin is drawn
        let p = pose.position(joint);
        let p = if view.mirror { mirror_point(p) } else { p };
        overlay.sphere(
            root.translation + gltf_point(p),
            0.06,
            Color::srgb(1.0, 0.85, 0.2),
        );
    }
    if !view.tapes {
        return;
    }
    for (part, line) in tape_lines(&pose, view.mirror) {
        let points = line.into_iter().map(|p| root.translation + p);
        tapes.linestrip(points, tape_colour(part));
    }
}

fn tape_colour(part: BodyPart) -> Color {
    let hue = part.index() as f32 / BodyPart::ALL.len() as f32 * 360.0;
    Color::hsl(hue, 0.9, 0.6)
}

/// Mirror mode as the viewer sets it.
pub fn apply_mirror(view: Res<View>, mut avatars: Query<&mut Avatar>) {
    if view.is_changed() {
        for mut avatar in &mut avatars {
            avatar.mirror = view.mirror;
        }
    }
}

/// Left drag turns the camera round the characters, the wheel moves it nearer.
pub fn orbit_camera(
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    mut cameras: Query<&mut OrbitCamera>,
) {
    for mut orbit in &mut cameras {
        if buttons.pressed(MouseButton::Left) || buttons.pressed(MouseButton::Right) {
            orbit.yaw -= motion.delta.x * 0.005;
            orbit.pitch = (orbit.pitch - motion.delta.y * 0.005).clamp(-1.4, 1.4);
        }
        if scroll.delta.y != 0.0 {
            orbit.distance = (orbit.distance * (1.0 - scroll.delta.y * 0.1)).clamp(0.8, 20.0);
        }
    }
}

/// The camera where the orbit puts it, moved back as far as the 3-D view's width needs
/// for the characters to fit across it (the panels beside it leave it narrow in a small
/// window, or when the user widens them), every frame: the view follows the panels.
pub fn place_camera(
    mut cameras: Query<(&OrbitCamera, &Camera, &Projection, &mut Transform)>,
    users: Query<(), With<UserCharacter>>,
) {
    let width = SCENE_WIDTH_M[usize::from(!users.is_empty())];
    for (orbit, camera, projection, mut transform) in &mut cameras {
        let fit = match (projection, camera.logical_viewport_size()) {
            (Projection::Perspective(p), Some(size)) if size.y > 0.0 => {
                fit_to_width(orbit.distance, p.fov, size.x / size.y, width)
            }
            _ => 1.0,
        };
        let placed = orbit.transform(fit);
        if *transform != placed {
            *transform = placed;
        }
    }
}
