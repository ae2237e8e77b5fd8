//! Why a course file was rejected, where (field path and line), and how lines are found.

use std::fmt;
use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// What kind of problem a [`CourseError`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The file could not be read.
    Io,
    /// Not TOML.
    Syntax,
    /// TOML, but not the schema: an unknown key, a missing field, a wrong type or an unknown
    /// name (robot kind, shape).
    Schema,
    /// Schema-valid, but a value is impossible (negative size, NaN, goal inside an obstacle…).
    Invalid,
}

/// A rejected course file: nothing of it is used.
#[derive(Clone, Debug, PartialEq)]
pub struct CourseError {
    /// What kind of problem.
    pub kind: ErrorKind,
    /// The file's name as given to [`crate::load`] (or `<string>`).
    pub file: String,
    /// Path of the offending field, e.g. `obstacles[2].radius_m` (empty: the whole file).
    pub field: String,
    /// 1-based line of the offending field (or of the table it is missing from), when known.
    pub line: Option<usize>,
    /// Why, in words.
    pub reason: String,
}

impl fmt::Display for CourseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if !self.field.is_empty() {
            write!(f, ": {}", self.field)?;
        }
        write!(f, ": {}", self.reason)
    }
}

impl std::error::Error for CourseError {}

/// One step of a field path.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Seg {
    /// A table key.
    Key(&'static str),
    /// An array index.
    Index(usize),
}

/// A field path being built during validation.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct FieldPath(pub Vec<Seg>);

impl FieldPath {
    pub fn key(&self, k: &'static str) -> FieldPath {
        let mut p = self.clone();
        p.0.push(Seg::Key(k));
        p
    }
    pub fn index(&self, i: usize) -> FieldPath {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (n, s) in self.0.iter().enumerate() {
            match s {
                Seg::Key(k) if n == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

/// Where the values of a parsed file are: toml's span of every key and value, kept to give
/// semantic errors a line.
pub(crate) struct Spans<'i> {
    text: &'i str,
    root: Option<DeTable<'i>>,
}

impl<'i> Spans<'i> {
    pub fn new(text: &'i str) -> Self {
        Spans {
            text,
            root: DeTable::parse(text).ok().map(|t| t.into_inner()),
        }
    }

    /// The span of the deepest value of `path` present in the file (a defaulted field points at
    /// its table).
    pub fn span_of(&self, path: &FieldPath) -> Option<Range<usize>> {
        let root = self.root.as_ref()?;
        let mut best: Option<Range<usize>> = None;
        let mut table = Some(root);
        let mut value: Option<&DeValue<'i>> = None;
        for seg in &path.0 {
            let next = match (seg, table, value) {
                (Seg::Key(k), Some(t), _) => t.get(*k).map(|v| {
                    // Prefer the key's own line for a table (its header), the value for a scalar.
                    let span = t
                        .get_key_value(*k)
                        .map(|(key, v)| {
                            if v.get_ref().is_table() {
                                key.span()
                            } else {
                                v.span()
                            }
                        })
                        .unwrap_or_else(|| v.span());
                    (span, v.get_ref())
                }),
                (Seg::Index(i), _, Some(DeValue::Array(a))) => {
                    a.get(*i).map(|v| (v.span(), v.get_ref()))
                }
                _ => None,
            };
            let Some((span, v)) = next else { break };
            best = Some(span);
            value = Some(v);
            table = v.as_table();
        }
        best
    }

    /// 1-based line of byte `offset`.
    pub fn line_of(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// The line of `path` in the file.
    pub fn line(&self, path: &FieldPath) -> Option<usize> {
        self.span_of(path).map(|s| self.line_of(s.start))
    }
}
