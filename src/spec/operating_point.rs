//! The `[operating_point]` / `[[operating_points]]` sections of a spec: where the model is
//! linearized, checked against the rest of the spec and resolved into plain names and numbers.
//!
//! ```toml
//! [[operating_points]]
//! name = "upright"             # an identifier; required in [[operating_points]]
//! guess = { th = 0.1 }         # coordinate → starting value of Newton's method (default 0)
//! fixed = { x = 0 }            # coordinate → value it is held at (not solved for)
//! inputs = { F = 0 }           # control / disturbance → constant value (default 0)
//! trim = ["F"]                 # inputs the statics solve for (their `inputs` value: the start)
//! ```
//!
//! Without either section a spec has one operating point, the static equilibrium that
//! Newton's method finds from q = 0 with zero inputs (see
//! [`crate::mechanics::operating_point`]); what follows is only checked here: every name is
//! one the spec declares in the right list, every number is finite, no coordinate is both
//! guessed and fixed, no input trimmed twice, and the names are unique.

use indexmap::IndexMap;
use toml::Spanned;

use super::error::SpecError;
use super::schema::{OperatingPointSection, SpecFile};
use super::source::{Location, SourceText};
use super::synthesis::unknown_name;
use super::{Spec, validate};

/// The name of the operating point of an `[operating_point]` without `name`.
pub const DEFAULT_OPERATING_POINT: &str = "default";

/// One operating point, resolved from the spec.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingPointSpec {
    /// Its name.
    pub name: String,
    /// Where it is written (its `name`, else its section), for errors about it.
    pub location: Location,
    /// The section's header as written, `[operating_point]` or `[[operating_points]]`, for
    /// messages.
    pub section: &'static str,
    /// Coordinate → starting value.
    pub guess: IndexMap<String, f64>,
    /// Coordinate → the value it is held at.
    pub fixed: IndexMap<String, f64>,
    /// Control or disturbance → constant value (a trim input's starting value).
    pub inputs: IndexMap<String, f64>,
    /// The controls or disturbances solved for.
    pub trim: Vec<String>,
}

impl Spec {
    /// The operating points of a validated spec, in file order; empty without the sections.
    pub fn operating_points(&self) -> Vec<OperatingPointSpec> {
        let (sections, header): (Vec<&Spanned<OperatingPointSection>>, _) =
            match &self.file.operating_point {
                Some(one) => (vec![one], "[operating_point]"),
                None => (
                    self.file.operating_points.iter().collect(),
                    "[[operating_points]]",
                ),
            };
        let map = |m: &IndexMap<Spanned<String>, Spanned<f64>>| -> IndexMap<String, f64> {
            m.iter()
                .map(|(k, v)| (k.get_ref().clone(), *v.get_ref()))
                .collect()
        };
        sections
            .into_iter()
            .map(|section| {
                let s = section.get_ref();
                OperatingPointSpec {
                    name: s
                        .name
                        .as_ref()
                        .map_or(DEFAULT_OPERATING_POINT.to_string(), |n| n.get_ref().clone()),
                    location: self.location(
                        s.name
                            .as_ref()
                            .map_or(section.span().start, |n| n.span().start),
                    ),
                    section: header,
                    guess: map(&s.guess),
                    fixed: map(&s.fixed),
                    inputs: map(&s.inputs),
                    trim: s.trim.iter().map(|t| t.get_ref().clone()).collect(),
                }
            })
            .collect()
    }
}

/// Checks of the operating-point sections; the errors in no particular order.
pub(crate) fn validate(file: &SpecFile, source: &SourceText) -> Vec<SpecError> {
    let mut errors = Vec::new();
    if let (Some(_), Some(first)) = (&file.operating_point, file.operating_points.first()) {
        errors.push(SpecError::Structure {
            location: source.location(first.span().start),
            message: "both [operating_point] and [[operating_points]]; expected one of them \
                      (a single point, or a list of named points)"
                .to_string(),
        });
    }
    let names = |list: &[crate::spec::schema::VariableDeclaration]| -> Vec<String> {
        list.iter().map(|v| v.name.get_ref().clone()).collect()
    };
    let coordinates = names(&file.coordinates);
    let mut inputs = names(&file.controls);
    inputs.extend(file.disturbances.iter().map(|d| d.name.get_ref().clone()));

    let sections: Vec<(&Spanned<OperatingPointSection>, &str)> = file
        .operating_point
        .iter()
        .map(|s| (s, "[operating_point]"))
        .chain(
            file.operating_points
                .iter()
                .map(|s| (s, "[[operating_points]]")),
        )
        .collect();
    let mut point_names = Vec::new();
    for (section, header) in sections {
        let s = section.get_ref();
        match &s.name {
            Some(name) => {
                errors.extend(validate::check_name(source, name, "an operating point"));
                point_names.push((name, "an operating point"));
            }
            None if header == "[[operating_points]]" => errors.push(SpecError::Structure {
                location: source.location(section.span().start),
                message: "an operating point without `name`; expected `name = \"...\"` in \
                          every [[operating_points]] table (e.g. \"empty\", \"loaded\")"
                    .to_string(),
            }),
            None => {}
        }
        let values = |map: &IndexMap<Spanned<String>, Spanned<f64>>, key: &str| {
            map.iter()
                .filter(|(_, v)| !v.get_ref().is_finite())
                .map(|(k, v)| SpecError::Value {
                    location: source.location(v.span().start),
                    message: format!(
                        "`{k}` in `{key}` of {header} is {}; expected a finite number",
                        v.get_ref()
                    ),
                })
                .collect::<Vec<_>>()
        };
        for (key, map) in [("guess", &s.guess), ("fixed", &s.fixed)] {
            for name in map.keys() {
                errors.extend(unknown_name(
                    source,
                    name,
                    &coordinates,
                    &format!("`{key}` of {header}"),
                    "a coordinate",
                ));
            }
            errors.extend(values(map, key));
        }
        for name in s.inputs.keys() {
            errors.extend(unknown_name(
                source,
                name,
                &inputs,
                &format!("`inputs` of {header}"),
                "a control or disturbance",
            ));
        }
        errors.extend(values(&s.inputs, "inputs"));
        for name in &s.trim {
            errors.extend(unknown_name(
                source,
                name,
                &inputs,
                &format!("`trim` of {header}"),
                "a control or disturbance",
            ));
        }
        let trimmed: Vec<_> = s.trim.iter().map(|t| (t, "a trim input")).collect();
        errors.extend(validate::duplicates(
            source,
            &trimmed,
            &format!("in `trim` of {header}"),
        ));
        for name in s.guess.keys() {
            if s.fixed.keys().any(|f| f.get_ref() == name.get_ref()) {
                errors.push(SpecError::Structure {
                    location: source.location(source.offset_in_string(name.span(), 0)),
                    message: format!(
                        "`{name}` is both guessed and fixed in {header}; expected it in \
                         `guess` (solved for, starting there) or in `fixed` (held there)"
                    ),
                });
            }
        }
    }
    errors.extend(validate::duplicates(
        source,
        &point_names,
        "among the operating points",
    ));
    if let Some(chosen) = file
        .synthesis
        .as_ref()
        .and_then(|s| s.operating_point.as_ref())
    {
        errors.extend(unknown_name(
            source,
            chosen,
            &declared_names(file),
            "`operating_point` of [synthesis]",
            "an operating point",
        ));
    }
    errors
}

/// The names of a spec's operating points, in file order: `default` for a spec without
/// `[[operating_points]]` (its static equilibrium, or its unnamed `[operating_point]`).
pub(crate) fn declared_names(file: &SpecFile) -> Vec<String> {
    match &file.operating_point {
        Some(one) => vec![
            one.get_ref()
                .name
                .as_ref()
                .map_or(DEFAULT_OPERATING_POINT.to_string(), |n| n.get_ref().clone()),
        ],
        None if file.operating_points.is_empty() => vec![DEFAULT_OPERATING_POINT.to_string()],
        None => file
            .operating_points
            .iter()
            .filter_map(|p| p.get_ref().name.as_ref().map(|n| n.get_ref().clone()))
            .collect(),
    }
}

impl Spec {
    /// The operating point `[synthesis] operating_point` chooses, with where it is written;
    /// `None` when the spec does not choose (the first point is used).
    pub fn chosen_operating_point(&self) -> Option<(String, Location)> {
        let chosen = self.file.synthesis.as_ref()?.operating_point.as_ref()?;
        Some((
            chosen.get_ref().clone(),
            self.location(self.source.offset_in_string(chosen.span(), 0)),
        ))
    }

    /// The names of the spec's operating points, in file order (`default` when it declares
    /// none).
    pub fn operating_point_names(&self) -> Vec<String> {
        declared_names(&self.file)
    }
}
