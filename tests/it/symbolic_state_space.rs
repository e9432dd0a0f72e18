//! The symbolic state space (`SymbolicStateSpace`, what codegen prints) against the numeric
//! one the library derives: on random cars and chains of the synthesis corpus (outputs with
//! accelerations, feedthrough, tyre damping on or off), the symbolic form evaluated at
//! perturbed parameter values equals the state space the library derives from the spec
//! rewritten with those values. So the symbolic entries are functions of the parameters alone
//! (no default value folded in) and the numeric model is their evaluation. And the one
//! decision about the road rates: structural in the symbolic form, the evaluation dropping
//! the ḋ columns only where they vanish at the parameters evaluated at.

use crate::support::corpus::cars::{Car, random_car};
use crate::support::corpus::chain::random_chain;
use crate::support::corpus::spec::Rng;
use crate::support::derive_text;
use nalgebra::DMatrix;
use ridegen::mechanics::{Derivation, NumericStateSpace};
use std::collections::HashMap;

/// The spec with every parameter `name = { value = v, … }` scaled by a random factor in
/// [0.5, 2] (zeros stay zero), and the new values by name.
fn perturbed(text: &str, r: &mut Rng) -> (String, HashMap<String, f64>) {
    let mut values = HashMap::new();
    let mut out = String::new();
    for line in text.lines() {
        let rewritten = line.split_once(" = { value = ").and_then(|(name, rest)| {
            let end = rest.find([',', ' ', '}'])?;
            let value: f64 = rest[..end].parse().ok()?;
            let scaled = value * 2f64.powf(r.uniform(-1.0, 1.0));
            values.insert(name.to_string(), scaled);
            Some(format!("{name} = {{ value = {scaled:e}{}", &rest[end..]))
        });
        out.push_str(rewritten.as_deref().unwrap_or(line));
        out.push('\n');
    }
    (out, values)
}

/// `|a − e| ≤ 1e-12 · max(‖a‖∞, ‖e‖∞)` entrywise: the two sides evaluate the same
/// expressions with the same values, so only the rounding of the order of operations may
/// differ (none is expected; the margin keeps the test independent of that).
fn assert_close(actual: &DMatrix<f64>, expected: &DMatrix<f64>, what: &str) {
    assert_eq!(actual.shape(), expected.shape(), "{what}: shape");
    let scale = actual.amax().max(expected.amax()).max(f64::MIN_POSITIVE);
    for (a, e) in actual.iter().zip(expected.iter()) {
        assert!(
            (a - e).abs() <= 1e-12 * scale,
            "{what}: {a} != {e}\nevaluated {actual}derived {expected}"
        );
    }
}

fn assert_same_state_space(
    evaluated: &NumericStateSpace,
    derived: &NumericStateSpace,
    label: &str,
) {
    assert_eq!(
        evaluated.includes_rates, derived.includes_rates,
        "{label}: rates"
    );
    assert_eq!(
        evaluated.disturbance_names, derived.disturbance_names,
        "{label}"
    );
    assert_close(&evaluated.a, &derived.a, &format!("{label}: A"));
    assert_close(&evaluated.b, &derived.b, &format!("{label}: B"));
    assert_close(&evaluated.e, &derived.e, &format!("{label}: E"));
    for (what, x, y) in [
        ("z", &evaluated.performance, &derived.performance),
        ("y", &evaluated.measured, &derived.measured),
    ] {
        assert_eq!(x.names, y.names, "{label}: {what} names");
        assert_close(&x.c, &y.c, &format!("{label}: C_{what}"));
        assert_close(&x.d_u, &y.d_u, &format!("{label}: D_{what}u"));
        assert_close(&x.d_w, &y.d_w, &format!("{label}: D_{what}w"));
    }
}

/// Evaluates `d`'s symbolic state space with the parameters by name from `values`.
fn evaluate(d: &Derivation, values: &HashMap<String, f64>) -> NumericStateSpace {
    let by_symbol: HashMap<_, f64> = d
        .model
        .parameters
        .iter()
        .map(|p| (p.symbol, values.get(&p.name).copied().unwrap_or(p.value)))
        .collect();
    d.symbolic
        .evaluate_with(&d.model, &|s| by_symbol[&s])
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_symbolic_state_space_evaluated_at_other_parameters_is_the_derived_one() {
    let mut cases = Vec::new();
    for seed in 0..12 {
        let mut r = Rng::new(0x5ca1_ab1e, seed);
        let car = [Car::Quarter, Car::Half, Car::Full][seed as usize % 3];
        cases.push((
            format!("car {car:?} (seed {seed})"),
            random_car(car, seed % 2 == 0, &mut r).text(),
        ));
        let n = 2 + r.int(0, 6);
        cases.push((
            format!("chain {n} (seed {seed})"),
            random_chain(n, &mut r).text(),
        ));
    }
    let mut r = Rng::new(0x0dd_ba11, 1);
    for (label, text) in cases {
        let d = derive_text(&text);
        // At the defaults the evaluation is the library's state space, bit for bit.
        let at_defaults = d.symbolic.evaluate(&d.model).unwrap();
        assert_eq!(at_defaults.a, d.state_space.a, "{label}");
        assert_eq!(at_defaults.performance.d_w, d.state_space.performance.d_w);
        let (changed, values) = perturbed(&text, &mut r);
        assert!(!values.is_empty(), "{label}: no parameter rewritten");
        let evaluated = evaluate(&d, &values);
        assert_ne!(
            evaluated.a, d.state_space.a,
            "{label}: the values did not change A"
        );
        assert_same_state_space(&evaluated, &derive_text(&changed).state_space, &label);
    }
}

#[test]
fn the_road_rates_are_decided_once_structurally_and_dropped_where_they_vanish() {
    let text = std::fs::read_to_string("specs/full_car_8dof_seat.toml").unwrap();
    let d = derive_text(&text);
    // c_t = 0 by default: its ḋ columns are in the symbolic w (generated code can set c_t),
    // not in the library's, where they are zero.
    assert!(d.symbolic.rates_in_w);
    assert_eq!(d.symbolic.nw(), 2 * d.model.disturbances.len());
    assert!(!d.state_space.includes_rates);
    assert_eq!(d.state_space.e.ncols(), d.model.disturbances.len());
    // With tyre damping the same symbolic form gives the rate columns, as deriving the spec
    // with c_t = 150 does.
    let damped = text.replace("c_t    = { value = 0,", "c_t    = { value = 150,");
    assert_ne!(damped, text);
    let values = HashMap::from([("c_t".to_string(), 150.0)]);
    let evaluated = evaluate(&d, &values);
    assert!(evaluated.includes_rates);
    assert_ne!(evaluated.e.columns(4, 4).amax(), 0.0);
    assert_same_state_space(&evaluated, &derive_text(&damped).state_space, "c_t = 150");
}
