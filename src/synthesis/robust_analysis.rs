//! The robust design of `[synthesis.robust]` across its parameter box, in time: what `build`
//! puts in its metrics table.
//!
//! At every vertex of the design (each corner of the box, re-derived, times each fault mode)
//! the model is simulated on the spec's scenario twice — passive, and in closed loop with the
//! exported robust controller ([`super::robust_controller`]) — and every metric of the spec's
//! `[[metrics]]` is computed for both. The table then shows, per metric, the **worst** robust
//! value over the vertices, the vertex where it occurs, and the passive car's value at that
//! same vertex (the fair comparison: a loaded car moves differently whatever the controller).
//!
//! A failed actuator at effectiveness e delivers e times its command: its column of B (and of
//! the outputs' control feedthrough) is scaled by e, as in the design. The metrics of a
//! control (`peak_control`) are of the command the controller sends, which is what the
//! design's effort rows weigh.

use super::robust::{RobustError, RobustResult, corners, derive_with_parameters};
use crate::control::Controller;
use crate::control::robust::fault_modes;
use crate::mechanics::Derivation;
use crate::sim::metrics::{self, LoopMetrics};
use crate::sim::{Integrator, ScenarioSettings};
use crate::spec::Spec;

/// The model at one vertex of the robust design.
#[derive(Debug, Clone)]
pub struct VertexModel {
    /// The vertex's name, as the design names it.
    pub name: String,
    /// The model there: re-derived at the corner, with the failed actuators' columns scaled.
    pub derivation: Derivation,
}

/// Every vertex of `nominal`'s `[synthesis.robust]` (corners in the design's order, each with
/// its fault modes), named as in `result` (the design of the same spec).
pub fn vertex_models(
    spec: &Spec,
    nominal: &Derivation,
    result: &RobustResult,
) -> Result<Vec<VertexModel>, RobustError> {
    let robust = nominal
        .synthesis
        .robust
        .as_ref()
        .ok_or(RobustError::NotDeclared)?;
    let controls = &nominal.state_space.control_names;
    let faults = robust.faults.as_ref();
    let may_fail: Vec<usize> = faults.map_or_else(Vec::new, |f| {
        f.may_fail
            .iter()
            .filter_map(|n| controls.iter().position(|c| c == n))
            .collect()
    });
    let modes = fault_modes(&may_fail, faults.map_or(0, |f| f.at_once));
    let effectiveness = faults.map_or(0.0, |f| f.effectiveness);
    let mut models = Vec::new();
    let mut names = result.vertices.iter().map(|v| v.name.clone());
    for values in corners(&robust.parameters) {
        let corner = if values.is_empty() {
            nominal.clone()
        } else {
            derive_with_parameters(spec, nominal, &values).map_err(|source| RobustError::Model {
                at: values
                    .iter()
                    .map(|(n, v)| format!("{n} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                source,
            })?
        };
        for mode in &modes {
            let mut derivation = corner.clone();
            let ss = &mut derivation.state_space;
            for &a in mode {
                ss.b.column_mut(a).scale_mut(effectiveness);
                ss.performance.d_u.column_mut(a).scale_mut(effectiveness);
                ss.measured.d_u.column_mut(a).scale_mut(effectiveness);
            }
            let name = names.next().ok_or_else(|| RobustError::Setting {
                setting: crate::spec::synthesis::Setting::Robust,
                message: "the design has fewer vertices than the box and its fault modes; \
                          expected the design of this spec"
                    .into(),
            })?;
            models.push(VertexModel { name, derivation });
        }
    }
    Ok(models)
}

/// One metric's worst case over the vertices.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WorstCase {
    /// The metric's label (a row of `[[metrics]]`).
    pub metric: String,
    /// Its unit.
    pub unit: String,
    /// The largest value of the robust closed loop over the vertices.
    pub robust: f64,
    /// The vertex where it occurs (the first such one).
    pub vertex: String,
    /// The passive car's value at that vertex.
    pub passive: f64,
}

/// The robust closed loop's metrics at every vertex, worst per metric (module docs); the
/// loops' metrics per vertex (passive, robust) are returned too.
pub fn worst_case_metrics(
    vertices: &[VertexModel],
    controller: &Controller,
    settings: &ScenarioSettings,
) -> Result<(Vec<WorstCase>, Vec<(String, Vec<LoopMetrics>)>), RobustError> {
    let mut per_vertex = Vec::with_capacity(vertices.len());
    for v in vertices {
        let loops = [("robust state feedback".to_string(), controller.clone())];
        let simulation = crate::sim::run_with(&v.derivation, settings, &loops, Integrator::Linear)?;
        per_vertex.push((
            v.name.clone(),
            metrics::evaluate(&v.derivation, &simulation)?,
        ));
    }
    let mut worst: Vec<WorstCase> = Vec::new();
    for (name, loops) in &per_vertex {
        // `run_with` puts the passive loop first, then the one controller.
        let (Some(passive), Some(robust)) = (loops.first(), loops.get(1)) else {
            continue;
        };
        for (i, (p, r)) in passive.metrics.iter().zip(&robust.metrics).enumerate() {
            match worst.get_mut(i) {
                Some(w) if r.value > w.robust => {
                    w.robust = r.value;
                    w.vertex = name.clone();
                    w.passive = p.value;
                }
                Some(_) => {}
                None => worst.push(WorstCase {
                    metric: r.metric.clone(),
                    unit: r.unit.clone(),
                    robust: r.value,
                    vertex: name.clone(),
                    passive: p.value,
                }),
            }
        }
    }
    Ok((worst, per_vertex))
}
