//! What a spec declares for `ridegen simulate`, and the name rules that stand in for
//! declarations in specs that make none.
//!
//! * Element roles: `role = "suspension" | "tyre"` on `[[springs]]` and `[[dampers]]`. Once
//!   any element declares a role, only declared roles count; otherwise a spring is a
//!   suspension when its name contains `suspension`, a tyre when it contains `tyre` or `tire`
//!   ([`named_role`]).
//! * Road inputs: `road = { behind, track }` on `[[disturbances]]`. Once any disturbance
//!   declares `road`, only those are road inputs; otherwise every disturbance in m (or without a
//!   unit) is, placed by its name's corner suffix (`sim::road::wheel_of`).
//! * `[[metrics]]`: each names a coordinate, element or control of the right kind.
//! * The `step` scenario of `[simulation]`: its amplitudes name disturbances.
//!
//! Checked here, at load, is everything that needs only the file: names, kinds, units. What
//! needs the model (the value of a road position, a tyre's static load) is checked where it is
//! evaluated, in [`crate::sim::scenario`], with the same located errors.

use toml::Spanned;

use super::error::{SpecError, closest};
use super::schema::{ElementRole, MetricKind, SpecFile};
use super::source::SourceText;
use super::validate;

/// The role a spring's or damper's name gives it under the name rules (specs that declare
/// no role): `suspension` in the name, else `tyre` or `tire` (any case).
pub(crate) fn named_role(name: &str) -> Option<ElementRole> {
    let lower = name.to_lowercase();
    if lower.contains("suspension") {
        Some(ElementRole::Suspension)
    } else if lower.contains("tyre") || lower.contains("tire") {
        Some(ElementRole::Tyre)
    } else {
        None
    }
}

/// Whether a unit is that of a length in metres, as road heights and the W_k weighting need
/// (an empty unit is taken as the SI unit, as everywhere in a spec).
pub(crate) fn is_metres(unit: &str) -> bool {
    matches!(unit.trim(), "" | "m")
}

/// Whether any spring or damper declares a role (then the name rules are off).
pub fn declares_element_roles(file: &SpecFile) -> bool {
    file.springs.iter().any(|s| s.role.is_some()) || file.dampers.iter().any(|d| d.role.is_some())
}

/// Whether any disturbance declares `road` (then the name rules are off).
pub fn declares_road_inputs(file: &SpecFile) -> bool {
    file.disturbances.iter().any(|d| d.road.is_some())
}

/// What a metric kind is computed of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MetricTarget {
    /// A coordinate's acceleration.
    Coordinate,
    /// A coordinate's acceleration in m/s², W_k-weighted.
    TranslationalCoordinate,
    /// A spring's or damper's extension.
    Element,
    /// A tyre spring.
    Tyre,
    /// A control input.
    Control,
}

impl MetricTarget {
    /// What `kind` is computed of.
    pub(crate) fn of(kind: MetricKind) -> MetricTarget {
        match kind {
            MetricKind::PeakAcceleration | MetricKind::RmsAcceleration => MetricTarget::Coordinate,
            MetricKind::WkRmsAcceleration | MetricKind::WkVdv => {
                MetricTarget::TranslationalCoordinate
            }
            MetricKind::PeakTravel | MetricKind::RmsTravel => MetricTarget::Element,
            MetricKind::PeakTyreLoad
            | MetricKind::RmsTyreLoad
            | MetricKind::PeakTyreLoadRatio
            | MetricKind::RmsTyreLoadRatio => MetricTarget::Tyre,
            MetricKind::PeakControl | MetricKind::RmsControl => MetricTarget::Control,
        }
    }
}

/// The role of spring `index` (0-based), declared or by the name rules.
pub(crate) fn spring_role(file: &SpecFile, index: usize) -> Option<ElementRole> {
    let spring = &file.springs[index];
    if declares_element_roles(file) {
        spring.role.as_ref().map(|r| *r.get_ref())
    } else {
        spring.name.as_deref().and_then(named_role)
    }
}

/// All checks of the declarations; the errors in no particular order.
pub(crate) fn validate(file: &SpecFile, source: &SourceText) -> Vec<SpecError> {
    let mut errors = Vec::new();
    let inside = |name: &Spanned<String>| source.location(source.offset_in_string(name.span(), 0));
    let with_hint = |mut message: String, given: &str, options: &[&str]| {
        if let Some(close) = closest(given, options) {
            message.push_str(&format!(" (did you mean `{close}`?)"));
        }
        message
    };

    // A tyre damper joins the tyre spring of its name: that spring must exist.
    for (i, damper) in file.dampers.iter().enumerate() {
        let Some(role) = &damper.role else { continue };
        if *role.get_ref() != ElementRole::Tyre {
            continue;
        }
        let paired = damper.name.as_ref().is_some_and(|name| {
            file.springs.iter().any(|s| {
                s.name.as_ref() == Some(name)
                    && s.role.as_ref().map(|r| *r.get_ref()) == Some(ElementRole::Tyre)
            })
        });
        if !paired {
            errors.push(SpecError::Structure {
                location: source.location(role.span().start),
                message: format!(
                    "[[dampers]] #{} has role \"tyre\" but no [[springs]] with role \"tyre\" has \
                     its name{}; expected a tyre spring of the same `name` (the damper's force \
                     joins that tyre's dynamic load)",
                    i + 1,
                    damper
                        .name
                        .as_ref()
                        .map_or(String::new(), |n| format!(" `{n}`"))
                ),
            });
        }
    }

    // Road inputs are heights in m: the road profiles are.
    for disturbance in &file.disturbances {
        if let Some(road) = &disturbance.road
            && !is_metres(&disturbance.unit)
        {
            errors.push(SpecError::Value {
                location: source.location(road.span().start),
                message: format!(
                    "disturbance `{}` is declared a road input but its unit is \"{}\"; \
                     expected unit = \"m\" (road profiles are heights in metres)",
                    disturbance.name.get_ref(),
                    disturbance.unit
                ),
            });
        }
    }

    // [[metrics]]: labels given once, each of a thing of the right kind.
    let labels: Vec<(&Spanned<String>, &'static str)> =
        file.metrics.iter().map(|m| (&m.name, "a metric")).collect();
    errors.extend(validate::duplicates(source, &labels, "within [[metrics]]"));
    let coordinates: Vec<&str> = file
        .coordinates
        .iter()
        .map(|c| c.name.get_ref().as_str())
        .collect();
    let controls: Vec<&str> = file
        .controls
        .iter()
        .map(|c| c.name.get_ref().as_str())
        .collect();
    let spring_names: Vec<&str> = file
        .springs
        .iter()
        .filter_map(|s| s.name.as_deref())
        .collect();
    let element_names: Vec<&str> = spring_names
        .iter()
        .copied()
        .chain(file.dampers.iter().filter_map(|d| d.name.as_deref()))
        .collect();
    for (i, metric) in file.metrics.iter().enumerate() {
        let table = format!("[[metrics]] #{}", i + 1);
        if metric.name.get_ref().trim().is_empty() {
            errors.push(SpecError::Value {
                location: inside(&metric.name),
                message: format!(
                    "empty `name` in {table}; expected the row's label, e.g. \"seat comfort\""
                ),
            });
        }
        if let Some(unit) = &metric.unit
            && unit.get_ref().trim().is_empty()
        {
            errors.push(SpecError::Value {
                location: inside(unit),
                message: format!(
                    "empty `unit` in {table}; expected the unit to show with the row, e.g. \
                     \"deg\", or no `unit` for the one that follows from the spec"
                ),
            });
        }
        let of = metric.of.get_ref().as_str();
        let unknown = |what: &str, options: &[&str]| SpecError::Structure {
            location: inside(&metric.of),
            message: with_hint(
                format!(
                    "`of = \"{of}\"` in {table} is not {what}; expected one of: {}",
                    options.join(", ")
                ),
                of,
                options,
            ),
        };
        match MetricTarget::of(*metric.kind.get_ref()) {
            MetricTarget::Coordinate | MetricTarget::TranslationalCoordinate => {
                let Some(coordinate) = file.coordinates.iter().find(|c| c.name.get_ref() == of)
                else {
                    errors.push(unknown("a coordinate", &coordinates));
                    continue;
                };
                if MetricTarget::of(*metric.kind.get_ref()) == MetricTarget::TranslationalCoordinate
                    && !is_metres(&coordinate.unit)
                {
                    errors.push(SpecError::Value {
                        location: inside(&metric.of),
                        message: format!(
                            "{table}: the ISO 2631-1 W_k weighting is defined for translational \
                             accelerations in m/s², but `{of}` is in \"{}\"; expected a \
                             coordinate in m, or kind = \"peak_acceleration\" / \
                             \"rms_acceleration\"",
                            coordinate.unit
                        ),
                    });
                }
            }
            MetricTarget::Element => {
                let springs = file
                    .springs
                    .iter()
                    .filter(|s| s.name.as_deref() == Some(of))
                    .count();
                let dampers = file
                    .dampers
                    .iter()
                    .filter(|d| d.name.as_deref() == Some(of))
                    .count();
                if springs + dampers == 0 {
                    errors.push(unknown("a spring or damper `name`", &element_names));
                } else if springs > 1 || (springs == 0 && dampers > 1) {
                    errors.push(SpecError::Structure {
                        location: inside(&metric.of),
                        message: format!(
                            "`of = \"{of}\"` in {table} names more than one \
                             {}; expected a name that only one spring (or one damper) has",
                            if springs > 1 { "spring" } else { "damper" }
                        ),
                    });
                }
            }
            MetricTarget::Tyre => {
                let found: Vec<usize> = (0..file.springs.len())
                    .filter(|&k| file.springs[k].name.as_deref() == Some(of))
                    .collect();
                match found.as_slice() {
                    [] => errors.push(unknown("a spring `name`", &spring_names)),
                    [k] if spring_role(file, *k) != Some(ElementRole::Tyre) => {
                        errors.push(SpecError::Structure {
                            location: inside(&metric.of),
                            message: format!(
                                "`of = \"{of}\"` in {table} is not a tyre spring; expected a \
                                 [[springs]] with role = \"tyre\"{}",
                                if declares_element_roles(file) {
                                    ""
                                } else {
                                    " (or, in a spec that declares no roles, `tyre` in its name)"
                                }
                            ),
                        })
                    }
                    [_] => {}
                    _ => errors.push(SpecError::Structure {
                        location: inside(&metric.of),
                        message: format!(
                            "`of = \"{of}\"` in {table} names more than one spring; expected a \
                             name that only one spring has"
                        ),
                    }),
                }
            }
            MetricTarget::Control => {
                if !controls.contains(&of) {
                    errors.push(unknown("a control", &controls));
                }
            }
        }
    }

    // The step scenario's amplitudes.
    if let Some(section) = &file.simulation {
        let disturbances: Vec<&str> = file
            .disturbances
            .iter()
            .map(|d| d.name.get_ref().as_str())
            .collect();
        for (name, amplitude) in &section.step {
            if !disturbances.contains(&name.get_ref().as_str()) {
                errors.push(SpecError::Structure {
                    location: source.location(name.span().start),
                    message: with_hint(
                        format!(
                            "`{name}` in `step` of [simulation] is not a disturbance; expected \
                             one of: {}",
                            disturbances.join(", ")
                        ),
                        name.get_ref(),
                        &disturbances,
                    ),
                });
            }
            let v = *amplitude.get_ref();
            if !v.is_finite() {
                errors.push(SpecError::Value {
                    location: source.location(amplitude.span().start),
                    message: format!(
                        "the step of `{name}` in [simulation] is {v}; expected a finite number"
                    ),
                });
            }
        }
        let is_step = section
            .scenario
            .as_ref()
            .is_some_and(|s| s.get_ref().trim() == "step");
        if let Some(scenario) = &section.scenario
            && is_step
            && section.step.is_empty()
        {
            errors.push(SpecError::Structure {
                location: source.location(scenario.span().start),
                message: "scenario \"step\" in [simulation] without steps; expected \
                          `step = { NAME = VALUE }` with the final value of one or more \
                          disturbances"
                    .to_string(),
            });
        }
    }
    errors
}
