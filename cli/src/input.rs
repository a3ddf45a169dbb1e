//! Reading inputs: `.meshcolors` files, and telling them from assets.

use std::io::Read;
use std::path::Path;

use meshcolors::Limits;
use meshcolors::file::{MAGIC, MeshFile};

use crate::fail::Failure;

/// What a path holds, by its first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// A `.meshcolors` file (it starts with the format's magic).
    MeshColors,
    /// Anything else: an asset for the importer (which names the problem if it is none).
    Asset,
}

/// Whether `path` starts with the `.meshcolors` magic. Fails (exit 1) when it cannot be read.
pub(crate) fn sniff(path: &Path) -> Result<Kind, Failure> {
    let mut f = std::fs::File::open(path).map_err(|e| Failure::input(path, e))?;
    let mut head = [0u8; MAGIC.len()];
    let mut got = 0;
    while got < head.len() {
        match f.read(&mut head[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(Failure::input(path, e)),
        }
    }
    Ok(if got == head.len() && head == MAGIC {
        Kind::MeshColors
    } else {
        Kind::Asset
    })
}

/// Reads a `.meshcolors` file under the default limits. Fails (exit 1) with the reader's typed
/// error: missing, truncated, corrupt, a newer version, not a `.meshcolors` file, too large.
pub(crate) fn load_file(path: &Path) -> Result<MeshFile, Failure> {
    meshcolors::file::load(path, &Limits::DEFAULT).map_err(|e| Failure::input(path, e))
}
