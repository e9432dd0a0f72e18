//! The generated MATLAB functions run in GNU Octave (`octave-cli`) and their numbers match the
//! library's. Octave is required: without it this test fails and says how to install it.

use crate::support::harness;

use crate::support::harness::{Case, STEP, compare, expected, literal, parse, run};
use std::fmt::Write;
use std::process::Command;

fn matrix(name: &str, rows: &[Vec<f64>], cols: usize) -> String {
    let body: Vec<String> = rows
        .iter()
        .map(|r| r.iter().map(|v| literal(*v)).collect::<Vec<_>>().join(", "))
        .collect();
    format!(
        "{name} = reshape([{}], {cols}, {}).';\n",
        body.join(", "),
        rows.len()
    )
}

fn script(case: &Case) -> String {
    let n = case.name();
    let inputs = case.inputs();
    let dir = case.dir.join("matlab");
    let mut s = String::from(
        "1;\nfunction pr(name, v)\n  v = v.';\n  printf('%s', name);\n  printf(' %.17g', v(:));\n  printf('\\n');\nend\n",
    );
    writeln!(s, "addpath('{}');", dir.display()).unwrap();
    let column = |v: &[f64]| {
        format!(
            "[{}].'",
            v.iter().map(|x| literal(*x)).collect::<Vec<_>>().join(", ")
        )
    };
    writeln!(
        s,
        "x0 = {};\nu0 = {};\nd0 = {};\nabsolute = {};",
        column(&inputs.x0),
        column(&inputs.u0),
        column(&inputs.d0),
        column(&inputs.absolute)
    )
    .unwrap();
    s.push_str(&matrix("road", &inputs.road, case.nd));
    s.push_str(&matrix("ys", &inputs.ys, case.ny()));
    writeln!(s, "p = {n}_default_params();\n[A, B, E] = {n}_state_space(p);\npr('A', A); pr('B', B); pr('E', E);").unwrap();
    writeln!(s, "[Cz, Dzu, Dzw, Cy, Dyu, Dyw] = {n}_output_matrices(p);\npr('Cz', Cz); pr('Dzu', Dzu); pr('Dzw', Dzw); pr('Cy', Cy); pr('Dyu', Dyu); pr('Dyw', Dyw);").unwrap();
    writeln!(s, "pr('xdot', {n}_dynamics(p, x0, u0, d0));\nm = {n}_model_init(p);\npr('model_xdot', m.A * x0 + m.B * u0 + m.E * d0);\npr('y', m.Cy * x0 + m.Dyu * u0 + m.Dyw * d0);").unwrap();
    writeln!(s, "pr('sf_u', {n}_sf_control(x0));").unwrap();
    writeln!(s, "x = x0;\nfor k = 1:rows(road)\n  x = {n}_sf_rk4_step(m, x, road(k, :), {});\n  pr('sf_trajectory', x);\nend", literal(STEP)).unwrap();
    writeln!(s, "x = x0;\nxc = {n}_of_reset().xc;\nfor k = 1:rows(road)\n  [x, xc] = {n}_of_rk4_step(m, x, xc, road(k, :), {});\n  pr('of_trajectory', x);\n  pr('of_trajectory', xc);\nend", literal(STEP)).unwrap();
    writeln!(s, "st = {n}_of_reset();\nfor k = 1:rows(ys)\n  [st, u] = {n}_of_step(st, ys(k, :));\n  pr('of_u', u);\nend").unwrap();
    match case.robust_order() {
        Some(0) => {
            writeln!(s, "pr('rsf_u', {n}_rsf_control(x0));").unwrap();
            writeln!(s, "x = x0;\nfor k = 1:rows(road)\n  x = {n}_rsf_rk4_step(m, x, road(k, :), {});\n  pr('rsf_trajectory', x);\nend", literal(STEP)).unwrap();
        }
        Some(_) => {
            writeln!(s, "xc0 = {};", column(&inputs.xc0)).unwrap();
            s.push_str(&matrix("xs", &inputs.xs, case.nx()));
            writeln!(s, "[rxc_dot, u] = {n}_rsf_continuous(xc0, x0);\npr('rsf_u', u);\npr('rsf_xc_dot', rxc_dot);").unwrap();
            writeln!(s, "x = x0;\nrxc = {n}_rsf_reset().xc;\nfor k = 1:rows(road)\n  [x, rxc] = {n}_rsf_rk4_step(m, x, rxc, road(k, :), {});\n  pr('rsf_trajectory', x);\n  pr('rsf_trajectory', rxc);\nend", literal(STEP)).unwrap();
            writeln!(s, "rs = {n}_rsf_reset();\nfor k = 1:rows(xs)\n  [rs, u] = {n}_rsf_step(rs, xs(k, :));\n  pr('rsf_step_u', u);\nend").unwrap();
        }
        None => {}
    }
    if case.nonlinear() {
        writeln!(
            s,
            "pr('nl_xdot', {n}_nonlinear_dynamics(p, absolute, u0, d0));"
        )
        .unwrap();
        for sample in case.nonlinear_samples() {
            for (name, value) in &sample.parameters {
                writeln!(s, "p.{name} = {};", literal(*value)).unwrap();
            }
            writeln!(
                s,
                "pr('nl_random', {n}_nonlinear_dynamics(p, {}, {}, {}));",
                column(&sample.inputs.absolute),
                column(&sample.inputs.u0),
                column(&sample.inputs.d0)
            )
            .unwrap();
            // The linear model at the sample's parameters (about the equilibrium there).
            writeln!(s, "[A, B, E] = {n}_state_space(p);\npr('ss_random', A);\n[Cz, Dzu, Dzw, Cy, Dyu, Dyw] = {n}_output_matrices(p);\npr('ss_random', Cz);").unwrap();
        }
        writeln!(s, "p = {n}_default_params();").unwrap();
    }
    writeln!(
        s,
        "p.{} = {};\n[A, B, E] = {n}_state_space(p);\npr('A_changed', A);",
        case.changed.0,
        literal(case.changed.1)
    )
    .unwrap();
    if case.checks_equilibrium() {
        writeln!(
            s,
            "p = {n}_default_params();\n[ok, i] = {n}_check_equilibrium(p);\npr('eq_default', i);"
        )
        .unwrap();
    }
    if let Some((name, value)) = &case.rejected {
        writeln!(s, "p.{name} = {};\n[ok, i] = {n}_check_equilibrium(p);\npr('eq_rejected', i);\n[A, B, E] = {n}_state_space(p);\npr('A_rejected', double(isnan(A(1, 1))));", literal(*value)).unwrap();
    }
    if let Some((name, value)) = &case.singular {
        // The reason is the one the solve gives for a singular Jacobian; the matrices stop
        // with the `:equilibrium` error.
        writeln!(s, "p = {n}_default_params();\np.{name} = {};\n[~, ok, why] = {n}_equilibrium(p);\npr('eq_singular', 2 * (~ok && strcmp(why, 'the Jacobian of the statics is singular')));\ntry\n  [A, B, E] = {n}_state_space(p);\n  pr('A_singular', 0);\ncatch err\n  pr('A_singular', double(strcmp(err.identifier, '{n}:equilibrium')));\nend", literal(*value)).unwrap();
    }
    s
}

#[test]
fn generated_matlab_runs_in_octave_and_matches_the_library() {
    let octave = std::env::var("OCTAVE").unwrap_or_else(|_| "octave-cli".into());
    if Command::new(&octave).arg("--version").output().is_err() {
        panic!(
            "`{octave}` was not found: the generated MATLAB code is tested in GNU Octave. Install \
             it (Debian/Ubuntu: `apt-get install -y octave`; .ci/run does) or set OCTAVE to its \
             command-line binary"
        );
    }
    for case in harness::cases() {
        let path = case.dir.join("run.m");
        std::fs::write(&path, script(&case)).unwrap();
        let output = run(
            Command::new(&octave)
                .args(["--no-gui", "--norc", "--no-history", "--quiet"])
                .arg(&path),
            &format!("Octave on the generated MATLAB of {}", case.label),
        );
        compare(
            &format!("Octave, {}", case.label),
            &parse(&output),
            &expected(&case),
            1e-9,
        );
        let _ = std::fs::remove_dir_all(&case.dir);
    }
}
