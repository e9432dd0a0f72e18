//! The mechanics phases against hand-derived results: the quarter car's textbook matrices, the
//! 8-DOF car's entries derived by hand, the element and raw-energy routes giving the same model,
//! a nonlinear pendulum linearized about a displaced equilibrium, and the error cases.

use crate::support::{derive_file, try_derive_text};
use nalgebra::DMatrix;
use ridegen::mechanics::{Derivation, ModelError};
use ridegen::spec;
use std::path::Path;

fn parameter(d: &Derivation, name: &str) -> f64 {
    d.model
        .parameters
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("no parameter {name}"))
        .value
}

fn index(d: &Derivation, name: &str) -> usize {
    d.model
        .coordinates
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no coordinate {name}"))
}

fn assert_close(actual: f64, expected: f64, what: &str) {
    let tolerance = 1e-9 * (1.0 + expected.abs());
    assert!(
        (actual - expected).abs() <= tolerance,
        "{what}: {actual} != {expected}"
    );
}

fn assert_matrix_close(actual: &DMatrix<f64>, expected: &DMatrix<f64>, what: &str) {
    assert_eq!(actual.shape(), expected.shape(), "{what}: shape");
    for i in 0..actual.nrows() {
        for j in 0..actual.ncols() {
            assert_close(
                actual[(i, j)],
                expected[(i, j)],
                &format!("{what}[{i},{j}]"),
            );
        }
    }
}

mod operating_points;

const QUARTER_CAR: &str = r#"
[model]
name = "quarter"
[parameters]
m_s = { value = 300.0 }
m_u = { value = 40.0 }
k_s = { value = 20000.0 }
k_t = { value = 190000.0 }
c_s = { value = 1000.0 }
c_t = { value = 30.0 }
g = { value = 9.81 }
[[coordinates]]
name = "z_s"
[[coordinates]]
name = "z_u"
[[controls]]
name = "f"
[[disturbances]]
name = "zr"
[[masses]]
mass = "m_s"
position = "z_s"
[[masses]]
mass = "m_u"
position = "z_u"
[[springs]]
stiffness = "k_s"
extension = "z_s - z_u"
[[springs]]
stiffness = "k_t"
extension = "z_u - zr"
[[dampers]]
damping = "c_s"
extension = "z_s - z_u"
[[dampers]]
damping = "c_t"
extension = "z_u - zr"
[[gravity]]
mass = "m_s"
height = "z_s"
[[gravity]]
mass = "m_u"
height = "z_u"
[[actuators]]
force = "f"
along = "z_s - z_u"
[[performance_outputs]]
name = "body_acc"
expr = "der(z_s, 2)"
[[performance_outputs]]
name = "tyre_load"
expr = "k_t*(z_u - zr)"
[[measured_outputs]]
name = "deflection"
expr = "z_s - z_u"
"#;

#[test]
fn quarter_car_matches_the_textbook_model() {
    let d = try_derive_text(QUARTER_CAR).unwrap();
    let (ms, mu, ks, kt, cs, ct, g) = (300.0, 40.0, 20000.0, 190000.0, 1000.0, 30.0, 9.81);
    // ẋ = A x + B f + E [zr; żr], x = [z_s, z_u, ż_s, ż_u]
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(4, 4, &[
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -ks / ms, ks / ms, -cs / ms, cs / ms,
        ks / mu, -(ks + kt) / mu, cs / mu, -(cs + ct) / mu,
    ]);
    let b = DMatrix::from_column_slice(4, 1, &[0.0, 0.0, 1.0 / ms, -1.0 / mu]);
    let e = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, kt / mu, ct / mu]);
    assert_matrix_close(&d.state_space.a, &a, "A");
    assert_matrix_close(&d.state_space.b, &b, "B");
    assert_matrix_close(&d.state_space.e, &e, "E");
    assert_eq!(d.state_space.disturbance_names, ["zr", "zr_dot"]);
    assert_eq!(
        d.state_space.state_names,
        ["z_s", "z_u", "z_s_dot", "z_u_dot"]
    );
    // Static deflections: the tyre carries both masses, the spring the body.
    let z_u0 = -(ms + mu) * g / kt;
    assert_close(d.linear.equilibrium[1], z_u0, "z_u0");
    assert_close(d.linear.equilibrium[0], z_u0 - ms * g / ks, "z_s0");
    // Symbolic entries, exactly.
    let text = |m: &Vec<Vec<ridegen::expr::Expr>>, i: usize, j: usize| d.model.text(&m[i][j]);
    assert_eq!(text(&d.linear.k_sym, 1, 1), "k_s + k_t");
    assert_eq!(text(&d.linear.c_sym, 0, 1), "-c_s");
    assert_eq!(text(&d.linear.g_sym, 1, 0), "k_t");
    assert_eq!(text(&d.linear.g_rate_sym, 1, 0), "c_t");
    // Body acceleration = row 3 of A and B: the feedthrough of the actuator force.
    let z = &d.state_space.performance;
    assert_matrix_close(
        &z.c.rows(0, 1).into_owned(),
        &a.rows(2, 1).into_owned(),
        "C_z acc",
    );
    assert_close(z.d_u[(0, 0)], 1.0 / ms, "D_zu acc");
    // Tyre load: k_t (z_u − zr), a direct disturbance feedthrough.
    assert_close(z.c[(1, 1)], kt, "C_z tyre");
    assert_close(z.d_w[(1, 0)], -kt, "D_zd tyre");
    let y = &d.state_space.measured;
    assert_eq!(
        y.c.row(0).iter().copied().collect::<Vec<_>>(),
        vec![1.0, -1.0, 0.0, 0.0]
    );
}

#[test]
fn without_tyre_damping_the_road_rates_do_not_enter() {
    let d =
        try_derive_text(&QUARTER_CAR.replace("c_t = { value = 30.0 }", "c_t = { value = 0.0 }"))
            .unwrap();
    assert_eq!(d.state_space.disturbance_names, ["zr"]);
    assert_eq!(d.state_space.e.ncols(), 1);
}

#[test]
fn full_car_matrices_match_entries_derived_by_hand() {
    let d = derive_file("specs/full_car_8dof_seat.toml");
    let p = |n: &str| parameter(&d, n);
    let (ks, kt, kseat, cs, cseat) = (p("k_s"), p("k_t"), p("k_seat"), p("c_s"), p("c_seat"));
    let (l1, l2, w1, w2, s1, s2) = (p("L1"), p("L2"), p("w1"), p("w2"), p("s1"), p("s2"));
    let i = |n: &str| index(&d, n);
    let k = &d.linear.k;
    let c = &d.linear.c;
    assert_close(k[(i("z_s"), i("z_s"))], 4.0 * ks + kseat, "K[z_s][z_s]");
    assert_close(
        k[(i("phi"), i("phi"))],
        2.0 * ks * (w1 * w1 + w2 * w2) + kseat * s1 * s1,
        "K[phi][phi]",
    );
    assert_close(
        k[(i("theta"), i("theta"))],
        2.0 * ks * (l1 * l1 + l2 * l2) + kseat * s2 * s2,
        "K[theta][theta]",
    );
    assert_close(
        k[(i("z_s"), i("phi"))],
        2.0 * ks * (w1 - w2) - kseat * s1,
        "K[z_s][phi]",
    );
    assert_close(
        k[(i("z_s"), i("theta"))],
        2.0 * ks * (l2 - l1) + kseat * s2,
        "K[z_s][theta]",
    );
    assert_close(
        k[(i("phi"), i("theta"))],
        ks * (-w1 * l1 + w2 * l1 + w1 * l2 - w2 * l2) - kseat * s1 * s2,
        "K[phi][theta]",
    );
    assert_close(k[(i("z_seat"), i("z_seat"))], kseat, "K[z_seat][z_seat]");
    assert_close(k[(i("z_seat"), i("phi"))], kseat * s1, "K[z_seat][phi]");
    assert_close(
        k[(i("z_seat"), i("theta"))],
        -kseat * s2,
        "K[z_seat][theta]",
    );
    assert_close(k[(i("z_u_RL"), i("z_u_RL"))], ks + kt, "K[z_u_RL][z_u_RL]");
    assert_close(k[(i("z_u_RL"), i("phi"))], -ks * w1, "K[z_u_RL][phi]");
    assert_close(k[(i("z_u_FR"), i("theta"))], -ks * l2, "K[z_u_FR][theta]");
    assert_close(k[(i("z_u_RL"), i("z_u_RR"))], 0.0, "wheels are not coupled");
    assert_close(
        c[(i("phi"), i("phi"))],
        2.0 * cs * (w1 * w1 + w2 * w2) + cseat * s1 * s1,
        "C[phi][phi]",
    );
    assert_close(c[(i("z_s"), i("z_s"))], 4.0 * cs + cseat, "C[z_s][z_s]");
    // Mass matrix: diag(m_s, I_x, I_y, m_seat, m_u × 4).
    let m = &d.linear.m;
    let diagonal = [
        p("m_s"),
        p("I_x"),
        p("I_y"),
        p("m_seat"),
        p("m_u"),
        p("m_u"),
        p("m_u"),
        p("m_u"),
    ];
    assert_matrix_close(
        m,
        &DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&diagonal)),
        "M",
    );
    // Actuators: f_RL acts along z1 (+1 on the body, −1 on its wheel, lever arms w1, −L1);
    // f_seat along −z9 (−1 on the seat, +1 on the body, −s1 on phi, +s2 on theta).
    let f = &d.linear.f;
    let (rl, seat) = (0, 4);
    let column = |j: usize| (0..8).map(|r| f[(r, j)]).collect::<Vec<_>>();
    assert_eq!(column(rl), vec![1.0, w1, -l1, 0.0, -1.0, 0.0, 0.0, 0.0]);
    assert_eq!(column(seat), vec![1.0, -s1, s2, -1.0, 0.0, 0.0, 0.0, 0.0]);
    // Road inputs act through the tyre springs only.
    assert_close(d.linear.g[(i("z_u_RL"), 0)], kt, "G");
    assert_eq!(d.linear.g.iter().filter(|v| **v != 0.0).count(), 4);
    // The symbolic entries print exactly.
    assert_eq!(
        d.model.text(&d.linear.k_sym[i("z_s")][i("z_s")]),
        "4*k_s + k_seat"
    );
    assert_eq!(
        d.model.text(&d.linear.k_sym[i("phi")][i("phi")]),
        "2*k_s*w1^2 + 2*k_s*w2^2 + k_seat*s1^2"
    );
    // c_t = 0 in Table 1: no road-rate inputs.
    assert_eq!(
        d.state_space.disturbance_names,
        ["zr_RL", "zr_RR", "zr_FL", "zr_FR"]
    );
}

#[test]
fn matrices_are_the_jacobians_of_the_equations_by_finite_differences() {
    // An independent check of the linearization: perturb each atom of the residuals numerically.
    let d = derive_file("specs/full_car_8dof_seat.toml");
    let n = d.model.coordinates.len();
    let q0 = d.linear.equilibrium.clone();
    let residual = |i: usize, q: &[f64], v: &[f64], a: &[f64]| {
        let e = d.equations.equations[i].residual();
        d.model.evaluate(&e, &|atom| {
            let index = d
                .model
                .coordinates
                .iter()
                .position(|c| c.symbol == atom.symbol);
            match (index, atom.order) {
                (Some(k), 0) => q[k],
                (Some(k), 1) => v[k],
                (Some(k), 2) => a[k],
                _ => 0.0,
            }
        })
    };
    let h = 1e-6;
    let zero = vec![0.0; n];
    for i in 0..n {
        for j in 0..n {
            let mut plus = q0.clone();
            let mut minus = q0.clone();
            plus[j] += h;
            minus[j] -= h;
            let k =
                (residual(i, &plus, &zero, &zero) - residual(i, &minus, &zero, &zero)) / (2.0 * h);
            assert!(
                (k - d.linear.k[(i, j)]).abs() <= 1e-5 * (1.0 + d.linear.k[(i, j)].abs()),
                "K[{i}][{j}]"
            );
            let mut v = zero.clone();
            v[j] = h;
            let c = (residual(i, &q0, &v, &zero) - residual(i, &q0, &zero, &zero)) / h;
            assert!(
                (c - d.linear.c[(i, j)]).abs() <= 1e-5 * (1.0 + d.linear.c[(i, j)].abs()),
                "C[{i}][{j}]"
            );
        }
    }
}

/// The 8-DOF spec with its elements replaced by eq. (11)–(13) written out as raw T, V, D.
fn full_car_from_raw_energies() -> String {
    let text = std::fs::read_to_string("specs/full_car_8dof_seat.toml").unwrap();
    let mut table: toml::Table = text.parse().unwrap();
    // (The [[metrics]] about the springs go with them.)
    for key in [
        "masses", "inertias", "springs", "gravity", "dampers", "metrics",
    ] {
        table.remove(key);
    }
    let kinetic = "1/2*m_s*der(z_s)^2 + 1/2*I_x*der(phi)^2 + 1/2*I_y*der(theta)^2 + 1/2*m_u*der(z_u_RR)^2 \
                   + 1/2*m_seat*der(z_seat)^2 + 1/2*m_u*der(z_u_FR)^2 + 1/2*m_u*der(z_u_FL)^2 + 1/2*m_u*der(z_u_RL)^2";
    let potential = "1/2*k_s*z1^2 + 1/2*k_t*z5^2 + 1/2*k_s*z2^2 + 1/2*k_t*z6^2 + 1/2*k_s*z3^2 + 1/2*k_t*z7^2 \
                     + 1/2*k_s*z4^2 + 1/2*k_t*z8^2 + 1/2*k_seat*z9^2 - m_u*g*z_u_RL - m_u*g*z_u_RR - m_u*g*z_u_FL \
                     - m_u*g*z_u_FR - m_s*z_s*g";
    let dissipation = "1/2*c_s*der(z1)^2 + 1/2*c_t*der(z5)^2 + 1/2*c_s*der(z2)^2 + 1/2*c_t*der(z6)^2 \
                       + 1/2*c_s*der(z3)^2 + 1/2*c_t*der(z7)^2 + 1/2*c_s*der(z4)^2 + 1/2*c_t*der(z8)^2 + 1/2*c_seat*der(z9)^2";
    let mut energies = toml::Table::new();
    energies.insert("kinetic".into(), kinetic.into());
    energies.insert("potential".into(), potential.into());
    energies.insert("dissipation".into(), dissipation.into());
    table.insert("energies".into(), toml::Value::Table(energies));
    toml::to_string(&table).unwrap()
}

#[test]
fn elements_and_raw_energies_give_the_same_model() {
    let from_elements = derive_file("specs/full_car_8dof_seat.toml");
    let from_energies = try_derive_text(&full_car_from_raw_energies()).unwrap();
    for (a, b) in from_elements
        .equations
        .equations
        .iter()
        .zip(&from_energies.equations.equations)
    {
        assert_eq!(
            a.residual(),
            b.residual(),
            "equation of coordinate {}",
            a.coordinate
        );
    }
    let (x, y) = (&from_elements.linear, &from_energies.linear);
    for (name, p, q) in [
        ("M", &x.m_sym, &y.m_sym),
        ("C", &x.c_sym, &y.c_sym),
        ("K", &x.k_sym, &y.k_sym),
        ("F", &x.f_sym, &y.f_sym),
    ] {
        assert_eq!(p, q, "{name}");
    }
    assert_eq!(from_elements.state_space.a, from_energies.state_space.a);
    assert_eq!(from_elements.state_space.e, from_energies.state_space.e);
}

const PENDULUM: &str = r#"
[model]
name = "pendulum"
[parameters]
m = { value = 2.0 }
L = { value = 0.5 }
g = { value = 9.81 }
tau0 = { value = 3.0 }
[[coordinates]]
name = "theta"
[[controls]]
name = "u"
[[masses]]
mass = "m"
position = "L*sin(theta)"
[[masses]]
mass = "m"
position = "-L*cos(theta)"
[[gravity]]
mass = "m"
height = "-L*cos(theta)"
[generalized_forces]
theta = "tau0 + u"
[[performance_outputs]]
name = "tip_x"
expr = "L*sin(theta)"
"#;

#[test]
fn nonlinear_pendulum_linearizes_about_its_displaced_equilibrium() {
    let d = try_derive_text(PENDULUM).unwrap();
    let (m, l, g, tau0) = (2.0, 0.5, 9.81, 3.0);
    // m g L sin θ0 = τ0
    let theta0 = f64::asin(tau0 / (m * g * l));
    assert_close(d.linear.equilibrium[0], theta0, "theta0");
    assert_close(d.linear.m[(0, 0)], m * l * l, "M");
    assert_close(d.linear.k[(0, 0)], m * g * l * theta0.cos(), "K");
    assert_close(d.linear.f[(0, 0)], 1.0, "F");
    assert_close(d.state_space.performance.c[(0, 0)], l * theta0.cos(), "C_z");
    // The full equation keeps the nonlinearity.
    let text = d.model.text(&d.equations.equations[0].lhs);
    assert!(
        text.contains("sin(theta)") && text.contains("cos(theta)"),
        "{text}"
    );
}

#[test]
fn a_coordinate_without_mass_is_a_clear_error() {
    let spec = QUARTER_CAR.replace("[[masses]]\nmass = \"m_u\"\nposition = \"z_u\"\n", "");
    let err = try_derive_text(&spec).unwrap_err();
    assert!(matches!(err, ModelError::SingularMass { .. }), "{err}");
    assert!(err.to_string().contains("`z_u`"), "{err}");
    // Located at the coordinate's declaration.
    assert_eq!(
        err.location().map(|l| l.line),
        Some(line_of(&spec, "name = \"z_u\"")),
        "{err}"
    );
}

/// The 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let offset = text.find(needle).expect("the needle is in the text");
    text[..offset].matches('\n').count() + 1
}

#[test]
fn gravity_on_an_unsupported_mass_has_no_equilibrium() {
    let spec = QUARTER_CAR.replace(
        "[[springs]]\nstiffness = \"k_t\"\nextension = \"z_u - zr\"\n",
        "",
    );
    let err = try_derive_text(&spec).unwrap_err();
    assert!(matches!(err, ModelError::NoEquilibrium { .. }), "{err}");
    assert!(err.to_string().contains("no static equilibrium"), "{err}");
    assert_eq!(
        err.location().map(|l| l.line),
        Some(line_of(&spec, "name = \"z_s\"")),
        "{err}"
    );
}

#[test]
fn expression_errors_point_at_the_character_in_the_file() {
    let spec = QUARTER_CAR.replace(
        "extension = \"z_u - zr\"\n[[dampers]]",
        "extension = \"z_u - zrr\"\n[[dampers]]",
    );
    let err = try_derive_text(&spec).unwrap_err();
    let message = err.to_string();
    let line = spec.lines().position(|l| l.contains("z_u - zrr")).unwrap() + 1;
    let column = spec.lines().nth(line - 1).unwrap().find("zrr").unwrap() + 1;
    assert!(
        message.contains(&format!("test.toml:{line}:{column}:")),
        "{message}"
    );
    assert!(message.contains("unknown symbol `zrr`"), "{message}");
    assert!(message.contains("did you mean `zr`"), "{message}");
}

#[test]
fn circular_definitions_are_an_error() {
    let spec = QUARTER_CAR.replace(
        "[[masses]]\nmass = \"m_s\"",
        "[definitions]\na = \"b + z_s\"\nb = \"2*a\"\n\n[[masses]]\nmass = \"m_s\"",
    );
    let err = try_derive_text(&spec).unwrap_err();
    assert!(
        err.to_string()
            .contains("circular definitions: a -> b -> a"),
        "{err}"
    );
}

#[test]
fn the_half_car_and_quarter_car_specs_derive() {
    for path in ["specs/quarter_car.toml", "specs/half_car_pitch.toml"] {
        let d = derive_file(path);
        let n = d.model.coordinates.len();
        assert_eq!(d.state_space.a.shape(), (2 * n, 2 * n), "{path}");
        let eigenvalues = d.state_space.a.complex_eigenvalues();
        assert!(
            eigenvalues.iter().all(|l| l.re < 0.0),
            "{path}: passive model must be stable"
        );
    }
}

#[test]
fn element_coefficients_must_have_a_physical_sign() {
    let negative = QUARTER_CAR.replace("stiffness = \"k_s\"", "stiffness = \"-k_s\"");
    let err = try_derive_text(&negative).unwrap_err().to_string();
    assert!(
        err.contains("the stiffness `-k_s` has the value -20000; expected a value ≥ 0"),
        "{err}"
    );
    let line = negative
        .lines()
        .position(|l| l.contains("\"-k_s\""))
        .unwrap()
        + 1;
    assert!(err.contains(&format!("test.toml:{line}:")), "{err}");
    let massless = QUARTER_CAR.replace("m_u = { value = 40.0 }", "m_u = { value = 0.0 }");
    let err = try_derive_text(&massless).unwrap_err().to_string();
    assert!(
        err.contains("the mass `m_u` has the value 0; expected a positive value"),
        "{err}"
    );
}

#[test]
fn deeply_nested_definitions_are_rejected_not_a_stack_overflow() {
    let mut spec = String::from(
        "[model]\nname = \"deep\"\n[parameters]\nm = { value = 1.0 }\nk = { value = 1.0 }\n",
    );
    spec += "[[coordinates]]\nname = \"x\"\n[definitions]\nd0 = \"x\"\n";
    for i in 1..5000 {
        spec += &format!("d{i} = \"d{} + x\"\n", i - 1);
    }
    spec += "[[masses]]\nmass = \"m\"\nposition = \"x\"\n[[springs]]\nstiffness = \"k\"\nextension = \"d4999\"\n";
    let err = try_derive_text(&spec).unwrap_err().to_string();
    assert!(err.contains("definitions nested 101 deep"), "{err}");
}

/// The quarter car of `specs/` with `from` replaced by `to` (once), derived within a minute;
/// the text and the error message, if any.
fn derive_hostile(from: &str, to: &str) -> (String, Result<(), String>) {
    let original = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    assert!(original.contains(from), "{from}");
    let text = original.replacen(from, to, 1);
    (text.clone(), within_a_minute(text, |d| d.map(|_| ())))
}

/// Derives a spec on a thread that must finish within a minute (the hostile inputs below used
/// to hang, exhaust memory or overflow the stack) and gives `inspect`'s verdict on it.
fn within_a_minute<T: Send + 'static>(
    text: String,
    inspect: impl FnOnce(Result<Derivation, String>) -> T + Send + 'static,
) -> T {
    let (sender, receiver) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let loaded = spec::from_str(Path::new("test.toml"), &text).map_err(|e| e.to_string());
            let result = loaded.and_then(|l| Derivation::from_spec(&l).map_err(|e| e.to_string()));
            let _ = sender.send(inspect(result));
        })
        .unwrap();
    receiver
        .recv_timeout(std::time::Duration::from_secs(60))
        .unwrap_or_else(|_| panic!("the derivation did not finish within a minute (or panicked)"))
}

/// Asserts a derivation failed with `test.toml:LINE:COLUMN:` at the line of `at` and a
/// message containing `says`.
fn assert_located(text: &str, result: Result<(), String>, at: &str, says: &str) {
    let message = match result {
        Ok(_) => panic!("expected an error at `{at}`"),
        Err(message) => message,
    };
    let line = line_of(text, at);
    assert!(
        message.starts_with(&format!("test.toml:{line}:")),
        "expected the error at line {line} (`{at}`): {message}"
    );
    assert!(message.contains(says), "expected `{says}` in: {message}");
}

#[test]
fn fractional_powers_of_what_is_zero_at_rest_are_located_errors_not_stack_overflows() {
    for (force, by) in [
        ("sqrt(f)", "by `f`"),
        ("f^(1/3)", "by `f`"),
        ("sqrt(der(z_s))", "by `der(z_s, 1)`"),
        ("k_s + sqrt(zr)", "by `zr`"),
    ] {
        let to = format!("force = \"{force}\"");
        let (text, result) = derive_hostile("force = \"f\"", &to);
        assert_located(&text, result, &to, &format!("no finite derivative {by}"));
    }
}

#[test]
fn expressions_that_grow_past_the_budgets_are_located_errors() {
    for (extension, says) in [
        ("(z_s + 1)^1000000000", "term-by-term products"),
        (
            "(z_s + z_u + zr + k_s + c_s + m_s + m_u + g)^20",
            "too large",
        ),
    ] {
        let to = format!("extension = \"{extension}\"");
        let (text, result) = derive_hostile("extension = \"d_s\"", &to);
        assert_located(&text, result, &to, says);
    }
    // A chain of definitions, each using the previous one twice: 2^n nodes once substituted.
    for n in [12, 20] {
        let chain: String = (1..=n)
            .map(|i| format!("e{i} = \"sin(e{}) + cos(e{})\"\n", i - 1, i - 1))
            .collect();
        let original = "d_t = \"z_u - zr\"";
        let with_chain = format!("{original}\ne0 = \"z_s - z_u\"\n{chain}");
        let text = std::fs::read_to_string("specs/quarter_car.toml")
            .unwrap()
            .replacen(original, &with_chain, 1)
            .replacen("extension = \"d_s\"", &format!("extension = \"e{n}\""), 1);
        let message =
            within_a_minute(text.clone(), |d| d.err()).expect("a chain this long is refused");
        assert!(message.contains("too large"), "{message}");
        let location = message
            .strip_prefix("test.toml:")
            .and_then(|rest| rest.split(':').next())
            .and_then(|line| line.parse::<usize>().ok())
            .unwrap_or_else(|| panic!("not located in test.toml: {message}"));
        let line = text.lines().nth(location - 1).unwrap();
        assert!(
            line.starts_with('e') || line.contains("extension"),
            "points at {line}: {message}"
        );
    }
}

#[test]
fn exact_arithmetic_does_not_wrap() {
    // (-2)^(-127) = -1/2^127 has no i128 denominator; the result falls back to the double of
    // the exact value instead of wrapping: K = (1 - 1e38/2^127)·k_s = 0.41225…·k_s.
    let text = std::fs::read_to_string("specs/quarter_car.toml")
        .unwrap()
        .replacen(
            "stiffness = \"k_s\"",
            "stiffness = \"k_s * (1 + 1e38 * (-2)^(-127))\"",
            1,
        );
    let (k, k_s) = within_a_minute(text, |d| {
        let d = d.unwrap();
        (d.linear.k[(0, 0)], parameter(&d, "k_s"))
    });
    let expected = (1.0 - 1e38 / 2f64.powi(127)) * k_s;
    assert!(
        (k - expected).abs() <= 1e-12 * expected,
        "{k} != {expected}"
    );
}

#[test]
fn outputs_the_state_space_form_cannot_express_are_located_errors() {
    for (output, says) in [
        ("der(z_s, 3)", "order 3 of the coordinate `z_s`"),
        ("der(f)", "order 1 of the control input `f`"),
        ("der(zr, 2)", "order 2 of the disturbance input `zr`"),
        ("sqrt(der(z_s))", "is not finite"),
        ("1.7e38/f", "is not finite"),
    ] {
        let to = format!("expr = \"{output}\"");
        let (text, result) = derive_hostile("expr = \"der(z_s)\"", &to);
        assert_located(&text, result, &to, says);
    }
}

#[test]
fn static_equations_that_are_not_finite_point_at_the_element() {
    // c_t = 0 in the quarter car: d_s/c_t is infinite; ln(d_s) is ln(0) at rest.
    for extension in ["d_s / c_t", "ln(d_s)"] {
        let to = format!("extension = \"{extension}\"");
        let (text, result) = derive_hostile("extension = \"d_s\"", &to);
        assert_located(&text, result, &to, "is not finite");
    }
}

use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The audit finds the factor of an equation multiplied through by any nonzero
    /// expression in the parameters (a rational times up to two parameters to powers ±1, ±2):
    /// "scaled", with that factor (compared by value at the spec's parameters); the same
    /// equation with one more term differs.
    #[test]
    fn the_audit_finds_any_factor_in_the_parameters(
        coordinate in 0usize..2,
        numerator in (-5i32..=5).prop_filter("nonzero", |n| *n != 0),
        denominator in 1i32..=4,
        powers in proptest::collection::vec((0usize..4, -2i32..=2), 0..=2),
    ) {
        let d = derive_file("specs/quarter_car.toml");
        let names = ["m_s", "k_s", "c_s", "k_t"];
        let mut factor = format!("({numerator}/{denominator})");
        for (p, k) in &powers {
            if *k != 0 {
                factor.push_str(&format!("*{}^({k})", names[*p]));
            }
        }
        let equation = &d.equations.equations[coordinate];
        let residual = format!(
            "(({}) - ({}))",
            d.model.text(&equation.lhs),
            d.model.text(&equation.rhs)
        );
        let coordinate_name = &d.model.coordinates[coordinate].name;
        for (extra, status) in [("", "scaled"), (" + z_s", "differs")] {
            let reference = format!(
                "[source]\ntitle = \"t\"\n[[equations]]\nlabel = \"(1)\"\n\
                 coordinate = \"{coordinate_name}\"\nlhs = \"{residual}/({factor}){extra}\"\n\
                 rhs = \"0\"\n"
            );
            let (source, parsed) =
                spec::reference_from_str(Path::new("reference.toml"), &reference).unwrap();
            let audit = ridegen::audit::audit(&d, &source, &parsed).unwrap();
            let e = &audit.equations[0];
            // The factor is 1 when the rational is and every parameter's powers cancel.
            let net_power = |p: usize| -> i32 {
                powers.iter().filter(|(q, _)| *q == p).map(|(_, k)| k).sum()
            };
            let is_one = numerator == denominator && (0..names.len()).all(|p| net_power(p) == 0);
            let expected = if is_one && extra.is_empty() { "match" } else { status };
            prop_assert_eq!(e.status.as_str(), expected, "{}", reference);
            if expected == "scaled" {
                let value = |text: &str| {
                    let table = &audit.table;
                    let parsed = ridegen::expr::parse(text, table).unwrap();
                    d.model.evaluate(&parsed, &|_| 0.0)
                };
                let found = d.model.evaluate(e.factor.as_ref().unwrap(), &|_| 0.0);
                let wanted = value(&factor);
                prop_assert!((found - wanted).abs() <= 1e-12 * wanted.abs(), "{} vs {}", found, wanted);
            }
        }
    }
}
