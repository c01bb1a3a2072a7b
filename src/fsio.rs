//! Writing files without following links: the primitives the run folder, the journal, the
//! reports and the command objective's logs share. A leaf: it depends on nothing else in the
//! crate. Why a run folder is written this way is in [`crate::engine::run_dir`].

use std::fs;
use std::io;
use std::path::Path;

/// Writes `contents` to `path` through a fresh temporary file in the same folder and a
/// rename. The temporary file is created exclusively (a link planted under its name is
/// removed, not followed) and the rename replaces whatever `path` was, a link included, so
/// nothing outside the folder is ever written through a link.
pub fn write_file(path: &Path, contents: &[u8]) -> io::Result<()> {
    use std::io::Write;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    match fs::remove_file(&tmp) {
        Ok(()) => {}
        Err(e) if e.kind() == io::ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    let mut f = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)?;
    let written = f.write_all(contents).and_then(|()| f.flush());
    drop(f);
    if let Err(e) = written {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    fs::rename(&tmp, path)
}

/// Opens `path` for appending (creating it), refusing to follow a symbolic link there.
pub fn open_append(path: &Path) -> io::Result<fs::File> {
    let mut o = fs::OpenOptions::new();
    o.create(true).append(true);
    no_follow(&mut o);
    o.open(path)
}

#[cfg(unix)]
pub(crate) fn no_follow(o: &mut fs::OpenOptions) {
    use std::os::unix::fs::OpenOptionsExt;
    o.custom_flags(libc::O_NOFOLLOW);
}

#[cfg(not(unix))]
pub(crate) fn no_follow(_o: &mut fs::OpenOptions) {}

/// Makes sure `path` is a real folder: creates it if missing; a link or a file in its place
/// is an error.
pub fn ensure_dir(path: &Path) -> io::Result<()> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_dir() => Ok(()),
        Ok(_) => Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!(
                "{} is not a folder (spotlang does not follow links inside a run folder)",
                path.display()
            ),
        )),
        Err(e) if e.kind() == io::ErrorKind::NotFound => match fs::create_dir(path) {
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => ensure_dir(path),
            r => r,
        },
        Err(e) => Err(e),
    }
}

/// Takes an exclusive advisory lock on `file` without waiting: false when another open
/// file holds it.
#[cfg(unix)]
pub fn try_lock(file: &fs::File) -> io::Result<bool> {
    use std::os::fd::AsRawFd;
    // SAFETY: flock(2) takes a descriptor we own (borrowed for the call) and plain flags.
    let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if r == 0 {
        return Ok(true);
    }
    let e = io::Error::last_os_error();
    if e.kind() == io::ErrorKind::WouldBlock {
        Ok(false)
    } else {
        Err(e)
    }
}

/// How long a journal writer or a run folder's claim waits for a lock before it reports
/// another process ([`try_lock_patiently`]).
pub const LOCK_PATIENCE: std::time::Duration = std::time::Duration::from_millis(500);

/// [`try_lock`], waiting up to [`LOCK_PATIENCE`] for a lock that is released within moments.
/// A child process started (by any thread of this process) while the file was open holds a
/// copy of its descriptor, and with it the lock, from `fork` until its `exec` closes the
/// copy: a writer that closes the file and opens it again meanwhile, as the validation does
/// after tuning and an in-process resume does with the run folder's lock, would otherwise
/// take that child for another spotlang process. Another process that really holds the lock
/// holds it for longer than that.
pub fn try_lock_patiently(file: &fs::File) -> io::Result<bool> {
    let start = std::time::Instant::now();
    loop {
        if try_lock(file)? {
            return Ok(true);
        }
        if start.elapsed() >= LOCK_PATIENCE {
            return Ok(false);
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// Elsewhere there is no lock: one writer per folder is then the user's care.
#[cfg(not(unix))]
pub fn try_lock(_file: &fs::File) -> io::Result<bool> {
    Ok(true)
}
