//! Bad input never crashes ridegen: valid specs mutated at random (lines dropped or duplicated,
//! numbers changed, identifiers swapped, the file truncated) either load and derive, or give a
//! clean error with a location — never a panic.

use proptest::prelude::*;
use proptest::sample::select;
use ridegen::mechanics::{Derivation, ModelError};
use std::path::Path;

const SPECS: [&str; 3] = [
    "specs/quarter_car.toml",
    "specs/half_car_pitch.toml",
    "specs/full_car_8dof_seat.toml",
];

#[derive(Clone, Debug)]
enum Mutation {
    DropLine(usize),
    DuplicateLine(usize),
    ChangeNumber(usize, String),
    SwapIdentifiers(usize, usize),
    Truncate(usize),
    InsertText(usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let number = prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e400".to_string()),
        Just("nan".to_string()),
        Just("-0.0".to_string()),
        Just("\"x\"".to_string()),
        (-1e6f64..1e6).prop_map(|v| format!("{v}")),
    ];
    let text = prop_oneof![
        Just("(".to_string()),
        Just(")".to_string()),
        Just("der(".to_string()),
        Just("^^".to_string()),
        Just("/0".to_string()),
        Just("[[springs]]\n".to_string()),
        Just("\"".to_string()),
        Just("sin(".repeat(300)),
        "[a-z_]{1,8}".prop_map(|s| s),
    ];
    prop_oneof![
        any::<usize>().prop_map(Mutation::DropLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), number).prop_map(|(i, n)| Mutation::ChangeNumber(i, n)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapIdentifiers(a, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), text).prop_map(|(i, t)| Mutation::InsertText(i, t)),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // An empty text (after a truncation to nothing) is one empty line, so that every
    // mutation has a line to work on.
    if lines.is_empty() {
        lines.push(String::new());
    }
    let n = lines.len();
    match m {
        Mutation::DropLine(i) => {
            lines.remove(i % n);
        }
        Mutation::DuplicateLine(i) => {
            let line = lines[i % n].clone();
            lines.insert(i % n, line);
        }
        Mutation::ChangeNumber(i, replacement) => {
            let numbers: Vec<(usize, usize, usize)> = lines
                .iter()
                .enumerate()
                .flat_map(|(l, line)| {
                    let mut spans = Vec::new();
                    let bytes = line.as_bytes();
                    let mut j = 0;
                    while j < bytes.len() {
                        if bytes[j].is_ascii_digit()
                            && (j == 0
                                || !bytes[j - 1].is_ascii_alphanumeric() && bytes[j - 1] != b'_')
                        {
                            let start = j;
                            while j < bytes.len() && (bytes[j].is_ascii_digit() || bytes[j] == b'.')
                            {
                                j += 1;
                            }
                            spans.push((l, start, j));
                        }
                        j += 1;
                    }
                    spans
                })
                .collect();
            if let Some((l, start, end)) = numbers.get(i % numbers.len().max(1)) {
                lines[*l].replace_range(start..end, replacement);
            }
        }
        Mutation::SwapIdentifiers(a, b) => {
            let joined = lines.join("\n");
            let words: Vec<&str> = joined
                .split(|c: char| !c.is_ascii_alphanumeric() && c != '_')
                .filter(|w| w.chars().next().is_some_and(|c| c.is_ascii_alphabetic()))
                .collect();
            if !words.is_empty() {
                let (x, y) = (
                    words[a % words.len()].to_string(),
                    words[b % words.len()].to_string(),
                );
                let swapped = joined
                    .replace(&x, "\u{1}")
                    .replace(&y, &x)
                    .replace('\u{1}', &y);
                return swapped;
            }
        }
        Mutation::Truncate(i) => {
            let cut = i % text.len().max(1);
            let cut = (0..=cut)
                .rev()
                .find(|c| text.is_char_boundary(*c))
                .unwrap_or(0);
            return text[..cut].to_string();
        }
        Mutation::InsertText(i, t) => {
            let l = i % n;
            let at = lines[l].len() / 2;
            let at = (0..=at)
                .rev()
                .find(|c| lines[l].is_char_boundary(*c))
                .unwrap_or(0);
            lines[l].insert_str(at, t);
        }
    }
    lines.join("\n")
}

/// Loads and derives; `Err` carries the message. A panic fails the property.
fn derive(text: &str) -> Result<Derivation, String> {
    let spec =
        ridegen::spec::from_str(Path::new("mutated.toml"), text).map_err(|e| e.to_string())?;
    Derivation::from_spec(&spec).map_err(|e: ModelError| e.to_string())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_specs_give_a_model_or_a_clean_error(which in 0..SPECS.len(), mutations in prop::collection::vec(mutation(), 1..4)) {
        let mut text = std::fs::read_to_string(SPECS[which]).unwrap();
        for m in &mutations {
            text = apply(&text, m);
        }
        let outcome = std::panic::catch_unwind(|| derive(&text));
        match outcome {
            Err(_) => prop_assert!(false, "panic on mutations {mutations:?}"),
            Ok(Ok(d)) => {
                // A valid model is a consistent one.
                let n = d.model.coordinates.len();
                prop_assert_eq!(d.state_space.a.shape(), (2 * n, 2 * n));
            }
            Ok(Err(message)) => {
                prop_assert!(message.starts_with("mutated.toml:"), "{message}");
            }
        }
    }
}

/// Found by the property in a local run: a truncation to nothing, then a dropped line, made
/// the test's own `apply` index an empty list of lines. Every mutation of an empty text is
/// defined, and the loader gives a clean error for each result.
#[test]
fn mutations_of_an_empty_text_are_defined() {
    for m in [
        Mutation::DropLine(0),
        Mutation::DuplicateLine(3),
        Mutation::ChangeNumber(1, "2".into()),
        Mutation::SwapIdentifiers(0, 1),
        Mutation::Truncate(5),
        Mutation::InsertText(7, "[[springs]]\n".into()),
    ] {
        let text = apply("", &m);
        let message = derive(&text).err().unwrap_or_default();
        assert!(message.starts_with("mutated.toml:"), "{m:?}: {message}");
    }
}

// ---------------------------------------------------------------------------------------------
// Hostile expressions: what line mutations of valid specs do not reach.

/// An expression of the spec language, generated as a tree and written out as text.
#[derive(Clone, Debug)]
enum Hostile {
    Name(&'static str),
    /// A definition (spec) or alias (reference file) declared before the one being built.
    Earlier(usize),
    Number(&'static str),
    Sum(Box<Hostile>, Box<Hostile>),
    Difference(Box<Hostile>, Box<Hostile>),
    Product(Box<Hostile>, Box<Hostile>),
    Quotient(Box<Hostile>, Box<Hostile>),
    /// Fractional, negative, huge and tiny powers.
    Power(Box<Hostile>, &'static str),
    Function(&'static str, Box<Hostile>),
    /// A function of zero: `ln(0)`, `sqrt(0)`, `exp(0)`, ...
    FunctionOfZero(&'static str),
    Derivative(Box<Hostile>, u8),
}

impl Hostile {
    /// The text, with `prefix` naming earlier definitions (`e`) or aliases (`a`); an index
    /// past the ones declared so far wraps around to one of them, or to `z_s` if there is none.
    fn text(&self, prefix: char, earlier: usize) -> String {
        let t = |h: &Hostile| h.text(prefix, earlier);
        match self {
            Hostile::Name(n) => n.to_string(),
            Hostile::Earlier(i) if earlier > 0 => format!("{prefix}{}", i % earlier),
            Hostile::Earlier(_) => "z_s".into(),
            Hostile::Number(n) => n.to_string(),
            Hostile::Sum(a, b) => format!("({} + {})", t(a), t(b)),
            Hostile::Difference(a, b) => format!("({} - {})", t(a), t(b)),
            Hostile::Product(a, b) => format!("{} * {}", t(a), t(b)),
            Hostile::Quotient(a, b) => format!("({}) / ({})", t(a), t(b)),
            Hostile::Power(a, e) => format!("({})^({e})", t(a)),
            Hostile::Function(f, a) => format!("{f}({})", t(a)),
            Hostile::FunctionOfZero(f) => format!("{f}(0)"),
            Hostile::Derivative(a, 1) => format!("der({})", t(a)),
            Hostile::Derivative(a, n) => format!("der({}, {n})", t(a)),
        }
    }
}

const FUNCTIONS: &[&str] = &["sin", "cos", "tan", "exp", "ln", "sqrt"];

fn hostile() -> impl Strategy<Value = Hostile> {
    let leaf = prop_oneof![
        4 => select(&["z_s", "z_u", "f", "zr", "k_s", "c_t", "m_s", "d_s", "d_t"][..]).prop_map(Hostile::Name),
        2 => (0..8usize).prop_map(Hostile::Earlier),
        1 => select(&["0", "1", "2", "-2", "0.5", "1e38", "1.7e38", "1e-300", "1e300"][..]).prop_map(Hostile::Number),
        1 => select(FUNCTIONS).prop_map(Hostile::FunctionOfZero),
    ];
    leaf.prop_recursive(5, 48, 2, move |inner| {
        let boxed = || inner.clone().prop_map(Box::new);
        prop_oneof![
            (boxed(), boxed()).prop_map(|(a, b)| Hostile::Sum(a, b)),
            (boxed(), boxed()).prop_map(|(a, b)| Hostile::Difference(a, b)),
            (boxed(), boxed()).prop_map(|(a, b)| Hostile::Product(a, b)),
            (boxed(), boxed()).prop_map(|(a, b)| Hostile::Quotient(a, b)),
            (
                boxed(),
                select(
                    &[
                        "1/2",
                        "-1/2",
                        "1/3",
                        "-2/3",
                        "3/2",
                        "2",
                        "-1",
                        "-3",
                        "20",
                        "-127",
                        "1000000000",
                        "0.5"
                    ][..]
                )
            )
                .prop_map(|(a, e)| Hostile::Power(a, e)),
            (select(FUNCTIONS), boxed()).prop_map(|(f, a)| Hostile::Function(f, a)),
            (boxed(), 1..5u8).prop_map(|(a, n)| Hostile::Derivative(a, n)),
        ]
    })
}

/// Where a hostile expression goes in the quarter car.
const TARGETS: [&str; 4] = [
    "extension = \"d_s\"",
    "force = \"f\"",
    "expr = \"der(z_s)\"",
    "stiffness = \"k_s\"",
];

/// The quarter car with hostile definitions (each over the ones before it) and a hostile
/// expression at each chosen target.
fn hostile_spec(definitions: &[Hostile], targets: &[(usize, Hostile)]) -> String {
    let mut text = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let bodies: String = definitions
        .iter()
        .enumerate()
        .map(|(i, d)| format!("e{i} = \"{}\"\n", d.text('e', i)))
        .collect();
    text = text.replacen(
        "d_t = \"z_u - zr\"",
        &format!("d_t = \"z_u - zr\"\n{bodies}"),
        1,
    );
    for (which, e) in targets {
        let target = TARGETS[*which % TARGETS.len()];
        let key = target.split(' ').next().unwrap_or("expr");
        let replacement = format!("{key} = \"{}\"", e.text('e', definitions.len()));
        text = text.replacen(target, &replacement, 1);
    }
    text
}

/// A reference file for `audit --against` with hostile aliases (each over the ones before it).
fn hostile_reference(aliases: &[Hostile], lhs: &Hostile) -> String {
    let bodies: String = aliases
        .iter()
        .enumerate()
        .map(|(i, a)| format!("a{i} = \"{}\"\n", a.text('a', i)))
        .collect();
    format!(
        "[source]\ntitle = \"hostile\"\n\n[aliases]\n{bodies}\n[[equations]]\nlabel = \"(1)\"\n\
         coordinate = \"z_s\"\nlhs = \"{}\"\nrhs = \"0\"\n",
        lhs.text('a', aliases.len())
    )
}

/// Derives the spec and audits it against the reference, on a thread that must finish within
/// the budget; every error must be located in its file.
fn derive_and_audit_within(spec: String, reference: String, seconds: u64) -> Result<(), String> {
    let (sender, receiver) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let outcome = std::panic::catch_unwind(|| -> Result<(), String> {
                let derivation = derive(&spec)?;
                let (source, reference) =
                    ridegen::spec::reference_from_str(Path::new("reference.toml"), &reference)
                        .map_err(|e| e.to_string())?;
                ridegen::audit::audit(&derivation, &source, &reference)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            });
            let _ = sender.send(outcome.map_err(|_| "panic".to_string()));
        })
        .map_err(|e| e.to_string())?;
    let outcome = receiver
        .recv_timeout(std::time::Duration::from_secs(seconds))
        .map_err(|_| format!("no result within {seconds} s"))?;
    match outcome? {
        Ok(()) => Ok(()),
        Err(message)
            if message.starts_with("mutated.toml:") || message.starts_with("reference.toml:") =>
        {
            Ok(())
        }
        Err(message) => Err(format!("an error without a location: {message}")),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    /// Hostile definitions, element expressions, outputs and aliases give a model and an audit,
    /// or a located error, within 20 s each (the budgets make it a few milliseconds; the
    /// margin is for a loaded machine) — never a panic, a hang or an unlocated message.
    #[test]
    fn hostile_expressions_give_a_result_or_a_located_error_within_the_budget(
        definitions in prop::collection::vec(hostile(), 0..6),
        targets in prop::collection::vec((0..TARGETS.len(), hostile()), 1..4),
        aliases in prop::collection::vec(hostile(), 0..6),
        lhs in hostile(),
    ) {
        let spec = hostile_spec(&definitions, &targets);
        let reference = hostile_reference(&aliases, &lhs);
        let outcome = derive_and_audit_within(spec.clone(), reference.clone(), 20);
        prop_assert!(outcome.is_ok(), "{}\n--- spec\n{spec}\n--- reference\n{reference}", outcome.unwrap_err());
    }
}

/// Thousands of aliases, each 90 `sin(` deep around the one before, overflowed the stack;
/// now the definitions' nesting limit refuses them, located at the alias.
#[test]
fn deeply_nested_aliases_are_a_located_error() {
    let spec = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let mut bodies = String::from("a0 = \"z_s\"\n");
    for i in 1..=2000 {
        let body = format!("{}a{}{}", "sin(".repeat(90), i - 1, ")".repeat(90));
        bodies.push_str(&format!("a{i} = \"{body}\"\n"));
    }
    let reference = format!(
        "[source]\ntitle = \"deep\"\n\n[aliases]\n{bodies}\n[[equations]]\nlabel = \"(1)\"\n\
         coordinate = \"z_s\"\nlhs = \"a2000\"\nrhs = \"0\"\n"
    );
    assert_eq!(
        derive_and_audit_within(spec.clone(), reference.clone(), 60),
        Ok(())
    );
    let derivation = derive(&spec).unwrap();
    let (source, parsed) =
        ridegen::spec::reference_from_str(Path::new("reference.toml"), &reference).unwrap();
    let message = ridegen::audit::audit(&derivation, &source, &parsed)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        message.contains("nested") && message.starts_with("reference.toml:"),
        "{message}"
    );
}
