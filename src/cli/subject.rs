//! The performer's subject file (`--subject FILE`) of `live`, `export` and `simulate`:
//! ours (TOML) or a ShapeRecorder subject file (the vendor's `[linklengths]`, read as
//! `docs/VENDOR.md` §7.7 says and mapped onto the subject's lengths).

use anyhow::{Context, Result};
use shapewrap::vendor::subject_file::{VendorSubject, LINK_LENGTHS};
use shapewrap::Subject;
use std::path::Path;

/// The subject in `path`, or the default subject (a 1.75 m adult).
pub fn load_subject(path: Option<&Path>) -> Result<Subject> {
    let Some(path) = path else {
        return Ok(Subject::default());
    };
    let bytes = std::fs::read(path)
        .with_context(|| format!("cannot read subject file {}", path.display()))?;
    // the vendor's categories are found by substring, as its own reader finds them
    let vendor = bytes
        .windows(LINK_LENGTHS.len())
        .any(|w| w == LINK_LENGTHS.as_bytes());
    Ok(if vendor {
        VendorSubject::read(path)?.to_subject()
    } else {
        Subject::load(path)?
    })
}
