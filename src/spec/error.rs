//! Errors of the spec loader, each located in the file.
//!
//! Every message reads `error: FILE:LINE:COLUMN: what is wrong; expected what`, so that the
//! reader knows where to look and what to write there. Errors of the TOML crate (syntax, unknown
//! key, missing key, wrong type) are rewritten into that form by [`from_toml`], which also names
//! the table the error is in (`[[springs]] #2`, `[parameters] m_s`, ...).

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
    #[error("error: {}: cannot read the file: {source}; expected a readable file", path.display())]
    Read {
        /// The path as given.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML, or does not have the shape of a spec: syntax error, unknown
    /// key, missing key, value of the wrong type.
    #[error("error: {location}: {message}")]
    Toml {
        /// Where.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// A declared name is not an identifier, or is reserved by a target language.
    #[error("error: {location}: {message}")]
    Name {
        /// Where the name is (the offending character, if one is).
        location: Location,
        /// The name as written.
        name: String,
        /// What is wrong; expected what.
        message: String,
    },
    /// A name is declared twice.
    #[error("error: {location}: {message}")]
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
    #[error("error: {location}: {message}")]
    Value {
        /// Where the value is.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// A size limit is exceeded (too many coordinates, too long an expression, too large a file).
    #[error("error: {location}: {message}")]
    Limit {
        /// Where.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// The parts of the spec do not fit together (no coordinates, a generalized force on
    /// something that is not a coordinate, ...).
    #[error("error: {location}: {message}")]
    Structure {
        /// Where.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// A located error raised by another module (e.g. a parse error in an expression string);
    /// made with [`SpecError::at`].
    #[error("error: {location}: {message}")]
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
    /// assert_eq!(error.to_string(), "error: car.toml:1:10: unexpected end of expression; expected an operand");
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
            | SpecError::At { location, .. } => Some(location),
        }
    }

    /// The message without the `error: FILE:LINE:COLUMN: ` prefix.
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
    "equations",
];

/// One step of a path into the TOML tree.
#[derive(Debug, Clone, PartialEq)]
enum Step {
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
    let location = source.location(span.start);
    let raw = error.message().trim();
    // Empty spans at the very start are what the TOML crate gives for document-level errors.
    let path = match tree {
        Some(tree) if !(span.start == 0 && span.end == 0) => path_at(tree, &span),
        _ => Vec::new(),
    };
    let message = rewrite(raw, &path, &source.text()[span.clone()], top_level_keys);
    SpecError::Toml { location, message }
}

/// The message of a TOML error in the `what is wrong; expected what` form.
fn rewrite(raw: &str, path: &[Step], spanned_text: &str, top_level_keys: &[&str]) -> String {
    if let Some(rest) = raw.strip_prefix("unknown field `") {
        let (key, expected) = rest.split_once('`').unwrap_or((rest, ""));
        let table = parent_if_last_is(path, key);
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
        if !table.is_empty() && top_level_keys.contains(&key) {
            message.push_str(&format!(
                " — `{key}` is a top-level key: TOML puts every `key = value` after a [table] \
                 header into that table, so write `{key} = ...` before the first header, or \
                 write it as a [[{key}]] or [{key}] table"
            ));
        }
        return message;
    }
    if let Some(rest) = raw.strip_prefix("missing field `") {
        let key = rest.split_once('`').map_or(rest, |(key, _)| key);
        let table = describe(path);
        return match (path.is_empty(), key) {
            (true, "model") => "missing the [model] table; expected a [model] table with at \
                                least `name = \"...\"`"
                .to_string(),
            (true, "coordinates") => "missing the coordinates; expected at least one \
                                      [[coordinates]] table with `name = \"...\"`"
                .to_string(),
            (true, "equations") => "missing the equations; expected at least one \
                                    [[equations]] table"
                .to_string(),
            (true, "source") => {
                "missing the [source] table; expected a [source] table with `title = \"...\"`"
                    .to_string()
            }
            _ => format!("missing required key `{key}` in {table}; expected `{key} = ...` there"),
        };
    }
    for prefix in ["invalid type: ", "invalid value: ", "invalid length "] {
        if let Some(rest) = raw.strip_prefix(prefix) {
            let (found, expected) = rest.rsplit_once(", expected ").unwrap_or((rest, ""));
            let what = match path.split_last() {
                Some((Step::Key(key), parent)) => format!("`{key}` in {}", describe(parent)),
                Some((Step::Index(_), _)) => describe(path),
                None => "the value".to_string(),
            };
            let problem = prefix.trim_end_matches([' ', ':']);
            return format!(
                "{problem} for {what}: found {found}; expected {}",
                plain_expected(expected)
            );
        }
    }
    if raw == "duplicate key" {
        return format!(
            "duplicate key `{}` in {}; expected each key at most once in a table",
            spanned_text.trim(),
            describe(parent_if_last_is(path, spanned_text.trim()))
        );
    }
    // Everything else is a syntax error of the TOML parser, e.g. "extra assignment between
    // key-value pairs, expected value".
    let (what, expected) = match raw.split_once(", expected ") {
        Some((what, expected)) => (what.to_string(), expected.to_string()),
        None => (raw.to_string(), "valid TOML".to_string()),
    };
    let what = what.lines().next().unwrap_or("").trim().to_string();
    format!("TOML syntax error: {what}; expected {}", expected.trim())
}

/// The path without its last step, if the last step is the key `key`.
fn parent_if_last_is<'p>(path: &'p [Step], key: &str) -> &'p [Step] {
    match path.split_last() {
        Some((Step::Key(last), parent)) if last == key => parent,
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
fn describe(path: &[Step]) -> String {
    let Some((Step::Key(first), rest)) = path.split_first() else {
        return "the top level of the file".to_string();
    };
    let mut out;
    let mut rest = rest;
    if ARRAYS_OF_TABLES.contains(&first.as_str()) {
        out = format!("[[{first}]]");
        if let Some((Step::Index(i), tail)) = rest.split_first() {
            out.push_str(&format!(" #{}", i + 1));
            rest = tail;
        }
    } else {
        out = format!("[{first}]");
    }
    let mut dotted = String::new();
    for step in rest {
        match step {
            Step::Key(key) => {
                if !dotted.is_empty() {
                    dotted.push('.');
                }
                dotted.push_str(key);
            }
            Step::Index(i) => dotted.push_str(&format!("[{i}]")),
        }
    }
    if !dotted.is_empty() {
        out.push(' ');
        out.push_str(&dotted);
    }
    out
}

/// The deepest path in the tree whose key or value span contains `span`.
fn path_at(tree: &DeTable<'_>, span: &std::ops::Range<usize>) -> Vec<Step> {
    let mut best = (Vec::new(), usize::MAX);
    let mut path = Vec::new();
    walk_table(tree, span, &mut path, &mut best);
    best.0
}

fn contains(outer: &std::ops::Range<usize>, inner: &std::ops::Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end && outer.start < outer.end
}

/// Records `path` as the best match if it is deeper (or as deep and tighter) than the best so far.
fn consider(path: &[Step], width: usize, best: &mut (Vec<Step>, usize)) {
    if path.len() > best.0.len() || (path.len() == best.0.len() && width < best.1) {
        *best = (path.to_vec(), width);
    }
}

fn walk_table(
    table: &DeTable<'_>,
    span: &std::ops::Range<usize>,
    path: &mut Vec<Step>,
    best: &mut (Vec<Step>, usize),
) {
    for (key, value) in table {
        path.push(Step::Key(key.get_ref().to_string()));
        for candidate in [key.span(), value.span()] {
            if contains(&candidate, span) {
                consider(path, candidate.len(), best);
            }
        }
        walk_value(value.get_ref(), span, path, best);
        path.pop();
    }
}

fn walk_value(
    value: &DeValue<'_>,
    span: &std::ops::Range<usize>,
    path: &mut Vec<Step>,
    best: &mut (Vec<Step>, usize),
) {
    match value {
        DeValue::Table(table) => walk_table(table, span, path, best),
        DeValue::Array(array) => {
            for (i, item) in array.iter().enumerate() {
                path.push(Step::Index(i));
                if contains(&item.span(), span) {
                    consider(path, item.span().len(), best);
                }
                walk_value(item.get_ref(), span, path, best);
                path.pop();
            }
        }
        _ => {}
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

/// Levenshtein distance, in characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut current = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != *cb);
            current.push(substitution.min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_single_edits() {
        assert_eq!(edit_distance("stifness", "stiffness"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(
            closest("stifness", &["name", "stiffness"]),
            Some("stiffness")
        );
        assert_eq!(closest("xyz", &["name", "stiffness"]), None);
    }

    #[test]
    fn paths_read_like_the_format() {
        let key = |k: &str| Step::Key(k.to_string());
        assert_eq!(describe(&[]), "the top level of the file");
        assert_eq!(describe(&[key("model")]), "[model]");
        assert_eq!(
            describe(&[key("springs"), Step::Index(1)]),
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
        assert_eq!(error.to_string(), "error: a.toml:3:7: bad; expected good");
        assert_eq!(error.location(), Some(&location));
        assert_eq!(error.message(), "bad; expected good");
    }
}
