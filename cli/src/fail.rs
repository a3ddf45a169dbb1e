//! Failures and exit codes: every failure is one line, `meshcolors: <what>: <cause>`, and one of
//! the documented exit codes.

use std::fmt;
use std::path::Path;
use std::process::ExitCode;

/// The documented exit codes (also in `--help` and the README).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Exit {
    /// 1: an input cannot be read or parsed, or holds what the library refuses (a typed
    /// error: malformed OBJ/glTF, corrupt `.meshcolors`, too large for the limits, ...).
    BadInput,
    /// 2: the command line is wrong (clap's own code for usage errors, kept for the checks clap
    /// cannot express).
    Usage,
    /// 3: the requested backend is unavailable (compiled out, no adapter or device) or cannot
    /// do what was asked (a texel format it cannot filter, a device failure).
    Backend,
    /// 4: an output file cannot be written, or `-o` names what must not be replaced (anything
    /// but a regular file or a new path, or the command's own input).
    Output,
}

impl Exit {
    /// The process exit status.
    pub(crate) fn code(self) -> u8 {
        match self {
            Exit::BadInput => 1,
            Exit::Usage => 2,
            Exit::Backend => 3,
            Exit::Output => 4,
        }
    }
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> ExitCode {
        ExitCode::from(e.code())
    }
}

/// What `--help` says about exit codes.
pub(crate) const EXIT_CODES_HELP: &str = "\
Exit codes:
  0  success
  1  bad input: a file cannot be read or parsed, or holds what the library refuses
  2  usage error: unknown command, option or value
  3  backend unavailable: compiled without it, no GPU adapter or Vulkan device, or the
     device cannot do what was asked (a texel format it cannot filter, a device failure)
  4  an output file cannot be written, or -o is refused: it names anything but a regular
     file or a new path (a directory, symbolic link, FIFO, device), or the command's input

Errors are printed on one line: `meshcolors: <file>: <cause>`.";

/// A failure: which file (or backend, or option) it is about, why, and the exit code.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Failure {
    /// The exit code.
    pub(crate) exit: Exit,
    /// The file, backend or option the failure is about.
    pub(crate) subject: String,
    /// Why, on one line.
    pub(crate) cause: String,
}

impl Failure {
    /// A failure about `subject`.
    pub(crate) fn new(exit: Exit, subject: impl Into<String>, cause: impl fmt::Display) -> Self {
        Failure {
            exit,
            subject: printable(&subject.into()),
            cause: printable(&one_line(&cause.to_string())),
        }
    }

    /// A failure about the file at `path`.
    pub(crate) fn file(exit: Exit, path: &Path, cause: impl fmt::Display) -> Self {
        Self::new(exit, path.display().to_string(), cause)
    }

    /// The file at `path` cannot be read or parsed (exit 1).
    pub(crate) fn input(path: &Path, cause: impl fmt::Display) -> Self {
        Self::file(Exit::BadInput, path, cause)
    }

    /// The file at `path` cannot be written (exit 4).
    pub(crate) fn output(path: &Path, cause: impl fmt::Display) -> Self {
        Self::file(Exit::Output, path, cause)
    }

    /// A command line clap accepted but that makes no sense (exit 2).
    pub(crate) fn usage(option: &str, cause: impl fmt::Display) -> Self {
        Self::new(Exit::Usage, option, cause)
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "meshcolors: {}: {}", self.subject, self.cause)
    }
}

/// `s` on one line: line breaks (and the blanks around them) become `"; "`, so that every
/// failure is exactly one line of stderr, whatever the library's message holds.
pub(crate) fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// `s` safe to print on a terminal: every control character (C0, DEL, C1: ESC, NUL, a
/// carriage return, ...) and every bidirectional-text control becomes a visible escape,
/// `\xNN` (below U+0080) or `\u{NNNN}`; everything else, other non-ASCII text included, is
/// kept. For what a file or a path provides: a section name, a cause quoting a file.
pub(crate) fn printable(s: &str) -> String {
    use std::fmt::Write as _;
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        // The marks, embeddings, overrides and isolates that reorder what follows them.
        let bidi = matches!(c, '\u{200e}'..='\u{200f}' | '\u{202a}'..='\u{202e}')
            || matches!(c, '\u{2066}'..='\u{2069}');
        if c.is_control() || bidi {
            let n = u32::from(c);
            let _ = if n < 0x80 {
                write!(out, "\\x{n:02x}")
            } else {
                write!(out, "\\u{{{n:04x}}}")
            };
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn causes_are_one_line() {
        assert_eq!(one_line("a\n  b\r\n\nc  "), "a; b; c");
        let f = Failure::input(Path::new("x.obj"), "line 3:\nbad face");
        assert_eq!(f.to_string(), "meshcolors: x.obj: line 3:; bad face");
        assert_eq!(f.exit.code(), 1);
    }

    #[test]
    fn control_characters_are_escaped() {
        assert_eq!(printable("a\u{1b}[2Jb\0c\u{7f}"), "a\\x1b[2Jb\\x00c\\x7f");
        assert_eq!(printable("\u{9b}x\u{202e}y"), "\\u{009b}x\\u{202e}y");
        assert_eq!(printable("é ü 漢 \\ \""), "é ü 漢 \\ \"");
        let f = Failure::input(Path::new("e\u{1b}.obj"), "line 1: bad \r\u{7}");
        assert_eq!(
            f.to_string(),
            "meshcolors: e\\x1b.obj: line 1: bad \\x0d\\x07"
        );
    }

    #[test]
    fn codes_are_the_documented_ones() {
        for (e, c) in [
            (Exit::BadInput, 1),
            (Exit::Usage, 2),
            (Exit::Backend, 3),
            (Exit::Output, 4),
        ] {
            assert_eq!(e.code(), c);
            assert!(EXIT_CODES_HELP.contains(&format!("  {c}  ")));
        }
    }
}
