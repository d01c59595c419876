//! Writes the default mannequin, `assets/mannequin.glb`, from the ShapeWrap skeleton of
//! the default subject; or, with `--mixamo` or `--vrm`, the retargeting tests'
//! Mixamo-named or VRM-named character (to try `shapestudio live --avatar` with).
//! `cargo run -p shapestudio-avatar --bin make-mannequin [--mixamo | --vrm] [PATH]`

use avatar::mannequin::Character;
use shapewrap::{BodyModel, Subject};

fn main() -> std::io::Result<()> {
    let mut character = Character::mannequin();
    let mut path = None;
    for arg in std::env::args().skip(1) {
        match arg.as_str() {
            "--mixamo" => character = Character::mixamo_test(),
            "--vrm" => character = Character::vrm_test(),
            flag if flag.starts_with("--") => {
                eprintln!("unknown option {flag}: use --mixamo, --vrm or none");
                std::process::exit(2);
            }
            _ => path = Some(arg),
        }
    }
    let path = path.unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/mannequin.glb").into()
    });
    let model = BodyModel::new(Subject::default(), 5);
    let glb = character.glb(&model);
    std::fs::write(&path, &glb)?;
    println!("{path}: {} bytes", glb.len());
    Ok(())
}
