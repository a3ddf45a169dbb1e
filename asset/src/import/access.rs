//! The file-access policy of an import: which files an asset may make the importer read, and
//! how much of them.
//!
//! An asset names other files: OBJ `mtllib` and MTL `map_Kd`, glTF buffer and image URIs.
//! Assets come from strangers, so each of those names is untrusted. Joining it to the asset's
//! folder is not enough: joining an absolute path discards the folder, `..` climbs out of it,
//! a symlink inside it can point anywhere, and `/dev/zero`, a FIFO or a `/proc` file reports a
//! length of 0 and then never ends (or never starts). Every referenced file therefore goes
//! through one reader (`Files::read`, crate-private), the one place where the rules are applied:
//!
//! 1. The reference must be relative. An absolute path (`/etc/passwd`, `C:\...` on Windows) is
//!    refused unless it lies in a root the user allowed ([`FileAccess::allow`]). URI schemes
//!    (`file:`, `http:`) are refused by the glTF URI parser before this.
//! 2. Resolved against the referring file's folder, and then canonicalized (every `..` and
//!    every symlink resolved), it must lie inside the asset's folder (the folder of the file
//!    the import was started on, canonicalized) or inside an allowed root. A reference that
//!    lies outside them already when its `..` are resolved lexically is refused before the
//!    file system is asked whether the target exists, so such a refusal says nothing about
//!    what exists outside.
//! 3. It must be a regular file: directories, FIFOs, sockets and devices are refused before
//!    they are opened (opening a FIFO blocks until a writer comes). On Unix the file is then
//!    opened with `O_NONBLOCK | O_NOFOLLOW` and checked again through the open handle, so a
//!    path swapped for a FIFO or symlink between the check and the open is refused too.
//! 4. It is read through a cap: at most [`Limits::max_bytes`] bytes are taken, counted as they
//!    arrive, whatever the file system says its length is; one byte more is
//!    [`ImportErrorKind::Limit`].
//!
//! A refusal under rules 1-3 is an [`ImportErrorKind::Access`] naming the reference, what it
//! resolved to and the rule; it is an error, never a note, because an asset that points
//! outside its folder is hostile or broken, and either way the user must hear of it. A file
//! that simply is not there stays what it was: a note for a texture or MTL file (its material
//! keeps its factor), an error for a buffer the geometry needs.
//!
//! The file the import starts on is the user's own choice, not the asset's: it may be a
//! symlink, and it may lie anywhere, but it must be a regular file too and is read through the
//! same cap (an OBJ that is a symlink to `/dev/zero` is refused, not read until memory ends).

use std::fmt;
use std::fs::File;
use std::io::Read;
use std::path::{Component, Path, PathBuf};

use meshcolors::Limits;
use meshcolors::file::TargetKind;

use super::ImportErrorKind;

/// Where an import may read the files an asset refers to, besides the asset's own folder.
///
/// The default allows the asset's folder only: the folder of the file given to
/// [`load`](super::load) (or the `base_dir` given to a `parse` function), canonicalized, and
/// everything below it. [`FileAccess::allow`] adds a root (e.g. a shared texture library that
/// the assets of a project name with `../textures/...`, or an absolute path an exporter wrote).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FileAccess {
    roots: Vec<PathBuf>,
}

impl FileAccess {
    /// The default: the asset's folder only.
    pub fn asset_folder_only() -> Self {
        FileAccess::default()
    }

    /// Also allows every file under `root` (a folder; it is canonicalized when an import
    /// starts, and an import whose root does not exist fails with
    /// [`ImportErrorKind::BadOption`]).
    #[must_use]
    pub fn allow(mut self, root: impl Into<PathBuf>) -> Self {
        self.roots.push(root.into());
        self
    }

    /// The roots allowed besides the asset's folder, as given.
    pub fn allowed_roots(&self) -> &[PathBuf] {
        &self.roots
    }
}

/// The rule a reference broke.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum AccessRule {
    /// An absolute path, outside every allowed root.
    Absolute,
    /// A URI with a scheme (`file:`, `http:`, ...): only relative references and `data:` URIs
    /// are read.
    Scheme(String),
    /// The reference resolves (after `..`, percent-decoding and symlinks) outside the asset's
    /// folder and every allowed root.
    Outside,
    /// Not a regular file: a directory, a FIFO, a device, a socket.
    NotRegular(TargetKind),
    /// The reference is empty or names the asset's folder itself.
    Empty,
}

impl fmt::Display for AccessRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AccessRule::Absolute => f.write_str("an absolute path"),
            AccessRule::Scheme(s) => write!(f, "a URI with the scheme {s:?}"),
            AccessRule::Outside => f.write_str("outside the folders an import may read"),
            AccessRule::NotRegular(TargetKind::Other) => f.write_str("not a regular file"),
            AccessRule::NotRegular(kind) => write!(f, "{kind}, not a regular file"),
            AccessRule::Empty => f.write_str("an empty reference"),
        }
    }
}

/// Why a referenced file was not read: the reference, what it resolved to, the rule, and the
/// folders that may be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AccessError {
    /// What refers to the file: `"buffer URI"`, `"image URI"`, `"mtllib"`, `"map_Kd"`, or
    /// `"file"` for the file the import was started on.
    pub what: &'static str,
    /// The reference as the asset wrote it (percent-decoded for glTF URIs).
    pub reference: String,
    /// The path it resolved to, when it got that far.
    pub resolved: Option<PathBuf>,
    /// The rule it broke.
    pub rule: AccessRule,
    /// The folders the import may read (the asset's folder first), canonicalized.
    pub allowed: Vec<PathBuf>,
}

impl fmt::Display for AccessError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {:?}", self.what, self.reference)?;
        if let Some(r) = &self.resolved {
            write!(f, " (resolves to {})", r.display())?;
        }
        write!(f, " is refused: {}", self.rule)?;
        if !self.allowed.is_empty() && !matches!(self.rule, AccessRule::NotRegular(_)) {
            let shown: Vec<String> = self
                .allowed
                .iter()
                .map(|p| p.display().to_string())
                .collect();
            write!(f, "; files are read only inside {}", shown.join(", "))?;
        }
        Ok(())
    }
}

/// Opens `path` for reading without blocking on a FIFO (and, unless `follow`, without
/// following a final symlink: a canonical path has none, so one there was swapped in), then
/// checks the open handle is a regular file. Errors: what it is instead, or the open's error.
fn open_regular(path: &Path, follow: bool) -> Result<File, Result<TargetKind, std::io::Error>> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        let nofollow = if follow { 0 } else { libc::O_NOFOLLOW };
        options.custom_flags(libc::O_NONBLOCK | nofollow);
    }
    #[cfg(not(unix))]
    let _ = follow;
    let file = options.open(path).map_err(Err)?;
    let meta = file.metadata().map_err(Err)?;
    match TargetKind::of(meta.file_type()) {
        Some(kind) => Err(Ok(kind)),
        None => Ok(file),
    }
}

/// Reads `file` through the cap of `limits`: at most `max_bytes` bytes, counted as read. A
/// length the file system reports past the cap is refused before a byte is read (the error
/// gives that length); a reported length only sizes the first reservation, so a file that
/// reports less than it holds (0 for `/proc` files) is still stopped at the cap.
fn read_capped(
    mut file: File,
    what: &'static str,
    limits: &Limits,
) -> Result<Vec<u8>, ImportErrorKind> {
    let cap = limits.max_bytes.min(isize::MAX as u64 - 1);
    let reported = file.metadata().map(|m| m.len()).unwrap_or(0);
    limits
        .check(what, reported, 1)
        .map_err(ImportErrorKind::Limit)?;
    let mut bytes = Vec::new();
    bytes.try_reserve_exact(reported as usize).map_err(|_| {
        ImportErrorKind::Read(format!("out of memory: {what} needs {reported} bytes"))
    })?;
    (&mut file)
        .take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| ImportErrorKind::Read(e.to_string()))?;
    if bytes.len() as u64 > cap {
        return Err(ImportErrorKind::Limit(meshcolors::Error::TooLarge {
            what,
            size: bytes.len() as u64,
            limit: cap,
        }));
    }
    Ok(bytes)
}

/// Reads the file the import was started on (the user's choice: any folder, symlinks
/// followed), refusing anything but a regular file and reading through the cap.
pub(crate) fn read_start(
    path: &Path,
    what: &'static str,
    limits: &Limits,
) -> Result<Vec<u8>, ImportErrorKind> {
    let refused = |rule| {
        ImportErrorKind::Access(Box::new(AccessError {
            what: "file",
            reference: path.display().to_string(),
            resolved: None,
            rule,
            allowed: Vec::new(),
        }))
    };
    // Checked before opening: opening a FIFO would block until a writer comes.
    let meta = std::fs::metadata(path).map_err(|e| ImportErrorKind::Read(e.to_string()))?;
    if let Some(kind) = TargetKind::of(meta.file_type()) {
        return Err(refused(AccessRule::NotRegular(kind)));
    }
    let file = open_regular(path, true).map_err(|e| match e {
        Ok(kind) => refused(AccessRule::NotRegular(kind)),
        Err(e) => ImportErrorKind::Read(e.to_string()),
    })?;
    read_capped(file, what, limits)
}

/// The files one import may read: the asset's folder and the allowed roots, canonicalized
/// once, and the cap.
#[derive(Debug)]
pub(crate) struct Files {
    /// The asset's folder, canonical; `None` when the import was given no folder (then no
    /// referenced file is read).
    folder: Option<PathBuf>,
    /// The asset's folder, then the allowed roots, canonical.
    allowed: Vec<PathBuf>,
    /// Whether roots besides the asset's folder were allowed (then an absolute reference may
    /// name a file in one of them).
    widened: bool,
    limits: Limits,
}

/// A referenced file that was read: its canonical path and its bytes.
#[derive(Debug)]
pub(crate) struct Loaded {
    /// The canonical path (inside an allowed folder).
    pub(crate) path: PathBuf,
    /// The bytes, at most the cap.
    pub(crate) bytes: Vec<u8>,
}

impl Files {
    /// The policy of an import whose asset lives in `folder` (`None`: no folder, nothing
    /// referenced is read). Errors: [`ImportErrorKind::Read`] when the folder cannot be
    /// canonicalized, [`ImportErrorKind::BadOption`] for an allowed root that cannot be.
    pub(crate) fn new(
        folder: Option<&Path>,
        access: &FileAccess,
        limits: &Limits,
    ) -> Result<Files, ImportErrorKind> {
        let folder = folder
            .map(|f| {
                std::fs::canonicalize(f).map_err(|e| {
                    ImportErrorKind::Read(format!("the asset's folder {}: {e}", f.display()))
                })
            })
            .transpose()?;
        let mut allowed: Vec<PathBuf> = folder.iter().cloned().collect();
        for root in access.allowed_roots() {
            let canonical = std::fs::canonicalize(root).map_err(|e| {
                ImportErrorKind::BadOption(format!("allowed root {}: {e}", root.display()))
            })?;
            if !canonical.is_dir() {
                return Err(ImportErrorKind::BadOption(format!(
                    "allowed root {} is not a folder",
                    root.display()
                )));
            }
            allowed.push(canonical);
        }
        Ok(Files {
            folder,
            widened: !access.allowed_roots().is_empty(),
            allowed,
            limits: *limits,
        })
    }

    /// The asset's folder (canonical), if the import has one.
    pub(crate) fn folder(&self) -> Option<&Path> {
        self.folder.as_deref()
    }

    /// The folders that may be read: the asset's, then the allowed roots (canonical).
    pub(crate) fn allowed(&self) -> &[PathBuf] {
        &self.allowed
    }

    /// Whether `path` (canonical) lies in an allowed folder.
    fn allows(&self, path: &Path) -> bool {
        self.allowed.iter().any(|root| path.starts_with(root))
    }

    fn refuse(
        &self,
        what: &'static str,
        reference: &str,
        resolved: Option<PathBuf>,
        rule: AccessRule,
    ) -> ImportErrorKind {
        ImportErrorKind::Access(Box::new(AccessError {
            what,
            reference: reference.to_string(),
            resolved,
            rule,
            allowed: self.allowed.clone(),
        }))
    }

    /// Reads the file `reference` names, relative to `from` (the folder of the file that
    /// holds the reference: the asset's folder, or an MTL file's), under the rules of the
    /// module docs. `what` names the reference in errors (`"buffer URI"`, `"mtllib"`, ...).
    ///
    /// Errors: [`ImportErrorKind::Access`] for a rule broken, [`ImportErrorKind::Read`] for a
    /// file that is not there or cannot be read, [`ImportErrorKind::Limit`] past the cap.
    pub(crate) fn read(
        &self,
        reference: &str,
        from: &Path,
        what: &'static str,
    ) -> Result<Loaded, ImportErrorKind> {
        let path = self.resolve(reference, from, what)?;
        self.read_resolved(path, reference, what)
    }

    /// Reads `path`, which [`Files::resolve`] gave for `reference` (for a caller that needed
    /// the path first, e.g. to read a file named twice once), with the open-time checks.
    pub(crate) fn read_resolved(
        &self,
        path: PathBuf,
        reference: &str,
        what: &'static str,
    ) -> Result<Loaded, ImportErrorKind> {
        let file = open_regular(&path, false).map_err(|e| match e {
            Ok(kind) => self.refuse(
                what,
                reference,
                Some(path.clone()),
                AccessRule::NotRegular(kind),
            ),
            Err(e) => ImportErrorKind::Read(e.to_string()),
        })?;
        let bytes = read_capped(file, what, &self.limits)?;
        Ok(Loaded { path, bytes })
    }

    /// The canonical path `reference` names from `from`, after every rule but the open-time
    /// checks; the file exists and is a regular file.
    pub(crate) fn resolve(
        &self,
        reference: &str,
        from: &Path,
        what: &'static str,
    ) -> Result<PathBuf, ImportErrorKind> {
        if self.folder.is_none() {
            return Err(ImportErrorKind::Read(
                "not read: the asset was parsed without a folder".into(),
            ));
        }
        let relative = Path::new(reference);
        if reference.is_empty() {
            return Err(self.refuse(what, reference, None, AccessRule::Empty));
        }
        let absolute = relative.has_root() || relative.is_absolute() || has_prefix(relative);
        if absolute && !self.widened {
            return Err(self.refuse(what, reference, None, AccessRule::Absolute));
        }
        // Lexically first, so that a refusal does not depend on what exists outside.
        let joined = from.join(relative);
        if !lexically_inside(&joined, &self.allowed) {
            let rule = if absolute {
                AccessRule::Absolute
            } else {
                AccessRule::Outside
            };
            return Err(self.refuse(what, reference, None, rule));
        }
        let canonical =
            std::fs::canonicalize(&joined).map_err(|e| ImportErrorKind::Read(e.to_string()))?;
        if !self.allows(&canonical) {
            let rule = if relative.is_absolute() {
                AccessRule::Absolute
            } else {
                AccessRule::Outside
            };
            return Err(self.refuse(what, reference, Some(canonical), rule));
        }
        let meta =
            std::fs::metadata(&canonical).map_err(|e| ImportErrorKind::Read(e.to_string()))?;
        if let Some(kind) = TargetKind::of(meta.file_type()) {
            return Err(self.refuse(
                what,
                reference,
                Some(canonical),
                AccessRule::NotRegular(kind),
            ));
        }
        Ok(canonical)
    }
}

/// Whether the path has a Windows drive or UNC prefix (`C:`, `\\server\share`).
fn has_prefix(p: &Path) -> bool {
    matches!(p.components().next(), Some(Component::Prefix(_)))
}

/// Whether `path` (absolute: a canonical folder joined with a reference), with its `.` and
/// `..` resolved lexically, lies inside one of the `allowed` folders (canonical). Checked
/// before the file system is asked, so that a refusal does not depend on what exists outside;
/// the canonical path decides afterwards (a symlink inside can still lead out).
fn lexically_inside(path: &Path, allowed: &[PathBuf]) -> bool {
    let mut at = PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                // `..` at the root stays at the root, as the file system has it.
                at.pop();
            }
            Component::CurDir => {}
            c => at.push(c),
        }
    }
    allowed.iter().any(|root| at.starts_with(root))
}
