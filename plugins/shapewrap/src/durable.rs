//! Writing files so that a crash or a power cut leaves the old file or the new one,
//! whole, and never loses a file that was reported written: the data is forced to disk
//! before it is renamed into place, and the folder after, since a new or renamed name
//! lives in the folder, not the file. One helper for every file the studio replaces
//! (calibrations, settings) or creates once (a take's metadata).

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::Path;

/// Replaces (or creates) `path` with `bytes`: written to a new temporary file in the
/// same folder (a unique name, created exclusively), forced to disk, renamed over
/// `path`, then the folder forced to disk. A reader sees the old contents or the new,
/// never part of them; on any error the temporary file is removed and `path` is as it
/// was.
pub fn replace_file(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = folder_of(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // as `std::fs::write` would create it (0666 less the umask), not owner-only
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let mut tmp = builder.tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    // on error the temporary file is handed back in the error and removed with it
    tmp.persist(path).map_err(|e| e.error)?;
    sync_dir(dir)
}

/// Creates `path` with `bytes`; it must not exist (an error of kind
/// [`io::ErrorKind::AlreadyExists`] if it does, and the file there is left alone). The
/// file and its folder are forced to disk before this returns.
pub fn create_file(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = OpenOptions::new().write(true).create_new(true).open(path)?;
    file.write_all(bytes)?;
    file.sync_all()?;
    sync_dir(folder_of(path))
}

/// Forces a folder's entries (files created, renamed or removed in it) onto the disk.
pub fn sync_dir(dir: &Path) -> io::Result<()> {
    #[cfg(unix)]
    File::open(dir)?.sync_all()?;
    // elsewhere a folder cannot be opened as a file; its entries go with the files
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_replaced_file_is_only_ever_seen_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("settings.toml");
        // two contents of 4 MB, each of one repeated byte: any mix of them shows
        let contents = [vec![b'a'; 4 << 20], vec![b'b'; 4 << 20]];
        replace_file(&path, &contents[0]).unwrap();
        let done = Arc::new(AtomicBool::new(false));
        let reader = {
            let (path, done) = (path.clone(), done.clone());
            std::thread::spawn(move || {
                let mut reads = 0u32;
                while !done.load(Ordering::Relaxed) || reads == 0 {
                    let bytes = std::fs::read(&path).unwrap();
                    assert_eq!(bytes.len(), 4 << 20, "a part-written file was seen");
                    assert!(
                        bytes.iter().all(|b| *b == bytes[0]),
                        "a mix of old and new was seen"
                    );
                    reads += 1;
                }
                reads
            })
        };
        for k in 0..20 {
            replace_file(&path, &contents[k % 2]).unwrap();
        }
        done.store(true, Ordering::Relaxed);
        assert!(reader.join().unwrap() > 0);
        assert_eq!(std::fs::read(&path).unwrap(), contents[1]);
        assert_eq!(
            names(dir.path()),
            ["settings.toml"],
            "no temporary file left"
        );
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&path).unwrap().permissions().mode();
            assert_eq!(mode & 0o600, 0o600);
        }
    }

    #[test]
    fn a_failed_replace_leaves_the_old_file_and_no_temporary_one() {
        let dir = tempfile::tempdir().unwrap();
        // the target is a folder with something in it: the rename fails
        let path = dir.path().join("tape-5101.toml");
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("keep"), b"kept").unwrap();
        assert!(replace_file(&path, b"serial = 5101\n").is_err());
        assert_eq!(
            names(dir.path()),
            ["tape-5101.toml"],
            "the temporary file is gone"
        );
        assert_eq!(std::fs::read(path.join("keep")).unwrap(), b"kept");
        // no folder to write into: an error, nothing made
        let missing = dir.path().join("missing").join("a.toml");
        assert!(replace_file(&missing, b"x").is_err());
        assert!(!dir.path().join("missing").exists());
    }

    #[test]
    fn create_file_never_replaces_an_existing_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("take.toml");
        create_file(&path, b"name = \"first\"\n").unwrap();
        let error = create_file(&path, b"name = \"second\"\n").unwrap_err();
        assert_eq!(error.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&path).unwrap(), b"name = \"first\"\n");
        // a relative name in the current folder works too (its folder is ".")
        assert_eq!(folder_of(Path::new("take.toml")), Path::new("."));
    }
}
