//! Names a spec may not declare, because a language ridegen reads or writes gives them a meaning.
//!
//! Declared names (parameters, coordinates, inputs, definitions, outputs, the model) become
//! identifiers in generated Rust, C (whose headers may be included from C++) and MATLAB/Octave
//! code, and are read by ridegen's own expression language. A name any of them reserves would
//! give code that does not compile, or that silently means something else (`pi`, `i`, `eps` in
//! MATLAB). Reserved are: the keywords of each language, MATLAB's constants, the object-like
//! macros of the C standard headers (`M_PI`, `EOF`, `NULL`, `linux` under gnu17, …: the
//! parameter struct would not compile; `c_macros.txt`), and every identifier ridegen itself
//! generates for the model ([`generated_identifiers`]: `PREFIX_NX`, `prefix_state_space`,
//! `Params`, …).
use std::sync::OnceLock;

/// Why a name is reserved: by which language, and as what.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reservation {
    /// The language, e.g. `"MATLAB/Octave"`.
    pub language: &'static str,
    /// What the name is there, e.g. `"a keyword"`.
    pub role: &'static str,
}

/// Function names of ridegen's expression language.
pub const EXPRESSION_FUNCTIONS: &[&str] = &["sin", "cos", "tan", "exp", "ln", "sqrt", "der"];

/// Rust 2024 strict and reserved keywords (and `_`).
const RUST: &[&str] = &[
    "_", "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum",
    "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move",
    "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true",
    "type", "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "gen",
    "macro", "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
];

/// C keywords of C99, C11 and C23.
const C: &[&str] = &[
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "_Bool",
    "_Complex",
    "_Imaginary",
    "_Alignas",
    "_Alignof",
    "_Atomic",
    "_Generic",
    "_Noreturn",
    "_Static_assert",
    "_Thread_local",
    "alignas",
    "alignof",
    "bool",
    "constexpr",
    "false",
    "nullptr",
    "static_assert",
    "thread_local",
    "true",
    "typeof",
    "typeof_unqual",
    "_BitInt",
    "_Decimal32",
    "_Decimal64",
    "_Decimal128",
];

/// C++ keywords (and alternative operator tokens) not already in [`C`].
const CPP: &[&str] = &[
    "and",
    "and_eq",
    "asm",
    "bitand",
    "bitor",
    "catch",
    "char8_t",
    "char16_t",
    "char32_t",
    "class",
    "compl",
    "concept",
    "consteval",
    "constinit",
    "const_cast",
    "co_await",
    "co_return",
    "co_yield",
    "decltype",
    "delete",
    "dynamic_cast",
    "explicit",
    "export",
    "friend",
    "mutable",
    "namespace",
    "new",
    "noexcept",
    "not",
    "not_eq",
    "operator",
    "or",
    "or_eq",
    "private",
    "protected",
    "public",
    "reinterpret_cast",
    "requires",
    "static_cast",
    "template",
    "this",
    "throw",
    "try",
    "typeid",
    "typename",
    "using",
    "virtual",
    "wchar_t",
    "xor",
    "xor_eq",
];

/// MATLAB keywords (`iskeyword`) and Octave's additional ones.
const MATLAB_KEYWORDS: &[&str] = &[
    "break",
    "case",
    "catch",
    "classdef",
    "continue",
    "else",
    "elseif",
    "end",
    "for",
    "function",
    "global",
    "if",
    "otherwise",
    "parfor",
    "persistent",
    "return",
    "spmd",
    "switch",
    "try",
    "while",
    "do",
    "until",
    "endclassdef",
    "endenumeration",
    "endevents",
    "endfor",
    "endfunction",
    "endif",
    "endmethods",
    "endparfor",
    "endproperties",
    "endspmd",
    "endswitch",
    "endwhile",
    "end_try_catch",
    "end_unwind_protect",
    "enumeration",
    "events",
    "methods",
    "properties",
    "unwind_protect",
    "unwind_protect_cleanup",
];

/// MATLAB/Octave built-in constants, which a variable of the same name would shadow.
const MATLAB_CONSTANTS: &[&str] = &[
    "pi", "e", "i", "j", "I", "J", "eps", "Inf", "inf", "NaN", "nan", "NA", "true", "false",
    "realmax", "realmin", "flintmax", "intmax", "intmin",
];

/// The object-like macros of the C standard headers, one a line (`#` lines are comments).
const C_LIBRARY_MACROS: &str = include_str!("c_macros.txt");

/// The byte range of each name in `c_macros.txt` (its lines that are neither empty nor
/// comments), found when ridegen is compiled: nothing to build at start-up, where collecting
/// the thousand names would cost more than all the lookups of a spec.
const MACRO_NAMES: [(usize, usize); macro_lines(C_LIBRARY_MACROS.as_bytes(), &mut [])] = {
    let mut ranges = [(0, 0); macro_lines(C_LIBRARY_MACROS.as_bytes(), &mut [])];
    macro_lines(C_LIBRARY_MACROS.as_bytes(), &mut ranges);
    ranges
};

/// Counts the names of a macro list, one a line (`#` lines are comments), and writes their
/// byte ranges into `ranges` as far as it is long.
const fn macro_lines(text: &[u8], ranges: &mut [(usize, usize)]) -> usize {
    let (mut start, mut count) = (0, 0);
    while start < text.len() {
        let mut end = start;
        while end < text.len() && text[end] != b'\n' {
            end += 1;
        }
        if end > start && text[start] != b'#' {
            if count < ranges.len() {
                ranges[count] = (start, end);
            }
            count += 1;
        }
        start = end + 1;
    }
    count
}

fn c_library_macro(name: &str) -> bool {
    // The file is sorted (a unit test keeps it so): searched by halves.
    let text = C_LIBRARY_MACROS.as_bytes();
    MACRO_NAMES
        .binary_search_by(|&(start, end)| text[start..end].cmp(name.as_bytes()))
        .is_ok()
}

/// Suffixes of the C macros generated for a model (after its upper-case name and `_`).
const GENERATED_C_MACROS: &[&str] = &[
    "H",
    "NQ",
    "NX",
    "NU",
    "ND",
    "NY",
    "NZ",
    "NXC",
    "SAMPLE_TIME",
    "RSF_NXC",
    "RSF_SAMPLE_TIME",
];

/// Suffixes of the C functions and types of the header, and of the MATLAB functions,
/// generated for a model (after its name and `_`).
const GENERATED_PREFIXED: &[&str] = &[
    "default_params",
    "state_space",
    "output_matrices",
    "matrices",
    "dynamics",
    "nonlinear_dynamics",
    "check_equilibrium",
    "equilibrium",
    "model_init",
    "model_dynamics",
    "model_measure",
    "sf_control",
    "sf_rk4_step",
    "of_continuous",
    "of_reset",
    "of_step",
    "of_rk4_step",
    "rsf_control",
    "rsf_rk4_step",
    "rsf_continuous",
    "rsf_reset",
    "rsf_step",
    "params_t",
    "model_t",
    "of_state_t",
    "rsf_state_t",
];

/// Suffixes of the C file's internal (`static`) helpers, after the model's name and `_`:
/// reserved like the rest, but neither MATLAB functions nor in the header, so not bound by
/// MATLAB's namelengthmax ([`generated_public_identifiers`]).
const GENERATED_PREFIXED_INTERNAL: &[&str] = &[
    "solve",
    "statics",
    "statics_jacobian",
    "newton_step",
    "state_space_settled",
    "output_matrices_settled",
    "of_closed_loop",
];

/// The items of the generated Rust module, and the local functions of the MATLAB files.
const GENERATED_UNPREFIXED: &[&str] = &[
    "NQ",
    "NE",
    "NX",
    "NU",
    "ND",
    "NY",
    "NZ",
    "NXC",
    "SAMPLE_TIME",
    "RSF_NXC",
    "RSF_SAMPLE_TIME",
    "Params",
    "Model",
    "OfState",
    "RsfState",
    "EquilibriumError",
    "default_params",
    "state_space",
    "output_matrices",
    "dynamics",
    "nonlinear_dynamics",
    "check_equilibrium",
    "equilibrium",
    "statics",
    "statics_jacobian",
    "newton_step",
    "state_space_settled",
    "output_matrices_settled",
    "model_init",
    "model_dynamics",
    "model_measure",
    "sf_control",
    "sf_rk4_step",
    "of_continuous",
    "of_reset",
    "of_step",
    "of_rk4_step",
    "of_closed_loop",
    "rsf_control",
    "rsf_rk4_step",
    "rsf_continuous",
    "rsf_reset",
    "rsf_step",
    "solve",
    "powi",
    "abs",
    // MATLAB: local functions of NAME_equilibrium.m and the dynamic controllers' RK4 steps.
    "jacobian",
    "closed_loop",
];

/// Every identifier the generated code of model `model` defines: the C macros, functions and
/// types (`PREFIX_NX`, `prefix_state_space`, `prefix_params_t`, …), the MATLAB functions
/// (the same names, and the files' local functions) and the Rust module's items (`NX`,
/// `Params`, `state_space`, …). The tables are checked against what the templates emit by
/// `tests/it/reserved_names.rs`, which renders every template and fails on a top-level
/// identifier missing here.
pub fn generated_identifiers(model: &str) -> Vec<String> {
    let mut identifiers = generated_public_identifiers(model);
    identifiers.extend(
        GENERATED_PREFIXED_INTERNAL
            .iter()
            .map(|suffix| format!("{model}_{suffix}")),
    );
    identifiers.extend(GENERATED_UNPREFIXED.iter().map(|item| item.to_string()));
    identifiers
}

/// The identifiers a user of the generated code of model `model` sees under the model's name:
/// the header's macros, functions and types, which are also the MATLAB functions and files
/// (and so at most MATLAB's namelengthmax long).
pub fn generated_public_identifiers(model: &str) -> Vec<String> {
    let upper = model.to_uppercase();
    GENERATED_C_MACROS
        .iter()
        .map(|suffix| format!("{upper}_{suffix}"))
        .chain(
            GENERATED_PREFIXED
                .iter()
                .map(|suffix| format!("{model}_{suffix}")),
        )
        .collect()
}

/// The public identifiers ([`generated_public_identifiers`]) among `generated`, the
/// [`generated_identifiers`] of a model, which lists them first.
pub(crate) fn public_identifiers(generated: &[String]) -> &[String] {
    &generated[..(GENERATED_C_MACROS.len() + GENERATED_PREFIXED.len()).min(generated.len())]
}

/// Why `name` cannot be declared in the spec of model `model`: a language reserves it
/// ([`reserved_by`]), or the generated code defines it ([`generated_identifiers`]).
pub fn reserved_in_model(model: &str, name: &str) -> Option<Reservation> {
    reserved_by(name).or_else(|| generated_reservation(&generated_identifiers(model), name))
}

/// Why `name` cannot be declared beside the identifiers `generated` ([`generated_identifiers`]
/// of the model, computed once for all the names of a spec): it is one of them.
pub(crate) fn generated_reservation(generated: &[String], name: &str) -> Option<Reservation> {
    generated.iter().any(|g| g == name).then_some(Reservation {
        language: "the code ridegen generates for this model",
        role: "an identifier",
    })
}

/// Which language reserves `name`, if any (the first found, in the order: expression language,
/// Rust, C, C++, MATLAB/Octave, the C standard headers).
pub fn reserved_by(name: &str) -> Option<Reservation> {
    keyword(name).or_else(|| {
        c_library_macro(name).then_some(Reservation {
            language: "C (the standard headers)",
            role: "a macro",
        })
    })
}

/// Which language has `name` as a keyword, a function of the expression language or a
/// built-in MATLAB constant.
fn keyword(name: &str) -> Option<Reservation> {
    const TABLES: [(&[&str], &str, &str); 6] = [
        (
            EXPRESSION_FUNCTIONS,
            "ridegen's expression language",
            "a function",
        ),
        (RUST, "Rust", "a keyword"),
        (C, "C", "a keyword"),
        (CPP, "C++", "a keyword"),
        (MATLAB_KEYWORDS, "MATLAB/Octave", "a keyword"),
        (MATLAB_CONSTANTS, "MATLAB/Octave", "a built-in constant"),
    ];
    // Every word with the first table that has it, sorted by word and searched by halves: a
    // spec asks for each of its names and each identifier generated for it, a scan of all six
    // tables each time cost more than sorting them once.
    static FIRST_TABLE: OnceLock<Vec<(&'static str, usize)>> = OnceLock::new();
    let words = FIRST_TABLE.get_or_init(|| {
        let mut words: Vec<(&str, usize)> = TABLES
            .iter()
            .enumerate()
            .flat_map(|(table, (words, _, _))| words.iter().map(move |w| (*w, table)))
            .collect();
        words.sort_unstable();
        words.dedup_by_key(|(word, _)| *word);
        words
    });
    let found = words.binary_search_by(|(word, _)| (*word).cmp(name)).ok()?;
    let (_, language, role) = TABLES[words[found].1];
    Some(Reservation { language, role })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The search by halves needs the names sorted, one a line, with nothing else among them.
    #[test]
    fn the_c_macros_are_sorted_one_a_line() {
        let names: Vec<&str> = MACRO_NAMES
            .iter()
            .map(|&(start, end)| &C_LIBRARY_MACROS[start..end])
            .collect();
        assert!(names.len() > 900, "{}", names.len());
        let listed: Vec<&str> = C_LIBRARY_MACROS
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .collect();
        assert_eq!(names, listed);
        for pair in names.windows(2) {
            assert!(pair[0] < pair[1], "{pair:?}");
        }
        for name in &names {
            assert!(
                !name.is_empty() && name.trim() == *name && !name.starts_with('#'),
                "{name:?}"
            );
            assert!(c_library_macro(name), "{name}");
            for near in [
                format!("{name}_"),
                format!("_{name}"),
                name[1..].to_string(),
            ] {
                assert_eq!(
                    c_library_macro(&near),
                    names.contains(&near.as_str()),
                    "{near}"
                );
            }
        }
        for absent in ["", "A", "zzz", "m_s", "ADJ_ESTERRO"] {
            assert!(!c_library_macro(absent), "{absent}");
        }
    }

    /// The sorted search names the first table that has a word, as a scan of the tables in
    /// order does ("true" is Rust's before it is MATLAB's).
    #[test]
    fn the_search_finds_the_first_table_with_the_word() {
        let tables = [
            EXPRESSION_FUNCTIONS,
            RUST,
            C,
            CPP,
            MATLAB_KEYWORDS,
            MATLAB_CONSTANTS,
        ];
        let languages = [
            "ridegen's expression language",
            "Rust",
            "C",
            "C++",
            "MATLAB/Octave",
            "MATLAB/Octave",
        ];
        for word in tables.iter().flat_map(|t| t.iter()) {
            let first = tables.iter().position(|t| t.contains(word)).unwrap();
            assert_eq!(
                keyword(word).map(|r| r.language),
                Some(languages[first]),
                "{word}"
            );
        }
        assert_eq!(keyword("true").map(|r| r.role), Some("a keyword"));
        assert_eq!(
            keyword("realmax").map(|r| r.role),
            Some("a built-in constant")
        );
        for absent in ["", "a", "zz", "Sin", "x_1"] {
            assert!(keyword(absent).is_none(), "{absent}");
        }
    }

    #[test]
    fn each_language_is_named() {
        let language = |name| reserved_by(name).map(|r| r.language);
        assert_eq!(language("der"), Some("ridegen's expression language"));
        assert_eq!(language("fn"), Some("Rust"));
        assert_eq!(language("gen"), Some("Rust"));
        assert_eq!(language("register"), Some("C"));
        assert_eq!(language("class"), Some("C++"));
        assert_eq!(language("end"), Some("MATLAB/Octave"));
        assert_eq!(language("NaN"), Some("MATLAB/Octave"));
        assert_eq!(
            reserved_by("pi").map(|r| r.role),
            Some("a built-in constant")
        );
        assert_eq!(language("M_PI"), Some("C (the standard headers)"));
        assert_eq!(language("EOF"), Some("C (the standard headers)"));
        assert_eq!(language("linux"), Some("C (the standard headers)"));
        assert_eq!(language("bool"), Some("C"));
        assert_eq!(language("z_s"), None);
        assert_eq!(language("m_seat"), None);
        assert_eq!(language("theta"), None);
    }

    #[test]
    fn generated_identifiers_are_reserved_in_their_model() {
        let reserved = |name| reserved_in_model("car", name).map(|r| r.language);
        let generated = Some("the code ridegen generates for this model");
        for name in [
            "CAR_NX",
            "CAR_H",
            "CAR_SAMPLE_TIME",
            "car_state_space",
            "car_params_t",
        ] {
            assert_eq!(reserved(name), generated, "{name}");
        }
        assert_eq!(reserved("Params"), generated);
        assert_eq!(reserved("NX"), generated);
        assert_eq!(reserved("BUS_NX"), None);
        assert_eq!(reserved("car_mass"), None);
    }

    #[test]
    fn the_public_identifiers_come_first() {
        let generated = generated_identifiers("car");
        assert_eq!(
            public_identifiers(&generated),
            generated_public_identifiers("car").as_slice()
        );
        assert!(generated.len() > public_identifiers(&generated).len());
    }
}
