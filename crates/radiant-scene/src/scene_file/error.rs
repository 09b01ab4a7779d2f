//! Scene-file errors that name the file, the line, the column and the field, and suggest the
//! nearest valid name.

use std::fmt;
use std::ops::Range;

use thiserror::Error;
use toml::de::{DeTable, DeValue};

/// Where in a scene file something went wrong, and what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file's name, as given to the parser.
    pub file: String,
    /// 1-based line, if known.
    pub line: Option<usize>,
    /// 1-based column (in characters), if known.
    pub column: Option<usize>,
    /// The dotted path of the offending field, such as `materials.red.kd` or `lights[2].angle`.
    /// Empty for the document as a whole.
    pub field: String,
    /// What is wrong.
    pub message: String,
    /// The nearest valid name, for a misspelt field, variant or reference.
    pub suggestion: Option<String>,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(col) = self.column {
                write!(f, ":{col}")?;
            }
        }
        write!(f, ": ")?;
        if !self.field.is_empty() {
            write!(f, "`{}`: ", self.field)?;
        }
        write!(f, "{}", self.message)?;
        if let Some(s) = &self.suggestion {
            write!(f, " (did you mean `{s}`?)")?;
        }
        Ok(())
    }
}

/// Why a scene file could not be loaded.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read the scene file: {source}")]
    Io {
        /// The file's path.
        file: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("{0}")]
    Syntax(Box<Diagnostic>),
    /// The TOML is well formed but does not describe a valid scene: an unknown or missing
    /// field, a wrong type, a value out of range, or a reference to something that does not
    /// exist.
    #[error("{0}")]
    Invalid(Box<Diagnostic>),
}

impl SceneError {
    /// The diagnostic, for syntax and validation errors.
    pub fn diagnostic(&self) -> Option<&Diagnostic> {
        match self {
            SceneError::Io { .. } => None,
            SceneError::Syntax(d) | SceneError::Invalid(d) => Some(d),
        }
    }
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// One step of a field path (a table key or an array index), as an error names a field: not
/// the tracers' ray `Segment`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum PathStep {
    Key(String),
    Index(usize),
}

pub(crate) fn format_path(path: &[PathStep]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            PathStep::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            PathStep::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// The span of the value at `path` in the parsed document, or of its deepest existing
/// ancestor. For a missing key, the span of the table that should hold it.
pub(crate) fn span_of(
    root: &DeTable<'_>,
    path: &[PathStep],
    key_span: bool,
) -> Option<Range<usize>> {
    let mut table = root;
    let mut best: Option<Range<usize>> = None;
    let mut value: Option<&DeValue<'_>> = None;
    for (i, seg) in path.iter().enumerate() {
        let last = i + 1 == path.len();
        match (seg, value) {
            (PathStep::Key(k), None) | (PathStep::Key(k), Some(DeValue::Table(_))) => {
                if let Some(DeValue::Table(t)) = value {
                    table = t;
                }
                let (key, v) = table.get_key_value(k.as_str())?;
                best = Some(if last && key_span {
                    key.span()
                } else {
                    v.span()
                });
                value = Some(v.get_ref());
            }
            (PathStep::Index(n), Some(DeValue::Array(a))) => {
                let v = a.get(*n)?;
                best = Some(v.span());
                value = Some(v.get_ref());
            }
            _ => break,
        }
    }
    best
}

/// The candidate nearest to `word` by edit distance, if it is near enough to be a plausible
/// typo.
pub(crate) fn nearest<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let (best, distance) = candidates
        .into_iter()
        .map(|c| {
            (
                c,
                strsim::damerau_levenshtein(&word.to_lowercase(), &c.to_lowercase()),
            )
        })
        .min_by_key(|&(_, d)| d)?;
    let len = word.chars().count();
    let near = (distance <= 2 || distance * 3 <= len) && distance < len;
    (near && distance > 0).then(|| best.to_string())
}

/// Extracts the backticked names from a serde message such as
/// "unknown field `kdd`, expected one of `ka`, `kd`".
pub(crate) fn suggestion_from_serde(message: &str) -> Option<String> {
    let rest = message
        .strip_prefix("unknown field ")
        .or_else(|| message.strip_prefix("unknown variant "))?;
    let mut ticks = rest.split('`').skip(1).step_by(2);
    let word = ticks.next()?;
    let expected_part = rest.split_once("expected")?.1;
    let expected: Vec<&str> = expected_part.split('`').skip(1).step_by(2).collect();
    nearest(word, expected)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_characters() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        let off = text.find('=').unwrap();
        assert_eq!(line_column(text, off), (1, 3));
        let off = text.rfind('=').unwrap();
        assert_eq!(line_column(text, off), (2, 4));
    }

    #[test]
    fn suggestions() {
        let m = "unknown field `kdd`, expected one of `ka`, `kd`, `ks`, `shininess`";
        assert_eq!(suggestion_from_serde(m).as_deref(), Some("kd"));
        let m = "unknown variant `icosfere`, expected one of `uv-sphere`, `icosphere`";
        assert_eq!(suggestion_from_serde(m).as_deref(), Some("icosphere"));
        let m = "unknown field `zzzzzzzz`, expected `ka` or `kd`";
        assert_eq!(suggestion_from_serde(m), None);
    }
}
