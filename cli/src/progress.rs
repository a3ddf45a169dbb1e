//! Progress display on stderr, only when stderr is a terminal and `-q` is not given: a bar for
//! work counted in steps, a spinner for work that reports no steps. Otherwise every method is a
//! no-op, so pipes and logs get no control characters.

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

/// Whether progress and informational messages go to stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Verbosity {
    /// `-q`: nothing but errors (and a command's requested output on stdout).
    pub(crate) quiet: bool,
}

impl Verbosity {
    /// Whether to draw progress: stderr is a terminal and not quiet.
    fn draw(self) -> bool {
        !self.quiet && std::io::stderr().is_terminal()
    }

    /// Prints an informational line to stderr unless quiet, its control characters escaped
    /// (import notes carry names from the file: material names, URIs, paths).
    pub(crate) fn note(self, line: impl std::fmt::Display) {
        if !self.quiet {
            eprintln!("{}", crate::fail::printable(&line.to_string()));
        }
    }

    /// A bar of `len` steps labelled `what`.
    pub(crate) fn bar(self, what: &str, len: u64) -> Progress {
        if !self.draw() {
            return Progress(None);
        }
        let style = ProgressStyle::with_template("{msg:>10} [{bar:40}] {percent:>3}% {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        let bar = ProgressBar::new(len).with_style(style);
        bar.set_message(what.to_owned());
        Progress(Some(bar))
    }

    /// A spinner labelled `what`, for work that reports no steps.
    pub(crate) fn spinner(self, what: &str) -> Progress {
        if !self.draw() {
            return Progress(None);
        }
        let style = ProgressStyle::with_template("{spinner} {msg} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner());
        let bar = ProgressBar::new_spinner().with_style(style);
        bar.set_message(what.to_owned());
        bar.enable_steady_tick(Duration::from_millis(120));
        Progress(Some(bar))
    }
}

/// A bar or spinner, or nothing.
#[derive(Debug)]
pub(crate) struct Progress(Option<ProgressBar>);

impl Progress {
    /// Advances by `n` steps.
    pub(crate) fn inc(&self, n: u64) {
        if let Some(b) = &self.0 {
            b.inc(n);
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(b) = self.0.take() {
            b.finish_and_clear();
        }
    }
}
