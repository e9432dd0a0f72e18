//! The `[synthesis]` section of a spec: settings of the H∞ synthesis (`ridegen synth`),
//! checked against the rest of the spec and resolved into plain names and numbers.
//!
//! ```toml
//! [synthesis]
//! paper_outputs = ["seat_acc", "pitch_acc", "roll_acc"]   # default: every performance output
//! gain_bound = 2e5                                         # optional, ‖K‖₂ ≤ κ
//! decay_rate = 0.5                                         # optional, Re λ ≤ −α (1/s)
//!
//! [synthesis.output_weights]     # performance output → weight ≥ 0 (default 1, 0 drops it)
//! seat_acc = 1.0
//!
//! [synthesis.control_weights]    # control → ρ > 0; the realizable z gets ρ·u
//! f_RL = 1e-3
//!
//! [synthesis.sensor_noise]       # measured output → noise level ≥ 0 (default 0: none)
//! defl_RL = 1e-3
//! ```
//!
//! What the numbers mean is documented where they are used, in
//! [`crate::synthesis::plant`]; here they are only checked: every name is one the spec declares
//! in the right list, every number is finite and has the right sign, and the paper's output
//! list is not empty and names each output once.

use indexmap::IndexMap;
use toml::Spanned;

use super::error::{SpecError, closest};
use super::schema::{Output, SpecFile, SynthesisSection, Variable};
use super::source::SourceText;
use super::{Spec, validate};

/// Settings of the H∞ synthesis, resolved from `[synthesis]` (all optional).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SynthesisSettings {
    /// Performance outputs of the `paper` formulation, in order; `None`: all.
    pub paper_outputs: Option<Vec<String>>,
    /// Bound κ on ‖K‖₂ of the realizable state feedback.
    pub gain_bound: Option<f64>,
    /// Guaranteed decay rate α of the realizable closed loops (0: none).
    pub decay_rate: f64,
    /// Performance output → weight (realizable formulation; missing outputs weigh 1).
    pub output_weights: IndexMap<String, f64>,
    /// Control → weight ρ of ρ·u (realizable formulation).
    pub control_weights: IndexMap<String, f64>,
    /// Measured output → noise level (realizable output feedback; missing outputs: no noise).
    pub sensor_noise: IndexMap<String, f64>,
}

impl SynthesisSettings {
    /// The settings of a validated spec (defaults if it has no `[synthesis]`).
    pub fn from_spec(spec: &Spec) -> SynthesisSettings {
        spec.file
            .synthesis
            .as_ref()
            .map_or_else(SynthesisSettings::default, SynthesisSettings::from_section)
    }

    /// The settings of a (validated) `[synthesis]` section.
    pub fn from_section(section: &SynthesisSection) -> SynthesisSettings {
        let map = |m: &IndexMap<Spanned<String>, Spanned<f64>>| {
            m.iter()
                .map(|(k, v)| (k.get_ref().clone(), *v.get_ref()))
                .collect()
        };
        SynthesisSettings {
            paper_outputs: section
                .paper_outputs
                .as_ref()
                .map(|list| list.get_ref().iter().map(|s| s.get_ref().clone()).collect()),
            gain_bound: section.gain_bound.as_ref().map(|v| *v.get_ref()),
            decay_rate: section.decay_rate.as_ref().map_or(0.0, |v| *v.get_ref()),
            output_weights: map(&section.output_weights),
            control_weights: map(&section.control_weights),
            sensor_noise: map(&section.sensor_noise),
        }
    }
}

/// How a number of `[synthesis]` may be.
#[derive(Clone, Copy)]
enum Sign {
    Positive,
    NonNegative,
}

/// Checks of `[synthesis]`; the errors in no particular order.
pub(crate) fn validate(file: &SpecFile, source: &SourceText) -> Vec<SpecError> {
    let Some(section) = &file.synthesis else {
        return Vec::new();
    };
    let mut errors = Vec::new();
    let outputs = |list: &[Output]| -> Vec<String> {
        list.iter().map(|o| o.name.get_ref().clone()).collect()
    };
    let variables = |list: &[Variable]| -> Vec<String> {
        list.iter().map(|v| v.name.get_ref().clone()).collect()
    };
    let performance = outputs(&file.performance_outputs);
    let measured = outputs(&file.measured_outputs);
    let controls = variables(&file.controls);

    if let Some(list) = &section.paper_outputs {
        if list.get_ref().is_empty() {
            errors.push(SpecError::Value {
                location: source.location(list.span().start),
                message: "empty `paper_outputs` in [synthesis]; expected the names of one or \
                          more performance outputs, or no `paper_outputs` key (all of them)"
                    .to_string(),
            });
        }
        for name in list.get_ref() {
            errors.extend(unknown_name(
                source,
                name,
                &performance,
                "`paper_outputs` in [synthesis]",
                "a performance output",
            ));
        }
        let names: Vec<_> = list
            .get_ref()
            .iter()
            .map(|n| (n, "a paper output"))
            .collect();
        errors.extend(validate::duplicates(
            source,
            &names,
            "in `paper_outputs` of [synthesis]",
        ));
    }
    if let Some(bound) = &section.gain_bound {
        errors.extend(number(
            source,
            bound,
            "`gain_bound` in [synthesis]",
            Sign::Positive,
        ));
    }
    if let Some(rate) = &section.decay_rate {
        errors.extend(number(
            source,
            rate,
            "`decay_rate` in [synthesis]",
            Sign::NonNegative,
        ));
    }
    for (table, map, names, what, sign) in [
        (
            "[synthesis.output_weights]",
            &section.output_weights,
            &performance,
            "a performance output",
            Sign::NonNegative,
        ),
        (
            "[synthesis.control_weights]",
            &section.control_weights,
            &controls,
            "a control",
            Sign::Positive,
        ),
        (
            "[synthesis.sensor_noise]",
            &section.sensor_noise,
            &measured,
            "a measured output",
            Sign::NonNegative,
        ),
    ] {
        for (key, value) in map {
            errors.extend(unknown_name(source, key, names, table, what));
            errors.extend(number(source, value, &format!("`{key}` in {table}"), sign));
        }
    }
    errors
}

/// An error if `name` is not one of `names`.
fn unknown_name(
    source: &SourceText,
    name: &Spanned<String>,
    names: &[String],
    place: &str,
    what: &str,
) -> Option<SpecError> {
    if names.iter().any(|n| n == name.get_ref()) {
        return None;
    }
    let known: Vec<&str> = names.iter().map(String::as_str).collect();
    let expected = if known.is_empty() {
        format!("expected {what}, but the spec declares none")
    } else {
        format!("expected one of: {}", known.join(", "))
    };
    let mut message = format!("`{name}` in {place} is not {what}; {expected}");
    if let Some(close) = closest(name.get_ref(), &known) {
        message.push_str(&format!(" (did you mean `{close}`?)"));
    }
    Some(SpecError::Structure {
        location: source.location(source.offset_in_string(name.span(), 0)),
        message,
    })
}

/// An error if a number is not finite or has the wrong sign.
fn number(source: &SourceText, value: &Spanned<f64>, what: &str, sign: Sign) -> Option<SpecError> {
    let v = *value.get_ref();
    let (ok, expected) = match sign {
        Sign::Positive => (v.is_finite() && v > 0.0, "a finite number > 0"),
        Sign::NonNegative => (v.is_finite() && v >= 0.0, "a finite number ≥ 0"),
    };
    (!ok).then(|| SpecError::Value {
        location: source.location(value.span().start),
        message: format!("{what} is {v}; expected {expected}"),
    })
}
