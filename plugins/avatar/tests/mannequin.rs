//! The default mannequin, read by the `gltf` crate: the ShapeWrap skeleton by name and
//! hierarchy, a bind pose that matches it, and a skin every vertex of which is whole.

use glam::{Mat4, Quat, Vec3};
use shapewrap::{BodyModel, Joint, Subject};

fn asset() -> Vec<u8> {
    std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/mannequin.glb"
    ))
    .expect("assets/mannequin.glb (cargo run -p shapestudio-avatar --bin make-mannequin)")
}

#[test]
fn the_committed_mannequin_is_what_the_program_makes() {
    let made =
        avatar::mannequin::Character::mannequin().glb(&BodyModel::new(Subject::default(), 5));
    assert!(
        made == asset(),
        "run `cargo run -p shapestudio-avatar --bin make-mannequin`"
    );
}

#[test]
fn gltf_reads_the_shapewrap_skeleton_and_a_whole_skin() {
    let gltf = gltf::Gltf::from_slice(&asset()).expect("a valid glTF");
    let buffers = [gltf.blob.clone().expect("the binary chunk")];
    let document = gltf.document;
    let nodes: Vec<gltf::Node> = document.nodes().collect();
    let skin = document.skins().next().expect("a skin");
    let joints: Vec<gltf::Node> = skin.joints().collect();
    assert_eq!(joints.len(), Joint::ALL.len());

    // every joint by name, with its parent
    let parent_of = |index: usize| {
        nodes
            .iter()
            .find(|n| n.children().any(|c| c.index() == index))
    };
    for (node, joint) in joints.iter().zip(Joint::ALL) {
        assert_eq!(node.name(), Some(joint.name()));
        let parent = parent_of(node.index()).and_then(|p| p.name());
        assert_eq!(parent, joint.parent().map(|p| p.name()), "{joint}");
    }

    // the world transforms of the bind pose undo the inverse bind matrices
    let world = |node: &gltf::Node| -> Mat4 {
        let mut m = Mat4::IDENTITY;
        let mut at = Some(node.clone());
        while let Some(n) = at {
            let (t, r, s) = n.transform().decomposed();
            m = Mat4::from_scale_rotation_translation(
                Vec3::from(s),
                Quat::from_array(r),
                Vec3::from(t),
            ) * m;
            at = parent_of(n.index()).cloned();
        }
        m
    };
    let reader = skin.reader(|b| Some(&buffers[b.index()][..]));
    let inverse: Vec<[[f32; 4]; 4]> = reader.read_inverse_bind_matrices().unwrap().collect();
    for (node, inverse) in joints.iter().zip(&inverse) {
        let product = world(node) * Mat4::from_cols_array_2d(inverse);
        assert!(
            product.abs_diff_eq(Mat4::IDENTITY, 1e-5),
            "{:?}",
            node.name()
        );
    }

    // the T-pose in glTF's frame: the left wrist out to +X, at shoulder height
    let by_name =
        |name: &str| world(joints.iter().find(|n| n.name() == Some(name)).unwrap()).w_axis;
    let (wrist, shoulder, ankle) = (
        by_name("LeftWrist"),
        by_name("LeftShoulder"),
        by_name("LeftAnkle"),
    );
    assert!(
        wrist.x > 0.6 && (wrist.y - shoulder.y).abs() < 0.01,
        "{wrist} {shoulder}"
    );
    assert!(ankle.y < 0.15 && ankle.x > 0.0, "{ankle}");
    assert!(by_name("Head").z.abs() < 0.1);

    // the mesh: skinned whole, indices in range, a person's height
    let mesh = document.meshes().next().unwrap();
    let primitive = mesh.primitives().next().unwrap();
    let reader = primitive.reader(|b| Some(&buffers[b.index()][..]));
    let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    let weights: Vec<[f32; 4]> = reader.read_weights(0).unwrap().into_f32().collect();
    let skin_joints: Vec<[u16; 4]> = reader.read_joints(0).unwrap().into_u16().collect();
    let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
    assert_eq!(weights.len(), positions.len());
    assert_eq!(skin_joints.len(), positions.len());
    for (w, j) in weights.iter().zip(&skin_joints) {
        assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!(j.iter().all(|j| (*j as usize) < Joint::ALL.len()));
    }
    assert!(
        indices.len().is_multiple_of(3) && indices.iter().all(|i| (*i as usize) < positions.len())
    );
    let (low, high) = positions.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p[1]), hi.max(p[1]))
    });
    assert!(
        low > -0.1 && low < 0.1 && high > 1.6 && high < 1.95,
        "{low}..{high}"
    );
}
