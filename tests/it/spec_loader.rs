//! The spec loader on the spec files of `specs/` and on broken variants of a small spec: each
//! error names the right place (line:column) and says what is expected.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use ridegen::spec::{self, EXPRESSION_FUNCTIONS, Spec, SpecError};

fn specs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("specs")
}

fn load_spec(name: &str) -> Spec {
    let path = specs_dir().join(name);
    spec::load(&path).unwrap_or_else(|e| panic!("{name} should load: {e}"))
}

/// A small valid spec; the error tests break it in one place each.
const BASE: &str = r#"[model]
name = "quarter"

[parameters]
m_s = { value = 300, unit = "kg", positive = true }
k_s = { value = 2.0e4, unit = "N/m", positive = true }
g = { value = 9.81 }

[[coordinates]]
name = "z_s"

[[controls]]
name = "f"

[definitions]
defl = "z_s"

[[springs]]
stiffness = "k_s"
extension = "defl"

[[gravity]]
mass = "m_s"
height = "z_s"

[[performance_outputs]]
name = "acc"
expr = "der(z_s, 2)"
"#;

/// Loads `text` as `t.toml` and returns the error it must give.
fn error_of(text: &str) -> SpecError {
    match spec::from_str(Path::new("t.toml"), text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

/// `BASE` with `from` replaced by `to` (which must occur).
fn base_with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "`{from}` not in BASE");
    BASE.replacen(from, to, 1)
}

/// Asserts the error is at `line:column` and its message is `message`.
fn assert_error(error: &SpecError, line: usize, column: usize, message: &str) {
    let location = error.location().expect("a located error");
    assert_eq!(
        (location.line, location.column),
        (line, column),
        "location of: {error}"
    );
    assert_eq!(
        error.to_string(),
        format!("t.toml:{line}:{column}: {message}")
    );
}

// ------------------------------------------------------------------------------------------
// The spec files
// ------------------------------------------------------------------------------------------

#[test]
fn base_spec_loads() {
    let spec = spec::from_str(Path::new("t.toml"), BASE).unwrap();
    assert_eq!(spec.file.model.name.get_ref(), "quarter");
    assert_eq!(spec.path, Path::new("t.toml"));
    assert_eq!(*spec.file.parameters["k_s"].value.get_ref(), 2.0e4);
    let defl = &spec.file.definitions["defl"];
    assert_eq!(spec.location(defl.span().start).to_string(), "t.toml:16:8");
}

#[test]
fn full_car_follows_section_2_of_the_paper() {
    let spec = load_spec("full_car_8dof_seat.toml");
    let f = &spec.file;
    let names = |vars: &[ridegen::spec::VariableDeclaration]| -> Vec<String> {
        vars.iter().map(|v| v.name.get_ref().clone()).collect()
    };
    assert_eq!(
        names(&f.coordinates),
        [
            "z_s", "phi", "theta", "z_seat", "z_u_RL", "z_u_RR", "z_u_FL", "z_u_FR"
        ]
    );
    assert_eq!(
        names(&f.controls),
        ["f_RL", "f_RR", "f_FL", "f_FR", "f_seat"]
    );
    let disturbances: Vec<_> = f.disturbances.iter().map(|d| d.variable()).collect();
    assert_eq!(names(&disturbances), ["zr_RL", "zr_RR", "zr_FL", "zr_FR"]);

    // Table 1.
    let table_1 = [
        ("m_s", 1400.0),
        ("m_u", 40.0),
        ("m_seat", 90.0),
        ("I_x", 2100.0),
        ("I_y", 460.0),
        ("k_t", 190_000.0),
        ("k_s", 25_500.0),
        ("k_seat", 15_000.0),
        ("c_t", 0.0),
        ("c_s", 1000.0),
        ("c_seat", 500.0),
        ("L1", 1.44),
        ("L2", 0.96),
        ("w1", 1.44),
        ("w2", 0.71),
        ("s1", 0.25),
        ("s2", 0.3),
        ("g", 9.81),
    ];
    assert_eq!(f.parameters.len(), table_1.len());
    for (name, value) in table_1 {
        let parameter = &f.parameters[name];
        assert_eq!(*parameter.value.get_ref(), value, "{name}");
        assert!(!parameter.unit.is_empty(), "{name} has a unit");
        assert!(
            !parameter.description.is_empty(),
            "{name} has a description"
        );
        assert_eq!(parameter.positive, name != "c_t", "{name}: positive");
    }

    // Eq. (2)-(10).
    let definitions: Vec<(&str, &str)> = f
        .definitions
        .iter()
        .map(|(k, v)| (k.get_ref().as_str(), v.get_ref().as_str()))
        .collect();
    assert_eq!(
        definitions,
        [
            ("z1", "z_s - z_u_RL + w1*phi - L1*theta"),
            ("z2", "z_s - z_u_RR - w2*phi - L1*theta"),
            ("z3", "z_s - z_u_FL + w1*phi + L2*theta"),
            ("z4", "z_s - z_u_FR + L2*theta - w2*phi"),
            ("z5", "z_u_RL - zr_RL"),
            ("z6", "z_u_RR - zr_RR"),
            ("z7", "z_u_FL - zr_FL"),
            ("z8", "z_u_FR - zr_FR"),
            ("z9", "z_seat - z_s - s2*theta + s1*phi"),
        ]
    );

    // Eq. (11)-(13) and the forces of (16)-(23).
    let pairs = |items: Vec<(&String, &String)>| -> Vec<String> {
        items.into_iter().map(|(a, b)| format!("{a}:{b}")).collect()
    };
    assert_eq!(
        pairs(
            f.masses
                .iter()
                .map(|m| (m.mass.get_ref(), m.position.get_ref()))
                .collect()
        ),
        [
            "m_s:z_s",
            "m_seat:z_seat",
            "m_u:z_u_RL",
            "m_u:z_u_RR",
            "m_u:z_u_FL",
            "m_u:z_u_FR"
        ]
    );
    assert_eq!(
        pairs(
            f.inertias
                .iter()
                .map(|m| (m.inertia.get_ref(), m.angle.get_ref()))
                .collect()
        ),
        ["I_x:phi", "I_y:theta"]
    );
    assert_eq!(
        pairs(
            f.springs
                .iter()
                .map(|s| (s.stiffness.get_ref(), s.extension.get_ref()))
                .collect()
        ),
        [
            "k_s:z1",
            "k_s:z2",
            "k_s:z3",
            "k_s:z4",
            "k_t:z5",
            "k_t:z6",
            "k_t:z7",
            "k_t:z8",
            "k_seat:z9"
        ]
    );
    assert_eq!(
        pairs(
            f.dampers
                .iter()
                .map(|d| (d.damping.get_ref(), d.extension.get_ref()))
                .collect()
        ),
        [
            "c_s:z1",
            "c_s:z2",
            "c_s:z3",
            "c_s:z4",
            "c_t:z5",
            "c_t:z6",
            "c_t:z7",
            "c_t:z8",
            "c_seat:z9"
        ]
    );
    // Eq. (12) as printed: heights opposite to z, and no seat term.
    assert_eq!(
        pairs(
            f.gravity
                .iter()
                .map(|g| (g.mass.get_ref(), g.height.get_ref()))
                .collect()
        ),
        [
            "m_s:-z_s",
            "m_u:-z_u_RL",
            "m_u:-z_u_RR",
            "m_u:-z_u_FL",
            "m_u:-z_u_FR"
        ]
    );
    assert!(f.gravity.iter().all(|g| g.g.is_none()));
    assert_eq!(
        pairs(
            f.actuators
                .iter()
                .map(|a| (a.force.get_ref(), a.along.get_ref()))
                .collect()
        ),
        ["f_RL:z1", "f_RR:z2", "f_FL:z3", "f_FR:z4", "f_seat:-z9"]
    );
    assert!(f.energies.is_none() && f.generalized_forces.is_empty());

    let outputs = |list: &[ridegen::spec::Output]| -> Vec<String> {
        list.iter()
            .map(|o| format!("{}={}", o.name.get_ref(), o.expr.get_ref()))
            .collect()
    };
    assert_eq!(
        outputs(&f.performance_outputs),
        [
            "seat_acc=der(z_seat, 2)",
            "pitch_acc=der(theta, 2)",
            "roll_acc=der(phi, 2)",
            "travel_RL=z1",
            "travel_RR=z2",
            "travel_FL=z3",
            "travel_FR=z4",
            "seat_travel=z9"
        ]
    );
    assert_eq!(
        outputs(&f.measured_outputs),
        [
            "defl_RL=z1",
            "defl_RR=z2",
            "defl_FL=z3",
            "defl_FR=z4",
            "seat_defl=z9",
            "roll_rate=der(phi)",
            "pitch_rate=der(theta)",
            "heave_vel=der(z_s)"
        ]
    );
    assert_eq!(
        spec.reference_path(),
        Some(specs_dir().join("paper_equations.toml"))
    );
}

#[test]
fn quarter_and_half_car_load() {
    let quarter = load_spec("quarter_car.toml");
    assert_eq!(quarter.file.coordinates.len(), 2);
    assert_eq!(quarter.file.gravity.len(), 2);
    assert_eq!(quarter.file.performance_outputs.len(), 3);
    assert_eq!(quarter.file.measured_outputs.len(), 2);
    assert_eq!(quarter.reference_path(), None);

    let half = load_spec("half_car_pitch.toml");
    let coordinates: Vec<&str> = half
        .file
        .coordinates
        .iter()
        .map(|c| c.name.get_ref().as_str())
        .collect();
    assert_eq!(coordinates, ["z_s", "theta", "z_u_F", "z_u_R"]);
    assert_eq!(half.file.controls.len(), 2);
    assert_eq!(half.file.disturbances.len(), 2);
    assert_eq!(half.file.inertias.len(), 1);
}

/// The identifiers of an expression (a crude scanner: enough to check names, not a parser).
fn identifiers(expr: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut chars = expr.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if c.is_ascii_digit() || c == '.' {
            // A number, with an exponent such as 1.9e5 or 2E-3.
            let mut previous = c;
            while let Some(&(_, d)) = chars.peek() {
                let exponent_sign = (d == '+' || d == '-') && matches!(previous, 'e' | 'E');
                if d.is_ascii_alphanumeric() || d == '.' || exponent_sign {
                    previous = d;
                    chars.next();
                } else {
                    break;
                }
            }
        } else if c.is_ascii_alphabetic() || c == '_' {
            let mut end = i + c.len_utf8();
            while let Some(&(j, d)) = chars.peek() {
                if d.is_ascii_alphanumeric() || d == '_' {
                    end = j + d.len_utf8();
                    chars.next();
                } else {
                    break;
                }
            }
            out.push(expr[i..end].to_string());
        } else {
            assert!(
                " +-*/^(),".contains(c),
                "unexpected character {c:?} in {expr:?}"
            );
        }
    }
    out
}

/// Every name a spec's expressions may use.
fn declared_names(spec: &Spec) -> HashSet<String> {
    let f = &spec.file;
    let mut names: HashSet<String> = EXPRESSION_FUNCTIONS.iter().map(|s| s.to_string()).collect();
    names.extend(f.parameters.keys().map(|k| k.get_ref().clone()));
    names.extend(f.definitions.keys().map(|k| k.get_ref().clone()));
    for list in [&f.coordinates, &f.controls] {
        names.extend(list.iter().map(|v| v.name.get_ref().clone()));
    }
    names.extend(f.disturbances.iter().map(|d| d.name.get_ref().clone()));
    names
}

/// Every expression of a spec.
fn expressions(spec: &Spec) -> Vec<&str> {
    let f = &spec.file;
    let mut out: Vec<&str> = f
        .definitions
        .values()
        .map(|e| e.get_ref().as_str())
        .collect();
    out.extend(
        f.masses
            .iter()
            .flat_map(|e| [&e.mass, &e.position])
            .map(|e| e.get_ref().as_str()),
    );
    out.extend(
        f.inertias
            .iter()
            .flat_map(|e| [&e.inertia, &e.angle])
            .map(|e| e.get_ref().as_str()),
    );
    out.extend(
        f.springs
            .iter()
            .flat_map(|e| [&e.stiffness, &e.extension])
            .map(|e| e.get_ref().as_str()),
    );
    out.extend(
        f.gravity
            .iter()
            .flat_map(|e| [&e.mass, &e.height])
            .map(|e| e.get_ref().as_str()),
    );
    out.extend(
        f.dampers
            .iter()
            .flat_map(|e| [&e.damping, &e.extension])
            .map(|e| e.get_ref().as_str()),
    );
    out.extend(
        f.actuators
            .iter()
            .flat_map(|e| [&e.force, &e.along])
            .map(|e| e.get_ref().as_str()),
    );
    out.extend(
        f.performance_outputs
            .iter()
            .chain(&f.measured_outputs)
            .map(|o| o.expr.get_ref().as_str()),
    );
    out
}

#[test]
fn spec_files_use_only_declared_names() {
    for file in [
        "full_car_8dof_seat.toml",
        "quarter_car.toml",
        "half_car_pitch.toml",
    ] {
        let spec = load_spec(file);
        let names = declared_names(&spec);
        for expr in expressions(&spec) {
            for name in identifiers(expr) {
                assert!(
                    names.contains(&name),
                    "{file}: `{name}` in {expr:?} is not declared"
                );
            }
        }
    }
}

#[test]
fn paper_equations_cover_every_coordinate_once_with_known_names() {
    let spec = load_spec("full_car_8dof_seat.toml");
    let path = spec.reference_path().unwrap();
    let (source, reference) = spec::load_reference(&path).unwrap();
    spec.check_reference(&source, &reference).unwrap();

    assert_eq!(
        reference.source.note,
        "Eq. 16-23 as printed, signs included."
    );
    let labels: Vec<&str> = reference
        .equations
        .iter()
        .map(|e| e.label.get_ref().as_str())
        .collect();
    assert_eq!(
        labels,
        [
            "(16)", "(17)", "(18)", "(19)", "(20)", "(21)", "(22)", "(23)"
        ]
    );
    let mut covered: Vec<&str> = reference
        .equations
        .iter()
        .map(|e| e.coordinate.get_ref().as_str())
        .collect();
    covered.sort();
    let mut coordinates: Vec<&str> = spec
        .file
        .coordinates
        .iter()
        .map(|c| c.name.get_ref().as_str())
        .collect();
    coordinates.sort();
    assert_eq!(covered, coordinates);

    // Aliases: every per-corner symbol, each mapped onto its per-kind parameter.
    assert_eq!(reference.aliases.len(), 20);
    for (alias, target) in &reference.aliases {
        let (kind, corner) = alias.get_ref().rsplit_once('_').unwrap();
        assert!(["RL", "RR", "FL", "FR"].contains(&corner), "{alias}");
        assert_eq!(target.get_ref(), kind, "{alias}");
    }

    let mut names = declared_names(&spec);
    names.extend(reference.aliases.keys().map(|k| k.get_ref().clone()));
    for equation in &reference.equations {
        for expr in [&equation.lhs, &equation.rhs] {
            for name in identifiers(expr.get_ref()) {
                assert!(
                    names.contains(&name),
                    "{}: `{name}` is not declared",
                    equation.label
                );
            }
        }
    }

    // Spot checks of the transcription, signs included.
    let eq = |label: &str| {
        reference
            .equations
            .iter()
            .find(|e| e.label.get_ref() == label)
            .unwrap()
    };
    assert_eq!(
        eq("(16)").lhs.get_ref(),
        "m_u_RR*der(z_u_RR, 2) - k_s_RR*z2 + k_t_RR*z6 - m_u_RR*g - c_s_RR*der(z2) + c_t_RR*der(z6)"
    );
    assert_eq!(eq("(20)").rhs.get_ref(), "-f_seat");
    assert_eq!(
        eq("(21)").rhs.get_ref(),
        "f_FR + f_RR + f_FL + f_RL + f_seat"
    );
    // Multi-line strings: line-ending backslashes join the lines with no gap.
    assert_eq!(
        eq("(23)").lhs.get_ref(),
        "I_y*der(theta, 2) - k_s_RL*z1*L1 + k_s_FL*z3*L2 - k_s_RR*z2*L1 + k_s_FR*z4*L2 - \
         k_seat*z9*s2 - c_s_RL*der(z1)*L1 + c_s_FL*der(z3)*L2 - c_s_RR*der(z2)*L1 - \
         c_s_FR*der(z4)*L2 - c_seat*der(z9)*s2"
    );
    // ... and offset_in_string still finds characters on the later lines.
    let lhs = &eq("(23)").lhs;
    let index = lhs.get_ref().find("- c_s_RL").unwrap();
    let offset = source.offset_in_string(lhs.span(), index);
    assert!(source.text()[offset..].starts_with("- c_s_RL"));
    let first_line = source.location(lhs.span().start).line;
    assert_eq!(source.location(offset).line, first_line + 2);
}

// ------------------------------------------------------------------------------------------
// TOML-level errors
// ------------------------------------------------------------------------------------------

#[test]
fn unknown_key() {
    let e = error_of(&base_with("stiffness =", "stifness ="));
    assert_error(
        &e,
        19,
        1,
        "unknown key `stifness` in [[springs]] #1; expected one of: name, stiffness, extension, \
         role (did you mean `stiffness`?)",
    );
    assert!(matches!(e, SpecError::Toml { .. }));

    let e = error_of(&base_with("unit = \"kg\"", "unti = \"kg\""));
    assert_error(
        &e,
        5,
        22,
        "unknown key `unti` in [parameters] m_s; expected one of: value, unit, description, \
         positive (did you mean `unit`?)",
    );

    let e = error_of(&base_with("[[springs]]", "[[spring]]"));
    let message = e.to_string();
    assert!(message.starts_with("t.toml:18:3: unknown key `spring` in the top level"));
    assert!(message.ends_with("(did you mean `springs`?)"), "{message}");
}

#[test]
fn top_level_key_after_a_header_gets_a_hint() {
    let text = base_with("[[coordinates]]\nname = \"z_s\"\n", "").replace(
        "[parameters]",
        "coordinates = [{ name = \"z_s\" }]\n[parameters]",
    );
    let e = error_of(&text);
    assert_error(
        &e,
        4,
        1,
        "unknown key `coordinates` in [model]; expected one of: name, description, reference \
         — `coordinates` is a top-level key: write `coordinates = ...` before the first [table] \
         header (after a header, TOML puts it into that table), or use [[coordinates]] tables",
    );
    // Before the first header it is fine.
    let text = base_with("[[coordinates]]\nname = \"z_s\"\n", "")
        .replace("[model]", "coordinates = [{ name = \"z_s\" }]\n[model]");
    spec::from_str(Path::new("t.toml"), &text).unwrap();
}

#[test]
fn missing_required_field() {
    let e = error_of(&base_with("extension = \"defl\"\n", ""));
    assert_error(
        &e,
        18,
        1,
        "missing required key `extension` in [[springs]] #1; expected `extension = ...` there",
    );
    let e = error_of(&base_with("[[coordinates]]\nname = \"z_s\"\n", ""));
    assert_error(
        &e,
        1,
        1,
        "missing the coordinates; expected at least one [[coordinates]] table with `name = \"...\"`",
    );
    let e = error_of(&base_with("value = 300, ", ""));
    assert_error(
        &e,
        5,
        7,
        "missing required key `value` in [parameters] m_s; expected `value = ...` there",
    );
    let e = error_of("");
    assert_error(
        &e,
        1,
        1,
        "missing the [model] table; expected a [model] table with at least `name = \"...\"`",
    );
}

#[test]
fn wrong_type() {
    let e = error_of(&base_with("value = 300", "value = \"300\""));
    assert_error(
        &e,
        5,
        17,
        "wrong type for `value` in [parameters] m_s: found string \"300\"; expected a number",
    );
    let e = error_of(&base_with("stiffness = \"k_s\"", "stiffness = 2"));
    assert_error(
        &e,
        19,
        13,
        "wrong type for `stiffness` in [[springs]] #1: found integer `2`; expected a string in \
         quotes",
    );
    let e = error_of(&base_with("positive = true }\nk_s", "positive = 1 }\nk_s"));
    assert_error(
        &e,
        5,
        46,
        "wrong type for `positive` in [parameters] m_s: found integer `1`; expected true or false",
    );
}

/// A table written as an array is refused, where serde alone would fill the table's fields by
/// position (`g = [9.81]` as `{ value = 9.81 }`) or take `[]` for a table of defaults.
#[test]
fn a_table_written_as_an_array_is_refused() {
    let e = error_of(&base_with("g = { value = 9.81 }", "g = [9.81]"));
    assert_error(
        &e,
        7,
        5,
        "wrong type for `g` in [parameters]: found sequence; expected a table",
    );
    let e = error_of(&format!("{BASE}\n[synthesis]\nrobust = []\n"));
    assert_error(
        &e,
        31,
        10,
        "wrong type for `robust` in [synthesis]: found sequence; expected a table",
    );
}

#[test]
fn toml_syntax_errors() {
    let e = error_of(&base_with("value = 300", "value = = 300"));
    assert_error(
        &e,
        5,
        17,
        "TOML syntax error: extra assignment between key-value pairs; expected value",
    );
    let e = error_of(&base_with("name = \"quarter\"", "name = \"quarter"));
    assert_error(
        &e,
        2,
        16,
        "TOML syntax error: invalid basic string; expected `\"`",
    );
    let e = error_of(&base_with("[[springs]]", "[[springs]"));
    assert_error(
        &e,
        18,
        11,
        "TOML syntax error: unclosed array table; expected `]`",
    );
    let e = error_of(&base_with("g = {", "k_s = {"));
    assert_error(
        &e,
        7,
        1,
        "duplicate key `k_s` in [parameters]; expected each key at most once in a table",
    );
}

// ------------------------------------------------------------------------------------------
// Validation errors
// ------------------------------------------------------------------------------------------

#[test]
fn name_declared_twice_points_at_both() {
    let e = error_of(&base_with("defl = ", "k_s = "));
    assert_error(
        &e,
        16,
        1,
        "`k_s` is declared twice: as a definition here and as a parameter at t.toml:6:1; \
         expected each name once across parameters, coordinates, controls, disturbances and \
         definitions",
    );
    let SpecError::Duplicate { first, name, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!((name.as_str(), first.line, first.column), ("k_s", 6, 1));

    // Across coordinates and controls, reported at the later one in the file.
    let e = error_of(&base_with("name = \"f\"", "name = \"z_s\""));
    assert_error(
        &e,
        13,
        9,
        "`z_s` is declared twice: as a control here and as a coordinate at t.toml:10:9; \
         expected each name once across parameters, coordinates, controls, disturbances and \
         definitions",
    );
}

#[test]
fn output_names_are_unique_within_each_list() {
    let outputs = "\n[[performance_outputs]]\nname = \"acc\"\nexpr = \"z_s\"\n";
    let e = error_of(&format!("{BASE}{outputs}"));
    assert_error(
        &e,
        31,
        9,
        "`acc` is declared twice: as a performance output here and as a performance output at \
         t.toml:27:9; expected each name once within [[performance_outputs]]",
    );
    // The same name may be a performance and a measured output.
    let measured = "\n[[measured_outputs]]\nname = \"acc\"\nexpr = \"der(z_s)\"\n";
    spec::from_str(Path::new("t.toml"), &format!("{BASE}{measured}")).unwrap();
}

#[test]
fn reserved_names_name_the_language() {
    let cases = [
        ("fn", "a keyword in Rust"),
        ("register", "a keyword in C"),
        ("class", "a keyword in C++"),
        ("end", "a keyword in MATLAB/Octave"),
        ("pi", "a built-in constant in MATLAB/Octave"),
        ("eps", "a built-in constant in MATLAB/Octave"),
        ("sqrt", "a function in ridegen's expression language"),
        ("der", "a function in ridegen's expression language"),
    ];
    for (name, reason) in cases {
        let e = error_of(&base_with("name = \"z_s\"", &format!("name = \"{name}\"")));
        assert_error(
            &e,
            10,
            9,
            &format!(
                "`{name}` cannot be the name of a coordinate: it is {reason}; expected another \
                 name (e.g. `{name}_1` or a more descriptive one)"
            ),
        );
        assert!(matches!(e, SpecError::Name { .. }));
    }
    // Map keys (parameters, definitions) are checked too, and so is the model name.
    let e = error_of(&base_with("defl = ", "NaN = "));
    assert_error(
        &e,
        16,
        1,
        "`NaN` cannot be the name of a definition: it is a built-in constant in MATLAB/Octave; \
         expected another name (e.g. `NaN_1` or a more descriptive one)",
    );
    let e = error_of(&base_with("name = \"quarter\"", "name = \"while\""));
    assert_eq!(e.location().unwrap().line, 2);
    assert!(e.to_string().contains("cannot be the name of the model"));
}

/// The model name prefixes every generated function, and MATLAB truncates function names
/// beyond 63 characters: the longest, `MODEL_nonlinear_dynamics`, leaves the model 44.
#[test]
fn a_model_name_too_long_for_its_generated_functions_is_located() {
    let fits = "m".repeat(44);
    let text = base_with("name = \"quarter\"", &format!("name = \"{fits}\""));
    spec::from_str(Path::new("t.toml"), &text).expect("44 characters fit");
    let long = "m".repeat(45);
    let e = error_of(&base_with(
        "name = \"quarter\"",
        &format!("name = \"{long}\""),
    ));
    assert_error(
        &e,
        2,
        9,
        &format!(
            "the model name `{long}` is too long: its generated `{long}_nonlinear_dynamics` \
             would have 64 characters, more than 63 (MATLAB's namelengthmax truncates function \
             names); expected a model name of at most 44 characters"
        ),
    );
}

#[test]
fn invalid_identifiers_point_at_the_bad_character() {
    let e = error_of(&base_with("name = \"z_s\"", "name = \"z-s\""));
    assert_error(
        &e,
        10,
        10,
        "`z-s` is not a valid name for a coordinate: character `-` is not allowed; expected an \
         identifier: a letter, then letters, digits or `_` (e.g. `z_s`)",
    );
    let e = error_of(&base_with("name = \"z_s\"", "name = \"2z\""));
    assert_eq!(e.location().unwrap().column, 9);
    let e = error_of(&base_with("name = \"z_s\"", "name = \"\""));
    assert!(e.to_string().contains("empty name for a coordinate"), "{e}");
    // A quoted map key: the column counts characters, quotes included.
    let e = error_of(&base_with("defl = ", "\"dé fl\" = "));
    assert_error(
        &e,
        16,
        3,
        "`dé fl` is not a valid name for a definition: character `é` is not allowed; expected \
         an identifier: a letter, then letters, digits or `_` (e.g. `z_s`)",
    );
    let e = error_of(&base_with("name = \"z_s\"", "name = \"_z\""));
    assert!(
        e.to_string()
            .contains("MATLAB/Octave names must begin with a letter")
    );
    let long = "x".repeat(64);
    let e = error_of(&base_with("name = \"z_s\"", &format!("name = \"{long}\"")));
    assert_eq!(e.location().unwrap().column, 8 + 1 + 63);
    assert!(e.to_string().contains("expected at most 63"));
}

#[test]
fn parameter_values_must_be_finite_and_positive_when_declared() {
    let e = error_of(&base_with("value = 9.81", "value = nan"));
    assert_error(
        &e,
        7,
        15,
        "parameter `g` has value NaN; expected a finite number",
    );
    let e = error_of(&base_with("value = 9.81", "value = -inf"));
    assert_error(
        &e,
        7,
        15,
        "parameter `g` has value -inf; expected a finite number",
    );
    let e = error_of(&base_with("value = 300", "value = 0"));
    assert_error(
        &e,
        5,
        17,
        "parameter `m_s` is declared `positive = true` but its value is 0; expected a value > 0 \
         (or remove `positive = true`)",
    );
    assert!(matches!(e, SpecError::Value { .. }));
    // Zero is fine without `positive`.
    spec::from_str(Path::new("t.toml"), &base_with("value = 9.81", "value = 0")).unwrap();
}

#[test]
fn at_least_one_coordinate() {
    let text = base_with("[[coordinates]]\nname = \"z_s\"\n", "")
        .replace("[model]", "coordinates = []\n\n[model]");
    let e = error_of(&text);
    assert_error(
        &e,
        1,
        1,
        "no coordinates; expected at least one [[coordinates]] table with `name = \"...\"`",
    );
}

#[test]
fn size_limits() {
    let coordinates: String = (0..=spec::MAX_COORDINATES)
        .map(|i| format!("[[coordinates]]\nname = \"q{i}\"\n"))
        .collect();
    let text = base_with(
        "[[coordinates]]\nname = \"z_s\"\n",
        &format!("[[coordinates]]\nname = \"z_s\"\n{coordinates}"),
    );
    let e = error_of(&text);
    assert!(matches!(e, SpecError::Limit { .. }), "{e}");
    assert_eq!(e.location().unwrap().line, 10 + 2 * spec::MAX_COORDINATES);
    assert!(
        e.to_string()
            .ends_with("too many coordinates (1002); expected at most 1000"),
        "{e}"
    );

    let long = format!("z_s{}", " + z_s".repeat(2000));
    let e = error_of(&base_with("defl = \"z_s\"", &format!("defl = \"{long}\"")));
    assert_error(
        &e,
        16,
        8,
        "definition `defl` is 12003 characters long; expected at most 10000 (split it with \
         [definitions])",
    );
}

#[test]
fn generalized_forces_act_on_coordinates() {
    let e = error_of(&format!("{BASE}\n[generalized_forces]\nz_u = \"f\"\n"));
    assert_error(
        &e,
        31,
        1,
        "`z_u` in [generalized_forces] is not a coordinate; expected one of: z_s (did you mean \
         `z_s`?)",
    );
    spec::from_str(
        Path::new("t.toml"),
        &format!("{BASE}\n[generalized_forces]\nz_s = \"f\"\n"),
    )
    .unwrap();
}

#[test]
fn gravity_needs_g() {
    let e = error_of(&base_with("g = { value = 9.81 }\n", ""));
    assert_error(
        &e,
        22,
        8,
        "[[gravity]] #1 has no `g` and no parameter `g` is declared; expected a parameter \
         `g = { value = 9.81, unit = \"m/s^2\" }` or `g = \"...\"` in this element",
    );
    let own_g = base_with("g = { value = 9.81 }\n", "")
        .replace("height = \"z_s\"", "height = \"z_s\"\ng = \"9.81\"");
    spec::from_str(Path::new("t.toml"), &own_g).unwrap();
}

#[test]
fn the_first_error_in_the_file_is_reported() {
    // Two problems: a reserved name on line 10 and a bad value on line 5.
    let text = base_with("name = \"z_s\"", "name = \"end\"").replace("value = 300", "value = -1");
    assert_eq!(error_of(&text).location().unwrap().line, 5);
}

// ------------------------------------------------------------------------------------------
// Files and expression positions
// ------------------------------------------------------------------------------------------

/// A fresh file under the system's temporary directory.
fn temp_file(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ridegen-spec-loader-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn files_that_cannot_be_read() {
    let e = spec::load(Path::new("/nonexistent/ridegen/spec.toml")).unwrap_err();
    assert!(matches!(e, SpecError::Read { .. }));
    assert!(e.location().is_none());
    assert!(
        e.to_string()
            .starts_with("/nonexistent/ridegen/spec.toml: cannot read the file: ")
    );

    let path = temp_file("latin1.toml", b"[model]\nname = \"caf\xe9\"\n");
    let e = spec::load(&path).unwrap_err();
    let location = e.location().unwrap();
    assert_eq!((location.line, location.column), (2, 12));
    assert!(
        e.to_string()
            .ends_with("invalid UTF-8 (byte 0xe9); expected UTF-8 text, as TOML requires")
    );

    let path = temp_file("ok.toml", BASE.as_bytes());
    let spec = spec::load(&path).unwrap();
    assert_eq!(spec.source.name(), path.display().to_string());
}

#[test]
fn expression_positions_for_both_string_kinds() {
    let text = base_with(
        "defl = \"z_s\"",
        "defl = \"z_s - 2*\\\"x\\\"\"\nlit = 'z_s - \\ + y'",
    );
    let spec = spec::from_str(Path::new("t.toml"), &text).unwrap();
    let source = &spec.source;

    // Basic string "z_s - 2*\"x\"": content `z_s - 2*"x"`; character 9 is x.
    let basic = &spec.file.definitions["defl"];
    assert_eq!(basic.get_ref(), "z_s - 2*\"x\"");
    let offset = source.offset_in_string(basic.span(), 9);
    assert_eq!(&source.text()[offset..offset + 1], "x");
    assert_eq!(source.location(offset).to_string(), "t.toml:16:19");
    // Character 8 is the escaped quote: it maps to its backslash.
    let offset = source.offset_in_string(basic.span(), 8);
    assert_eq!(&source.text()[offset..offset + 2], "\\\"");

    // Literal string 'z_s - \ + y': content as written; character 10 is y.
    let literal = &spec.file.definitions["lit"];
    assert_eq!(literal.get_ref(), "z_s - \\ + y");
    let offset = source.offset_in_string(literal.span(), 10);
    assert_eq!(source.location(offset).to_string(), "t.toml:17:18");

    // Another module reports an expression error with it.
    let error = SpecError::at(
        source.location(source.offset_in_string(literal.span(), 6)),
        "unexpected character `\\`; expected an operand",
    );
    assert_eq!(
        error.to_string(),
        "t.toml:17:14: unexpected character `\\`; expected an operand"
    );
}

// ------------------------------------------------------------------------------------------
// Reference files
// ------------------------------------------------------------------------------------------

const REFERENCE: &str = r#"[source]
title = "A paper"

[aliases]
k_s_F = "k_s"

[[equations]]
label = "(1)"
coordinate = "z_s"
lhs = "m_s*der(z_s, 2) + k_s_F*z_s"
rhs = "0"
"#;

fn reference_error(text: &str) -> SpecError {
    spec::reference_from_str(Path::new("r.toml"), text).unwrap_err()
}

#[test]
fn reference_files_are_checked() {
    let (source, reference) = spec::reference_from_str(Path::new("r.toml"), REFERENCE).unwrap();
    assert_eq!(reference.source.title, "A paper");
    let spec = spec::from_str(Path::new("t.toml"), BASE).unwrap();
    spec.check_reference(&source, &reference).unwrap();

    let e = reference_error(&REFERENCE.replace("lhs =", "lsh ="));
    assert_eq!(
        e.to_string(),
        "r.toml:10:1: unknown key `lsh` in [[equations]] #1; expected one of: label, \
         coordinate, lhs, rhs (did you mean `lhs`?)"
    );
    let twice = format!(
        "{REFERENCE}\n[[equations]]\nlabel = \"(2)\"\ncoordinate = \"z_s\"\nlhs = \"0\"\nrhs = \"0\"\n"
    );
    let e = reference_error(&twice);
    assert_eq!(
        e.to_string(),
        "r.toml:15:15: `z_s` is declared twice: as the coordinate of an equation here and \
         as the coordinate of an equation at r.toml:9:15; expected each name once among \
         [[equations]] (one equation per coordinate)"
    );
    let e = reference_error("[source]\ntitle = \"x\"\n");
    assert_eq!(
        e.to_string(),
        "r.toml:1:1: missing the equations; expected at least one [[equations]] table"
    );

    // Against a spec: the coordinate must be one of its coordinates.
    let (source, reference) = spec::reference_from_str(
        Path::new("r.toml"),
        &REFERENCE.replace("\"z_s\"", "\"z_u\""),
    )
    .unwrap();
    let e = spec.check_reference(&source, &reference).unwrap_err();
    assert_eq!(
        e.to_string(),
        "r.toml:9:14: `z_u` in [[equations]] #1 is not a coordinate of t.toml; expected \
         one of: z_s (did you mean `z_s`?)"
    );
    // An alias may not redefine a declared name.
    let (source, reference) =
        spec::reference_from_str(Path::new("r.toml"), &REFERENCE.replace("k_s_F =", "k_s ="))
            .unwrap();
    let e = spec.check_reference(&source, &reference).unwrap_err();
    assert_eq!(
        e.to_string(),
        "r.toml:5:1: alias `k_s` redefines a name declared in the spec at t.toml:6:1; \
         expected aliases only for names the spec does not declare"
    );
}
