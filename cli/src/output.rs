//! Output files (`-o`): written to a temporary sibling and renamed into place when complete
//! ([`meshcolors::file::AtomicFile`]: a random name created exclusively, so a planted link is
//! never followed; synced before the rename; an existing file's permissions kept), so that a
//! failed or interrupted command never leaves a truncated file under the requested name (nor
//! destroys an existing one), and an unwritable destination is found before the long work.
//!
//! Refused before any work (exit 4): a destination that is not a regular file or a new path (a
//! directory, a symbolic link, a FIFO, a device such as `/dev/null`), and the command's own
//! input (the same file by device and inode, whatever the spelling or a hard link).
//!
//! Temporary files are removed on every error path (dropping an [`Output`] removes its file)
//! and on SIGINT, SIGTERM and SIGHUP: a thread waits for those signals, removes the temporary
//! files still registered in [`LIVE`], then dies of the signal it got (as if it had none
//! handled; a shell reports `128 + signal`). A signal ignored when the command started (`nohup`)
//! stays ignored. SIGXFSZ (`ulimit -f`) is ignored, so that a write past the limit fails with
//! `EFBIG` and goes the error path (exit 4, the temporary file removed).

use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

use meshcolors::file::AtomicFile;

use crate::fail::Failure;

/// The temporary files of the outputs not yet committed or dropped, for the signal thread.
/// Held while a temporary file is created and registered, and while one is renamed and
/// unregistered, so that the signal thread never misses one nor removes a committed one.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// [`LIVE`], whatever a panic left it in (a list of paths is always usable).
fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

/// An output being written. Dropped without [`Output::commit`], it removes its temporary file.
#[derive(Debug)]
pub(crate) struct Output {
    path: PathBuf,
    tmp: PathBuf,
    writer: Option<BufWriter<AtomicFile>>,
}

impl Output {
    /// Creates the temporary file for `path`, next to it (so the final rename stays on one file
    /// system). Fails (exit 4) when `path` is one of `inputs`, is not a regular file or a new
    /// path, or when its folder does not exist or cannot be written.
    pub(crate) fn create(path: &Path, inputs: &[&Path]) -> Result<Output, Failure> {
        signals::install();
        refuse_inputs(path, inputs)?;
        let mut live = live();
        let file = AtomicFile::create(path).map_err(|e| Failure::output(path, e))?;
        let tmp = file.temp_path().to_path_buf();
        live.push(tmp.clone());
        drop(live);
        Ok(Output {
            path: path.to_path_buf(),
            tmp,
            writer: Some(BufWriter::new(file)),
        })
    }

    /// The final path.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// The writer of the temporary file.
    pub(crate) fn writer(&mut self) -> &mut BufWriter<AtomicFile> {
        self.writer
            .as_mut()
            .expect("the writer lives until commit, which consumes the output")
    }

    /// Flushes, syncs and renames the file into place (on failure the temporary file is
    /// removed).
    pub(crate) fn commit(mut self) -> Result<(), Failure> {
        let w = self
            .writer
            .take()
            .expect("the writer lives until commit, which consumes the output");
        let file = match w.into_inner() {
            Ok(f) => f,
            Err(e) => {
                let (e, w) = e.into_parts();
                // Not flushed again: dropping the file removes it.
                drop(w.into_parts());
                unregister(&self.tmp);
                return Err(Failure::output(&self.path, e));
            }
        };
        let mut live = live();
        let done = file.commit().map_err(|e| Failure::output(&self.path, e));
        live.retain(|p| p != &self.tmp);
        done
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if let Some(w) = self.writer.take() {
            // Not committed: the temporary file is incomplete. Dropping the file removes it
            // (the buffer is not flushed first); then it is no longer the signal thread's.
            drop(w.into_parts());
            unregister(&self.tmp);
        }
    }
}

/// Takes `tmp` off [`LIVE`] (after it is removed, so that a signal in between still finds it).
fn unregister(tmp: &Path) {
    live().retain(|p| p != tmp);
}

/// Fails (exit 4) when `path` is the same file as one of `inputs` (by device and inode on Unix:
/// whatever the spelling, a hard link, an input named through a symbolic link). Inputs that
/// cannot be read are left to their reader to report.
fn refuse_inputs(path: &Path, inputs: &[&Path]) -> Result<(), Failure> {
    let Ok(out) = std::fs::symlink_metadata(path) else {
        return Ok(());
    };
    for input in inputs {
        if let Ok(inp) = std::fs::metadata(input)
            && same_file(&out, &inp, path, input)
        {
            return Err(Failure::output(
                path,
                format!(
                    "is the same file as the input {}: refused (the output would replace it)",
                    input.display()
                ),
            ));
        }
    }
    Ok(())
}

/// Whether the metadata `a` (of `pa`) and `b` (of `pb`) are of one file.
#[cfg(unix)]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata, _pa: &Path, _pb: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    (a.dev(), a.ino()) == (b.dev(), b.ino())
}

/// Whether the metadata `a` (of `pa`) and `b` (of `pb`) are of one file.
#[cfg(not(unix))]
fn same_file(_a: &std::fs::Metadata, _b: &std::fs::Metadata, pa: &Path, pb: &Path) -> bool {
    match (std::fs::canonicalize(pa), std::fs::canonicalize(pb)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The signal thread (Unix).
#[cfg(unix)]
mod signals {
    use std::sync::Once;

    use libc::c_int;
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
    use signal_hook::iterator::Signals;

    /// Starts the signal thread and ignores SIGXFSZ, once (before the first temporary file).
    pub(super) fn install() {
        static ONCE: Once = Once::new();
        ONCE.call_once(|| {
            // SAFETY: setting a standard signal's disposition to SIG_IGN, no handler involved.
            unsafe {
                libc::signal(SIGXFSZ, libc::SIG_IGN);
            }
            let wanted: Vec<c_int> = [SIGINT, SIGTERM, SIGHUP]
                .into_iter()
                .filter(|&s| !ignored(s))
                .collect();
            let Ok(mut signals) = Signals::new(&wanted) else {
                // Without the thread a signal kills as before: the outputs stay atomic, only
                // a temporary file may be left.
                return;
            };
            let spawned = std::thread::Builder::new()
                .name("signals".into())
                .spawn(move || {
                    if let Some(signal) = signals.forever().next() {
                        die_of(signal);
                    }
                });
            drop(spawned);
        });
    }

    /// Removes the live temporary files, then dies of `signal` (the default action: the parent
    /// sees the signal). The list stays locked: no new temporary file starts meanwhile.
    fn die_of(signal: c_int) -> ! {
        let live = super::live();
        for tmp in live.iter() {
            let _ = std::fs::remove_file(tmp);
        }
        let _ = signal_hook::low_level::emulate_default_handler(signal);
        // Not reached for these signals (the emulation aborts if the signal did not kill).
        std::process::exit(128 + signal)
    }

    /// Whether `signal` was ignored when the command started (`nohup`, a background job of a
    /// non-interactive shell): then it stays ignored, as the caller wants.
    fn ignored(signal: c_int) -> bool {
        // SAFETY: `sigaction` is plain data, for which all zeroes is a valid value.
        let mut old: libc::sigaction = unsafe { std::mem::zeroed() };
        // SAFETY: a null new action only reads the current one into `old`, a valid pointer.
        let r = unsafe { libc::sigaction(signal, std::ptr::null(), &mut old) };
        r == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

/// No signal thread off Unix: the outputs stay atomic, an interrupted command may leave its
/// temporary file.
#[cfg(not(unix))]
mod signals {
    /// Nothing to install.
    pub(super) fn install() {}
}
