//! Reading TOML input files with every error located by file, line and dotted key.
//!
//! ```
//! use serde::Deserialize;
//! #[derive(Deserialize)]
//! #[serde(deny_unknown_fields)]
//! struct Job { speed: f64 }
//! let src = toml_input::Source::new("speed = 1.0\nsped = 2.0\n", "job.toml");
//! let err = src.deserialize::<Job>().err().expect("unknown key");
//! assert_eq!(err.line, Some(2));
//! assert!(err.to_string().starts_with("job.toml:2: `sped`"));
//! ```

use std::fmt;

use serde::de::DeserializeOwned;
use toml::Spanned;

/// An error located in an input file.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file the text came from.
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// Dotted key path (`servo.base.min`), when known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_located(f, &self.file, self.line, self.key.as_deref(), &self.message)
    }
}

/// Writes a located fault the way every input error of the toolkit reads:
/// ``file:line: `key`: what`` (line and key when known).
pub fn write_located(
    f: &mut fmt::Formatter<'_>,
    file: &str,
    line: Option<usize>,
    key: Option<&str>,
    what: &dyn fmt::Display,
) -> fmt::Result {
    write!(f, "{file}")?;
    if let Some(line) = line {
        write!(f, ":{line}")?;
    }
    if let Some(key) = key {
        write!(f, ": `{key}`")?;
    }
    write!(f, ": {what}")
}

impl std::error::Error for InputError {}

/// A dotted key as written (`"min"`, ` servo . base `) in its bare form (`min`,
/// `servo.base`).
fn bare(key: &str) -> String {
    key.split('.')
        .map(|part| {
            part.trim()
                .trim_matches(|c| c == '"' || c == '\'')
                .to_string()
        })
        .collect::<Vec<_>>()
        .join(".")
}

/// Why `name` cannot name a thing in messages, tables and program labels (an object, a
/// box), or `None`: it must not be empty (or blank), nor hold control characters (a
/// newline would split the line it is written on).
pub fn bad_label(name: &str) -> Option<&'static str> {
    if name.trim().is_empty() {
        Some("must not be empty")
    } else if name.chars().any(char::is_control) {
        Some("must not hold control characters (a newline, a tab)")
    } else {
        None
    }
}

/// Why `name` cannot name a job (its reports directory is named after it), or `None`:
/// it must not be empty, nor hold control characters or path separators, nor be `.` or
/// `..`.
pub fn bad_name(name: &str) -> Option<&'static str> {
    if let Some(why) = bad_label(name) {
        Some(why)
    } else if name.contains(['/', '\\']) || name == "." || name == ".." {
        Some("must not hold `/` or `\\` or be `.` or `..` (it names the reports directory)")
    } else {
        None
    }
}

/// A TOML text and the name of the file it came from.
#[derive(Debug, Clone, Copy)]
pub struct Source<'a> {
    /// The text.
    pub text: &'a str,
    /// The file name used in errors.
    pub file: &'a str,
}

impl<'a> Source<'a> {
    /// Wraps a text.
    pub fn new(text: &'a str, file: &'a str) -> Source<'a> {
        Source { text, file }
    }

    /// Deserialises the whole text; a syntax or schema error (unknown key, missing key,
    /// wrong type) comes back located.
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, InputError> {
        toml::from_str(self.text).map_err(|e| InputError {
            file: self.file.to_string(),
            line: e.span().map(|s| self.line_of(s.start)),
            key: e.span().and_then(|s| self.key_at(s.start)),
            message: e.message().trim().to_string(),
        })
    }

    /// 1-based line of a byte offset.
    pub fn line_of(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// The dotted key whose line holds `offset`: the nearest `[table]` header above,
    /// joined with the key left of `=` on that line (just the table on a header line).
    pub fn key_at(&self, offset: usize) -> Option<String> {
        let end = offset.min(self.text.len());
        let start = self.text[..end].rfind('\n').map_or(0, |i| i + 1);
        let line = self.text[start..].lines().next().unwrap_or("");
        // `[a.b]` or `[[a]]`, possibly followed by a comment; quotes around parts dropped.
        let header = |l: &str| {
            let inner = l.trim().strip_prefix('[')?;
            let inner = inner.strip_prefix('[').unwrap_or(inner);
            let end = inner.find(']')?;
            Some(bare(&inner[..end]))
        };
        if let Some(t) = header(line) {
            return Some(t);
        }
        let table = self.text[..start].lines().rev().find_map(header);
        let key = line
            .split_once('=')
            .map(|(k, _)| bare(k))
            .filter(|k| !k.starts_with('#') && !k.is_empty());
        match (table, key) {
            (Some(t), Some(k)) => Some(format!("{t}.{k}")),
            (None, Some(k)) => Some(k),
            (t, None) => t,
        }
    }

    /// The number at `key`, if it is finite and `ok` holds; otherwise an error located
    /// there saying it must be `what`.
    pub fn number(
        &self,
        key: &str,
        v: &Spanned<f64>,
        ok: impl Fn(f64) -> bool,
        what: &str,
    ) -> Result<f64, InputError> {
        let x = *v.get_ref();
        if x.is_finite() && ok(x) {
            Ok(x)
        } else {
            Err(self.error_at(key, v, format!("must be {what}, got {x:?}")))
        }
    }

    /// [`Source::number`] for an optional key, `default` when it is absent.
    pub fn optional_number(
        &self,
        key: &str,
        v: &Option<Spanned<f64>>,
        default: f64,
        ok: impl Fn(f64) -> bool,
        what: &str,
    ) -> Result<f64, InputError> {
        v.as_ref()
            .map_or(Ok(default), |v| self.number(key, v, ok, what))
    }

    /// An error at a spanned value, with the given dotted key.
    pub fn error_at<T>(
        &self,
        key: &str,
        at: &Spanned<T>,
        message: impl Into<String>,
    ) -> InputError {
        InputError {
            file: self.file.to_string(),
            line: Some(self.line_of(at.span().start)),
            key: Some(key.to_string()),
            message: message.into(),
        }
    }
}

/// A point or vector in an input file: exactly three numbers (`[x, y, z]`). An array of
/// any other length, or with an element that is not a number, is refused, where a plain
/// `[f64; 3]` would ignore extra elements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vec3(pub [f64; 3]);

impl<'de> serde::Deserialize<'de> for Vec3 {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Vec3, D::Error> {
        struct Three;
        impl<'de> serde::de::Visitor<'de> for Three {
            type Value = Vec3;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an array of exactly three numbers [x, y, z]")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec3, A::Error> {
                let mut v = [0.0; 3];
                for (i, slot) in v.iter_mut().enumerate() {
                    *slot = seq
                        .next_element::<f64>()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                // Count what is left, whatever its type, to say how long the array was.
                let mut n = 3;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    n += 1;
                }
                if n > 3 {
                    return Err(serde::de::Error::invalid_length(n, &self));
                }
                Ok(Vec3(v))
            }
        }
        d.deserialize_seq(Three)
    }
}

/// The largest input text file read \[bytes\]: 64 MiB (a task, a job, a scene, an arm
/// description, a measurements file or a program of more than a million keyframes fit).
pub const MAX_INPUT_BYTES: u64 = 64 << 20;
/// The largest map file read \[bytes\]: 1 GiB (the finest map the limits allow, 4 million
/// cells of about 200 bytes, fits).
pub const MAX_MAP_BYTES: u64 = 1 << 30;

/// Reads a text file of at most [`MAX_INPUT_BYTES`] ([`read_text_capped`]).
pub fn read_text(path: &std::path::Path) -> std::io::Result<String> {
    read_text_capped(path, MAX_INPUT_BYTES)
}

/// Reads a text file of at most `limit` bytes. A longer one (or an endless one, such as
/// `/dev/zero`) is an [`std::io::ErrorKind::InvalidData`] error, "file too large (limit
/// … MiB)", after reading one byte past the limit and nothing more. A file that is not
/// UTF-8 is an [`std::io::ErrorKind::InvalidData`] error that names the line and column
/// of the first byte that is not, so the user can find it (the standard library's error
/// says only "stream did not contain valid UTF-8").
pub fn read_text_capped(path: &std::path::Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("file too large (limit {} MiB)", limit >> 20),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let at = e.utf8_error().valid_up_to();
        let before = &bytes[..at];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let line_start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        // Characters before the bad byte on its line (the part before it is valid UTF-8).
        let column = String::from_utf8_lossy(&before[line_start..])
            .chars()
            .count()
            + 1;
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text: line {line}, column {column} holds the byte 0x{:02x}",
                bytes[at]
            ),
        )
    })
}
