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
//!
//! [synthesis.robust]             # optional: a robust and constrained state feedback
//! energy_from = "bump"           #   (keys and checks in `super::robust`)
//! ```
//!
//! What the numbers mean is documented where they are used, in
//! [`crate::synthesis::plant`]; here they are only checked: every name is one the spec declares
//! in the right list, every number is finite and has the right sign, and the paper's output
//! list is not empty and names each output once.

use indexmap::IndexMap;
use toml::Spanned;

use super::error::{SpecError, closest};
use super::robust::{RobustSettings, limit_location};
use super::schema::{Output, SpecFile, SynthesisSection, VariableDeclaration};
use super::source::{Location, SourceText};
use super::{Spec, validate};

/// The decay rate α of the realizable closed loops without `decay_rate` (1/s): none.
pub(crate) const DEFAULT_DECAY_RATE: f64 = 0.0;

/// The weight of a performance output that `[synthesis.output_weights]` does not name.
pub(crate) const DEFAULT_OUTPUT_WEIGHT: f64 = 1.0;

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
    /// The robust and constrained state feedback, if the spec asks for one.
    pub robust: Option<RobustSettings>,
    /// Where each setting is written in the spec (empty for settings made in code).
    pub locations: SettingLocations,
}

/// A key of `[synthesis]`, or one entry of its tables: what a failed design can blame.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Setting {
    /// `paper_outputs`.
    PaperOutputs,
    /// `gain_bound`.
    GainBound,
    /// `decay_rate`.
    DecayRate,
    /// `[synthesis.output_weights]`, or the entry of the output named.
    OutputWeights(Option<String>),
    /// `[synthesis.control_weights]`, or the entry of the control named.
    ControlWeights(Option<String>),
    /// `[synthesis.sensor_noise]`, or the entry of the measured output named.
    SensorNoise(Option<String>),
    /// `[synthesis.robust]` as a whole (its parameter box, fault modes and weights).
    Robust,
    /// The energy bound of `[synthesis.robust]` (`energy` or `energy_from`).
    RobustEnergy,
    /// The `[[synthesis.robust.limits]]` entry of this index (0-based).
    RobustLimit(usize),
    /// The group of this index (0-based) of `shared_inputs` in `[synthesis.robust]`.
    RobustSharedInputs(usize),
    /// The entry of this performance output in `comfort_reduction` of `[synthesis.robust]`.
    RobustComfort(String),
}

impl std::fmt::Display for Setting {
    /// Where the setting is written, as messages name it (`[synthesis.output_weights]`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Setting::PaperOutputs => "`paper_outputs` of [synthesis]",
            Setting::GainBound => "`gain_bound` of [synthesis]",
            Setting::DecayRate => "`decay_rate` of [synthesis]",
            Setting::OutputWeights(_) => "[synthesis.output_weights]",
            Setting::ControlWeights(_) => "[synthesis.control_weights]",
            Setting::SensorNoise(_) => "[synthesis.sensor_noise]",
            Setting::Robust => "[synthesis.robust]",
            Setting::RobustEnergy => "the energy bound of [synthesis.robust]",
            Setting::RobustLimit(_) => "[[synthesis.robust.limits]]",
            Setting::RobustSharedInputs(_) => "`shared_inputs` of [synthesis.robust]",
            Setting::RobustComfort(_) => "`comfort_reduction` of [synthesis.robust]",
        })
    }
}

impl Setting {
    /// The entry `name` of this setting's table (the setting itself if it has no entries).
    pub fn entry(&self, name: &str) -> Setting {
        let name = Some(name.to_string());
        match self {
            Setting::OutputWeights(_) => Setting::OutputWeights(name),
            Setting::ControlWeights(_) => Setting::ControlWeights(name),
            Setting::SensorNoise(_) => Setting::SensorNoise(name),
            other => other.clone(),
        }
    }

    /// The table an entry belongs to (the setting itself if it is not an entry).
    fn table(&self) -> Setting {
        match self {
            Setting::OutputWeights(Some(_)) => Setting::OutputWeights(None),
            Setting::ControlWeights(Some(_)) => Setting::ControlWeights(None),
            Setting::SensorNoise(Some(_)) => Setting::SensorNoise(None),
            Setting::RobustEnergy
            | Setting::RobustLimit(_)
            | Setting::RobustSharedInputs(_)
            | Setting::RobustComfort(_) => Setting::Robust,
            other => other.clone(),
        }
    }
}

/// Where the `[synthesis]` settings are written: each key, each table (its header) and each
/// table entry, and the section itself, so that an error can name the line to change.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SettingLocations {
    /// The `[synthesis]` header (or, for a section written without one, its first key).
    section: Option<Location>,
    /// Each setting that is written.
    settings: IndexMap<Setting, Location>,
}

impl SettingLocations {
    /// Where `setting` is written; for a setting that is not, the table it would go in, or
    /// the `[synthesis]` section (`None` if the spec has none).
    pub fn of(&self, setting: &Setting) -> Option<&Location> {
        self.settings
            .get(setting)
            .or_else(|| self.settings.get(&setting.table()))
            .or(self.section.as_ref())
    }

    /// The locations of the section of a spec.
    fn of_section(section: &SynthesisSection, source: &SourceText) -> SettingLocations {
        let mut settings = IndexMap::new();
        let at = |offset: usize| source.location(offset);
        if let Some(list) = &section.paper_outputs {
            settings.insert(Setting::PaperOutputs, at(list.span().start));
        }
        if let Some(bound) = &section.gain_bound {
            settings.insert(Setting::GainBound, at(bound.span().start));
        }
        if let Some(rate) = &section.decay_rate {
            settings.insert(Setting::DecayRate, at(rate.span().start));
        }
        type SettingOf = fn(Option<String>) -> Setting;
        for (header, map, entry) in [
            (
                "[synthesis.output_weights]",
                &section.output_weights,
                Setting::OutputWeights as SettingOf,
            ),
            (
                "[synthesis.control_weights]",
                &section.control_weights,
                Setting::ControlWeights,
            ),
            (
                "[synthesis.sensor_noise]",
                &section.sensor_noise,
                Setting::SensorNoise,
            ),
        ] {
            let first = map.keys().next().map(|k| at(k.span().start));
            if let Some(table) = header_offset(source, header).map(at).or(first) {
                settings.insert(entry(None), table);
            }
            for key in map.keys() {
                settings.insert(entry(Some(key.get_ref().clone())), at(key.span().start));
            }
        }
        if let Some(robust) = &section.robust {
            let first_limit = robust.limits.first().map(|l| limit_location(l, source));
            if let Some(header) = header_offset(source, "[synthesis.robust]")
                .map(at)
                .or(first_limit)
            {
                settings.insert(Setting::Robust, header);
            }
            if let Some(offset) = robust
                .energy
                .as_ref()
                .map(|e| e.span().start)
                .or(robust.energy_from.as_ref().map(|e| e.span().start))
            {
                settings.insert(Setting::RobustEnergy, at(offset));
            }
            for (i, limit) in robust.limits.iter().enumerate() {
                settings.insert(Setting::RobustLimit(i), limit_location(limit, source));
            }
            for (i, group) in robust.shared_inputs.iter().enumerate() {
                settings.insert(Setting::RobustSharedInputs(i), at(group.span().start));
            }
            for (output, reduction) in &robust.comfort_reduction {
                settings.insert(
                    Setting::RobustComfort(output.get_ref().clone()),
                    at(reduction.span().start),
                );
            }
        }
        let section = header_offset(source, "[synthesis]")
            .map(at)
            .or_else(|| settings.values().next().cloned());
        SettingLocations { section, settings }
    }
}

/// The byte offset of the line that is exactly the table header `header` (comments and
/// surrounding blanks aside), if there is one.
fn header_offset(source: &SourceText, header: &str) -> Option<usize> {
    let text = source.text();
    // Only a line that contains `header` can be it: those are found by a substring search, so
    // that a load does not split every line of the file at its comment once per header
    // looked for (README, "Speed", has what that costs).
    text.match_indices(header).find_map(|(at, _)| {
        let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
        let end = text[at..].find('\n').map_or(text.len(), |i| at + i + 1);
        let line = &text[start..end];
        let code = line.split('#').next().unwrap_or(line).trim();
        (code == header).then(|| start + (line.len() - line.trim_start().len()))
    })
}

impl SynthesisSettings {
    /// The settings of a validated spec (defaults if it has no `[synthesis]`).
    pub fn from_spec(spec: &Spec) -> SynthesisSettings {
        spec.file
            .synthesis
            .as_ref()
            .map_or_else(SynthesisSettings::default, |section| SynthesisSettings {
                locations: SettingLocations::of_section(section, &spec.source),
                ..SynthesisSettings::from_section(section)
            })
    }

    /// The settings of a (validated) `[synthesis]` section (without their locations, which
    /// need the spec's text: see [`SynthesisSettings::from_spec`]).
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
            decay_rate: section
                .decay_rate
                .as_ref()
                .map_or(DEFAULT_DECAY_RATE, |v| *v.get_ref()),
            output_weights: map(&section.output_weights),
            control_weights: map(&section.control_weights),
            sensor_noise: map(&section.sensor_noise),
            robust: section.robust.as_ref().map(RobustSettings::from_section),
            locations: SettingLocations::default(),
        }
    }
}

/// How a number of `[synthesis]` may be.
#[derive(Clone, Copy)]
enum NumberSign {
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
    let variables = |list: &[VariableDeclaration]| -> Vec<String> {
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
            NumberSign::Positive,
        ));
    }
    if let Some(rate) = &section.decay_rate {
        errors.extend(number(
            source,
            rate,
            "`decay_rate` in [synthesis]",
            NumberSign::NonNegative,
        ));
    }
    for (table, map, names, what, sign) in [
        (
            "[synthesis.output_weights]",
            &section.output_weights,
            &performance,
            "a performance output",
            NumberSign::NonNegative,
        ),
        (
            "[synthesis.control_weights]",
            &section.control_weights,
            &controls,
            "a control",
            NumberSign::Positive,
        ),
        (
            "[synthesis.sensor_noise]",
            &section.sensor_noise,
            &measured,
            "a measured output",
            NumberSign::NonNegative,
        ),
    ] {
        for (key, value) in map {
            errors.extend(unknown_name(source, key, names, table, what));
            errors.extend(number(source, value, &format!("`{key}` in {table}"), sign));
        }
    }
    if let Some(robust) = &section.robust {
        errors.extend(super::robust::validate(file, robust, source));
    }
    errors
}

/// An error if `name` is not one of `names`.
pub(super) fn unknown_name(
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

/// The widest range of a nonzero number of `[synthesis]`: weights, noise levels, the gain
/// bound and the decay rate scale the generalized plant's blocks, and data spread over more
/// than 24 decades cannot be balanced in double precision (the LMIs square them), so the
/// solver would fail with a numerical error instead of an answer.
pub(crate) const SETTING_RANGE: (f64, f64) = (1e-12, 1e12);

/// An error if a number is not finite, has the wrong sign or is outside [`SETTING_RANGE`].
fn number(
    source: &SourceText,
    value: &Spanned<f64>,
    what: &str,
    sign: NumberSign,
) -> Option<SpecError> {
    let v = *value.get_ref();
    let (low, high) = SETTING_RANGE;
    let in_range = v == 0.0 || (low..=high).contains(&v.abs());
    let (ok, expected) = match sign {
        NumberSign::Positive => (
            v.is_finite() && v > 0.0 && in_range,
            "a number in [1e-12, 1e12]",
        ),
        NumberSign::NonNegative => (
            v.is_finite() && v >= 0.0 && in_range,
            "0 or a number in [1e-12, 1e12]",
        ),
    };
    (!ok).then(|| SpecError::Value {
        location: source.location(value.span().start),
        message: format!("{what} is {}; expected {expected}", readable(v)),
    })
}

/// A number as the user would write it: plain in [1e-4, 1e6), else in exponent form (so that
/// 1e300 does not print as 301 digits).
fn readable(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `header_offset` read line by line: every line, its code before a `#`, trimmed.
    fn header_offset_line_by_line(text: &str, header: &str) -> Option<usize> {
        let mut offset = 0;
        for line in text.split_inclusive('\n') {
            let code = line.split('#').next().unwrap_or(line).trim();
            if code == header {
                return Some(offset + (line.len() - line.trim_start().len()));
            }
            offset += line.len();
        }
        None
    }

    proptest! {
        /// The substring search finds the same line as reading every line.
        #[test]
        fn the_header_search_agrees_with_reading_every_line(
            pieces in proptest::collection::vec(
                prop::sample::select(vec![
                    "[synthesis]", "[synthesis.robust]", "#", "\n", "\r\n", " ", "\t", "x",
                    "=", "\"", "\u{a0}",
                ]),
                0..40,
            )
        ) {
            let text = pieces.concat();
            let source = SourceText::new("s.toml", text.as_str());
            for header in ["[synthesis]", "[synthesis.robust]"] {
                prop_assert_eq!(
                    header_offset(&source, header),
                    header_offset_line_by_line(&text, header)
                );
            }
        }
    }

    /// The header line is found where it stands alone (blanks and a comment aside), not
    /// where the same text is in a comment, a string or a longer header.
    #[test]
    fn the_header_is_the_line_that_is_only_the_header() {
        let text = "# [synthesis] in a comment\n\
                    title = \"[synthesis]\"\n\
                    [synthesis.robust]\n\
                    x = 1 # [synthesis]\r\n  \
                    [synthesis]  # the section\r\n\
                    [synthesis]\n";
        let source = SourceText::new("s.toml", text);
        let at = header_offset(&source, "[synthesis]").expect("a header");
        assert_eq!(source.location(at).line, 5);
        assert_eq!(source.location(at).column, 3);
        assert!(text[at..].starts_with("[synthesis]  #"));
        let robust = header_offset(&source, "[synthesis.robust]").expect("a header");
        assert_eq!(source.location(robust).line, 3);
        assert_eq!(header_offset(&source, "[synthesis.sensor_noise]"), None);
        let last_line = SourceText::new("s.toml", "a = 1\n[synthesis]");
        assert_eq!(header_offset(&last_line, "[synthesis]"), Some(6));
        assert_eq!(
            header_offset(
                &SourceText::new("s.toml", "x = 1 # [synthesis]"),
                "[synthesis]"
            ),
            None
        );
    }
}
