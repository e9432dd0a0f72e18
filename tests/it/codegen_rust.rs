//! The generated Rust compiles with `rustc -D warnings` (as a `no_std` library where the model
//! needs no `std` math), and a harness binary's numbers match the library's.

use crate::support::harness;

use crate::support::harness::{Case, STEP, compare, expected, literal, parse, run};
use std::fmt::Write;
use std::process::Command;

fn array(name: &str, values: &[f64]) -> String {
    let body: Vec<String> = values.iter().map(|v| literal(*v)).collect();
    format!(
        "    let {name}: [f64; {}] = [{}];\n",
        values.len(),
        body.join(", ")
    )
}

fn harness(case: &Case) -> String {
    let n = case.name();
    let inputs = case.inputs();
    let mut r = String::new();
    writeln!(r, "#[path = \"{n}.rs\"]\nmod model;\nuse model::*;\n").unwrap();
    r.push_str("fn print(name: &str, v: &[f64]) {\n    let mut line = String::from(name);\n    for x in v {\n        line.push_str(&format!(\" {x:e}\"));\n    }\n    println!(\"{line}\");\n}\n\n");
    r.push_str("fn main() {\n    let _ = (NQ, SAMPLE_TIME);\n");
    r.push_str(&array("x0", &inputs.x0));
    r.push_str(&array("u0", &inputs.u0));
    r.push_str(&array("d0", &inputs.d0));
    r.push_str(&array("absolute", &inputs.absolute));
    let road: Vec<String> = inputs
        .road
        .iter()
        .map(|w| {
            format!(
                "[{}]",
                w.iter().map(|v| literal(*v)).collect::<Vec<_>>().join(", ")
            )
        })
        .collect();
    writeln!(
        r,
        "    let road: [[f64; ND]; {}] = [{}];",
        road.len(),
        road.join(", ")
    )
    .unwrap();
    let ys: Vec<String> = inputs
        .ys
        .iter()
        .map(|w| {
            format!(
                "[{}]",
                w.iter().map(|v| literal(*v)).collect::<Vec<_>>().join(", ")
            )
        })
        .collect();
    writeln!(
        r,
        "    let ys: [[f64; NY]; {}] = [{}];",
        ys.len(),
        ys.join(", ")
    )
    .unwrap();
    r.push_str(
        "    let mut p = default_params();
    assert_eq!(p, Params::default());
    let (mut a, mut b, mut e) = ([0.0; NX * NX], [0.0; NX * NU], [0.0; NX * ND]);
    state_space(&p, &mut a, &mut b, &mut e);
    print(\"A\", &a);
    print(\"B\", &b);
    print(\"E\", &e);
    let (mut cz, mut dzu, mut dzw) = ([0.0; NZ * NX], [0.0; NZ * NU], [0.0; NZ * ND]);
    let (mut cy, mut dyu, mut dyw) = ([0.0; NY * NX], [0.0; NY * NU], [0.0; NY * ND]);
    output_matrices(&p, &mut cz, &mut dzu, &mut dzw, &mut cy, &mut dyu, &mut dyw);
    print(\"Cz\", &cz);
    print(\"Dzu\", &dzu);
    print(\"Dzw\", &dzw);
    print(\"Cy\", &cy);
    print(\"Dyu\", &dyu);
    print(\"Dyw\", &dyw);
    let (mut xdot, mut y, mut u) = ([0.0; NX], [0.0; NY], [0.0; NU]);
    dynamics(&p, &x0, &u0, &d0, &mut xdot);
    print(\"xdot\", &xdot);
    let m = model_init(&p);
    model_dynamics(&m, &x0, &u0, &d0, &mut xdot);
    print(\"model_xdot\", &xdot);
    model_measure(&m, &x0, &u0, &d0, &mut y);
    print(\"y\", &y);
    sf_control(&x0, &mut u);
    print(\"sf_u\", &u);
    let mut x = x0;
    for w in &road {
",
    );
    writeln!(
        r,
        "        sf_rk4_step(&m, &mut x, w, {});\n        print(\"sf_trajectory\", &x);\n    }}",
        literal(STEP)
    )
    .unwrap();
    r.push_str("    let (mut x, mut xc) = (x0, [0.0; NXC]);\n    for w in &road {\n");
    writeln!(r, "        of_rk4_step(&m, &mut x, &mut xc, w, {});\n        print(\"of_trajectory\", &x);\n        print(\"of_trajectory\", &xc);\n    }}", literal(STEP)).unwrap();
    r.push_str("    let mut s = OfState::new();\n    of_reset(&mut s);\n    for yk in &ys {\n        of_step(&mut s, yk, &mut u);\n        print(\"of_u\", &u);\n    }\n");
    match case.robust_order() {
        Some(0) => {
            r.push_str("    rsf_control(&x0, &mut u);\n    print(\"rsf_u\", &u);\n    let mut x = x0;\n    for w in &road {\n");
            writeln!(r, "        rsf_rk4_step(&m, &mut x, w, {});\n        print(\"rsf_trajectory\", &x);\n    }}", literal(STEP)).unwrap();
        }
        Some(_) => {
            r.push_str(&array("xc0", &inputs.xc0));
            let xs: Vec<String> = inputs
                .xs
                .iter()
                .map(|x| {
                    format!(
                        "[{}]",
                        x.iter().map(|v| literal(*v)).collect::<Vec<_>>().join(", ")
                    )
                })
                .collect();
            writeln!(
                r,
                "    let xs: [[f64; NX]; {}] = [{}];",
                xs.len(),
                xs.join(", ")
            )
            .unwrap();
            r.push_str("    let mut rxc_dot = [0.0; RSF_NXC];\n    rsf_continuous(&xc0, &x0, &mut rxc_dot, &mut u);\n    print(\"rsf_u\", &u);\n    print(\"rsf_xc_dot\", &rxc_dot);\n");
            r.push_str("    let (mut x, mut rxc) = (x0, [0.0; RSF_NXC]);\n    for w in &road {\n");
            writeln!(r, "        rsf_rk4_step(&m, &mut x, &mut rxc, w, {});\n        print(\"rsf_trajectory\", &x);\n        print(\"rsf_trajectory\", &rxc);\n    }}", literal(STEP)).unwrap();
            r.push_str("    let _ = RSF_SAMPLE_TIME;\n    let mut rs = RsfState::new();\n    rsf_reset(&mut rs);\n    for xk in &xs {\n        rsf_step(&mut rs, xk, &mut u);\n        print(\"rsf_step_u\", &u);\n    }\n");
        }
        None => {}
    }
    if case.nonlinear() {
        r.push_str("    nonlinear_dynamics(&p, &absolute, &u0, &d0, &mut xdot);\n    print(\"nl_xdot\", &xdot);\n");
        for sample in case.nonlinear_samples() {
            for (name, value) in &sample.parameters {
                writeln!(r, "    p.{name} = {};", literal(*value)).unwrap();
            }
            r.push_str("    {\n");
            r.push_str(&array("xs", &sample.inputs.absolute));
            r.push_str(&array("us", &sample.inputs.u0));
            r.push_str(&array("ws", &sample.inputs.d0));
            r.push_str("    nonlinear_dynamics(&p, &xs, &us, &ws, &mut xdot);\n    print(\"nl_random\", &xdot);\n    }\n");
            // The linear model at the sample's parameters (about the equilibrium there).
            r.push_str("    state_space(&p, &mut a, &mut b, &mut e);\n    print(\"ss_random\", &a);\n    output_matrices(&p, &mut cz, &mut dzu, &mut dzw, &mut cy, &mut dyu, &mut dyw);\n    print(\"ss_random\", &cz);\n");
        }
        r.push_str("    p = default_params();\n");
    } else {
        r.push_str("    let _ = absolute;\n");
    }
    writeln!(r, "    p.{} = {};\n    state_space(&p, &mut a, &mut b, &mut e);\n    print(\"A_changed\", &a);", case.changed.0, literal(case.changed.1)).unwrap();
    if case.checks_equilibrium() {
        r.push_str("    let code = |p: &Params| match check_equilibrium(p) {\n        Ok(()) => 0.0,\n        Err((i, _)) => (i + 1) as f64,\n    };\n    p = default_params();\n    print(\"eq_default\", &[code(&p)]);\n");
    }
    if let Some((name, value)) = &case.rejected {
        writeln!(r, "    p.{name} = {};\n    print(\"eq_rejected\", &[code(&p)]);\n    state_space(&p, &mut a, &mut b, &mut e);\n    print(\"A_rejected\", &[if a[0].is_nan() {{ 1.0 }} else {{ 0.0 }}]);", literal(*value)).unwrap();
    }
    if let Some((name, value)) = &case.singular {
        writeln!(r, "    p = default_params();\n    p.{name} = {};\n    let code = match equilibrium(&p) {{\n        Ok(_) => 0.0,\n        Err(EquilibriumError::Singular) => 2.0,\n        #[allow(unreachable_patterns)]\n        Err(_) => 9.0,\n    }};\n    print(\"eq_singular\", &[code]);\n    state_space(&p, &mut a, &mut b, &mut e);\n    print(\"A_singular\", &[if a[0].is_nan() {{ 1.0 }} else {{ 0.0 }}]);", literal(*value)).unwrap();
    }
    r.push_str("}\n");
    r
}

fn rustc() -> Command {
    Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
}

#[test]
fn generated_rust_compiles_without_warnings_and_matches_the_library() {
    for case in harness::cases() {
        let dir = case.dir.join("rust");
        std::fs::write(dir.join("harness.rs"), harness(&case)).unwrap();
        let exe = dir.join("harness");
        run(
            rustc()
                .args([
                    "--edition",
                    "2024",
                    "-D",
                    "warnings",
                    "-C",
                    "opt-level=1",
                    "-o",
                ])
                .arg(&exe)
                .arg(dir.join("harness.rs")),
            &format!("rustc on the generated Rust of {}", case.label),
        );
        let output = run(
            &mut Command::new(&exe),
            &format!("the Rust harness of {}", case.label),
        );
        compare(
            &format!("Rust, {}", case.label),
            &parse(&output),
            &expected(&case),
            1e-9,
        );

        // Without transcendental functions the module is a `no_std` library.
        let module = &case
            .files
            .iter()
            .find(|f| f.path.starts_with("rust"))
            .unwrap()
            .contents;
        let needs_std = module.contains("need `std`");
        // (A nonlinear model may have none: a damper whose coefficient depends on q.)
        let transcendental = [
            "f64::sin(",
            "f64::cos(",
            "f64::tan(",
            "f64::exp(",
            "f64::ln(",
            "f64::sqrt(",
            "f64::powf(",
        ]
        .iter()
        .any(|f| module.contains(f));
        assert_eq!(needs_std, transcendental, "{}", case.label);
        if !needs_std {
            std::fs::write(
                dir.join("lib.rs"),
                format!(
                    "#![no_std]\n#[path = \"{}.rs\"]\npub mod model;\n",
                    case.name()
                ),
            )
            .unwrap();
            run(
                rustc()
                    .args([
                        "--edition",
                        "2024",
                        "-D",
                        "warnings",
                        "--crate-type",
                        "lib",
                        "-o",
                    ])
                    .arg(dir.join("libmodel.rlib"))
                    .arg(dir.join("lib.rs")),
                &format!("rustc on the generated Rust of {} as no_std", case.label),
            );
        }
        let _ = std::fs::remove_dir_all(&case.dir);
    }
}
