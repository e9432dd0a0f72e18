//! The controllers of `ridegen simulate --controllers FILE`: [`read_controllers`].
//!
//! The file is JSON in the layout the synthesis writes:
//!
//! ```json
//! { "state_feedback":  { "K": [[...], ...], "gamma": 0.5 },
//!   "output_feedback": { "Ac": [[...]], "Bc": [[...]], "Cc": [[...]], "Dc": [[...]] } }
//! ```
//!
//! either key optional, matrices as arrays of rows, in the model's units and orders (states
//! x = [q; q̇], controls, measured outputs as in the spec). Several formulations may be given
//! as `{ "formulations": { "paper": { ... }, "realizable": { ... } } }`; each loop is then
//! named `state feedback (paper)` and so on.
//!
//! Every error names the place in the file as `FILE:LINE:COLUMN` (the value that is wrong, or
//! the object that lacks a key), as the spec's errors do: the text is checked as JSON by
//! `serde_json` (which also bounds its nesting), then walked in the syntax tree of
//! `jsonc_parser` (strict JSON), whose nodes carry their byte ranges.

use super::CliError;
use crate::control::Controller;
use crate::mechanics::Derivation;
use crate::spec::SourceText;
use crate::wording::count;
use jsonc_parser::ast::{Array, Object, Value};
use jsonc_parser::common::Ranged;
use nalgebra::DMatrix;
use std::path::Path;

/// A controller read from a file, with the γ the file states (if any).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct NamedController {
    /// Loop name.
    pub name: String,
    /// The controller.
    pub controller: Controller,
    /// γ as stated by the file.
    pub gamma: Option<f64>,
}

/// A controller as read, with the byte offset of each of its matrices in the file.
struct Read {
    controller: NamedController,
    /// (`K`, `Ac`, …, offset of its value).
    matrices: Vec<(&'static str, usize)>,
    /// The offset of the controller's object, for an error that no one matrix explains.
    at: usize,
}

/// The controllers of the file at `path`, checked against the derivation's dimensions.
pub(crate) fn read_controllers(
    derivation: &Derivation,
    path: &Path,
) -> Result<Vec<NamedController>, CliError> {
    let file = path.display().to_string();
    let bytes = crate::spec::read_input_file(path, crate::spec::MAX_FILE_BYTES)
        .map_err(|e| CliError::Input(format!("{file}: cannot read the controllers file: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let source = SourceText::new(file.as_str(), String::from_utf8_lossy(e.as_bytes()));
        CliError::Input(format!(
            "{}: the controllers file is not UTF-8 ({}); expected JSON text",
            source.location(e.utf8_error().valid_up_to()),
            e.utf8_error()
        ))
    })?;
    // serde_json first: strict JSON, with its messages and its bound on nesting (128 levels,
    // which a `Value` enforces and `IgnoredAny` does not): the tree below is built
    // recursively.
    serde_json::from_str::<serde_json::Value>(&text).map_err(|e| {
        CliError::Input(format!(
            "{file}:{}:{}: not valid JSON: {e}",
            e.line().max(1),
            e.column().max(1)
        ))
    })?;
    let source = SourceText::new(file.as_str(), text.as_str());
    let strict = jsonc_parser::ParseOptions {
        allow_comments: false,
        allow_loose_object_property_names: false,
        allow_trailing_commas: false,
        allow_missing_commas: false,
        allow_single_quoted_strings: false,
        allow_hexadecimal_numbers: false,
        allow_unary_plus_numbers: false,
        allow_bare_decimal_point_numbers: false,
        allow_non_finite_numbers: false,
        allow_extended_string_escapes: false,
    };
    let parsed = jsonc_parser::parse_to_ast(&text, &Default::default(), &strict).map_err(|e| {
        located(
            &source,
            e.range().start,
            format!("not valid JSON: {}", e.kind()),
        )
    })?;
    let Some(value) = parsed.value else {
        return Err(located(
            &source,
            0,
            "the file is empty; expected a JSON object".into(),
        ));
    };
    parse(&value, &source)?
        .into_iter()
        .map(|c| fit(derivation, c, &source))
        .collect()
}

/// An input error at byte `offset` of the file.
fn located(source: &SourceText, offset: usize, message: String) -> CliError {
    CliError::Input(format!("{}: {message}", source.location(offset)))
}

/// Parses the whole file.
fn parse(value: &Value, source: &SourceText) -> Result<Vec<Read>, CliError> {
    let Value::Object(object) = value else {
        return Err(located(
            source,
            value.start(),
            format!(
                "the file holds {}; expected a JSON object with `state_feedback` and/or \
                 `output_feedback`",
                kind(value)
            ),
        ));
    };
    let mut out = Vec::new();
    if let Some(formulations) = object.get("formulations") {
        let Value::Object(formulations) = &formulations.value else {
            return Err(located(
                source,
                formulations.value.start(),
                format!(
                    "`formulations` is {}; expected an object: name → {{ state_feedback, \
                     output_feedback }}",
                    kind(&formulations.value)
                ),
            ));
        };
        for design in &formulations.properties {
            let name = design.name.as_str();
            let Value::Object(inner) = &design.value else {
                return Err(located(
                    source,
                    design.value.start(),
                    format!(
                        "`formulations.{name}` is {}; expected an object with `state_feedback` \
                         and/or `output_feedback`",
                        kind(&design.value)
                    ),
                ));
            };
            out.extend(parse_design(inner, Some(name), source)?);
        }
    }
    out.extend(parse_design(object, None, source)?);
    if out.is_empty() {
        return Err(located(
            source,
            object.start(),
            "no controller found; expected `state_feedback.K` or \
             `output_feedback.{Ac,Bc,Cc,Dc}` (or `formulations.NAME.…`)"
                .into(),
        ));
    }
    Ok(out)
}

fn parse_design(
    object: &Object,
    formulation: Option<&str>,
    source: &SourceText,
) -> Result<Vec<Read>, CliError> {
    let mut out = Vec::new();
    let name = |base: &str| match formulation {
        Some(f) => format!("{base} ({f})"),
        None => base.to_string(),
    };
    let context = |key: &str| match formulation {
        Some(f) => format!("formulations.{f}.{key}"),
        None => key.to_string(),
    };
    if let Some(sf) = object.get("state_feedback") {
        let c = context("state_feedback");
        let sf_object = design_object(&sf.value, &c, source)?;
        let (k, at_k) = matrix(sf_object, "K", &c, source)?;
        out.push(Read {
            controller: NamedController {
                name: name("state feedback"),
                controller: Controller::StateFeedback { k },
                gamma: gamma(sf_object, &c, source)?,
            },
            matrices: vec![("K", at_k)],
            at: sf.value.start(),
        });
    }
    if let Some(of) = object.get("output_feedback") {
        let c = context("output_feedback");
        let of_object = design_object(&of.value, &c, source)?;
        let mut matrices = Vec::new();
        let mut take = |key: &'static str| {
            matrix(of_object, key, &c, source).map(|(m, at)| {
                matrices.push((key, at));
                m
            })
        };
        let controller = Controller::OutputFeedback {
            ac: take("Ac")?,
            bc: take("Bc")?,
            cc: take("Cc")?,
            dc: take("Dc")?,
        };
        out.push(Read {
            controller: NamedController {
                name: name("output feedback"),
                controller,
                gamma: gamma(of_object, &c, source)?,
            },
            matrices,
            at: of.value.start(),
        });
    }
    Ok(out)
}

/// The object of a design (`state_feedback`, `output_feedback`).
fn design_object<'v, 'a>(
    value: &'v Value<'a>,
    context: &str,
    source: &SourceText,
) -> Result<&'v Object<'a>, CliError> {
    match value {
        Value::Object(object) => Ok(object),
        other => Err(located(
            source,
            other.start(),
            format!("`{context}` is {}; expected an object", kind(other)),
        )),
    }
}

/// The design's `gamma`, if it states one: a finite number.
fn gamma(object: &Object, context: &str, source: &SourceText) -> Result<Option<f64>, CliError> {
    let Some(gamma) = object.get("gamma") else {
        return Ok(None);
    };
    number(&gamma.value).map(Some).ok_or_else(|| {
        located(
            source,
            gamma.value.start(),
            format!(
                "`{context}.gamma` is {}; expected a finite number",
                kind(&gamma.value)
            ),
        )
    })
}

/// A JSON number as a finite `f64` (correctly rounded), `None` for any other value (serde_json
/// has already refused numbers beyond f64's range).
fn number(value: &Value) -> Option<f64> {
    match value {
        Value::NumberLit(n) => n.value.parse::<f64>().ok().filter(|v| v.is_finite()),
        _ => None,
    }
}

/// What a JSON value is, for messages.
fn kind(value: &Value) -> String {
    match value {
        Value::StringLit(_) => "a string".into(),
        Value::NumberLit(n) => format!("the number {}", n.value),
        Value::BooleanLit(_) => "a boolean".into(),
        Value::Object(_) => "an object".into(),
        Value::Array(_) => "an array".into(),
        Value::NullKeyword(_) => "null".into(),
    }
}

/// The matrix `key` of `parent`, given as an array of rows of numbers, and the offset of its
/// value in the file.
fn matrix(
    parent: &Object,
    key: &str,
    context: &str,
    source: &SourceText,
) -> Result<(DMatrix<f64>, usize), CliError> {
    let where_ = format!("`{context}.{key}`");
    let value = &parent
        .get(key)
        .ok_or_else(|| {
            located(
                source,
                parent.start(),
                format!("{where_} is missing; expected an array of rows"),
            )
        })?
        .value;
    let Value::Array(Array { elements: rows, .. }) = value else {
        return Err(located(
            source,
            value.start(),
            format!("{where_} is {}; expected an array of rows", kind(value)),
        ));
    };
    let mut data: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let Value::Array(Array { elements, .. }) = row else {
            return Err(located(
                source,
                row.start(),
                format!(
                    "row {} of {where_} is {}; expected an array of numbers",
                    i + 1,
                    kind(row)
                ),
            ));
        };
        let mut values = Vec::with_capacity(elements.len());
        for (j, entry) in elements.iter().enumerate() {
            let v = number(entry).ok_or_else(|| {
                located(
                    source,
                    entry.start(),
                    format!(
                        "entry {} of row {} of {where_} is {}; expected a finite number",
                        j + 1,
                        i + 1,
                        kind(entry)
                    ),
                )
            })?;
            values.push(v);
        }
        if let Some(first) = data.first()
            && first.len() != values.len()
        {
            return Err(located(
                source,
                row.start(),
                format!(
                    "row {} of {where_} has {}, row 1 has {}; expected equal rows",
                    i + 1,
                    count(values.len(), "entry"),
                    first.len()
                ),
            ));
        }
        data.push(values);
    }
    let ncols = data.first().map_or(0, Vec::len);
    Ok((
        DMatrix::from_fn(data.len(), ncols, |i, j| data[i][j]),
        value.start(),
    ))
}

/// Checks the sizes against the model ([`Controller::with_model_shapes`]: empty matrices,
/// `[]` for a static controller's Ac, Bc, Cc, get their 0-row or 0-column shape); a matrix of
/// the wrong shape is located at its value.
fn fit(
    derivation: &Derivation,
    read: Read,
    source: &SourceText,
) -> Result<NamedController, CliError> {
    let ss = &derivation.state_space;
    let (nx, nu, ny) = (ss.a.nrows(), ss.b.ncols(), ss.measured.c.nrows());
    let c = read.controller;
    match c.controller.with_model_shapes(nx, nu, ny) {
        Ok(controller) => Ok(NamedController { controller, ..c }),
        Err(mismatch) => {
            let at = read
                .matrices
                .iter()
                .find(|(name, _)| *name == mismatch.matrix)
                .map_or(read.at, |(_, at)| *at);
            Err(located(
                source,
                at,
                format!(
                    "{} of `{}` is {}×{}; expected {}×{} for `{}` ({})",
                    mismatch.matrix,
                    c.name,
                    mismatch.got.0,
                    mismatch.got.1,
                    mismatch.expected.0,
                    mismatch.expected.1,
                    derivation.model.name,
                    crate::wording::model_sizes(nx, nu, ny)
                ),
            ))
        }
    }
}
