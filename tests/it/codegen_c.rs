//! The generated C compiles cleanly under `gcc -std=c99 -Wall -Wextra -Werror -pedantic`, and a
//! small harness's numbers (matrices, dynamics, closed-loop trajectories, the discretized
//! controller, the nonlinear equations) match the library's.

use crate::support::harness;

use crate::support::harness::{Case, STEP, compare, expected, literal, parse, run};
use std::fmt::Write;
use std::process::Command;

fn array(name: &str, values: &[f64]) -> String {
    let body: Vec<String> = values.iter().map(|v| literal(*v)).collect();
    format!(
        "    static const double {name}[{}] = {{{}}};\n",
        values.len().max(1),
        if body.is_empty() {
            "0.0".into()
        } else {
            body.join(", ")
        }
    )
}

fn harness(case: &Case) -> String {
    let n = case.name();
    let up = n.to_uppercase();
    let inputs = case.inputs();
    let mut c = String::new();
    writeln!(c, "#include <stdio.h>\n#include \"{n}.h\"\n").unwrap();
    c.push_str(
        "static void print(const char *name, const double *v, int n)\n{\n    printf(\"%s\", name);\n    for (int i = 0; i < n; ++i) printf(\" %.17g\", v[i]);\n    printf(\"\\n\");\n}\n\n",
    );
    c.push_str("int main(void)\n{\n");
    c.push_str(&array("x0", &inputs.x0));
    c.push_str(&array("u0", &inputs.u0));
    c.push_str(&array("d0", &inputs.d0));
    c.push_str(&array("road", &inputs.road.concat()));
    c.push_str(&array("ys", &inputs.ys.concat()));
    c.push_str(&array("absolute", &inputs.absolute));
    writeln!(c, "    {n}_params_t p;\n    {n}_default_params(&p);").unwrap();
    writeln!(
        c,
        "    double A[{up}_NX * {up}_NX], B[{up}_NX * {up}_NU], E[{up}_NX * {up}_ND];"
    )
    .unwrap();
    writeln!(c, "    {n}_state_space(&p, A, B, E);").unwrap();
    writeln!(c, "    print(\"A\", A, {up}_NX * {up}_NX);\n    print(\"B\", B, {up}_NX * {up}_NU);\n    print(\"E\", E, {up}_NX * {up}_ND);").unwrap();
    writeln!(
        c,
        "    double Cz[{up}_NZ * {up}_NX], Dzu[{up}_NZ * {up}_NU], Dzw[{up}_NZ * {up}_ND];"
    )
    .unwrap();
    writeln!(
        c,
        "    double Cy[{up}_NY * {up}_NX], Dyu[{up}_NY * {up}_NU], Dyw[{up}_NY * {up}_ND];"
    )
    .unwrap();
    writeln!(
        c,
        "    {n}_output_matrices(&p, Cz, Dzu, Dzw, Cy, Dyu, Dyw);"
    )
    .unwrap();
    for (m, rows, cols) in [
        ("Cz", "NZ", "NX"),
        ("Dzu", "NZ", "NU"),
        ("Dzw", "NZ", "ND"),
        ("Cy", "NY", "NX"),
        ("Dyu", "NY", "NU"),
        ("Dyw", "NY", "ND"),
    ] {
        writeln!(c, "    print(\"{m}\", {m}, {up}_{rows} * {up}_{cols});").unwrap();
    }
    writeln!(c, "    double xdot[{up}_NX], y[{up}_NY], u[{up}_NU];").unwrap();
    writeln!(
        c,
        "    {n}_dynamics(&p, x0, u0, d0, xdot);\n    print(\"xdot\", xdot, {up}_NX);"
    )
    .unwrap();
    writeln!(c, "    {n}_model_t m;\n    {n}_model_init(&m, &p);").unwrap();
    writeln!(
        c,
        "    {n}_model_dynamics(&m, x0, u0, d0, xdot);\n    print(\"model_xdot\", xdot, {up}_NX);"
    )
    .unwrap();
    writeln!(
        c,
        "    {n}_model_measure(&m, x0, u0, d0, y);\n    print(\"y\", y, {up}_NY);"
    )
    .unwrap();
    writeln!(
        c,
        "    {n}_sf_control(x0, u);\n    print(\"sf_u\", u, {up}_NU);"
    )
    .unwrap();
    writeln!(c, "    double x[{up}_NX], xc[{up}_NXC + 1];").unwrap();
    writeln!(c, "    for (int i = 0; i < {up}_NX; ++i) x[i] = x0[i];").unwrap();
    writeln!(c, "    for (int k = 0; k < {}; ++k) {{\n        {n}_sf_rk4_step(&m, x, road + k * {up}_ND, {});\n        print(\"sf_trajectory\", x, {up}_NX);\n    }}", inputs.road.len(), literal(STEP)).unwrap();
    writeln!(c, "    for (int i = 0; i < {up}_NX; ++i) x[i] = x0[i];\n    for (int i = 0; i < {up}_NXC; ++i) xc[i] = 0.0;").unwrap();
    writeln!(c, "    for (int k = 0; k < {}; ++k) {{\n        {n}_of_rk4_step(&m, x, xc, road + k * {up}_ND, {});\n        print(\"of_trajectory\", x, {up}_NX);\n        print(\"of_trajectory\", xc, {up}_NXC);\n    }}", inputs.road.len(), literal(STEP)).unwrap();
    writeln!(c, "    {n}_of_state_t s;\n    {n}_of_reset(&s);").unwrap();
    writeln!(c, "    for (int k = 0; k < {}; ++k) {{\n        {n}_of_step(&s, ys + k * {up}_NY, u);\n        print(\"of_u\", u, {up}_NU);\n    }}", inputs.ys.len()).unwrap();
    match case.robust_order() {
        Some(0) => {
            writeln!(
                c,
                "    {n}_rsf_control(x0, u);\n    print(\"rsf_u\", u, {up}_NU);"
            )
            .unwrap();
            writeln!(c, "    for (int i = 0; i < {up}_NX; ++i) x[i] = x0[i];").unwrap();
            writeln!(c, "    for (int k = 0; k < {}; ++k) {{\n        {n}_rsf_rk4_step(&m, x, road + k * {up}_ND, {});\n        print(\"rsf_trajectory\", x, {up}_NX);\n    }}", inputs.road.len(), literal(STEP)).unwrap();
        }
        Some(_) => {
            c.push_str(&array("xc0", &inputs.xc0));
            c.push_str(&array("xs", &inputs.xs.concat()));
            writeln!(c, "    double rxc[{up}_RSF_NXC], rxc_dot[{up}_RSF_NXC];").unwrap();
            writeln!(c, "    {n}_rsf_continuous(xc0, x0, rxc_dot, u);\n    print(\"rsf_u\", u, {up}_NU);\n    print(\"rsf_xc_dot\", rxc_dot, {up}_RSF_NXC);").unwrap();
            writeln!(c, "    for (int i = 0; i < {up}_NX; ++i) x[i] = x0[i];\n    for (int i = 0; i < {up}_RSF_NXC; ++i) rxc[i] = 0.0;").unwrap();
            writeln!(c, "    for (int k = 0; k < {}; ++k) {{\n        {n}_rsf_rk4_step(&m, x, rxc, road + k * {up}_ND, {});\n        print(\"rsf_trajectory\", x, {up}_NX);\n        print(\"rsf_trajectory\", rxc, {up}_RSF_NXC);\n    }}", inputs.road.len(), literal(STEP)).unwrap();
            writeln!(c, "    {n}_rsf_state_t rs;\n    {n}_rsf_reset(&rs);").unwrap();
            writeln!(c, "    for (int k = 0; k < {}; ++k) {{\n        {n}_rsf_step(&rs, xs + k * {up}_NX, u);\n        print(\"rsf_step_u\", u, {up}_NU);\n    }}", inputs.xs.len()).unwrap();
        }
        None => {}
    }
    if case.nonlinear() {
        writeln!(c, "    {n}_nonlinear_dynamics(&p, absolute, u0, d0, xdot);\n    print(\"nl_xdot\", xdot, {up}_NX);").unwrap();
        for sample in case.nonlinear_samples() {
            for (name, value) in &sample.parameters {
                writeln!(c, "    p.{name} = {};", literal(*value)).unwrap();
            }
            c.push_str(
                "    {
",
            );
            c.push_str(&array("xs", &sample.inputs.absolute));
            c.push_str(&array("us", &sample.inputs.u0));
            c.push_str(&array("ws", &sample.inputs.d0));
            writeln!(c, "    {n}_nonlinear_dynamics(&p, xs, us, ws, xdot);\n    print(\"nl_random\", xdot, {up}_NX);\n    }}").unwrap();
            // The linear model at the sample's parameters (about the equilibrium there).
            writeln!(c, "    {n}_state_space(&p, A, B, E);\n    print(\"ss_random\", A, {up}_NX * {up}_NX);\n    {n}_output_matrices(&p, Cz, Dzu, Dzw, Cy, Dyu, Dyw);\n    print(\"ss_random\", Cz, {up}_NZ * {up}_NX);").unwrap();
        }
        writeln!(c, "    {n}_default_params(&p);").unwrap();
    } else {
        c.push_str("    (void)absolute;\n");
    }
    writeln!(c, "    p.{} = {};\n    {n}_state_space(&p, A, B, E);\n    print(\"A_changed\", A, {up}_NX * {up}_NX);", case.changed.0, literal(case.changed.1)).unwrap();
    if case.checks_equilibrium() {
        writeln!(c, "    {n}_default_params(&p);\n    double check = {n}_check_equilibrium(&p);\n    print(\"eq_default\", &check, 1);").unwrap();
    }
    if let Some((name, value)) = &case.rejected {
        writeln!(c, "    p.{name} = {};\n    check = {n}_check_equilibrium(&p);\n    print(\"eq_rejected\", &check, 1);\n    {n}_state_space(&p, A, B, E);\n    double rejected = A[0] != A[0] ? 1.0 : 0.0;\n    print(\"A_rejected\", &rejected, 1);", literal(*value)).unwrap();
    }
    if let Some((name, value)) = &case.singular {
        writeln!(c, "    {{\n    double zs[{up}_NQ + {up}_NU];\n    {n}_default_params(&p);\n    p.{name} = {};\n    double code = {n}_equilibrium(&p, zs);\n    print(\"eq_singular\", &code, 1);\n    {n}_state_space(&p, A, B, E);\n    double singular = A[0] != A[0] ? 1.0 : 0.0;\n    print(\"A_singular\", &singular, 1);\n    }}", literal(*value)).unwrap();
    }
    c.push_str("    return 0;\n}\n");
    c
}

#[test]
fn generated_c_compiles_cleanly_and_matches_the_library() {
    for case in harness::cases() {
        let c_dir = case.dir.join("c");
        std::fs::write(c_dir.join("harness.c"), harness(&case)).unwrap();
        let exe = c_dir.join("harness");
        run(
            Command::new(std::env::var("CC").unwrap_or_else(|_| "gcc".into()))
                .args([
                    "-std=c99",
                    "-Wall",
                    "-Wextra",
                    "-Werror",
                    "-pedantic",
                    "-O1",
                    "-o",
                ])
                .arg(&exe)
                .arg(c_dir.join("harness.c"))
                .arg(c_dir.join(format!("{}.c", case.name())))
                .arg("-lm"),
            &format!("gcc on the generated C of {}", case.label),
        );
        let output = run(
            &mut Command::new(&exe),
            &format!("the C harness of {}", case.label),
        );
        compare(
            &format!("C, {}", case.label),
            &parse(&output),
            &expected(&case),
            1e-9,
        );
        let _ = std::fs::remove_dir_all(&case.dir);
    }
}

#[test]
fn the_header_also_compiles_as_cpp_and_declares_the_issue_api() {
    let case = harness::case(
        "quarter_car",
        &harness::spec_file("quarter_car"),
        ("k_s", 1.0),
        1e-6,
    );
    let header = std::fs::read_to_string(case.dir.join("c/quarter_car.h")).unwrap();
    for declaration in [
        "#define QUARTER_CAR_NX 4",
        "#define QUARTER_CAR_NU 1",
        "#define QUARTER_CAR_ND 2",
        "#define QUARTER_CAR_NY 2",
        "void quarter_car_default_params(quarter_car_params_t *p);",
        "void quarter_car_state_space(const quarter_car_params_t *p, double *A, double *B, double *E);",
        "void quarter_car_dynamics(const quarter_car_params_t *p, const double *x, const double *u,\n    const double *d, double *xdot);",
        "void quarter_car_sf_control(const double *x, double *u);",
        "void quarter_car_of_step(quarter_car_of_state_t *s, const double *y, double *u);",
        "} quarter_car_of_state_t;",
        "double k_s; /* Suspension spring stiffness [N/m] */",
    ] {
        assert!(
            header.contains(declaration),
            "missing `{declaration}` in\n{header}"
        );
    }
    let dir = case.dir.join("c");
    std::fs::write(dir.join("use.cpp"), "#include \"quarter_car.h\"\nint main() { quarter_car_params_t p; quarter_car_default_params(&p); return p.m_s > 0 ? 0 : 1; }\n").unwrap();
    // The header promises C++ use (`extern "C"`): a missing g++ fails the test, as a missing
    // gcc, Octave or Chromium does, instead of skipping the check unseen.
    if Command::new("g++").arg("--version").output().is_err() {
        panic!(
            "`g++` was not found: the generated C header is checked as C++ too. Install it \
             (Debian/Ubuntu: `apt-get install -y g++`; .ci/run does)"
        );
    }
    run(
        Command::new("g++")
            .args(["-Wall", "-Wextra", "-Werror", "-pedantic", "-c", "-o"])
            .arg(dir.join("use.o"))
            .arg(dir.join("use.cpp")),
        "g++ on the generated header",
    );
    let _ = std::fs::remove_dir_all(&case.dir);
}

#[test]
fn algebraic_loops_are_rejected_and_strictly_proper_controllers_go_controls_first() {
    let case = harness::case(
        "acc",
        &harness::accelerometer_quarter_car(),
        ("m_s", 1.0),
        1e-6,
    );
    let source = std::fs::read_to_string(case.dir.join("c/quarter_car.c")).unwrap();
    assert!(source.contains("u = Cc xc first"), "{source}");
    let _ = std::fs::remove_dir_all(&case.dir);
    let ridegen::control::Controller::OutputFeedback { ac, bc, cc, dc } = &case.output_feedback
    else {
        unreachable!()
    };
    let with_feedthrough = ridegen::control::Controller::OutputFeedback {
        ac: ac.clone(),
        bc: bc.clone(),
        cc: cc.clone(),
        dc: dc.map(|_| 0.5),
    };
    let controllers = ridegen::codegen::Controllers {
        output_feedback: Some(&with_feedthrough),
        ..Default::default()
    };
    let mut options = ridegen::codegen::GenerateOptions::new("acc.toml", "OUT");
    options.sample_time = Some(0.01);
    let error = ridegen::codegen::generate(&case.derivation, &controllers, &options).unwrap_err();
    assert!(error.to_string().contains("algebraic loop"), "{error}");
    // Without a sample time the output feedback cannot be discretized.
    options.sample_time = None;
    let error = ridegen::codegen::generate(&case.derivation, &controllers, &options).unwrap_err();
    assert!(error.to_string().contains("--sample-time"), "{error}");
}

/// Whether `text[at..]` starts an identifier (not the tail of a longer one).
fn starts_identifier(text: &str, at: usize) -> bool {
    text[..at]
        .chars()
        .next_back()
        .is_none_or(|c| !(c.is_alphanumeric() || c == '_'))
}

/// How often `text` calls `function(` (as a whole identifier).
fn calls(text: &str, function: &str) -> usize {
    let call = format!("{function}(");
    text.match_indices(&call)
        .filter(|(at, _)| starts_identifier(text, *at))
        .count()
}

/// The functions a C or Rust source defines, each with its body (from its `{` to the matching
/// `}`).
fn function_bodies(source: &str) -> Vec<(String, String)> {
    let mut functions = Vec::new();
    for (line_start, line) in source.lines().scan(0, |offset, line| {
        let start = *offset;
        *offset += line.len() + 1;
        Some((start, line))
    }) {
        let Some(rest) = [
            "void ",
            "static void ",
            "int ",
            "static int ",
            "pub fn ",
            "fn ",
        ]
        .iter()
        .find_map(|keyword| line.strip_prefix(keyword)) else {
            continue;
        };
        let Some(name) = rest.split('(').next().filter(|n| !n.contains(' ')) else {
            continue;
        };
        let open = line_start + source[line_start..].find('{').unwrap();
        let mut depth = 0;
        let close = source[open..]
            .char_indices()
            .find_map(|(i, c)| {
                depth += match c {
                    '{' => 1,
                    '}' => -1,
                    _ => 0,
                };
                (depth == 0).then_some(open + i)
            })
            .unwrap();
        functions.push((name.to_string(), source[open..=close].to_string()));
    }
    functions
}

/// How many times calling `function` of `source` runs `solve`: its own calls, and those of the
/// generated functions it calls (`solve` itself is not entered).
fn solves(source: &str, function: &str, solve: &str) -> usize {
    let functions = function_bodies(source);
    fn count(functions: &[(String, String)], function: &str, solve: &str) -> usize {
        let (_, body) = functions
            .iter()
            .find(|(name, _)| name == function)
            .unwrap_or_else(|| panic!("no function `{function}`"));
        functions
            .iter()
            .filter(|(name, _)| name != function && name != solve)
            .map(|(name, _)| match calls(body, name) {
                0 => 0,
                n => n * count(functions, name, solve),
            })
            .sum::<usize>()
            + calls(body, solve)
    }
    count(&functions, function, solve)
}

/// model_init (and the C `_matrices` the FMU refreshes with) solves the operating point of a
/// nonlinear spec once for all its matrices, as state_space and output_matrices each do for
/// theirs; MATLAB's model_init solves it once and passes it on.
#[test]
fn model_init_solves_the_equilibrium_once() {
    let case = harness::case(
        "cart_hanging",
        harness::CART_HANGING_MASS,
        ("k", 500.0),
        1e-2,
    );
    let file = |path: &str| {
        let file = case.files.iter().find(|f| f.path.to_str() == Some(path));
        file.unwrap_or_else(|| panic!("no {path}")).contents.clone()
    };
    let c = file("c/cart_hanging.c");
    for function in [
        "cart_hanging_state_space",
        "cart_hanging_output_matrices",
        "cart_hanging_matrices",
        "cart_hanging_model_init",
    ] {
        assert_eq!(
            solves(&c, function, "cart_hanging_equilibrium"),
            1,
            "{function}"
        );
    }
    let rust = file("rust/cart_hanging.rs");
    for function in ["state_space", "output_matrices", "model_init"] {
        assert_eq!(solves(&rust, function, "equilibrium"), 1, "Rust {function}");
    }
    let matlab = file("matlab/cart_hanging_model_init.m");
    assert_eq!(calls(&matlab, "cart_hanging_equilibrium"), 1, "{matlab}");
    assert!(
        matlab.contains("cart_hanging_state_space(p, z)"),
        "{matlab}"
    );
    assert!(
        matlab.contains("cart_hanging_output_matrices(p, z)"),
        "{matlab}"
    );
    let _ = std::fs::remove_dir_all(&case.dir);
}
