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

use super::CliError;
use crate::control::Controller;
use crate::mechanics::Derivation;
use nalgebra::DMatrix;
use serde_json::Value;
use std::path::Path;

/// A controller read from a file, with the γ the file states (if any).
#[derive(Clone, Debug, PartialEq)]
pub struct NamedController {
    /// Loop name.
    pub name: String,
    /// The controller.
    pub controller: Controller,
    /// γ as stated by the file.
    pub gamma: Option<f64>,
}

/// The controllers of the file at `path`, checked against the derivation's dimensions.
pub fn read_controllers(
    derivation: &Derivation,
    path: &Path,
) -> Result<Vec<NamedController>, CliError> {
    let bytes = crate::spec::read_input_file(path, crate::spec::MAX_FILE_BYTES).map_err(|e| {
        CliError::Input(format!(
            "{}: cannot read the controllers file: {e}",
            path.display()
        ))
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        CliError::Input(format!(
            "{}: the controllers file is not UTF-8 ({e}); expected JSON text",
            path.display()
        ))
    })?;
    let value: Value = serde_json::from_str(&text).map_err(|e| {
        CliError::Input(format!(
            "{}:{}:{}: not valid JSON: {e}",
            path.display(),
            e.line(),
            e.column()
        ))
    })?;
    parse(&value, path)?
        .into_iter()
        .map(|c| fit(derivation, c, path))
        .collect()
}

fn input(path: &Path, message: String) -> CliError {
    CliError::Input(format!("{}: {message}", path.display()))
}

/// Parses the whole file.
fn parse(value: &Value, path: &Path) -> Result<Vec<NamedController>, CliError> {
    let object = value.as_object().ok_or_else(|| {
        input(
            path,
            "expected a JSON object with `state_feedback` and/or `output_feedback`".into(),
        )
    })?;
    let mut out = Vec::new();
    if let Some(formulations) = object.get("formulations") {
        let formulations = formulations.as_object().ok_or_else(|| {
            input(
                path,
                "`formulations` must be an object: name → { state_feedback, output_feedback }"
                    .into(),
            )
        })?;
        for (name, design) in formulations {
            out.extend(parse_design(design, Some(name), path)?);
        }
    }
    out.extend(parse_design(value, None, path)?);
    if out.is_empty() {
        return Err(input(
            path,
            "no controller found; expected `state_feedback.K` or `output_feedback.{Ac,Bc,Cc,Dc}` \
             (or `formulations.NAME.…`)"
                .into(),
        ));
    }
    Ok(out)
}

fn parse_design(
    value: &Value,
    formulation: Option<&str>,
    path: &Path,
) -> Result<Vec<NamedController>, CliError> {
    let mut out = Vec::new();
    let name = |base: &str| match formulation {
        Some(f) => format!("{base} ({f})"),
        None => base.to_string(),
    };
    let context = |key: &str| match formulation {
        Some(f) => format!("formulations.{f}.{key}"),
        None => key.to_string(),
    };
    let gamma = |v: &Value| v.get("gamma").and_then(Value::as_f64);
    if let Some(sf) = value.get("state_feedback") {
        let k = matrix(sf, "K", &context("state_feedback"), path)?;
        out.push(NamedController {
            name: name("state feedback"),
            controller: Controller::StateFeedback { k },
            gamma: gamma(sf),
        });
    }
    if let Some(of) = value.get("output_feedback") {
        let c = context("output_feedback");
        out.push(NamedController {
            name: name("output feedback"),
            controller: Controller::OutputFeedback {
                ac: matrix(of, "Ac", &c, path)?,
                bc: matrix(of, "Bc", &c, path)?,
                cc: matrix(of, "Cc", &c, path)?,
                dc: matrix(of, "Dc", &c, path)?,
            },
            gamma: gamma(of),
        });
    }
    Ok(out)
}

/// A matrix given as an array of rows of numbers.
fn matrix(parent: &Value, key: &str, context: &str, path: &Path) -> Result<DMatrix<f64>, CliError> {
    let where_ = format!("`{context}.{key}`");
    let rows = parent
        .get(key)
        .ok_or_else(|| input(path, format!("missing {where_}; expected an array of rows")))?
        .as_array()
        .ok_or_else(|| input(path, format!("{where_} must be an array of rows")))?;
    let mut data: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| input(path, format!("row {} of {where_} is not an array", i + 1)))?;
        let values: Option<Vec<f64>> = row.iter().map(Value::as_f64).collect();
        let values = values
            .filter(|v| v.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                input(
                    path,
                    format!(
                        "row {} of {where_} has an entry that is not a finite number",
                        i + 1
                    ),
                )
            })?;
        if let Some(first) = data.first()
            && first.len() != values.len()
        {
            return Err(input(
                path,
                format!(
                    "row {} of {where_} has {} entries, row 1 has {}; expected equal rows",
                    i + 1,
                    values.len(),
                    first.len()
                ),
            ));
        }
        data.push(values);
    }
    let ncols = data.first().map_or(0, Vec::len);
    Ok(DMatrix::from_fn(data.len(), ncols, |i, j| data[i][j]))
}

/// Checks the sizes against the model ([`Controller::with_model_shapes`]: empty matrices,
/// `[]` for a static controller's Ac, Bc, Cc, get their 0-row or 0-column shape).
fn fit(
    derivation: &Derivation,
    c: NamedController,
    path: &Path,
) -> Result<NamedController, CliError> {
    let ss = &derivation.state_space;
    let (nx, nu, ny) = (ss.a.nrows(), ss.b.ncols(), ss.measured.c.nrows());
    match c.controller.with_model_shapes(nx, nu, ny) {
        Ok(controller) => Ok(NamedController { controller, ..c }),
        Err(mismatch) => Err(input(
            path,
            format!(
                "{} of `{}` is {}×{}; expected {}×{} for `{}` ({nx} states, {nu} controls, \
                 {ny} measured outputs)",
                mismatch.matrix,
                c.name,
                mismatch.got.0,
                mismatch.got.1,
                mismatch.expected.0,
                mismatch.expected.1,
                derivation.model.name
            ),
        )),
    }
}
