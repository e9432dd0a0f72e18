//! Operating points (`[operating_point]`, `[[operating_points]]`): equilibria found from
//! guesses, fixed coordinates with trim inputs, several points in one spec, the stability of
//! each, and the located errors when the statics have no solution from the start given. Every
//! expected value is derived by hand in the comments.

use super::{QUARTER_CAR, assert_close, index, line_of, parameter};
use crate::support::try_derive_text;
use proptest::prelude::*;
use ridegen::mechanics::{Derivation, ModelError, Verdict};
use std::f64::consts::{FRAC_PI_2, PI};

/// A double pendulum whose angles are measured from the horizontal (y up): it hangs at
/// θ₁ = θ₂ = −π/2 and balances upright at +π/2; at q = 0 the gravity torques are largest and
/// their Jacobian vanishes, so Newton's method cannot start there.
const DOUBLE_PENDULUM_FROM_HORIZONTAL: &str = r#"
[model]
name = "double_pendulum_h"
[parameters]
m1 = { value = 2.0 }
m2 = { value = 1.5 }
L1 = { value = 0.7 }
L2 = { value = 0.5 }
b = { value = 0.3 }
g = { value = 9.81 }
[[coordinates]]
name = "th1"
unit = "rad"
[[coordinates]]
name = "th2"
unit = "rad"
[[controls]]
name = "tau"
[definitions]
x1 = "L1*cos(th1)"
y1 = "L1*sin(th1)"
x2 = "x1 + L2*cos(th2)"
y2 = "y1 + L2*sin(th2)"
[[masses]]
mass = "m1"
position = "x1"
[[masses]]
mass = "m1"
position = "y1"
[[masses]]
mass = "m2"
position = "x2"
[[masses]]
mass = "m2"
position = "y2"
[[gravity]]
mass = "m1"
height = "y1"
[[gravity]]
mass = "m2"
height = "y2"
[[dampers]]
damping = "b"
extension = "th1"
[[dampers]]
damping = "b"
extension = "th2 - th1"
[generalized_forces]
th1 = "tau"
[[performance_outputs]]
name = "tip_y"
expr = "y2"
"#;

fn with_points(spec: &str, points: &str) -> String {
    format!("{spec}\n{points}")
}

/// The linearization of the double pendulum about θ₁ = θ₂ = s·π/2 (s = −1 hanging, +1
/// upright), derived by hand: with φᵢ the deviations, T = ½(m₁+m₂)L₁²φ̇₁² + m₂L₁L₂φ̇₁φ̇₂ +
/// ½m₂L₂²φ̇₂² (cos(θ₁ − θ₂) = 1 there), V ≈ −s·½[(m₁+m₂)gL₁φ₁² + m₂gL₂φ₂²] (sin(s·π/2 + φ)
/// = s·cos φ), so M = [[(m₁+m₂)L₁², m₂L₁L₂], [m₂L₁L₂, m₂L₂²]], K = −s·diag((m₁+m₂)gL₁, m₂gL₂).
fn check_double_pendulum_at(d: &Derivation, point: usize, s: f64) {
    let p = |n: &str| parameter(d, n);
    let (m1, m2, l1, l2, g) = (p("m1"), p("m2"), p("L1"), p("L2"), p("g"));
    let linear = &d.operating_points[point].linear;
    for q in &linear.equilibrium {
        assert_close(*q, s * FRAC_PI_2, "equilibrium angle");
    }
    let m = [
        [(m1 + m2) * l1 * l1, m2 * l1 * l2],
        [m2 * l1 * l2, m2 * l2 * l2],
    ];
    let k = [[-s * (m1 + m2) * g * l1, 0.0], [0.0, -s * m2 * g * l2]];
    for i in 0..2 {
        for j in 0..2 {
            // Entries of cos(π/2) ≈ 6e-17 in the products: absolute rounding of the scale 10.
            assert!((linear.m[(i, j)] - m[i][j]).abs() <= 1e-12, "M{i}{j}");
            assert!(
                (linear.k[(i, j)] - k[i][j]).abs() <= 1e-12 * 30.0,
                "K{i}{j}"
            );
        }
    }
}

#[test]
fn the_double_pendulum_from_the_horizontal_has_no_equilibrium_from_zero_with_a_hint() {
    let err = try_derive_text(DOUBLE_PENDULUM_FROM_HORIZONTAL).unwrap_err();
    let message = err.to_string();
    assert!(matches!(err, ModelError::NoEquilibrium { .. }), "{err}");
    assert!(
        message.contains("guess = { th1 = …, th2 = … }"),
        "{message}"
    );
}

#[test]
fn the_double_pendulum_from_the_horizontal_linearizes_at_both_guessed_equilibria() {
    let spec = with_points(
        DOUBLE_PENDULUM_FROM_HORIZONTAL,
        r#"
[[operating_points]]
name = "hanging"
guess = { th1 = -1.2, th2 = -1.9 }
[[operating_points]]
name = "upright"
guess = { th1 = 1.3, th2 = 1.8 }
"#,
    );
    let d = try_derive_text(&spec).unwrap_or_else(|e| panic!("{e}"));
    assert!(d.declares_operating_points);
    assert_eq!(d.operating_points.len(), 2);
    assert_eq!(d.operating_points[0].name(), "hanging");
    assert_eq!(d.operating_points[1].name(), "upright");
    check_double_pendulum_at(&d, 0, -1.0);
    check_double_pendulum_at(&d, 1, 1.0);
    // The first point is the one the rest of the pipeline uses.
    assert_eq!(
        d.linear.equilibrium,
        d.operating_points[0].linear.equilibrium
    );
    assert_eq!(d.state_space.a, d.operating_points[0].state_space.a);
    // Hanging with joint damping: stable; upright: unstable.
    let hanging = d.operating_points[0].stability.as_ref().unwrap();
    assert_eq!(
        hanging.verdict(),
        Verdict::AsymptoticallyStable,
        "{hanging:?}"
    );
    let upright = d.operating_points[1].stability.as_ref().unwrap();
    assert_eq!(upright.verdict(), Verdict::Unstable, "{upright:?}");
    assert!(
        upright.summary().starts_with("unstable"),
        "{}",
        upright.summary()
    );
}

/// A bad start is an error located at the operating point's name that says the residual it
/// reached, the worst equation and what to do.
#[test]
fn a_start_from_which_newton_cannot_proceed_is_a_located_error() {
    let spec = with_points(
        DOUBLE_PENDULUM_FROM_HORIZONTAL,
        r#"
[[operating_points]]
name = "level"
guess = { th1 = 0.0, th2 = 0.0 }
"#,
    );
    let err = try_derive_text(&spec).unwrap_err();
    let message = err.to_string();
    assert!(matches!(err, ModelError::NoEquilibrium { .. }), "{err}");
    assert_eq!(
        err.location().map(|l| l.line),
        Some(line_of(&spec, "name = \"level\"")),
        "{err}"
    );
    assert!(message.contains("operating point `level`"), "{message}");
    // At θ = 0 the torque on th1 is (m₁+m₂)gL₁ + ..., on th2 m₂gL₂ = 7.3575.
    assert!(message.contains("`th2` (-7.357500e0)"), "{message}");
    assert!(message.contains("guess = {"), "{message}");
}

/// V = ½k·e² + m·g·x with the extension e = x + 10x²: r = k·e·e' + m·g. With m·g/k = 0.0132
/// the only real root is x = −0.11 (r/k = 200(x + 0.11)((x + 0.02)² + 0.0002)): plain
/// Newton's method from 0 overshot, its residual grew, and the spec was reported as having no
/// static equilibrium. The line search finds it from 0, and so does a guess.
const PROGRESSIVE_SPRING: &str = r#"
[model]
name = "progressive"
[parameters]
m = { value = 1.0 }
k = { value = 1000.0 }
g = { value = 13.2 }
[[coordinates]]
name = "d_t"
[[masses]]
mass = "m"
position = "d_t"
[[springs]]
stiffness = "k"
extension = "d_t + 10*d_t^2"
[[gravity]]
mass = "m"
height = "d_t"
"#;

#[test]
fn a_root_plain_newton_missed_is_found_from_zero_and_from_a_guess() {
    let from_zero = try_derive_text(PROGRESSIVE_SPRING).unwrap_or_else(|e| panic!("{e}"));
    assert!(!from_zero.declares_operating_points);
    assert_close(from_zero.linear.equilibrium[0], -0.11, "from 0");
    let spec = with_points(
        PROGRESSIVE_SPRING,
        "[operating_point]\nguess = { d_t = -0.3 }\n",
    );
    let d = try_derive_text(&spec).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(d.operating_points[0].name(), "default");
    let x = d.linear.equilibrium[0];
    assert_close(x, -0.11, "from the guess");
    let (e, de) = (x + 10.0 * x * x, 1.0 + 20.0 * x);
    // The static equation itself, and the stiffness K = k·(e'² + e·e'') with e'' = 20.
    assert!((1000.0 * e * de + 13.2).abs() <= 1e-8, "r({x})");
    assert_close(d.linear.k[(0, 0)], 1000.0 * (de * de + 20.0 * e), "K");
    assert_eq!(
        d.stability().unwrap().verdict(),
        Verdict::MarginallyStable,
        "undamped: ±iω"
    );
}

/// A pendulum on a cart, the angle from hanging down: upright is θ = π. Linearized there, by
/// hand (bob at (x + l sin θ, −l cos θ)): M = [[M+m, −m l], [−m l, m l²]], K = diag(0, −m g l),
/// so M ẍ = F + m g θ and θ̈ = g(M+m)/(M l)·θ: eigenvalues ±√(g(M+m)/(M l)) and 0, 0.
const CART_PENDULUM: &str = r#"
[model]
name = "cart_pendulum"
[parameters]
M = { value = 2.0 }
m = { value = 0.4 }
l = { value = 0.6 }
g = { value = 9.81 }
[[coordinates]]
name = "x"
[[coordinates]]
name = "th"
[[controls]]
name = "F"
[definitions]
bob_x = "x + l*sin(th)"
bob_y = "-l*cos(th)"
[[masses]]
mass = "M"
position = "x"
[[masses]]
mass = "m"
position = "bob_x"
[[masses]]
mass = "m"
position = "bob_y"
[[gravity]]
mass = "m"
height = "bob_y"
[[actuators]]
force = "F"
along = "x"
[[performance_outputs]]
name = "angle"
expr = "th"
"#;

#[test]
fn an_upright_pendulum_on_a_cart_linearizes_at_the_top_and_is_unstable() {
    let spec = with_points(
        CART_PENDULUM,
        "[operating_point]\nname = \"upright\"\nfixed = { x = 0 }\nguess = { th = 3.0 }\n",
    );
    let d = try_derive_text(&spec).unwrap_or_else(|e| panic!("{e}"));
    let p = |n: &str| parameter(&d, n);
    let (big_m, m, l, g) = (p("M"), p("m"), p("l"), p("g"));
    assert_close(d.linear.equilibrium[index(&d, "th")], PI, "θ₀");
    assert_eq!(d.linear.equilibrium[index(&d, "x")], 0.0);
    assert!((d.linear.m[(0, 1)] + m * l).abs() <= 1e-12, "M01");
    assert!((d.linear.k[(1, 1)] + m * g * l).abs() <= 1e-12, "K11");
    let stability = d.stability().unwrap();
    assert_eq!(stability.verdict(), Verdict::Unstable);
    let unstable = stability.unstable();
    assert_eq!(unstable.len(), 1, "{stability:?}");
    let expected = (g * (big_m + m) / (big_m * l)).sqrt();
    // Eigenvalues of a 4 × 4 A with entries ≤ 20: accurate to rounding times a modest
    // condition number.
    assert!(
        (unstable[0].re - expected).abs() <= 1e-9 * expected,
        "{unstable:?}"
    );
    assert!(unstable[0].im.abs() <= 1e-9);
    let all = &stability.eigenvalues;
    assert!(
        all.iter()
            .any(|l| (l.re + expected).abs() <= 1e-9 * expected)
    );
    assert_eq!(
        all.iter().filter(|l| l.norm() <= 1e-6).count(),
        2,
        "{all:?}"
    );

    // Without the section Newton stays at the stable bottom, θ = 0.
    let hanging = try_derive_text(CART_PENDULUM).unwrap();
    assert_eq!(hanging.linear.equilibrium, vec![0.0, 0.0]);
    assert_eq!(
        hanging.stability().unwrap().verdict(),
        Verdict::MarginallyStable
    );
}

/// The quarter car, empty and loaded by a payload P on the body (a constant disturbance
/// force), and held at ride height z_s = 0 by the actuator (a trim input). By hand, with
/// zr = 0: the tyre carries everything, z_u = −((m_s+m_u)g + P)/k_t, and the suspension the
/// body, z_s = z_u − (m_s g + P)/k_s. Held at z_s = 0, z_u is the same (the actuator acts
/// between body and wheel) and the body's equation k_s(z_s − z_u) + m_s g + P = f gives the
/// trim force f = −k_s z_u + m_s g + P.
#[test]
fn an_empty_and_a_loaded_quarter_car_give_one_model_each() {
    let spec = QUARTER_CAR.to_string()
        + r#"
[[disturbances]]
name = "payload"
[[actuators]]
force = "payload"
along = "z_s"
[[operating_points]]
name = "empty"
[[operating_points]]
name = "loaded"
inputs = { payload = -1500.0 }
[[operating_points]]
name = "levelled"
inputs = { payload = -1500.0 }
fixed = { z_s = 0.0 }
trim = ["f"]
"#;
    let d = try_derive_text(&spec).unwrap_or_else(|e| panic!("{e}"));
    let p = |n: &str| parameter(&d, n);
    let (m_s, m_u, k_s, k_t, g) = (p("m_s"), p("m_u"), p("k_s"), p("k_t"), p("g"));
    let names: Vec<&str> = d.operating_points.iter().map(|o| o.name()).collect();
    assert_eq!(names, ["empty", "loaded", "levelled"]);
    for (point, load) in [(0, 0.0), (1, 1500.0)] {
        let q = &d.operating_points[point].linear.equilibrium;
        let z_u = -((m_s + m_u) * g + load) / k_t;
        assert_close(q[1], z_u, "z_u");
        assert_close(q[0], z_u - (m_s * g + load) / k_s, "z_s");
    }
    let levelled = &d.operating_points[2].linear;
    let z_u = -((m_s + m_u) * g + 1500.0) / k_t;
    assert_eq!(levelled.equilibrium[0], 0.0);
    assert_close(levelled.equilibrium[1], z_u, "levelled z_u");
    assert_close(
        levelled.point.controls[0],
        -k_s * z_u + m_s * g + 1500.0,
        "trim f",
    );
    assert_eq!(levelled.point.trimmed, ["f"]);
    assert_eq!(levelled.point.disturbances[1], -1500.0);
    // A linear model: the same matrices at every point.
    assert_eq!(
        d.operating_points[0].state_space.a,
        d.operating_points[1].state_space.a
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// From any start that converges, the point found balances the equations of motion (their
    /// residuals evaluated independently of the solver, through the unexpanded equations) and
    /// is one of the four equilibria θᵢ = ±π/2 (mod 2π).
    #[test]
    fn every_equilibrium_found_from_a_random_guess_balances_the_statics(
        th1 in -3.0f64..3.0,
        th2 in -3.0f64..3.0,
    ) {
        let spec = with_points(
            DOUBLE_PENDULUM_FROM_HORIZONTAL,
            &format!("[operating_point]\nguess = {{ th1 = {th1:?}, th2 = {th2:?} }}\n"),
        );
        let Ok(d) = try_derive_text(&spec) else { return Ok(()) };
        let q = &d.linear.equilibrium;
        for e in &d.equations.equations {
            let r = d.model.evaluate(&e.residual(), &|a| match (d.model.coordinate_index(a), a.order) {
                (Some(i), 0) => q[i],
                _ => 0.0,
            });
            // The solver stops at |r| ≤ 1e-9·(1 + |r(start)|), and |r(start)| is at most the
            // largest torque, (m₁+m₂)·g·L₁ + m₂·g·L₂ = 31.4 N·m.
            prop_assert!(r.abs() <= 1e-9 * 32.4, "r = {r} at {q:?}");
        }
        // That residual moves an angle by at most |r|/k_min, k_min = m₂·g·L₂ = 7.36 N·m: 4.4e-9.
        for angle in q {
            let folded = (angle - FRAC_PI_2).rem_euclid(PI);
            prop_assert!(folded.min(PI - folded) <= 1e-8, "{angle}");
        }
    }
}

/// `derive` reports every point: the JSON's `operating_points` array (by name, with the
/// equilibrium, the inputs, the stability and the matrices), the text's list with the verdict.
/// A spec without the sections has no `operating_points` key, but its `stability`.
#[test]
fn derive_reports_every_operating_point_and_its_stability() {
    let spec = with_points(
        DOUBLE_PENDULUM_FROM_HORIZONTAL,
        r#"
[[operating_points]]
name = "hanging"
guess = { th1 = -1.0, th2 = -1.0 }
[[operating_points]]
name = "upright"
guess = { th1 = 1.0, th2 = 1.0 }
"#,
    );
    let d = try_derive_text(&spec).unwrap();
    let doc = ridegen::export::derivation_json(&d);
    let points = doc["operating_points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    assert_eq!(points[1]["name"], "upright");
    assert_eq!(points[1]["stability"]["verdict"], "unstable");
    assert_eq!(points[0]["stability"]["verdict"], "asymptotically stable");
    assert!(
        !points[1]["stability"]["unstable"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    let th1 = points[1]["equilibrium"]["th1"].as_f64().unwrap();
    assert_close(th1, FRAC_PI_2, "upright th1");
    assert_eq!(points[1]["A"].as_array().unwrap().len(), 4);
    // The top level is the first point's.
    assert_eq!(doc["A"], points[0]["A"]);
    assert_eq!(doc["stability"], points[0]["stability"]);
    let text = ridegen::audit::derivation_text(&d);
    assert!(text.contains("Operating points (the matrices below are about `hanging`"));
    assert!(text.contains("  `upright`\n    th1 = 1.5708 rad"), "{text}");
    assert!(
        text.contains("    stability: unstable: 2 eigenvalues with a positive real part"),
        "{text}"
    );

    let plain = try_derive_text(QUARTER_CAR).unwrap();
    let doc = ridegen::export::derivation_json(&plain);
    assert!(doc.get("operating_points").is_none());
    assert_eq!(doc["stability"]["verdict"], "asymptotically stable");
}

/// The double pendulum hanging and upright, with `extra` after the points.
fn hanging_and_upright(extra: &str) -> String {
    with_points(
        DOUBLE_PENDULUM_FROM_HORIZONTAL,
        &format!(
            r#"
[[operating_points]]
name = "hanging"
guess = {{ th1 = -1.2, th2 = -1.9 }}
[[operating_points]]
name = "upright"
guess = {{ th1 = 1.3, th2 = 1.8 }}
{extra}"#
        ),
    )
}

/// Checks that `d`'s downstream model (linear, state space, symbolic, stability) is that of
/// point `index`, and differs from the other's (the two have different A).
fn assert_selected(d: &Derivation, index: usize) {
    let point = &d.operating_points[index];
    assert_eq!(d.selected, index);
    assert_eq!(d.selected_point().name(), point.name());
    assert_eq!(d.linear.point, point.linear.point);
    assert_eq!(d.state_space.a, point.state_space.a);
    assert_eq!(
        d.symbolic.evaluate(&d.model).unwrap().a,
        point.state_space.a
    );
    assert_ne!(d.state_space.a, d.operating_points[1 - index].state_space.a);
    assert_eq!(d.stability(), point.stability.as_ref());
}

#[test]
fn the_synthesis_section_chooses_the_operating_point_used_downstream() {
    let first = try_derive_text(&hanging_and_upright("")).unwrap_or_else(|e| panic!("{e}"));
    assert_selected(&first, 0);
    let chosen = try_derive_text(&hanging_and_upright(
        "[synthesis]\noperating_point = \"upright\"\n",
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_selected(&chosen, 1);
    assert_eq!(chosen.stability().unwrap().verdict(), Verdict::Unstable);
    check_double_pendulum_at(&chosen, chosen.selected, 1.0);
    // Every point is still linearized, in spec order.
    let names: Vec<&str> = chosen.operating_points.iter().map(|p| p.name()).collect();
    assert_eq!(names, ["hanging", "upright"]);
}

#[test]
fn a_command_line_choice_overrides_the_spec_and_an_unknown_one_lists_the_names() {
    let text = hanging_and_upright("[synthesis]\noperating_point = \"upright\"\n");
    let spec = ridegen::spec::from_str(std::path::Path::new("test.toml"), &text).unwrap();
    let d = Derivation::at_operating_point(&spec, Some("hanging")).unwrap();
    assert_selected(&d, 0);
    let err = Derivation::at_operating_point(&spec, Some("uprite")).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("`uprite` (--operating-point) is not an operating point of the spec")
            && message.contains("expected one of: hanging, upright"),
        "{message}"
    );
    // At the first operating point, where the names are declared.
    assert_eq!(
        err.location().map(|l| (l.line, l.column)),
        Some((line_of(&text, "name = \"hanging\""), 8)),
        "{err}"
    );
    // A spec without operating points has one, `default`.
    let plain = ridegen::spec::from_str(std::path::Path::new("q.toml"), QUARTER_CAR).unwrap();
    assert_eq!(
        Derivation::at_operating_point(&plain, Some("default"))
            .unwrap()
            .selected,
        0
    );
    let err = Derivation::at_operating_point(&plain, Some("loaded")).unwrap_err();
    assert!(
        err.to_string().contains("expected one of: default"),
        "{err}"
    );
}

#[test]
fn an_unknown_operating_point_in_the_synthesis_section_is_a_located_error() {
    let text = hanging_and_upright("[synthesis]\noperating_point = \"uprigth\"\n");
    let err = ridegen::spec::from_str(std::path::Path::new("test.toml"), &text).unwrap_err();
    let message = err.to_string();
    let line = line_of(&text, "operating_point = \"uprigth\"");
    assert!(
        message.contains(&format!("test.toml:{line}:20:"))
            && message.contains(
                "`uprigth` in `operating_point` of [synthesis] is not an operating point; \
                 expected one of: hanging, upright (did you mean `upright`?)"
            ),
        "{message}"
    );
}
