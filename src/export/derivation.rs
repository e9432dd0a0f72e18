//! The derivation's document: `derive --json` and `build`'s `model.json` (layout in the
//! README, "JSON export"): names, parameters, definitions, the equilibrium and stability, the
//! operating points, the numeric and symbolic matrices and the equations. Symbolic entries are
//! strings in the spec's expression language.

use super::rows;
use crate::audit::render::{Names, equation, first_order_matrices, second_order_matrices};
use crate::expr::{Latex, Text};
use crate::mechanics::{Derivation, LinearizedPoint, Stability};
use serde_json::{Map, Value, json};

/// The JSON document of a derivation.
pub fn derivation_json(d: &Derivation) -> Value {
    let m = &d.model;
    let names = Names::of(d);
    let s = &d.state_space;
    let mut doc = Map::new();
    doc.insert("model".into(), json!(m.name));
    doc.insert("description".into(), json!(m.description));
    doc.insert("coordinates".into(), json!(names.coordinates));
    doc.insert("controls".into(), json!(names.controls));
    doc.insert("disturbances".into(), json!(s.disturbance_names));
    doc.insert(
        "disturbance_displacements".into(),
        json!(names.disturbances),
    );
    doc.insert("state".into(), json!(s.state_names));
    let parameters: Map<String, Value> = m
        .parameters
        .iter()
        .map(|p| (p.name.clone(), json!(p.value)))
        .collect();
    doc.insert("parameters".into(), Value::Object(parameters));
    let units: Map<String, Value> = m
        .parameters
        .iter()
        .map(|p| (p.name.clone(), json!(p.unit)))
        .collect();
    doc.insert("parameter_units".into(), Value::Object(units));
    // The spec's definitions (z1 … z9 of the paper), in spec order, as written in the
    // engine's syntax, and in the coordinates and parameters alone, so that a script can
    // evaluate the equations without reading the TOML.
    let definitions: Map<String, Value> = m
        .definitions
        .iter()
        .map(|&symbol| {
            let body = m.table.definition_value(crate::expr::Atom::of(symbol));
            let expanded = m.table.expand_definitions(&body);
            (
                m.table.name(symbol).to_string(),
                json!({ "expr": m.text(&body), "expanded": m.text(&expanded) }),
            )
        })
        .collect();
    doc.insert("definitions".into(), Value::Object(definitions));
    let equilibrium: Map<String, Value> = m
        .coordinates
        .iter()
        .zip(&d.linear.equilibrium)
        .map(|(c, v)| (c.name.clone(), json!(v)))
        .collect();
    doc.insert("equilibrium".into(), Value::Object(equilibrium));
    doc.insert("stability".into(), stability_json(d.stability()));
    if d.declares_operating_points {
        doc.insert(
            "selected_operating_point".into(),
            json!(d.selected_point().name()),
        );
        let points: Vec<Value> = d
            .operating_points
            .iter()
            .map(|p| operating_point_json(d, &names, p))
            .collect();
        doc.insert("operating_points".into(), Value::Array(points));
    }
    for (name, _, numeric, _) in second_order_matrices(&d.linear, &names) {
        doc.insert(name.into(), rows(numeric));
    }
    let mut symbolic = Map::new();
    for (name, sym, _, _) in second_order_matrices(&d.linear, &names) {
        let text: Vec<Vec<String>> = sym
            .iter()
            .map(|row| row.iter().map(|e| m.text(e)).collect())
            .collect();
        symbolic.insert(name.into(), json!(text));
    }
    doc.insert("symbolic".into(), Value::Object(symbolic));
    for (name, matrix, _, _) in first_order_matrices(&d.state_space) {
        doc.insert(name.into(), rows(matrix));
    }
    doc.insert("performance_outputs".into(), json!(s.performance.names));
    doc.insert("measured_outputs".into(), json!(s.measured.names));
    let equations: Vec<Value> = (0..names.coordinates.len())
        .map(|i| {
            let e = &d.equations.equations[i];
            json!({
                "coordinate": names.coordinates[i],
                "text": equation(d, i, &Text),
                "latex": equation(d, i, &Latex),
                "lhs": m.text(&e.lhs),
                "rhs": m.text(&e.rhs),
            })
        })
        .collect();
    doc.insert("equations".into(), Value::Array(equations));
    Value::Object(doc)
}

/// `{"verdict", "eigenvalues": [[re, im], …], "unstable": [[re, im], …]}`, or null.
fn stability_json(stability: Option<&Stability>) -> Value {
    let Some(s) = stability else {
        return Value::Null;
    };
    let pairs = |values: &[nalgebra::Complex<f64>]| -> Value {
        values.iter().map(|l| json!([l.re, l.im])).collect()
    };
    json!({
        "verdict": s.verdict().as_str(),
        "eigenvalues": pairs(&s.eigenvalues),
        "unstable": pairs(&s.unstable()),
    })
}

/// One entry of `operating_points`: where (coordinates, inputs, trim), the stability and the
/// numeric matrices of its linear model (keys as at the top level).
fn operating_point_json(d: &Derivation, names: &Names, point: &LinearizedPoint) -> Value {
    let m = &d.model;
    let p = &point.linear.point;
    let by_name = |list: &[crate::mechanics::model::VariableInfo], values: &[f64]| -> Value {
        Value::Object(
            list.iter()
                .zip(values)
                .map(|(v, x)| (v.name.clone(), json!(x)))
                .collect(),
        )
    };
    let mut doc = Map::new();
    doc.insert("name".into(), json!(p.name));
    doc.insert(
        "equilibrium".into(),
        by_name(&m.coordinates, &p.coordinates),
    );
    doc.insert("controls".into(), by_name(&m.controls, &p.controls));
    doc.insert(
        "disturbances".into(),
        by_name(&m.disturbances, &p.disturbances),
    );
    doc.insert("trim".into(), json!(p.trimmed));
    doc.insert("stability".into(), stability_json(point.stability.as_ref()));
    doc.insert("w".into(), json!(point.state_space.disturbance_names));
    for (name, _, numeric, _) in second_order_matrices(&point.linear, names) {
        doc.insert(name.into(), rows(numeric));
    }
    for (name, matrix, _, _) in first_order_matrices(&point.state_space) {
        doc.insert(name.into(), rows(matrix));
    }
    Value::Object(doc)
}
