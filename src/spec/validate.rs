//! Checks of a deserialized spec that serde cannot express: names, uniqueness, values, sizes,
//! and references between sections. Expressions are not parsed here (the expression module does
//! that, locating its errors with [`SourceText::offset_in_string`]).

use std::collections::HashMap;
use std::ops::Range;

use toml::Spanned;
use toml::de::DeTable;

use super::error::{SpecError, closest};
use super::reserved::{
    generated_identifiers, generated_reservation, public_identifiers, reserved_by,
};
use super::schema::{ExprText, SpecFile};
use super::source::SourceText;

/// At most this many generalized coordinates.
pub const MAX_COORDINATES: usize = 1000;
/// At most this many declared names in all (parameters, coordinates, controls, disturbances,
/// definitions), and this many outputs of each kind.
pub const MAX_DECLARATIONS: usize = 10_000;
/// At most this many elements (masses, springs, ...) in all.
pub const MAX_ELEMENTS: usize = 10_000;
/// At most this many characters in one expression string.
pub const MAX_EXPRESSION_CHARS: usize = 10_000;
/// At most this many characters in a name (MATLAB's `namelengthmax`; C guarantees 63
/// significant characters too).
pub const MAX_NAME_CHARS: usize = 63;
/// At most this many bytes in a spec or reference file.
pub const MAX_FILE_BYTES: usize = 10_000_000;

/// All checks of a spec; the errors in no particular order.
pub(crate) fn validate(file: &SpecFile, source: &SourceText, tree: &DeTable<'_>) -> Vec<SpecError> {
    let mut errors = Vec::new();
    let mut push = |e: Option<SpecError>| errors.extend(e);
    // Every identifier the generated code defines, built once for all the checks below.
    let generated = generated_identifiers(file.model.name.get_ref());

    // The model name.
    let model_error = check_name(source, &file.model.name, "the model");
    let model_valid = model_error.is_none();
    push(model_error);
    if model_valid {
        push(generated_reserved(file, source, &generated));
    }
    if let Some(reference) = &file.model.reference
        && reference.get_ref().trim().is_empty()
    {
        push(Some(SpecError::Structure {
            location: source.location(reference.span().start),
            message: "empty `reference` in [model]; expected the path of a reference file, \
                      e.g. \"paper_equations.toml\", or no `reference` key"
                .to_string(),
        }));
    }

    // Declared names: each an identifier, not reserved, and declared once.
    let mut declarations: Vec<(&Spanned<String>, &'static str)> = Vec::new();
    declarations.extend(file.parameters.keys().map(|k| (k, "a parameter")));
    declarations.extend(file.coordinates.iter().map(|v| (&v.name, "a coordinate")));
    declarations.extend(file.controls.iter().map(|v| (&v.name, "a control")));
    declarations.extend(file.disturbances.iter().map(|v| (&v.name, "a disturbance")));
    declarations.extend(file.definitions.keys().map(|k| (k, "a definition")));
    for (name, what) in &declarations {
        push(check_name(source, name, what));
    }
    errors.extend(generated_collisions(
        file,
        source,
        &generated,
        &declarations,
    ));
    errors.extend(duplicates(
        source,
        &declarations,
        "across parameters, coordinates, controls, disturbances and definitions",
    ));
    if declarations.len() > MAX_DECLARATIONS {
        let (name, _) = declarations[MAX_DECLARATIONS];
        errors.push(limit(
            source,
            name.span(),
            format!(
                "too many declared names ({}); expected at most {MAX_DECLARATIONS} parameters, \
                 coordinates, controls, disturbances and definitions in all",
                declarations.len()
            ),
        ));
    }

    // Outputs: names unique within each list.
    for (outputs, table) in [
        (&file.performance_outputs, "performance_outputs"),
        (&file.measured_outputs, "measured_outputs"),
    ] {
        let what = if table == "performance_outputs" {
            "a performance output"
        } else {
            "a measured output"
        };
        let names: Vec<_> = outputs.iter().map(|o| (&o.name, what)).collect();
        for (name, what) in &names {
            errors.extend(check_name(source, name, what));
        }
        errors.extend(generated_collisions(file, source, &generated, &names));
        errors.extend(duplicates(source, &names, &format!("within [[{table}]]")));
        if outputs.len() > MAX_DECLARATIONS {
            errors.push(limit(
                source,
                outputs[MAX_DECLARATIONS].name.span(),
                format!(
                    "too many [[{table}]] ({}); expected at most {MAX_DECLARATIONS}",
                    outputs.len()
                ),
            ));
        }
    }

    // Parameter values.
    for (name, parameter) in &file.parameters {
        let value = *parameter.value.get_ref();
        let location = source.location(parameter.value.span().start);
        if !value.is_finite() {
            errors.push(SpecError::Value {
                location,
                message: format!("parameter `{name}` has value {value}; expected a finite number"),
            });
        } else if parameter.positive && value <= 0.0 {
            errors.push(SpecError::Value {
                location,
                message: format!(
                    "parameter `{name}` is declared `positive = true` but its value is {value}; \
                     expected a value > 0 (or remove `positive = true`)"
                ),
            });
        }
    }

    // Coordinates: at least one, not too many.
    if file.coordinates.is_empty() {
        let span = tree
            .get_key_value("coordinates")
            .map_or(0..0, |(key, _)| key.span());
        errors.push(SpecError::Structure {
            location: source.location(span.start),
            message: "no coordinates; expected at least one [[coordinates]] table with \
                      `name = \"...\"`"
                .to_string(),
        });
    }
    if file.coordinates.len() > MAX_COORDINATES {
        errors.push(limit(
            source,
            file.coordinates[MAX_COORDINATES].name.span(),
            format!(
                "too many coordinates ({}); expected at most {MAX_COORDINATES}",
                file.coordinates.len()
            ),
        ));
    }

    // Elements: not too many in all.
    let element_spans: Vec<Range<usize>> = file
        .masses
        .iter()
        .map(|e| e.mass.span())
        .chain(file.inertias.iter().map(|e| e.inertia.span()))
        .chain(file.springs.iter().map(|e| e.stiffness.span()))
        .chain(file.gravity.iter().map(|e| e.mass.span()))
        .chain(file.dampers.iter().map(|e| e.damping.span()))
        .chain(file.actuators.iter().map(|e| e.force.span()))
        .collect();
    if element_spans.len() > MAX_ELEMENTS {
        let mut spans = element_spans.clone();
        spans.sort_by_key(|s| s.start);
        errors.push(limit(
            source,
            spans[MAX_ELEMENTS].clone(),
            format!(
                "too many elements ({}); expected at most {MAX_ELEMENTS} masses, inertias, \
                 springs, gravity, dampers and actuators in all",
                element_spans.len()
            ),
        ));
    }

    // Expression strings: not too long.
    for (what, expr) in expressions(file) {
        let chars = expr.get_ref().chars().count();
        if chars > MAX_EXPRESSION_CHARS {
            errors.push(limit(
                source,
                expr.span(),
                format!(
                    "{what} is {chars} characters long; expected at most {MAX_EXPRESSION_CHARS} \
                     (split it with [definitions])"
                ),
            ));
        }
    }

    // Generalized forces act on coordinates.
    let coordinates: Vec<&str> = file
        .coordinates
        .iter()
        .map(|c| c.name.get_ref().as_str())
        .collect();
    for key in file.generalized_forces.keys() {
        if !coordinates.contains(&key.get_ref().as_str()) {
            let mut message = format!(
                "`{key}` in [generalized_forces] is not a coordinate; expected one of: {}",
                coordinates.join(", ")
            );
            if let Some(close) = closest(key.get_ref(), &coordinates) {
                message.push_str(&format!(" (did you mean `{close}`?)"));
            }
            errors.push(SpecError::Structure {
                location: source.location(key.span().start),
                message,
            });
        }
    }

    // Gravity without its own `g` needs a parameter `g`.
    if !file.parameters.contains_key("g") {
        for (i, element) in file.gravity.iter().enumerate() {
            if element.g.is_none() {
                errors.push(SpecError::Structure {
                    location: source.location(element.mass.span().start),
                    message: format!(
                        "[[gravity]] #{} has no `g` and no parameter `g` is declared; expected \
                         a parameter `g = {{ value = 9.81, unit = \"m/s^2\" }}` or `g = \"...\"` \
                         in this element",
                        i + 1
                    ),
                });
            }
        }
    }

    // The synthesis settings name outputs and controls of this spec.
    errors.extend(super::synthesis::validate(file, source));
    errors.extend(super::operating_point::validate(file, source));
    errors.extend(super::roles::validate(file, source));

    if let Some(simulation) = &file.simulation {
        errors.extend(check_simulation(simulation, file, source));
    }

    errors
}

/// `[simulation]`: a known scenario, positive numbers, coordinates that exist.
fn check_simulation(
    section: &super::schema::SimulationSection,
    file: &SpecFile,
    source: &SourceText,
) -> Vec<SpecError> {
    let mut errors = Vec::new();
    let value_error = |span: Range<usize>, message: String| SpecError::Value {
        location: source.location(span.start),
        message,
    };
    if let Some(scenario) = &section.scenario {
        let text = scenario.get_ref().trim();
        let known = text == "bump"
            || text == "sweep"
            || text == "step"
            || text.strip_prefix("iso8608:").is_some_and(|class| {
                class.len() == 1
                    && ('A'..='H')
                        .contains(&class.chars().next().unwrap_or(' ').to_ascii_uppercase())
            });
        if !known {
            errors.push(value_error(
                scenario.span(),
                format!(
                    "unknown scenario `{text}` in [simulation]; expected \"bump\", \"sweep\", \
                     \"iso8608:X\" with X a road class A-H (e.g. \"iso8608:C\") or \"step\""
                ),
            ));
        }
    }
    for (key, value) in [
        ("speed", &section.speed),
        ("duration", &section.duration),
        ("time_step", &section.time_step),
        ("bump_height", &section.bump_height),
        ("bump_length", &section.bump_length),
        ("sweep_amplitude", &section.sweep_amplitude),
        ("sweep_start", &section.sweep_start),
        ("sweep_end", &section.sweep_end),
        ("step_rise", &section.step_rise),
    ] {
        if let Some(value) = value {
            let v = *value.get_ref();
            if !(v.is_finite() && v > 0.0) {
                errors.push(value_error(
                    value.span(),
                    format!("`{key}` in [simulation] is {v}; expected a finite number > 0"),
                ));
            }
        }
    }
    for (key, value) in [
        ("bump_start", &section.bump_start),
        ("step_start", &section.step_start),
    ] {
        if let Some(start) = value {
            let v = *start.get_ref();
            if !(v.is_finite() && v >= 0.0) {
                errors.push(value_error(
                    start.span(),
                    format!("`{key}` in [simulation] is {v}; expected a finite number ≥ 0"),
                ));
            }
        }
    }
    if let Some(seed) = &section.seed
        && *seed.get_ref() < 0
    {
        errors.push(value_error(
            seed.span(),
            format!(
                "`seed` in [simulation] is {}; expected an integer ≥ 0",
                seed.get_ref()
            ),
        ));
    }
    let coordinates: Vec<&str> = file
        .coordinates
        .iter()
        .map(|c| c.name.get_ref().as_str())
        .collect();
    for (key, name) in [
        ("seat", &section.seat),
        ("pitch", &section.pitch),
        ("roll", &section.roll),
    ] {
        if let Some(name) = name
            && !coordinates.contains(&name.get_ref().as_str())
        {
            let mut message = format!(
                "`{key} = \"{}\"` in [simulation] is not a coordinate; expected one of: {}",
                name.get_ref(),
                coordinates.join(", ")
            );
            if let Some(close) = closest(name.get_ref(), &coordinates) {
                message.push_str(&format!(" (did you mean `{close}`?)"));
            }
            errors.push(SpecError::Structure {
                location: source.location(source.offset_in_string(name.span(), 0)),
                message,
            });
        }
    }
    errors
}

/// Every expression string of the spec, with words saying what it is.
fn expressions(file: &SpecFile) -> Vec<(String, &ExprText)> {
    let mut out: Vec<(String, &ExprText)> = Vec::new();
    for (name, expr) in &file.definitions {
        out.push((format!("definition `{name}`"), expr));
    }
    let numbered = |table: &str, i: usize, key: &str| format!("`{key}` of [[{table}]] #{}", i + 1);
    for (i, e) in file.masses.iter().enumerate() {
        out.push((numbered("masses", i, "mass"), &e.mass));
        out.push((numbered("masses", i, "position"), &e.position));
    }
    for (i, e) in file.inertias.iter().enumerate() {
        out.push((numbered("inertias", i, "inertia"), &e.inertia));
        out.push((numbered("inertias", i, "angle"), &e.angle));
    }
    for (i, e) in file.springs.iter().enumerate() {
        out.push((numbered("springs", i, "stiffness"), &e.stiffness));
        out.push((numbered("springs", i, "extension"), &e.extension));
    }
    for (i, e) in file.gravity.iter().enumerate() {
        out.push((numbered("gravity", i, "mass"), &e.mass));
        out.push((numbered("gravity", i, "height"), &e.height));
        if let Some(g) = &e.g {
            out.push((numbered("gravity", i, "g"), g));
        }
    }
    for (i, e) in file.dampers.iter().enumerate() {
        out.push((numbered("dampers", i, "damping"), &e.damping));
        out.push((numbered("dampers", i, "extension"), &e.extension));
    }
    for (i, e) in file.actuators.iter().enumerate() {
        out.push((numbered("actuators", i, "force"), &e.force));
        out.push((numbered("actuators", i, "along"), &e.along));
    }
    if let Some(energies) = &file.energies {
        for (key, expr) in [
            ("kinetic", &energies.kinetic),
            ("potential", &energies.potential),
            ("dissipation", &energies.dissipation),
        ] {
            if let Some(expr) = expr {
                out.push((format!("`{key}` in [energies]"), expr));
            }
        }
    }
    for (name, expr) in &file.generalized_forces {
        out.push((format!("generalized force `{name}`"), expr));
    }
    for (i, o) in file.performance_outputs.iter().enumerate() {
        out.push((numbered("performance_outputs", i, "expr"), &o.expr));
    }
    for (i, o) in file.measured_outputs.iter().enumerate() {
        out.push((numbered("measured_outputs", i, "expr"), &o.expr));
    }
    if let Some(wheelbase) = file.simulation.as_ref().and_then(|s| s.wheelbase.as_ref()) {
        out.push(("`wheelbase` in [simulation]".to_string(), wheelbase));
    }
    out
}

fn limit(source: &SourceText, span: Range<usize>, message: String) -> SpecError {
    SpecError::Limit {
        location: source.location(span.start),
        message,
    }
}

/// Checks that a declared name is an identifier that no target language reserves. `what` says
/// what the name names, with its article ("a parameter", "the model", ...).
pub(crate) fn check_name(
    source: &SourceText,
    name: &Spanned<String>,
    what: &str,
) -> Option<SpecError> {
    let text = name.get_ref();
    let at_char = |index: usize| source.location(source.offset_in_string(name.span(), index));
    let error = |index: usize, message: String| SpecError::Name {
        location: at_char(index),
        name: text.clone(),
        message,
    };
    let identifier = "an identifier: a letter, then letters, digits or `_` (e.g. `z_s`)";
    let Some(first) = text.chars().next() else {
        return Some(error(
            0,
            format!("empty name for {what}; expected {identifier}"),
        ));
    };
    if first == '_' {
        return Some(error(
            0,
            format!(
                "`{text}` cannot be the name of {what}: MATLAB/Octave names must begin with a \
                 letter, and C reserves names beginning with `_` and a capital or another `_`; \
                 expected {identifier}"
            ),
        ));
    }
    if let Some((index, c)) = text
        .chars()
        .enumerate()
        .find(|&(i, c)| !(c.is_ascii_alphabetic() || (i > 0 && (c.is_ascii_digit() || c == '_'))))
    {
        let c = if c.is_whitespace() || c.is_control() {
            format!("{c:?}")
        } else {
            format!("`{c}`")
        };
        return Some(error(
            index,
            format!(
                "`{text}` is not a valid name for {what}: character {c} is not allowed; \
                 expected {identifier}"
            ),
        ));
    }
    if let Some(index) = text.find("__") {
        return Some(error(
            index,
            format!(
                "`{text}` cannot be the name of {what}: C++ reserves every name containing `__`; \
                 expected {identifier} without two `_` in a row"
            ),
        ));
    }
    let length = text.chars().count();
    if length > MAX_NAME_CHARS {
        return Some(error(
            MAX_NAME_CHARS,
            format!(
                "the name `{text}` of {what} is {length} characters long; expected at most \
                 {MAX_NAME_CHARS} (MATLAB's namelengthmax)"
            ),
        ));
    }
    if let Some(reservation) = reserved_by(text) {
        return Some(error(
            0,
            format!(
                "`{text}` cannot be the name of {what}: it is {} in {}; expected another name \
                 (e.g. `{text}_1` or a more descriptive one)",
                reservation.role, reservation.language
            ),
        ));
    }
    None
}

/// Declared names that the generated code of the model defines itself (`PREFIX_NX`,
/// `prefix_state_space`, `Params`, …), and generated identifiers of the model that a language
/// reserves (a model whose macros would be standard macros); `generated` is
/// [`generated_identifiers`] of the model.
fn generated_collisions(
    file: &SpecFile,
    source: &SourceText,
    generated: &[String],
    names: &[(&Spanned<String>, &'static str)],
) -> Vec<SpecError> {
    let model = file.model.name.get_ref();
    let mut errors = Vec::new();
    for (name, what) in names {
        let text = name.get_ref();
        if reserved_by(text).is_none()
            && let Some(reservation) = generated_reservation(generated, text)
        {
            errors.push(SpecError::Name {
                location: source.location(source.offset_in_string(name.span(), 0)),
                name: text.clone(),
                message: format!(
                    "`{text}` cannot be the name of {what}: it is {} in {} `{model}`; expected \
                     another name (e.g. `{text}_1`)",
                    reservation.role, reservation.language
                ),
            });
        }
    }
    errors
}

/// The model's name, when an identifier generated from it is reserved by a language (e.g. a
/// model whose `PREFIX_H` guard would be a standard macro); `generated` is
/// [`generated_identifiers`] of the model.
fn generated_reserved(
    file: &SpecFile,
    source: &SourceText,
    generated: &[String],
) -> Option<SpecError> {
    let model = file.model.name.get_ref();
    if let Some(longest) = public_identifiers(generated)
        .iter()
        .filter(|g| g.contains(model.as_str()))
        .max_by_key(|g| g.chars().count())
        && longest.chars().count() > MAX_NAME_CHARS
    {
        let room = MAX_NAME_CHARS - (longest.chars().count() - model.chars().count());
        return Some(SpecError::Name {
            location: source.location(source.offset_in_string(file.model.name.span(), 0)),
            name: model.clone(),
            message: format!(
                "the model name `{model}` is too long: its generated `{longest}` would have {} \
                 characters, more than {MAX_NAME_CHARS} (MATLAB's namelengthmax truncates \
                 function names); expected a model name of at most {room} characters",
                longest.chars().count()
            ),
        });
    }
    generated
        .iter()
        .find_map(|g| reserved_by(g).map(|r| (g, r)))
        .map(|(generated, reservation)| SpecError::Name {
            location: source.location(source.offset_in_string(file.model.name.span(), 0)),
            name: model.clone(),
            message: format!(
                "`{model}` cannot be the name of the model: its generated `{generated}` is {} in \
                 {}; expected another model name",
                reservation.role, reservation.language
            ),
        })
}

/// Names declared more than once, reported at each later occurrence (in file order).
pub(crate) fn duplicates(
    source: &SourceText,
    names: &[(&Spanned<String>, &'static str)],
    scope: &str,
) -> Vec<SpecError> {
    let mut in_file_order: Vec<_> = names.to_vec();
    in_file_order.sort_by_key(|(name, _)| name.span().start);
    let mut first_seen: HashMap<&str, (&Spanned<String>, &str)> = HashMap::new();
    let mut errors = Vec::new();
    for (name, what) in in_file_order {
        match first_seen.get(name.get_ref().as_str()) {
            Some((first, first_what)) => {
                // Both located at the first character of the name (inside the quotes, if any).
                let at = |name: &Spanned<String>| {
                    source.location(source.offset_in_string(name.span(), 0))
                };
                let first_location = at(first);
                errors.push(SpecError::Duplicate {
                    location: at(name),
                    name: name.get_ref().clone(),
                    message: format!(
                        "`{name}` is declared twice: as {what} here and as {first_what} at \
                         {first_location}; expected each name once {scope}"
                    ),
                    first: Box::new(first_location),
                });
            }
            None => {
                first_seen.insert(name.get_ref().as_str(), (name, what));
            }
        }
    }
    errors
}
