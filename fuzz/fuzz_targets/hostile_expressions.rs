//! Fuzzes the symbolic engine through whole specs and reference files, with expressions built
//! from the input bytes by a grammar that reaches what line mutations of valid specs do not:
//! fractional and negative powers (also of zero), functions of zero, huge and tiny constants,
//! derivatives of every order, definitions nested on definitions, and reference-file aliases
//! nested on aliases. Every run must end in a model (and an audit) or in an error located in
//! the file, `error: FILE:LINE:COLUMN: ...`; a panic, a hang (libFuzzer's -timeout) or an
//! allocation beyond -rss_limit_mb is a finding.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ridegen::mechanics::Derivation;
use std::path::Path;

/// The input bytes as a stream of choices (zeros once they run out).
struct Choices<'a>(&'a [u8]);

impl Choices<'_> {
    fn next(&mut self) -> u8 {
        match self.0.split_first() {
            Some((first, rest)) => {
                self.0 = rest;
                *first
            }
            None => 0,
        }
    }

    fn pick<'s>(&mut self, options: &[&'s str]) -> &'s str {
        options[self.next() as usize % options.len()]
    }
}

const EXPONENTS: &[&str] = &[
    "1/2",
    "-1/2",
    "1/3",
    "-2/3",
    "2",
    "-1",
    "3/2",
    "-127",
    "20",
    "1000000000",
    "0.5",
    "-3",
];
const NUMBERS: &[&str] = &[
    "0", "1", "2", "-2", "1e38", "1.7e38", "1e-300", "0.5", "1e300",
];
const FUNCTIONS: &[&str] = &["sin", "cos", "tan", "exp", "ln", "sqrt"];

/// An expression over `names`, at most `depth` levels of operators deep.
fn expression(c: &mut Choices, depth: u8, names: &[String]) -> String {
    let leaf = |c: &mut Choices| names[c.next() as usize % names.len()].clone();
    if depth == 0 {
        return leaf(c);
    }
    let sub = |c: &mut Choices| expression(c, depth - 1, names);
    match c.next() % 13 {
        0 | 1 => leaf(c),
        2 => format!("({} + {})", sub(c), sub(c)),
        3 => format!("({} - {})", sub(c), sub(c)),
        4 => format!("{} * {}", sub(c), sub(c)),
        5 => format!("({}) / ({})", sub(c), sub(c)),
        6 => format!("({})^({})", sub(c), c.pick(EXPONENTS)),
        7 => format!("{}({})", c.pick(FUNCTIONS), sub(c)),
        8 => format!("{}(0)", c.pick(FUNCTIONS)),
        9 => format!("der({})", sub(c)),
        10 => format!("der({}, {})", sub(c), 1 + c.next() % 4),
        11 => format!("-({})", sub(c)),
        _ => c.pick(NUMBERS).to_string(),
    }
}

/// How deep the next expression may nest: 1 to 4 levels of operators.
fn depth(c: &mut Choices) -> u8 {
    1 + c.next() % 4
}

const QUARTER_CAR: &str = include_str!("../../specs/quarter_car.toml");

fuzz_target!(|data: &[u8]| {
    let mut c = Choices(data);
    let mut names: Vec<String> = ["z_s", "z_u", "f", "zr", "k_s", "c_t", "m_s", "d_s"]
        .map(String::from)
        .to_vec();
    // Definitions, each over the names before it (chains of definitions on definitions).
    let mut definitions = String::new();
    for i in 0..c.next() % 8 {
        let body = {
            let d = depth(&mut c);
            expression(&mut c, d, &names)
        };
        definitions.push_str(&format!("e{i} = \"{body}\"\n"));
        names.push(format!("e{i}"));
    }
    let mut spec = QUARTER_CAR.replace(
        "d_t = \"z_u - zr\"",
        &format!("d_t = \"z_u - zr\"\n{definitions}"),
    );
    // One element expression, an actuator force and an output from the same grammar.
    for target in [
        "extension = \"d_s\"",
        "force = \"f\"",
        "expr = \"der(z_s)\"",
    ] {
        if c.next() % 2 == 0 {
            let key = target.split(' ').next().unwrap_or("expr");
            let e = {
                let d = depth(&mut c);
                expression(&mut c, d, &names)
            };
            spec = spec.replacen(target, &format!("{key} = \"{e}\""), 1);
        }
    }
    let located = |message: String| {
        assert!(
            message.starts_with("fuzz.toml:") || message.starts_with("reference.toml:"),
            "an error without a location: {message}"
        )
    };
    let parsed = ridegen::spec::from_str(Path::new("fuzz.toml"), &spec);
    let Ok(loaded) = parsed else {
        return located(parsed.err().map(|e| e.to_string()).unwrap_or_default());
    };
    let derivation = match Derivation::from_spec(&loaded) {
        Ok(d) => d,
        Err(e) => return located(e.to_string()),
    };
    // A reference file whose aliases refer to aliases, over the spec's names.
    let mut aliases = String::new();
    let mut alias_names = names.clone();
    for i in 0..c.next() % 8 {
        let body = {
            let d = depth(&mut c);
            expression(&mut c, d, &alias_names)
        };
        aliases.push_str(&format!("a{i} = \"{body}\"\n"));
        alias_names.push(format!("a{i}"));
    }
    let lhs = {
        let d = depth(&mut c);
        expression(&mut c, d, &alias_names)
    };
    let reference = format!(
        "[source]\ntitle = \"fuzz\"\n\n[aliases]\n{aliases}\n[[equations]]\nlabel = \"(1)\"\n\
         coordinate = \"z_s\"\nlhs = \"{lhs}\"\nrhs = \"0\"\n"
    );
    match ridegen::spec::reference_from_str(Path::new("reference.toml"), &reference) {
        Ok((source, reference)) => {
            if let Err(e) = ridegen::audit::audit(&derivation, &source, &reference) {
                located(e.to_string());
            }
        }
        Err(e) => located(e.to_string()),
    }
});
