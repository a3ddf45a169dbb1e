//! Output files: written to a temporary sibling and renamed into place when complete, so that a
//! failed or interrupted command never leaves a truncated file under the requested name (nor
//! destroys an existing one), and an unwritable destination is found before the long work.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::fail::Failure;

/// An output being written. Dropped without [`Output::commit`], it removes its temporary file.
#[derive(Debug)]
pub(crate) struct Output {
    path: PathBuf,
    tmp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl Output {
    /// Creates the temporary file next to `path` (so the final rename stays on one file
    /// system). Fails (exit 4) when the directory does not exist or cannot be written.
    pub(crate) fn create(path: &Path) -> Result<Output, Failure> {
        let name = path
            .file_name()
            .ok_or_else(|| Failure::output(path, "not a file name"))?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".{}.tmp", std::process::id()));
        let tmp = path.with_file_name(tmp_name);
        let file = File::create(&tmp).map_err(|e| Failure::output(path, e))?;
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
    pub(crate) fn writer(&mut self) -> &mut BufWriter<File> {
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
        let done = w
            .into_inner()
            .map_err(|e| Failure::output(&self.path, e.error()))
            .and_then(|file| file.sync_all().map_err(|e| Failure::output(&self.path, e)))
            .and_then(|()| {
                std::fs::rename(&self.tmp, &self.path).map_err(|e| Failure::output(&self.path, e))
            });
        if done.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        done
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            // Not committed: the temporary file is incomplete. Nothing more can be done if
            // removing it fails; the failure that got here is what the user needs to see.
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
