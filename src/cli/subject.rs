//! The performer's subject file (`--subject FILE`, TOML) of `live`, `export` and
//! `simulate`.

use anyhow::Result;
use shapewrap::Subject;
use std::path::Path;

/// The subject in `path`, or the default subject (a 1.75 m adult).
pub fn load_subject(path: Option<&Path>) -> Result<Subject> {
    Ok(match path {
        Some(path) => Subject::load(path)?,
        None => Subject::default(),
    })
}
