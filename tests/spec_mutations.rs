//! Bad input never crashes ridegen: valid specs mutated at random (lines dropped or duplicated,
//! numbers changed, identifiers swapped, the file truncated) either load and derive, or give a
//! clean error with a location — never a panic.

use proptest::prelude::*;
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
                prop_assert!(message.starts_with("error: "), "{message}");
                prop_assert!(!message.trim().is_empty());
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
        assert!(message.starts_with("error: "), "{m:?}: {message}");
    }
}
