//! Writing output files without ever losing one.
//!
//! Every file shadec writes (images, frames, WGSL, normal maps, reports)
//! and every file shade-build generates goes to a temporary file in the destination's folder first and is renamed over the
//! destination only once it is complete, so a failed write (a full disk, a
//! file-size limit, an interrupted run) leaves the previous file as it was.
//! A destination that is one of the command's inputs (also through a
//! symbolic or hard link) is refused before anything is written.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Whether `a` and `b` name the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
        false
    }
    #[cfg(not(unix))]
    {
        match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

/// Refuses `output` when it is one of `inputs`.
pub fn check_not_input(output: &Path, inputs: &[PathBuf]) -> Result<(), String> {
    match inputs.iter().find(|i| same_file(output, i)) {
        Some(i) => Err(format!(
            "refusing to write `{}`: it is the input `{}`; choose another output path",
            output.display(),
            i.display()
        )),
        None => Ok(()),
    }
}

/// The most names [`create_temporary`] tries.
const TEMPORARY_TRIES: u32 = 64;

/// Creates a new hidden temporary file `.NAME.PID.N.tmp` in `dir` (never
/// an existing one, nor through a link): the first `N` whose name is free,
/// so that one left behind by a killed process with the same id (a rerun
/// in a container) does not stand in the way.
fn create_temporary(dir: &Path, name: &str) -> std::io::Result<(PathBuf, std::fs::File)> {
    let pid = std::process::id();
    let mut last = None;
    for n in 0..TEMPORARY_TRIES {
        let tmp = dir.join(format!(".{name}.{pid}.{n}.tmp"));
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free temporary file name")))
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8], inputs: &[PathBuf]) -> Result<(), String> {
    check_not_input(path, inputs)?;
    let cannot = |e: std::io::Error| format!("cannot write `{}`: {e}", path.display());
    let name = path.file_name().ok_or_else(|| format!("cannot write `{}`: not a file name", path.display()))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if path.is_dir() {
        return Err(format!("cannot write `{}`: it is a directory", path.display()));
    }
    let (tmp, mut f) = create_temporary(&dir, &name.to_string_lossy()).map_err(cannot)?;
    let written = (|| {
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(cannot(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("shade-write-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let d = temp_dir("replace");
        let p = d.join("out.wgsl");
        std::fs::write(&p, "old").unwrap();
        write_atomically(&p, b"new", &[]).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_temporary_left_by_a_process_with_the_same_id_is_not_in_the_way() {
        let d = temp_dir("leftover");
        let p = d.join("frame_0001.png");
        let left = d.join(format!(".frame_0001.png.{}.0.tmp", std::process::id()));
        std::fs::write(&left, "half a frame").unwrap();
        write_atomically(&p, b"whole", &[]).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "whole");
        assert_eq!(std::fs::read_to_string(&left).unwrap(), "half a frame");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 2);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn refuses_an_input_also_through_a_link() {
        let d = temp_dir("input");
        let src = d.join("x.shade");
        std::fs::write(&src, "surface s() { return emission(color(1.0)); }").unwrap();
        assert!(write_atomically(&src, b"oops", std::slice::from_ref(&src)).is_err());
        #[cfg(unix)]
        {
            let link = d.join("link.wgsl");
            std::os::unix::fs::symlink(&src, &link).unwrap();
            let e = write_atomically(&link, b"oops", std::slice::from_ref(&src)).unwrap_err();
            assert!(e.contains("it is the input"), "{e}");
        }
        assert!(std::fs::read_to_string(&src).unwrap().starts_with("surface"));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file() {
        let d = temp_dir("fail");
        let p = d.join("missing-dir").join("out.png");
        assert!(write_atomically(&p, b"x", &[]).is_err());
        let q = d.join("keep.png");
        std::fs::write(&q, "good").unwrap();
        // A directory in the way of the temporary file's rename target.
        let dir_target = d.join("adir");
        std::fs::create_dir(&dir_target).unwrap();
        assert!(write_atomically(&dir_target, b"x", &[]).is_err());
        assert_eq!(std::fs::read_to_string(&q).unwrap(), "good");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 2);
        let _ = std::fs::remove_dir_all(&d);
    }
}
