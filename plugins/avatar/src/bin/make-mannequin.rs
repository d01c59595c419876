//! Writes the default mannequin, `assets/mannequin.glb`, from the ShapeWrap skeleton of
//! the default subject. `cargo run -p shapestudio-avatar --bin make-mannequin [PATH]`

use shapewrap::{BodyModel, Subject};

fn main() -> std::io::Result<()> {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/mannequin.glb").into()
    });
    let model = BodyModel::new(Subject::default(), 5);
    let glb = avatar::mannequin::Character::mannequin().glb(&model);
    std::fs::write(&path, &glb)?;
    println!("{path}: {} bytes", glb.len());
    Ok(())
}
