//! MTL material libraries, for the base color only: what is read (and why `Kd` is taken as
//! linear) is documented for users in the OBJ importer's module docs, section "MTL".

use meshcolors::Limits;

use super::{ImportError, ImportErrorKind, push};

/// A `map_Kd` statement.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MapKd {
    /// The file name as written, `\` turned into `/`.
    pub(crate) file: String,
    /// `-o`: added to the texture coordinates (OBJ convention, `v` up).
    pub(crate) offset: [f32; 2],
    /// `-s`: multiplies the texture coordinates before the offset.
    pub(crate) scale: [f32; 2],
    /// `-clamp on`.
    pub(crate) clamp: bool,
}

/// One `newmtl` block, as far as the base color goes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MtlMaterial {
    /// The name (trimmed).
    pub(crate) name: String,
    /// `Kd`, if given.
    pub(crate) kd: Option<[f32; 3]>,
    /// Alpha from `d` (or `1 - Tr`), if given.
    pub(crate) alpha: Option<f32>,
    /// `map_Kd`, if given.
    pub(crate) map_kd: Option<MapKd>,
}

/// What [`parse`] read: the materials in file order, and notes on what it skipped.
#[derive(Debug, Default)]
pub(crate) struct Library {
    pub(crate) materials: Vec<MtlMaterial>,
    pub(crate) notes: Vec<String>,
}

struct Parser<'a> {
    file: &'a str,
    line: usize,
    lib: Library,
    /// Whether the current material's alpha came from `d` (which wins over `Tr`).
    alpha_from_d: bool,
    limits: &'a Limits,
}

impl Parser<'_> {
    fn err(&self, reason: String) -> ImportError {
        let material = self
            .lib
            .materials
            .last()
            .map(|m| m.name.clone())
            .unwrap_or_default();
        ImportError::new(
            self.file,
            Some(format!("line {}", self.line)),
            ImportErrorKind::BadMaterial { material, reason },
        )
    }

    fn note(&mut self, what: String) {
        let line = format!("{}:line {}: {what}", self.file, self.line);
        self.lib.notes.push(line);
    }

    /// A number of statement `what`, finite.
    fn number(&self, what: &str, token: Option<&str>) -> Result<f32, ImportError> {
        let Some(t) = token else {
            return Err(self.err(format!("{what}: a number is missing")));
        };
        match t.parse::<f32>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(self.err(format!("{what}: {t:?} is not finite"))),
            Err(_) => Err(self.err(format!("{what}: {t:?} is not a number"))),
        }
    }

    /// The material statements apply to; a statement before any `newmtl` is an error.
    fn current(&mut self, what: &str) -> Result<&mut MtlMaterial, ImportError> {
        if self.lib.materials.is_empty() {
            return Err(self.err(format!("{what} before any newmtl")));
        }
        Ok(self.lib.materials.last_mut().expect("checked non-empty"))
    }

    fn statement(&mut self, line: &str) -> Result<(), ImportError> {
        let line = line.split('#').next().unwrap_or_default().trim();
        let (keyword, rest) = match line.find(|c: char| c.is_ascii_whitespace()) {
            Some(n) => (&line[..n], line[n..].trim()),
            None => (line, ""),
        };
        match keyword {
            "newmtl" => {
                let m = MtlMaterial {
                    name: rest.to_string(),
                    kd: None,
                    alpha: None,
                    map_kd: None,
                };
                self.alpha_from_d = false;
                push(&mut self.lib.materials, m, "MTL materials", self.limits)
                    .map_err(|e| self.limit(e))?;
            }
            "Kd" => {
                let mut tokens = rest.split_ascii_whitespace();
                let first = tokens.next();
                if matches!(first, Some("spectral" | "xyz")) {
                    self.note(format!("Kd {rest} is not supported: the default is kept"));
                    return Ok(());
                }
                let r = self.number("Kd", first)?;
                let (g, b) = match tokens.next() {
                    None => (r, r),
                    g => (self.number("Kd", g)?, self.number("Kd", tokens.next())?),
                };
                self.current("Kd")?.kd = Some([r, g, b]);
            }
            "d" => {
                let mut tokens = rest.split_ascii_whitespace().peekable();
                if tokens.peek() == Some(&"-halo") {
                    tokens.next();
                    self.note("d -halo is read as a plain d".into());
                }
                let a = self.number("d", tokens.next())?;
                self.alpha_from_d = true;
                self.current("d")?.alpha = Some(a);
            }
            "Tr" => {
                let t = self.number("Tr", rest.split_ascii_whitespace().next())?;
                let from_d = self.alpha_from_d;
                let m = self.current("Tr")?;
                if !from_d {
                    m.alpha = Some(1.0 - t);
                }
            }
            "map_Kd" => {
                let map = self.map(rest)?;
                self.current("map_Kd")?.map_kd = Some(map);
            }
            _ => {}
        }
        Ok(())
    }

    fn limit(&self, e: meshcolors::Error) -> ImportError {
        ImportError::new(
            self.file,
            Some(format!("line {}", self.line)),
            ImportErrorKind::Limit(e),
        )
    }

    /// The options and file name of a `map_Kd` statement.
    fn map(&mut self, mut rest: &str) -> Result<MapKd, ImportError> {
        let mut map = MapKd {
            file: String::new(),
            offset: [0.0; 2],
            scale: [1.0; 2],
            clamp: false,
        };
        loop {
            rest = rest.trim_start();
            let token = rest.split_ascii_whitespace().next().unwrap_or_default();
            let args = match token {
                "-o" | "-s" | "-t" => 3,
                "-mm" => 2,
                "-blendu" | "-blendv" | "-bm" | "-boost" | "-cc" | "-clamp" | "-imfchan"
                | "-texres" | "-type" => 1,
                // Not an option: the file name starts here.
                _ => break,
            };
            rest = &rest[token.len()..];
            let mut values = Vec::new();
            for n in 0..args {
                let t = rest.split_ascii_whitespace().next().unwrap_or_default();
                // `-o`, `-s` and `-t` take one to three numbers.
                let numeric = matches!(token, "-o" | "-s" | "-t");
                if t.is_empty() || (numeric && n > 0 && t.parse::<f32>().is_err()) {
                    break;
                }
                rest = &rest.trim_start()[t.len()..];
                values.push(t);
            }
            match token {
                "-o" | "-s" => {
                    let mut uv = [0.0f32; 2];
                    for (n, slot) in uv.iter_mut().enumerate() {
                        *slot = match values.get(n) {
                            Some(v) => self.number(&format!("map_Kd {token}"), Some(v))?,
                            None if n == 0 => {
                                return Err(self.err(format!("map_Kd {token}: no number")));
                            }
                            // One number: `v` keeps the default (0 offset, 1 scale).
                            None if token == "-o" => 0.0,
                            None => 1.0,
                        };
                    }
                    if token == "-o" {
                        map.offset = uv;
                    } else {
                        map.scale = uv;
                    }
                }
                "-clamp" => map.clamp = values.first() == Some(&"on"),
                _ => self.note(format!(
                    "map_Kd option {token} {} ignored",
                    values.join(" ")
                )),
            }
        }
        let file = rest.trim().replace('\\', "/");
        if file.is_empty() {
            return Err(self.err("map_Kd without a file name".into()));
        }
        map.file = file;
        Ok(map)
    }
}

/// Parses the MTL text `text` of the file named `file` (for messages).
///
/// Errors: [`ImportErrorKind::BadMaterial`] naming the file, line and material for a color,
/// alpha or `map_Kd` option that is not finite numbers, a statement of a material before
/// any `newmtl`, and a `map_Kd` without a file; [`ImportErrorKind::Limit`] past the limits.
pub(crate) fn parse(file: &str, text: &str, limits: &Limits) -> Result<Library, ImportError> {
    let mut p = Parser {
        file,
        line: 0,
        lib: Library::default(),
        alpha_from_d: false,
        limits,
    };
    for (n, line) in text.lines().enumerate() {
        p.line = n + 1;
        p.statement(line)?;
    }
    Ok(p.lib)
}
