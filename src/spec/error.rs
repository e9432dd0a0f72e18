//! Errors of the spec loader, each located in the file.
//!
//! Every message reads `FILE:LINE:COLUMN: what is wrong; expected what` (the command line
//! prints it after `error: `), so that the reader knows where to look and what to write
//! there. Errors of the TOML crate (syntax, unknown key, missing key, wrong type) are
//! rewritten into that form by [`from_toml`], which also names the table the error is in
//! (`[[springs]] #2`, `[parameters] m_s`, ...).

use std::ops::Range;
use std::path::PathBuf;

use toml::de::{DeTable, DeValue};

use super::source::{Location, SourceText};

/// An error in a spec file (or in a file it refers to).
///
/// Every variant but [`SpecError::Read`] carries the [`Location`] of the problem;
/// [`SpecError::location`] returns it.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The file could not be read.
    #[error("{}: cannot read the file: {source}; expected a readable file", path.display())]
    Read {
        /// The path as given.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML, or does not have the shape of a spec: syntax error, unknown
    /// key, missing key, value of the wrong type.
    #[error("{location}: {message}")]
    Toml {
        /// Where.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// A declared name is not an identifier, or is reserved by a target language.
    #[error("{location}: {message}")]
    Name {
        /// Where the name is (the offending character, if one is).
        location: Location,
        /// The name as written.
        name: String,
        /// What is wrong; expected what.
        message: String,
    },
    /// A name is declared twice.
    #[error("{location}: {message}")]
    Duplicate {
        /// The second occurrence.
        location: Location,
        /// The name.
        name: String,
        /// The first occurrence (boxed to keep the error small).
        first: Box<Location>,
        /// What is wrong; expected what.
        message: String,
    },
    /// A value is not allowed (a parameter that is not finite, or not positive when declared so).
    #[error("{location}: {message}")]
    Value {
        /// Where the value is.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// A size limit is exceeded (too many coordinates, too long an expression, too large a file).
    #[error("{location}: {message}")]
    Limit {
        /// Where.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// The parts of the spec do not fit together (no coordinates, a generalized force on
    /// something that is not a coordinate, ...).
    #[error("{location}: {message}")]
    Structure {
        /// Where.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// Text with a character no spec may hold: a control character other than tab and line
    /// breaks, a bidirectional control, a line or paragraph separator (`spec::text`).
    #[error("{location}: {message}")]
    Text {
        /// Where the character is.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// A located error raised by another module (e.g. a parse error in an expression string);
    /// made with [`SpecError::at`].
    #[error("{location}: {message}")]
    At {
        /// Where.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
}

impl SpecError {
    /// A located error with a free message, for modules that check the spec further (the
    /// expression parser, the mechanics). Write the message as `what is wrong; expected what`.
    ///
    /// ```
    /// use ridegen::spec::{SourceText, SpecError};
    /// let source = SourceText::new("car.toml", "x = \"a + \"\n");
    /// let offset = source.offset_in_string(4..10, 4);
    /// let error = SpecError::at(source.location(offset), "unexpected end of expression; expected an operand");
    /// assert_eq!(error.to_string(), "car.toml:1:10: unexpected end of expression; expected an operand");
    /// ```
    pub fn at(location: Location, message: impl Into<String>) -> Self {
        SpecError::At {
            location,
            message: message.into(),
        }
    }

    /// The location of the error, if it has one.
    pub fn location(&self) -> Option<&Location> {
        match self {
            SpecError::Read { .. } => None,
            SpecError::Toml { location, .. }
            | SpecError::Name { location, .. }
            | SpecError::Duplicate { location, .. }
            | SpecError::Value { location, .. }
            | SpecError::Limit { location, .. }
            | SpecError::Structure { location, .. }
            | SpecError::Text { location, .. }
            | SpecError::At { location, .. } => Some(location),
        }
    }

    /// The message without its `FILE:LINE:COLUMN: ` location.
    pub fn message(&self) -> String {
        match self {
            SpecError::Read { source, .. } => {
                format!("cannot read the file: {source}; expected a readable file")
            }
            SpecError::Toml { message, .. }
            | SpecError::Name { message, .. }
            | SpecError::Duplicate { message, .. }
            | SpecError::Value { message, .. }
            | SpecError::Limit { message, .. }
            | SpecError::Structure { message, .. }
            | SpecError::Text { message, .. }
            | SpecError::At { message, .. } => message.clone(),
        }
    }
}

/// The tables of a spec (and of a reference file) that are arrays of tables, written
/// `[[name]]`; the others are written `[name]`.
const ARRAYS_OF_TABLES: &[&str] = &[
    "coordinates",
    "controls",
    "disturbances",
    "masses",
    "inertias",
    "springs",
    "gravity",
    "dampers",
    "actuators",
    "performance_outputs",
    "measured_outputs",
    "metrics",
    "operating_points",
    "equations",
];

/// One step of a path into the TOML tree.
#[derive(Debug, Clone, PartialEq)]
enum PathStep {
    Key(String),
    Index(usize),
}

/// Rewrites an error of the TOML crate as a located [`SpecError::Toml`].
///
/// `tree` is the parsed document (possibly partial, after a syntax error); it is used to name the
/// table the error is in. `top_level_keys` are the keys the top level of the file accepts; a key
/// that belongs there but appears inside a table gets a hint.
pub(crate) fn from_toml(
    source: &SourceText,
    tree: Option<&DeTable<'_>>,
    error: &toml::de::Error,
    top_level_keys: &[&str],
) -> SpecError {
    let span = error.span().unwrap_or(0..0);
    let context = ErrorContext {
        source,
        tree,
        span: span.clone(),
        top_level_keys,
    };
    SpecError::Toml {
        location: source.location(span.start),
        message: context.rewrite(error.message().trim()),
    }
}

/// What [`from_toml`] knows about an error.
struct ErrorContext<'a> {
    source: &'a SourceText,
    tree: Option<&'a DeTable<'a>>,
    span: Range<usize>,
    top_level_keys: &'a [&'a str],
}

impl ErrorContext<'_> {
    /// The path of the innermost key (`Spans::Keys`) or value (`Spans::Values`) around the error.
    fn path(&self, spans: Spans) -> Vec<PathStep> {
        match self.tree {
            // Empty spans at the very start are what the TOML crate gives for document-level
            // errors.
            Some(tree) if self.span != (0..0) => path_at(tree, &self.span, spans),
            _ => Vec::new(),
        }
    }

    /// The text the error span covers.
    fn spanned_text(&self) -> &str {
        self.source
            .text()
            .get(self.span.clone())
            .unwrap_or("")
            .trim()
    }

    /// A hint if a step of the path (below the top level) is a top-level key: the classic
    /// mistake of writing `coordinates = [...]` after a `[table]` header.
    fn top_level_hint(&self, path: &[PathStep]) -> String {
        let misplaced = path.iter().skip(1).find_map(|step| match step {
            PathStep::Key(key) if self.top_level_keys.contains(&key.as_str()) => Some(key),
            _ => None,
        });
        match misplaced {
            Some(key) => {
                let tables = if ARRAYS_OF_TABLES.contains(&key.as_str()) {
                    format!("[[{key}]] tables")
                } else {
                    format!("a [{key}] table")
                };
                format!(
                    " — `{key}` is a top-level key: write `{key} = ...` before the first \
                     [table] header (after a header, TOML puts it into that table), or use \
                     {tables}"
                )
            }
            None => String::new(),
        }
    }

    /// The message of a TOML error in the `what is wrong; expected what` form.
    fn rewrite(&self, raw: &str) -> String {
        if let Some(rest) = raw.strip_prefix("unknown field `") {
            let (key, expected) = rest.split_once('`').unwrap_or((rest, ""));
            let path = self.path(Spans::Keys);
            let table = parent_if_last_is(&path, key);
            let allowed = backticked(expected);
            let mut message = format!("unknown key `{key}` in {}", describe(table));
            if allowed.is_empty() {
                message.push_str("; expected no keys here");
            } else {
                message.push_str("; expected one of: ");
                message.push_str(&allowed.join(", "));
                if let Some(close) = closest(key, &allowed) {
                    message.push_str(&format!(" (did you mean `{close}`?)"));
                }
            }
            message.push_str(&self.top_level_hint(&path));
            return message;
        }
        if let Some(rest) = raw.strip_prefix("missing field `") {
            let key = rest.split_once('`').map_or(rest, |(key, _)| key);
            let path = self.path(Spans::Values);
            return match (path.is_empty(), key) {
                (true, "model") => "missing the [model] table; expected a [model] table with \
                                    at least `name = \"...\"`"
                    .to_string(),
                (true, "coordinates") => "missing the coordinates; expected at least one \
                                          [[coordinates]] table with `name = \"...\"`"
                    .to_string(),
                (true, "equations") => "missing the equations; expected at least one \
                                        [[equations]] table"
                    .to_string(),
                (true, "source") => "missing the [source] table; expected a [source] table \
                                     with `title = \"...\"`"
                    .to_string(),
                _ => format!(
                    "missing required key `{key}` in {}; expected `{key} = ...` there{}",
                    describe(&path),
                    self.top_level_hint(&path)
                ),
            };
        }
        for (prefix, problem) in [
            ("invalid type: ", "wrong type"),
            ("invalid value: ", "invalid value"),
            ("invalid length ", "wrong length"),
        ] {
            if let Some(rest) = raw.strip_prefix(prefix) {
                let (found, expected) = rest.rsplit_once(", expected ").unwrap_or((rest, ""));
                let path = self.path(Spans::Values);
                let what = match path.split_last() {
                    Some((PathStep::Key(key), parent)) => {
                        format!("`{key}` in {}", describe(parent))
                    }
                    Some((PathStep::Index(_), _)) => describe(&path),
                    None => "the value".to_string(),
                };
                return format!(
                    "{problem} for {what}: found {found}; expected {}{}",
                    plain_expected(expected),
                    self.top_level_hint(&path)
                );
            }
        }
        // A value outside an enumeration (`role = "spring"`): serde says "unknown variant `x`,
        // expected `a` or `b`" (or "expected one of `a`, `b`, `c`").
        if let Some(rest) = raw.strip_prefix("unknown variant `") {
            let (value, expected) = rest.split_once('`').unwrap_or((rest, ""));
            let allowed = backticked(expected);
            let path = self.path(Spans::Values);
            let what = match path.split_last() {
                Some((PathStep::Key(key), parent)) => format!("`{key}` in {}", describe(parent)),
                _ => describe(&path),
            };
            let mut message = format!(
                "unknown value \"{value}\" for {what}; expected one of: {}",
                allowed
                    .iter()
                    .map(|a| format!("\"{a}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            if let Some(close) = closest(value, &allowed) {
                message.push_str(&format!(" (did you mean \"{close}\"?)"));
            }
            return message;
        }
        if raw == "duplicate key" {
            let key = self.spanned_text();
            let before = self.source.text().get(..self.span.start).unwrap_or("");
            let line_start = before.rfind('\n').map_or(0, |i| i + 1);
            let line = self.source.text()[line_start..]
                .lines()
                .next()
                .unwrap_or("")
                .trim_start();
            if line.starts_with('[') {
                return format!(
                    "duplicate table `{}`; expected each [table] header once (an array of \
                     tables is written [[{key}]] for every element)",
                    line.trim_end()
                );
            }
            return format!(
                "duplicate key `{key}` in {}; expected each key at most once in a table",
                header_before(self.source.text(), line_start)
            );
        }
        // Everything else is a syntax error of the TOML parser, e.g. "extra assignment between
        // key-value pairs, expected value".
        let (what, expected) = raw.split_once(", expected ").unwrap_or((raw, "valid TOML"));
        let what = what.lines().next().unwrap_or("").trim();
        format!("TOML syntax error: {what}; expected {}", expected.trim())
    }
}

/// The last `[table]` or `[[table]]` header before byte `offset`, or the top level.
fn header_before(text: &str, offset: usize) -> String {
    text[..offset]
        .lines()
        .rev()
        .map(str::trim)
        .find(|line| line.starts_with('['))
        .map_or("the top level of the file".to_string(), |line| {
            line.split('#').next().unwrap_or(line).trim().to_string()
        })
}

/// The path without its last step, if the last step is the key `key`.
fn parent_if_last_is<'p>(path: &'p [PathStep], key: &str) -> &'p [PathStep] {
    match path.split_last() {
        Some((PathStep::Key(last), parent)) if last == key => parent,
        _ => path,
    }
}

/// The words between backticks in `text`.
fn backticked(text: &str) -> Vec<&str> {
    text.split('`').skip(1).step_by(2).collect()
}

/// serde's "expected" phrases in words a spec writer uses.
fn plain_expected(expected: &str) -> String {
    let expected = expected.trim();
    match expected {
        "f64" | "f32" | "a float" => "a number".to_string(),
        "i64" | "u64" | "i32" | "u32" | "usize" | "an integer" => "an integer".to_string(),
        "a string" => "a string in quotes".to_string(),
        "a boolean" => "true or false".to_string(),
        "a sequence" => "an array [...] (or [[...]] tables)".to_string(),
        "a map" => "a table".to_string(),
        "" => "another value".to_string(),
        _ if expected.starts_with("struct ") => "a table".to_string(),
        _ => expected.to_string(),
    }
}

/// A path in the words of the spec format: `[model]`, `[[springs]] #2`, `[parameters] m_s`.
fn describe(path: &[PathStep]) -> String {
    let Some((PathStep::Key(first), rest)) = path.split_first() else {
        return "the top level of the file".to_string();
    };
    let mut out;
    let mut rest = rest;
    if ARRAYS_OF_TABLES.contains(&first.as_str()) {
        out = format!("[[{first}]]");
        if let Some((PathStep::Index(i), tail)) = rest.split_first() {
            out.push_str(&format!(" #{}", i + 1));
            rest = tail;
        }
    } else {
        out = format!("[{first}]");
    }
    let mut dotted = String::new();
    for step in rest {
        match step {
            PathStep::Key(key) => {
                if !dotted.is_empty() {
                    dotted.push('.');
                }
                dotted.push_str(key);
            }
            PathStep::Index(i) => dotted.push_str(&format!("[{i}]")),
        }
    }
    if !dotted.is_empty() {
        out.push(' ');
        out.push_str(&dotted);
    }
    out
}

/// Which spans of the tree [`path_at`] matches against.
#[derive(Clone, Copy, PartialEq)]
enum Spans {
    /// Spans of keys: the path ends with the key the error points at.
    Keys,
    /// Spans of values (tables, array elements, scalars).
    Values,
}

/// The deepest path in the tree whose key or value span (as `spans` says) contains `span`.
fn path_at(tree: &DeTable<'_>, span: &Range<usize>, spans: Spans) -> Vec<PathStep> {
    let mut walk = Walk {
        span,
        spans,
        path: Vec::new(),
        best: (Vec::new(), usize::MAX),
    };
    walk.table(tree);
    walk.best.0
}

/// The state of [`path_at`].
struct Walk<'s> {
    span: &'s Range<usize>,
    spans: Spans,
    path: Vec<PathStep>,
    /// The best path so far and the width of its span.
    best: (Vec<PathStep>, usize),
}

impl Walk<'_> {
    /// Records the current path if `candidate` contains the error span and the path is deeper
    /// (or as deep and tighter) than the best so far.
    fn consider(&mut self, candidate: Range<usize>, kind: Spans) {
        let contains = candidate.start <= self.span.start
            && self.span.end <= candidate.end
            && candidate.start < candidate.end;
        let better = self.path.len() > self.best.0.len()
            || (self.path.len() == self.best.0.len() && candidate.len() < self.best.1);
        if kind == self.spans && contains && better {
            self.best = (self.path.clone(), candidate.len());
        }
    }

    fn table(&mut self, table: &DeTable<'_>) {
        for (key, value) in table {
            self.path.push(PathStep::Key(key.get_ref().to_string()));
            self.consider(key.span(), Spans::Keys);
            self.consider(value.span(), Spans::Values);
            self.value(value.get_ref());
            self.path.pop();
        }
    }

    fn value(&mut self, value: &DeValue<'_>) {
        match value {
            DeValue::Table(table) => self.table(table),
            DeValue::Array(array) => {
                for (i, item) in array.iter().enumerate() {
                    self.path.push(PathStep::Index(i));
                    self.consider(item.span(), Spans::Values);
                    self.value(item.get_ref());
                    self.path.pop();
                }
            }
            _ => {}
        }
    }
}

/// The candidate closest to `word` by edit distance, if it is close enough to be a typo.
pub(crate) fn closest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .iter()
        .map(|c| (edit_distance(word, c), *c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// Edit distance in characters, counting an insertion, a deletion, a substitution or a swap of
/// two neighbours as one edit (optimal string alignment).
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    // d[i][j]: distance between a[..i] and b[..j].
    let mut d = vec![vec![0; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    d[0] = (0..=b.len()).collect();
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[a.len()][b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_single_edits() {
        assert_eq!(edit_distance("stifness", "stiffness"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("lsh", "lhs"), 1);
        assert_eq!(
            closest("stifness", &["name", "stiffness"]),
            Some("stiffness")
        );
        assert_eq!(closest("xyz", &["name", "stiffness"]), None);
    }

    #[test]
    fn paths_read_like_the_format() {
        let key = |k: &str| PathStep::Key(k.to_string());
        assert_eq!(describe(&[]), "the top level of the file");
        assert_eq!(describe(&[key("model")]), "[model]");
        assert_eq!(
            describe(&[key("springs"), PathStep::Index(1)]),
            "[[springs]] #2"
        );
        assert_eq!(
            describe(&[key("parameters"), key("m_s"), key("value")]),
            "[parameters] m_s.value"
        );
    }

    #[test]
    fn at_builds_a_located_message() {
        let location = Location {
            file: "a.toml".into(),
            line: 3,
            column: 7,
        };
        let error = SpecError::at(location.clone(), "bad; expected good");
        assert_eq!(error.to_string(), "a.toml:3:7: bad; expected good");
        assert_eq!(error.location(), Some(&location));
        assert_eq!(error.message(), "bad; expected good");
    }
}
