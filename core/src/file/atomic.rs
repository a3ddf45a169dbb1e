//! Atomic replacement of a file: written to a new temporary file in the destination's folder and
//! renamed over the destination when complete.
//!
//! What it guards against, besides a truncated file after a failure:
//! - A planted link at the temporary name: the name is random (a [`RandomState`] hash of the
//!   process id, a counter and the time) and the file is created with `create_new` (`O_CREAT |
//!   O_EXCL`, which never follows a symbolic link), retried under a new name when one exists.
//! - Destroying what is not a regular file: a destination that is a directory, a symbolic
//!   link, a FIFO, a device or a socket is refused ([`AtomicFileError::NotRegular`]) before
//!   anything is created, and again just before the rename (a rename would replace the link
//!   or the device node itself).
//! - Loosening permissions: the temporary file is created with no more permissions than an
//!   existing destination has, and given exactly its permission bits (and, where allowed, its
//!   owner and group) before anything is written.

use std::collections::hash_map::RandomState;
use std::ffi::{OsStr, OsString};
use std::fmt;
use std::fs::{File, Metadata, OpenOptions};
use std::hash::{BuildHasher, Hasher};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Names tried before [`AtomicFile::create`] gives up (each taken name is one more try).
const NAME_TRIES: u32 = 64;

/// Bytes of the destination's name kept in the temporary name (so that it stays under the
/// 255-byte name limit of common file systems).
const NAME_BYTES: usize = 100;

/// What a destination is when it is neither a regular file nor absent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TargetKind {
    /// A directory.
    Directory,
    /// A symbolic link (to anything, or dangling).
    Symlink,
    /// A FIFO (named pipe).
    Fifo,
    /// A character device (`/dev/null`, a terminal).
    CharDevice,
    /// A block device (a disk).
    BlockDevice,
    /// A Unix socket.
    Socket,
    /// Anything else that is not a regular file.
    Other,
}

impl TargetKind {
    /// What a file of type `t` is, or `None` for a regular file (`t` from
    /// `symlink_metadata` says [`TargetKind::Symlink`] for a link; from `metadata`, what it
    /// leads to).
    pub fn of(t: std::fs::FileType) -> Option<TargetKind> {
        if t.is_file() {
            return None;
        }
        if t.is_dir() {
            return Some(TargetKind::Directory);
        }
        if t.is_symlink() {
            return Some(TargetKind::Symlink);
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if t.is_fifo() {
                return Some(TargetKind::Fifo);
            }
            if t.is_char_device() {
                return Some(TargetKind::CharDevice);
            }
            if t.is_block_device() {
                return Some(TargetKind::BlockDevice);
            }
            if t.is_socket() {
                return Some(TargetKind::Socket);
            }
        }
        Some(TargetKind::Other)
    }

    /// What it is, in words: `"a directory"`, `"a FIFO"`, `"a character device"`, ...
    pub fn name(self) -> &'static str {
        match self {
            TargetKind::Directory => "a directory",
            TargetKind::Symlink => "a symbolic link",
            TargetKind::Fifo => "a FIFO",
            TargetKind::CharDevice => "a character device",
            TargetKind::BlockDevice => "a block device",
            TargetKind::Socket => "a socket",
            TargetKind::Other => "not a regular file",
        }
    }
}

/// Why [`AtomicFile`] did not create or replace a file.
#[derive(Debug)]
#[non_exhaustive]
pub enum AtomicFileError {
    /// The destination exists and is not a regular file: replacing it would destroy a device
    /// node, a FIFO or a directory, or replace a symbolic link instead of writing where it
    /// points. Nothing was created.
    NotRegular(TargetKind),
    /// The path has no file name to write (`/`, `..`, or empty).
    NoFileName,
    /// Creating, writing, syncing or renaming the temporary file failed (the folder does not
    /// exist or cannot be written, the disk is full, ...).
    Io(io::Error),
}

impl fmt::Display for TargetKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for AtomicFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AtomicFileError::NotRegular(TargetKind::Other) => write!(
                f,
                "not a regular file: refused (only a regular file or a new path is replaced)"
            ),
            AtomicFileError::NotRegular(k) => write!(
                f,
                "is {}, not a regular file: refused (only a regular file or a new path is \
                 replaced)",
                k.name()
            ),
            AtomicFileError::NoFileName => write!(f, "not a file name"),
            AtomicFileError::Io(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for AtomicFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            AtomicFileError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<io::Error> for AtomicFileError {
    fn from(e: io::Error) -> Self {
        AtomicFileError::Io(e)
    }
}

impl From<AtomicFileError> for io::Error {
    /// The I/O error itself, or a refusal as [`io::ErrorKind::InvalidInput`] (with the
    /// [`AtomicFileError`] as its inner error).
    fn from(e: AtomicFileError) -> io::Error {
        match e {
            AtomicFileError::Io(e) => e,
            e => io::Error::new(io::ErrorKind::InvalidInput, e),
        }
    }
}

/// A file being written in place of `path`: its bytes go to a new temporary file in the same
/// folder, which [`commit`](AtomicFile::commit) syncs and renames over `path`. Dropped without a
/// commit (an error, a panic), it removes the temporary file: `path` is never left truncated,
/// and an existing file there is untouched until the commit replaces it whole.
///
/// ```no_run
/// use std::io::Write;
/// use meshcolors::file::AtomicFile;
///
/// let mut f = AtomicFile::create("out.txt")?;
/// f.write_all(b"complete or not at all\n")?;
/// f.commit()?;
/// # Ok::<(), meshcolors::file::AtomicFileError>(())
/// ```
///
/// Writes go straight to the file: wrap it in a [`std::io::BufWriter`] for small writes (and
/// take it back with `into_inner` before the commit).
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<File>,
}

impl AtomicFile {
    /// Creates the temporary file for `path`, next to it (so that the rename stays on one file
    /// system): `.NAME.<16 hex digits>.tmp`, a random name created exclusively. When `path`
    /// exists, the temporary file gets its permission bits (on Unix also its owner and group,
    /// where the process may set them).
    ///
    /// Errors: [`AtomicFileError::NotRegular`] when `path` exists and is not a regular file
    /// (checked without following a symbolic link), [`AtomicFileError::NoFileName`], and
    /// [`AtomicFileError::Io`] when the folder cannot be written (or does not exist).
    pub fn create(path: impl AsRef<Path>) -> Result<AtomicFile, AtomicFileError> {
        Self::create_with(path.as_ref(), random_suffix)
    }

    /// [`create`](Self::create) with the suffixes of the temporary names given by `suffix`
    /// (called with the try number).
    fn create_with(
        path: &Path,
        mut suffix: impl FnMut(u32) -> String,
    ) -> Result<AtomicFile, AtomicFileError> {
        let name = path.file_name().ok_or(AtomicFileError::NoFileName)?;
        let existing = target(path)?;
        let mut tries = 0;
        let (tmp, file) = loop {
            let tmp = path.with_file_name(temp_name(name, &suffix(tries)));
            match open_new(&tmp, existing.as_ref()) {
                Ok(file) => break (tmp, file),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && tries + 1 < NAME_TRIES => {
                    tries += 1;
                }
                Err(e) => return Err(AtomicFileError::Io(e)),
            }
        };
        let out = AtomicFile {
            path: path.to_path_buf(),
            tmp,
            file: Some(file),
        };
        if let Some(meta) = &existing {
            // On failure `out` is dropped, which removes the temporary file.
            out.keep_permissions(meta)?;
        }
        Ok(out)
    }

    /// Gives the temporary file the permissions (and where allowed the owner) of `meta`.
    fn keep_permissions(&self, meta: &Metadata) -> io::Result<()> {
        let file = self.file();
        #[cfg(unix)]
        {
            use std::os::unix::fs::{MetadataExt, PermissionsExt};
            // Best effort: only root may give a file away; a group the user is in is allowed.
            let ours = file.metadata()?;
            if (ours.uid(), ours.gid()) != (meta.uid(), meta.gid())
                && std::os::unix::fs::fchown(file, Some(meta.uid()), Some(meta.gid())).is_err()
            {
                let _ = std::os::unix::fs::fchown(file, None, Some(meta.gid()));
            }
            // After the owner: a change of owner may clear bits.
            file.set_permissions(std::fs::Permissions::from_mode(meta.mode() & 0o777))
        }
        #[cfg(not(unix))]
        {
            file.set_permissions(meta.permissions())
        }
    }

    /// The file this replaces when committed.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The temporary file the bytes go to until the commit (for a cleanup the drop cannot
    /// do, such as on a signal).
    pub fn temp_path(&self) -> &Path {
        &self.tmp
    }

    /// The temporary file.
    fn file(&self) -> &File {
        self.file
            .as_ref()
            .expect("the file lives until commit or drop, which consume it")
    }

    /// Syncs the temporary file to disk and renames it over [`path`](Self::path) (then syncs
    /// the folder, on Unix, so that the rename itself is durable). On failure the temporary
    /// file is removed and `path` is as it was.
    ///
    /// Errors: [`AtomicFileError::NotRegular`] when `path` was replaced by something other
    /// than a regular file since [`create`](Self::create); [`AtomicFileError::Io`] when the
    /// sync or the rename fails.
    pub fn commit(mut self) -> Result<(), AtomicFileError> {
        let file = self
            .file
            .take()
            .expect("the file lives until commit or drop, which consume it");
        let done = file
            .sync_all()
            .map_err(AtomicFileError::Io)
            .and_then(|()| target(&self.path).map(|_| ()))
            .and_then(|()| std::fs::rename(&self.tmp, &self.path).map_err(AtomicFileError::Io));
        drop(file);
        if done.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
            return done;
        }
        #[cfg(unix)]
        {
            // Best effort: the file is in place; some file systems cannot sync a folder.
            let dir = match self.path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file().write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.file().write_all(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file().flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            drop(file);
            // Nothing more can be done if this fails; the error that got here matters more.
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// What is at `path` now: `None` when nothing is, its metadata when it is a regular file, else
/// the refusal. A symbolic link is not followed.
fn target(path: &Path) -> Result<Option<Metadata>, AtomicFileError> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) => match TargetKind::of(meta.file_type()) {
            None => Ok(Some(meta)),
            Some(kind) => Err(AtomicFileError::NotRegular(kind)),
        },
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(AtomicFileError::Io(e)),
    }
}

/// Creates `tmp`, which must not exist (a link there is not followed): with no more
/// permissions than `existing` has (the umask applies as well), or the default ones.
fn open_new(tmp: &Path, existing: Option<&Metadata>) -> io::Result<File> {
    let mut o = OpenOptions::new();
    o.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
        o.mode(existing.map_or(0o666, |m| m.mode() & 0o777));
    }
    #[cfg(not(unix))]
    let _ = existing;
    o.open(tmp)
}

/// `.NAME.SUFFIX.tmp`, with at most [`NAME_BYTES`] bytes of the name.
fn temp_name(name: &OsStr, suffix: &str) -> OsString {
    let name = name.to_string_lossy();
    let mut end = name.len().min(NAME_BYTES);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    let mut s = OsString::from(".");
    s.push(&name[..end]);
    s.push(format!(".{suffix}.tmp"));
    s
}

/// 16 hex digits no other process (nor another call in this one) can predict: a SipHash, under
/// the standard library's random keys, of the process id, a counter and the time.
fn random_suffix(_try: u32) -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    h.write_u128(now);
    format!("{:016x}", h.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder for one test.
    fn dir(test: &str) -> PathBuf {
        let d = std::env::temp_dir()
            .join(format!("meshcolors-atomic-{}", std::process::id()))
            .join(test);
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// The names in `d`.
    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn commit_replaces_and_drop_leaves_nothing() {
        let d = dir("commit");
        let p = d.join("out.bin");
        std::fs::write(&p, b"old").unwrap();
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"new").unwrap();
        assert_eq!(
            std::fs::read(&p).unwrap(),
            b"old",
            "untouched until the commit"
        );
        let tmp = f.temp_path().to_path_buf();
        let n = tmp.file_name().unwrap().to_str().unwrap().to_owned();
        assert!(n.starts_with(".out.bin.") && n.ends_with(".tmp"), "{n}");
        assert_eq!(n.len(), ".out.bin.".len() + 16 + ".tmp".len(), "{n}");
        f.commit().unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        assert_eq!(names(&d), ["out.bin"]);
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"abandoned").unwrap();
        drop(f);
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        assert_eq!(names(&d), ["out.bin"]);
    }

    #[test]
    fn temporary_names_differ() {
        let d = dir("names");
        let p = d.join("x");
        let a = AtomicFile::create(&p).unwrap();
        let b = AtomicFile::create(&p).unwrap();
        assert_ne!(a.temp_path(), b.temp_path());
        // Two names drawn in a row for the same try differ (the counter and the time go in).
        let (first, second) = (random_suffix(0), random_suffix(0));
        assert_ne!(first, second);
        let long = "é".repeat(200);
        let t = temp_name(OsStr::new(&long), "0123456789abcdef");
        assert!(t.len() <= 1 + NAME_BYTES + 21, "{}", t.len());
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_link_at_the_temporary_name_is_not_followed() {
        let d = dir("planted");
        let victim = d.join("victim");
        std::fs::write(&victim, b"precious").unwrap();
        let p = d.join("out");
        // Links (one to the victim, one dangling) at the first two names the writer tries.
        std::os::unix::fs::symlink(&victim, d.join(".out.planted0.tmp")).unwrap();
        std::os::unix::fs::symlink(d.join("nowhere"), d.join(".out.planted1.tmp")).unwrap();
        let mut f = AtomicFile::create_with(&p, |t| format!("planted{t}")).unwrap();
        assert_eq!(f.temp_path(), d.join(".out.planted2.tmp"));
        f.write_all(b"output").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert!(!d.join("nowhere").exists());
        assert_eq!(std::fs::read(&p).unwrap(), b"output");
        assert!(std::fs::symlink_metadata(&p).unwrap().is_file());
        // Every name taken: an error, nothing written.
        let e = AtomicFile::create_with(&p, |_| "planted0".into()).unwrap_err();
        assert!(
            matches!(&e, AtomicFileError::Io(e) if e.kind() == io::ErrorKind::AlreadyExists),
            "{e:?}"
        );
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    }

    #[cfg(unix)]
    #[test]
    fn only_regular_files_are_replaced() {
        let d = dir("kinds");
        let victim = d.join("victim");
        std::fs::write(&victim, b"precious").unwrap();
        let link = d.join("link");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        let sub = d.join("sub");
        std::fs::create_dir(&sub).unwrap();
        for (p, kind) in [
            (&link, TargetKind::Symlink),
            (&sub, TargetKind::Directory),
            (&PathBuf::from("/dev/null"), TargetKind::CharDevice),
        ] {
            let e = AtomicFile::create(p).unwrap_err();
            assert!(
                matches!(e, AtomicFileError::NotRegular(k) if k == kind),
                "{e:?}"
            );
            assert!(e.to_string().contains("not a regular file: refused"), "{e}");
        }
        assert!(matches!(
            AtomicFile::create(d.join("..")),
            Err(AtomicFileError::NoFileName)
        ));
        // Replaced by a link between create and commit: refused then, the temporary removed.
        let p = d.join("late");
        let f = AtomicFile::create(&p).unwrap();
        std::os::unix::fs::symlink(&victim, &p).unwrap();
        let e = f.commit().unwrap_err();
        assert!(
            matches!(e, AtomicFileError::NotRegular(TargetKind::Symlink)),
            "{e:?}"
        );
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert_eq!(names(&d), ["late", "link", "sub", "victim"]);
    }

    #[cfg(unix)]
    #[test]
    fn permissions_are_kept() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir("modes");
        for mode in [0o600, 0o640, 0o444, 0o755] {
            let p = d.join(format!("m{mode:o}"));
            std::fs::write(&p, b"old").unwrap();
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(mode)).unwrap();
            let mut f = AtomicFile::create(&p).unwrap();
            let tmp_mode = std::fs::metadata(f.temp_path())
                .unwrap()
                .permissions()
                .mode();
            assert_eq!(
                tmp_mode & 0o777,
                mode,
                "the temporary file already has them"
            );
            f.write_all(b"new").unwrap();
            f.commit().unwrap();
            let m = std::fs::metadata(&p).unwrap().permissions().mode();
            assert_eq!(m & 0o777, mode, "{mode:o}");
            assert_eq!(std::fs::read(&p).unwrap(), b"new");
        }
    }
}
