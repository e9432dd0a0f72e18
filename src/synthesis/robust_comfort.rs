//! The ride-comfort promise of a robust design, per vertex: what a passenger feels with the
//! robust controller, against the passive car, at every corner of the box and in every fault
//! mode.
//!
//! The comfort outputs are the performance outputs of `wk` (reported) and of
//! `comfort_reduction` (promised) in `[synthesis.robust]`. At every vertex (the model
//! re-derived at the corner, a failed actuator's columns of B and of the outputs' control
//! feedthrough scaled by its effectiveness: [`super::robust_analysis::vertex_models`]) the
//! passive car and the **exported** controller ([`super::robust_controller`], the one
//! `generate` writes, whose W_k filters see the nominal model's rows) are simulated by the
//! simulator ([`crate::sim::run`], exact discretization) on the bump of `[simulation]`, and on
//! its ISO 8608 road when that is the spec's scenario. Each output's signal
//! z = C_z x + D_zu u + D_zd w is passed through the ISO 2631-1 W_k weighting
//! ([`crate::sim::iso2631`]) and its RMS taken over the simulated time. A promised reduction
//! r holds at a vertex when robust ≤ (1 − r) · passive there; one vertex below it on one
//! scenario is a broken promise ([`RobustError::Promise`], located at the output's entry of
//! `comfort_reduction`).
//!
//! What is promised is for these scenarios only: the bump's (or the road's) one input, not
//! every input of bounded energy as the limits are. The robust design's LMIs do not see the
//! reduction; it is checked after the design, like the peaks on the bump.

use super::robust::{RobustError, RobustSynthesis};
use super::robust_analysis::vertex_models;
use crate::control::Controller;
use crate::mechanics::Derivation;
use crate::sim::iso2631::{Weighting, rms};
use crate::sim::{LoopRun, ScenarioKind, ScenarioSettings, SimError};
use crate::spec::Spec;
use crate::spec::synthesis::Setting;

/// One comfort output on one scenario, at every vertex.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ComfortCheck {
    /// The performance output.
    pub output: String,
    /// Its unit, as the spec writes it.
    pub unit: String,
    /// The promised least reduction (`None`: reported, not promised).
    pub required: Option<f64>,
    /// The scenario: `bump`, or the ISO 8608 road's label (`iso8608:C`).
    pub scenario: String,
    /// Every vertex, in the design's order.
    pub vertices: Vec<VertexComfort>,
}

/// The W_k-weighted RMS of one output at one vertex, passive and with the robust controller.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VertexComfort {
    /// The vertex's name, as the design names it.
    pub vertex: String,
    /// The passive car's W_k-weighted RMS there.
    pub passive: f64,
    /// The robust closed loop's.
    pub robust: f64,
}

impl VertexComfort {
    /// 1 − robust/passive: the share by which the controller lowers the weighted RMS.
    pub fn reduction(&self) -> f64 {
        1.0 - self.robust / self.passive
    }
}

impl ComfortCheck {
    /// Whether the promise (if any) holds at the vertex.
    pub fn passes(&self, v: &VertexComfort) -> bool {
        self.required.is_none_or(|r| v.reduction() >= r)
    }

    /// The vertex with the least reduction (the first such one).
    pub fn worst(&self) -> Option<&VertexComfort> {
        self.vertices
            .iter()
            .reduce(|w, v| if v.reduction() < w.reduction() { v } else { w })
    }
}

/// The comfort of the robust design `result` of `nominal`'s `[synthesis.robust]`, its
/// exported controller `controller` simulated at every vertex (module docs), each promise
/// checked. Empty when the design has no comfort output.
pub(crate) fn comfort_checks(
    spec: &Spec,
    nominal: &Derivation,
    result: &RobustSynthesis,
    controller: &Controller,
) -> Result<Vec<ComfortCheck>, RobustError> {
    let Some(robust) = nominal.synthesis.robust.as_ref() else {
        return Err(RobustError::NotDeclared);
    };
    let outputs = robust.comfort_outputs();
    if outputs.is_empty() {
        return Ok(Vec::new());
    }
    let settings = ScenarioSettings::from_spec(spec, &nominal.model)
        .map_err(crate::mechanics::ModelError::from)
        .map_err(|source| RobustError::Model {
            at: "the scenario of [simulation]".into(),
            source,
        })?;
    let mut bump = settings.clone();
    bump.kind = ScenarioKind::Bump;
    let mut scenarios = vec![bump];
    if matches!(settings.kind, ScenarioKind::Iso8608(_)) {
        scenarios.push(settings);
    }
    let performance = &nominal.state_space.performance.names;
    let rows: Vec<usize> = outputs
        .iter()
        .map(|(name, _)| {
            performance
                .iter()
                .position(|p| p == name)
                .expect("validated: a performance output")
        })
        .collect();
    let mut checks: Vec<ComfortCheck> = Vec::new();
    for scenario in &scenarios {
        for (name, required) in &outputs {
            checks.push(ComfortCheck {
                output: name.clone(),
                unit: unit_of(nominal, name),
                required: *required,
                scenario: scenario.kind.label(),
                vertices: Vec::new(),
            });
        }
    }
    let wk = Weighting::wk();
    for vertex in vertex_models(spec, nominal, result)? {
        for (s, scenario) in scenarios.iter().enumerate() {
            let loops = [("robust state feedback".to_string(), controller.clone())];
            let simulation = crate::sim::run(&vertex.derivation, scenario, &loops)?;
            let h = simulation.grid.step;
            // `run` puts the passive loop first, then the one controller.
            let [passive, robust_loop] = &simulation.loops[..] else {
                unreachable!("one controller was simulated")
            };
            for (o, &row) in rows.iter().enumerate() {
                let weighted_rms = |run: &LoopRun| -> Result<f64, RobustError> {
                    Ok(rms(
                        &wk.apply(&output_signal(&vertex.derivation, run, row)?, h)?
                    ))
                };
                checks[s * outputs.len() + o].vertices.push(VertexComfort {
                    vertex: vertex.name.clone(),
                    passive: weighted_rms(passive)?,
                    robust: weighted_rms(robust_loop)?,
                });
            }
        }
    }
    for check in &checks {
        for v in &check.vertices {
            let blame = Setting::RobustComfort(check.output.clone());
            if !(v.passive > 0.0) {
                return Err(RobustError::Setting {
                    setting: blame,
                    message: format!(
                        "the passive car's W_k-weighted RMS of `{}` {} at vertex `{}` is {:e}, \
                         so no reduction of it is defined; expected an output the scenario moves",
                        check.output,
                        scenario_words(&check.scenario),
                        v.vertex,
                        v.passive
                    ),
                });
            }
        }
        if let (Some(required), Some(worst)) = (check.required, check.worst())
            && !check.passes(worst)
        {
            return Err(RobustError::Promise {
                setting: Setting::RobustComfort(check.output.clone()),
                message: format!(
                    "at vertex `{}` {}, the W_k-weighted RMS of `{}` is {:.4e} {}, {} the \
                     passive car's {:.4e} there; expected at least {:.1} % below it \
                     (`comfort_reduction`), i.e. at most {:.4e}",
                    worst.vertex,
                    scenario_words(&check.scenario),
                    check.output,
                    worst.robust,
                    check.unit,
                    change_words(worst.reduction()),
                    worst.passive,
                    100.0 * required,
                    (1.0 - required) * worst.passive,
                ),
            });
        }
    }
    Ok(checks)
}

/// "on the bump", "on the road iso8608:C": a scenario's label in a sentence.
fn scenario_words(label: &str) -> String {
    match label {
        "bump" => "on the bump".to_string(),
        road => format!("on the road {road}"),
    }
}

/// "12.3 % below" or "4.5 % above", for a reduction.
fn change_words(reduction: f64) -> String {
    if reduction >= 0.0 {
        format!("{:.1} % below", 100.0 * reduction)
    } else {
        format!("{:.1} % above", -100.0 * reduction)
    }
}

/// The unit the spec writes for performance output `name`.
fn unit_of(d: &Derivation, name: &str) -> String {
    d.model
        .performance_outputs
        .iter()
        .find(|o| o.name == name)
        .map_or_else(String::new, |o| o.unit.clone())
}

/// Performance output `row`, z = C_z x + D_zu u + D_zd w, at every sample of a loop's
/// response on the model `d` (whose D_zu columns carry the vertex's faults).
fn output_signal(d: &Derivation, run: &LoopRun, row: usize) -> Result<Vec<f64>, RobustError> {
    let p = &d.state_space.performance;
    let r = &run.response;
    if p.d_w.ncols() != r.w.ncols() || p.d_u.ncols() != r.u.ncols() {
        return Err(SimError::Model(format!(
            "performance output `{}` has {} disturbance and {} control columns, the simulation \
             {} and {}; expected the same model",
            p.names[row],
            p.d_w.ncols(),
            p.d_u.ncols(),
            r.w.ncols(),
            r.u.ncols()
        ))
        .into());
    }
    let z = &r.x * p.c.row(row).transpose()
        + &r.u * p.d_u.row(row).transpose()
        + &r.w * p.d_w.row(row).transpose();
    Ok(z.iter().copied().collect())
}
