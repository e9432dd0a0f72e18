//! The synthesis documents: `synth --json` and `build`'s `synth_paper.json`,
//! `synth_realizable.json` and `synth_robust.json`; `synth --sweep --json` ([`sweep_json`]);
//! `synth --sweep-limit --json` ([`limit_sweep_json`]).
//!
//! Layout (all matrices row-major, an array of rows; numbers that are not finite are
//! `null`):
//!
//! ```text
//! { "model", "formulation",
//!   "names": { "states", "disturbances", "controls", "performance", "measured" },
//!   "performance_weights",
//!   "plant": { "A", "B1", "B2", "C1", "D11", "D12", "C2", "D21", "D22" },   (unscaled)
//!   "passive_hinf", "physical_outputs", "physical_passive_hinf",
//!   "state_feedback": { "method", "gamma", "gamma_reached", "K", "verified_hinf", "margin", "max_real_eig",
//!                       "max_abs_gain", "gain_norm", "gain_bound", "decay_rate",
//!                       "physical_hinf", "solver": { "status", "iterations" } },
//!   "output_feedback": { "method", "gamma", "gamma_reached", "Ac", "Bc", "Cc", "Dc", "verified_hinf",
//!                        "margin", "max_real_eig", "controller_max_real_eig",
//!                        "coupling_condition", "max_abs_entries": { "Ac", "Bc", "Cc", "Dc" },
//!                        "decay_rate", "physical_hinf", "solver": { … } } | null,
//!   "notes": [ … ] }
//! ```
//!
//! A design that failed is `{ "error": "why" }` in place of its object (each design succeeds or
//! fails on its own).
//!
//! With a `[synthesis.robust]` (and the realizable formulation) the document also has
//! `"robust"`, see [`robust_json`]; the nominal output feedback analysed over
//! its box is `"robust_output_feedback"` ([`robust_output_feedback_json`]).
//!
//! `--sweep` writes `{ "model", "formulation", "passive_hinf", "free": {…}, "sweep": [ {
//! "gain_bound", "gamma", "verified_hinf", "gain_norm", "max_abs_gain" } | { "gain_bound",
//! "error" } ] }`.

use super::{number, rows};
use crate::control::LevelPoint;
use crate::synthesis::robust_analysis::OutputFeedbackAnalysis;
use crate::synthesis::{ComfortCheck, GainSweepPoint, RobustError, RobustSynthesis, Synthesis};
use serde_json::{Value, json};

/// The solver's outcome. Its wall-clock time is in the text report only: the JSON documents
/// are a deterministic function of the spec (two builds give the same bytes).
fn solver(status: impl std::fmt::Debug, iterations: u32) -> Value {
    json!({
        "status": format!("{status:?}"),
        "iterations": iterations,
    })
}

/// `synth --json`: the document of a synthesis ([`synthesis_json`]) with, for a robust
/// design, its `"robust"` ([`robust_json`]) and the nominal output feedback analysed over its
/// box, `"robust_output_feedback"` ([`robust_output_feedback_json`]).
pub fn synth_document(
    model: &str,
    operating_point: Option<&str>,
    s: &Synthesis,
    robust: Option<&Result<RobustSynthesis, RobustError>>,
    analysis: Option<&Result<OutputFeedbackAnalysis, RobustError>>,
) -> Value {
    let mut document = synthesis_json(model, operating_point, s);
    if let Some(robust) = robust {
        document["robust"] = robust_json(robust);
    }
    if let Some(analysis) = analysis {
        document["robust_output_feedback"] = robust_output_feedback_json(analysis);
    }
    document
}

/// `build`'s `synth_robust.json`: the robust design as [`robust_json`] has it, with the
/// nominal output feedback analysed over its box (if there is one) as
/// `"output_feedback_analysis"`.
pub fn robust_document(
    result: &RobustSynthesis,
    analysis: Option<&Result<OutputFeedbackAnalysis, RobustError>>,
) -> Value {
    let mut document = robust_design_json(result);
    if let Some(analysis) = analysis {
        document["output_feedback_analysis"] = robust_output_feedback_json(analysis);
    }
    document
}

/// The document of a synthesis: the plant and the nominal designs.
/// `operating_point`: the name of the operating point the plant is linearized about, for a
/// spec that declares them.
pub fn synthesis_json(model: &str, operating_point: Option<&str>, s: &Synthesis) -> Value {
    let p = &s.plant.plant;
    let g = p.plant();
    let failed = |e: &crate::synthesis::SynthesisError| json!({ "error": e.to_string() });
    let of = s.output_feedback.as_ref().map(|r| match r {
        Err(e) => failed(e),
        Ok(o) => {
            let od = &o.design;
            json!({
                "method": o.method,
                "gamma": number(od.gamma),
                "gamma_reached": number(od.gamma_reached),
                "Ac": rows(&od.ac),
                "Bc": rows(&od.bc),
                "Cc": rows(&od.cc),
                "Dc": rows(&od.dc),
                "verified_hinf": number(od.closed_loop_norm),
                "margin": number(o.margin()),
                "max_real_eig": number(od.closed_loop_max_real),
                "controller_max_real_eig": number(od.controller_max_real),
                "coupling_condition": number(od.coupling_condition),
                "max_abs_entries": {
                    "Ac": number(o.max_abs_entries[0]),
                    "Bc": number(o.max_abs_entries[1]),
                    "Cc": number(o.max_abs_entries[2]),
                    "Dc": number(o.max_abs_entries[3]),
                },
                "decay_rate": number(o.decay_rate),
                "physical_hinf": number(o.physical_hinf),
                "solver": solver(o.solver.status, o.solver.iterations),
            })
        }
    });
    let sf = match &s.state_feedback {
        Err(e) => failed(e),
        Ok(sf) => {
            let d = &sf.design;
            json!({
                "method": sf.method,
                "gamma": number(d.gamma),
                "gamma_reached": number(d.gamma_reached),
                "K": rows(&d.k),
                "verified_hinf": number(d.closed_loop_norm),
                "margin": number(sf.margin()),
                "max_real_eig": number(d.closed_loop_max_real),
                "max_abs_gain": number(sf.max_abs_gain),
                "gain_norm": number(d.gain_norm),
                "gain_bound": sf.gain_bound.map_or(Value::Null, number),
                "decay_rate": number(sf.decay_rate),
                "physical_hinf": number(sf.physical_hinf),
                "solver": solver(sf.solver.status, sf.solver.iterations),
            })
        }
    };
    let names = &s.plant;
    json!({
        "model": model,
        "operating_point": operating_point,
        "formulation": s.formulation.name(),
        "names": {
            "states": names.states,
            "disturbances": names.disturbances,
            "controls": names.controls,
            "performance": names.performance,
            "measured": names.measured,
        },
        "performance_weights": names.performance_weights.iter().map(|&v| number(v)).collect::<Vec<_>>(),
        "plant": {
            "A": rows(g.a()),
            "B1": rows(g.b1()),
            "B2": rows(g.b2()),
            "C1": rows(g.c1()),
            "D11": rows(g.d11()),
            "D12": rows(g.d12()),
            "C2": rows(p.c2()),
            "D21": rows(p.d21()),
            "D22": rows(p.d22()),
        },
        "passive_hinf": number(s.open_loop_hinf),
        "physical_outputs": s.physical_outputs,
        "physical_passive_hinf": number(s.physical_open_loop_hinf),
        "state_feedback": sf,
        "output_feedback": of.unwrap_or(Value::Null),
        "notes": s.notes,
    })
}

/// The free design (no bound) of a sweep, for its header.
pub struct SweepHeader<'a> {
    /// Model name.
    pub model: &'a str,
    /// The operating point the plant is linearized about, for a spec that declares them.
    pub operating_point: Option<&'a str>,
    /// Formulation name.
    pub formulation: &'a str,
    /// Passive ‖T_zw‖∞.
    pub passive: f64,
    /// γ without a bound.
    pub gamma: f64,
    /// Its verified norm.
    pub verified: f64,
    /// Its ‖K‖₂.
    pub gain_norm: f64,
    /// Its max |K_ij|.
    pub max_abs_gain: f64,
}

/// The JSON document of a sweep.
pub fn sweep_json(h: &SweepHeader<'_>, points: &[GainSweepPoint]) -> Value {
    json!({
        "model": h.model,
        "operating_point": h.operating_point,
        "formulation": h.formulation,
        "passive_hinf": number(h.passive),
        "free": {
            "gamma": number(h.gamma),
            "verified_hinf": number(h.verified),
            "gain_norm": number(h.gain_norm),
            "max_abs_gain": number(h.max_abs_gain),
        },
        "sweep": points.iter().map(|p| match &p.outcome {
            Ok(v) => json!({
                "gain_bound": number(p.bound),
                "gamma": number(v.gamma),
                "verified_hinf": number(v.verified_hinf),
                "gain_norm": number(v.gain_norm),
                "max_abs_gain": number(v.max_abs_gain),
            }),
            Err(e) => json!({ "gain_bound": number(p.bound), "error": e }),
        }).collect::<Vec<_>>(),
    })
}

/// The JSON of a robust design: `{ "gamma", "gamma_reached", "K", "gain_norm", "states",
/// "energy", "energy_source", "bump_energy", "road", "road_filter_pole" (rad/s, or null),
/// "vertices": [ { "name",
/// "verified_hinf", "passive_hinf", "max_real_eig", "limits": [ { "name", "limit",
/// "guaranteed_peak", "bump_peak", "road_peak", "pass" } ] } ], "interior": { "plants",
/// "worst_hinf", "worst_hinf_at", "worst_limit_ratio", "worst_limit_at" }, "limits_proof": {
/// "proved_by" ("common_lyapunov", or "per_vertex" where the LMIs held the limits raised),
/// "least_common_factor" (phase 1's, or null), "raised_by" (or null) } (null without limits),
/// "solver": {
/// "iterations", "point" ("least_effort" or "feasibility", [`LevelPoint`]) }, "comfort": [ { "output", "unit", "scenario", "required_reduction" (or null),
/// "vertices": [ { "name", "passive_wk_rms", "robust_wk_rms", "reduction", "pass" } ] } ] }`,
/// or `{ "error" }`; a broken comfort promise (the design verified, a `comfort_reduction`
/// not reached at some vertex) is `{ "error", "comfort" }`, its `"comfort"` as above (every
/// output and scenario, the failing vertices with `"pass": false`).
pub fn robust_json(result: &Result<RobustSynthesis, RobustError>) -> Value {
    match result {
        Err(e @ RobustError::ComfortPromise { checks }) => json!({
            "error": e.to_string(),
            "comfort": comfort_json(checks),
        }),
        Err(e) => json!({ "error": e.to_string() }),
        Ok(r) => robust_design_json(r),
    }
}

/// The name of the point a robust design's controller is at its level.
fn level_point(point: LevelPoint) -> &'static str {
    match point {
        LevelPoint::LeastEffort => "least_effort",
        LevelPoint::Feasibility => "feasibility",
    }
}

/// A robust design's object of [`robust_json`].
fn robust_design_json(r: &RobustSynthesis) -> Value {
    let d = &r.design;
    json!({
        "gamma": number(d.gamma),
        "gamma_reached": number(d.gamma_reached),
        "K": rows(&d.k),
        "gain_norm": number(d.gain_norm),
        "states": r.states,
        "energy": number(r.energy),
        "energy_source": r.energy_source,
        "bump_energy": r.bump_energy.map_or(Value::Null, number),
        "road": r.road,
        "road_filter_pole": r.road_pole.map_or(Value::Null, number),
        "vertices": r.vertices.iter().map(|v| json!({
            "name": v.name,
            "verified_hinf": number(v.closed_loop_norm),
            "passive_hinf": number(v.passive_norm),
            "max_real_eig": number(v.max_real),
            "limits": v.limits.iter().map(|l| json!({
                "name": l.name,
                "limit": number(l.limit),
                "guaranteed_peak": number(l.guaranteed),
                "bump_peak": l.bump_peak.map_or(Value::Null, number),
                "road_peak": l.road_peak.map_or(Value::Null, number),
                "pass": l.passes(r.energy, r.bump_energy),
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "interior": {
            "plants": r.interior.plants,
            "worst_hinf": r.interior.worst_norm.as_ref().map_or(Value::Null, |(n, _)| number(*n)),
            "worst_hinf_at": r.interior.worst_norm.as_ref().map(|(_, at)| at),
            "worst_limit_ratio": r.interior.worst_limit_ratio.as_ref().map_or(Value::Null, |(q, _)| number(*q)),
            "worst_limit_at": r.interior.worst_limit_ratio.as_ref().map(|(_, at)| at),
        },
        "limits_proof": if r.limits_proof().is_some() {
            json!({
                "proved_by": if d.limits_raised.is_some() { "per_vertex" } else { "common_lyapunov" },
                "least_common_factor": d.limits_factor.map_or(Value::Null, number),
                "raised_by": d.limits_raised.map_or(Value::Null, number),
            })
        } else {
            Value::Null
        },
        "solver": { "iterations": d.iterations, "point": level_point(d.point) },
        "comfort": comfort_json(&r.comfort),
    })
}

/// The comfort checks of a robust design (`"comfort"` of [`robust_json`]).
fn comfort_json(checks: &[ComfortCheck]) -> Value {
    checks
        .iter()
        .map(|c| {
            json!({
                "output": c.output,
                "unit": c.unit,
                "scenario": c.scenario,
                "required_reduction": c.required.map_or(Value::Null, number),
                "vertices": c.vertices.iter().map(|v| json!({
                    "name": v.vertex,
                    "passive_wk_rms": number(v.passive),
                    "robust_wk_rms": number(v.robust),
                    "reduction": number(v.reduction()),
                    "pass": c.passes(v),
                })).collect::<Vec<_>>(),
            })
        })
        .collect()
}

/// The same as JSON (`synth --json`'s `"robust_output_feedback"`).
pub fn robust_output_feedback_json(
    analysis: &Result<OutputFeedbackAnalysis, RobustError>,
) -> Value {
    match analysis {
        Err(e) => json!({ "error": e.to_string() }),
        Ok(a) => json!({
            "kind": "analysis of the nominal output feedback, not a guarantee",
            "energy": number(a.energy),
            "limits": a.limits.iter().map(|(n, l)| json!({ "name": n, "limit": number(*l) })).collect::<Vec<_>>(),
            "stable_everywhere": a.stable_everywhere(),
            "points": a.points.iter().map(|p| json!({
                "name": p.name,
                "place": p.place,
                "stable": p.stable,
                "max_real_eig": number(p.max_real),
                "hinf": p.norm.map_or(Value::Null, number),
                "worst_case_peaks": p.peaks.iter().map(|v| v.map_or(Value::Null, number)).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        }),
    }
}

/// The JSON document of `synth --sweep-limit`: `{ "model", "selector": { "kind", "name" },
/// "points": [ { "limit", "gamma", "worst_hinf", "worst_peak_ratio" } or
/// { "limit", "error" } ], "breaks": [[a, b], …] }`.
pub fn limit_sweep_json(
    model: &str,
    selector: &crate::synthesis::robust::LimitSelector,
    points: &[crate::synthesis::robust::LimitSweepPoint],
) -> Value {
    json!({
        "model": model,
        "selector": { "kind": selector.kind, "name": selector.name },
        "points": points.iter().map(|p| match &p.outcome {
            Ok(r) => json!({
                "limit": number(p.limit),
                "gamma": number(r.design.gamma),
                "worst_hinf": number(r.vertices.iter().map(|v| v.closed_loop_norm).fold(0.0, f64::max)),
                "worst_peak_ratio": number(r.vertices.iter().flat_map(|v| &v.limits)
                    .map(|l| l.guaranteed / l.limit).fold(0.0, f64::max)),
            }),
            Err(e) => json!({ "limit": number(p.limit), "error": e.to_string() }),
        }).collect::<Vec<_>>(),
        "breaks": crate::synthesis::robust::feasibility_breaks(points)
            .iter().map(|(a, b)| json!([number(*a), number(*b)])).collect::<Vec<_>>(),
    })
}
