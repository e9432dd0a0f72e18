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
//! scenario is a broken promise: [`RobustError::ComfortPromise`], which holds every check (the
//! figures of every vertex) and says each broken one (output and scenario) with its table
//! ([`ComfortCheck::broken_promise_text`]), located by the command line at the output's entry
//! of `comfort_reduction`.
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
    }
    if checks.iter().any(ComfortCheck::is_broken) {
        return Err(RobustError::ComfortPromise { checks });
    }
    Ok(checks)
}

impl ComfortCheck {
    /// Whether a promise is declared and fails at some vertex.
    pub fn is_broken(&self) -> bool {
        self.required.is_some() && self.vertices.iter().any(|v| !self.passes(v))
    }

    /// What a broken promise says: how many vertices fail and the worst, then every vertex
    /// in the design's order (the order of `synth`'s table and of the JSON) with the passive
    /// and robust W_k-weighted RMS, the most the promise allows, the reduction, the required
    /// one and pass/FAIL, one indented line each, the columns as wide as their longest entry.
    pub fn broken_promise_text(&self) -> String {
        use std::fmt::Write as _;
        let required = self.required.unwrap_or(0.0);
        let failing = self.vertices.iter().filter(|v| !self.passes(v)).count();
        let mut out = String::new();
        if let Some(worst) = self.worst() {
            let _ = write!(
                out,
                "the comfort promise of `{}` {} fails at {failing} of {} vertices, worst at `{}`, \
                 where its W_k-weighted RMS is {} the passive car's; expected at least {:.1} % \
                 below it at every vertex (`comfort_reduction`). Per vertex, in the design's \
                 order (W_k-weighted RMS{}; `at most`: (1 − {required}) · passive):",
                self.output,
                scenario_words(&self.scenario),
                self.vertices.len(),
                worst.vertex,
                change_words(worst.reduction()),
                100.0 * required,
                if self.unit.is_empty() {
                    String::new()
                } else {
                    format!(" in {}", self.unit)
                },
            );
        }
        let percent = |share: f64| format!("{:.1} %", 100.0 * share);
        let rows: Vec<[String; 7]> = self
            .vertices
            .iter()
            .map(|v| {
                [
                    v.vertex.clone(),
                    format!("{:.4e}", v.passive),
                    format!("{:.4e}", v.robust),
                    format!("{:.4e}", (1.0 - required) * v.passive),
                    percent(v.reduction()),
                    percent(required),
                    if self.passes(v) { "pass" } else { "FAIL" }.to_string(),
                ]
            })
            .collect();
        let header = [
            "vertex",
            "passive",
            "robust",
            "at most",
            "reduction",
            "required",
            "",
        ]
        .map(String::from);
        let mut widths = [0usize; 7];
        for row in std::iter::once(&header).chain(&rows) {
            for (w, cell) in widths.iter_mut().zip(row) {
                *w = (*w).max(cell.chars().count());
            }
        }
        for row in std::iter::once(&header).chain(&rows) {
            // The name left-aligned, the figures right-aligned, the verdict last.
            let mut line = format!("\n    {:<width$}", row[0], width = widths[0]);
            for (cell, &width) in row[1..6].iter().zip(&widths[1..6]) {
                let _ = write!(line, "  {cell:>width$}");
            }
            let _ = write!(line, "  {}", row[6]);
            out.push_str(line.trim_end());
        }
        out
    }
}

/// The message of [`RobustError::ComfortPromise`]: each broken promise of `checks` (one per
/// output and scenario) with its table, one after the other.
pub(crate) fn broken_promises_text(checks: &[ComfortCheck]) -> String {
    checks
        .iter()
        .filter(|c| c.is_broken())
        .map(ComfortCheck::broken_promise_text)
        .collect::<Vec<_>>()
        .join("\n")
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

#[cfg(test)]
mod tests {
    use super::{ComfortCheck, VertexComfort, broken_promises_text};

    fn check(output: &str, required: Option<f64>, vertices: &[(&str, f64, f64)]) -> ComfortCheck {
        ComfortCheck {
            output: output.into(),
            unit: "m/s^2".into(),
            required,
            scenario: "bump".into(),
            vertices: vertices
                .iter()
                .map(|&(vertex, passive, robust)| VertexComfort {
                    vertex: vertex.into(),
                    passive,
                    robust,
                })
                .collect(),
        }
    }

    /// A broken promise's table: a line per vertex in the given order, its columns aligned
    /// whatever the names' lengths (a long one and one with non-ASCII letters), each vertex
    /// marked by its own reduction against the promise.
    #[test]
    fn a_broken_promise_tabulates_every_vertex_aligned() {
        let long = "m_s = 400, m_seat = 120, k_t = 250000, f_FL, f_FR at 50 %, ünter";
        let c = check(
            "body_acc",
            Some(0.3),
            &[
                ("m_s = 250", 1.0, 0.5),
                (long, 2.0, 1.5),
                ("m_s = 400", 1.0, 1.2),
            ],
        );
        assert!(c.is_broken());
        let text = c.broken_promise_text();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 5, "{text}");
        assert!(
            lines[0].starts_with(
                "the comfort promise of `body_acc` on the bump fails at 2 of 3 vertices, worst \
                 at `m_s = 400`, where its W_k-weighted RMS is 20.0 % above the passive car's; \
                 expected at least 30.0 % below it"
            ),
            "{text}"
        );
        let verdicts: Vec<&str> = lines[2..]
            .iter()
            .map(|l| l.rsplit(' ').next().unwrap())
            .collect();
        assert_eq!(verdicts, ["pass", "FAIL", "FAIL"]);
        // Every line of the table puts each column's end at the same character.
        let ends = |line: &str| -> Vec<usize> {
            let chars: Vec<char> = line.chars().collect();
            (1..chars.len())
                .filter(|&i| chars[i - 1] != ' ' && chars[i] == ' ' && chars[i + 1] == ' ')
                .collect()
        };
        let row_ends = ends(lines[2]);
        for line in &lines[3..] {
            assert!(line.starts_with("    "), "{line}");
            assert_eq!(ends(line)[1..], row_ends[1..], "{text}");
        }
        assert!(
            lines[3].contains(long) && lines[3].contains("25.0 %"),
            "{text}"
        );
        assert!(lines[4].contains("-20.0 %"), "{text}");
    }

    /// Only promises that fail are said, one after the other; a reported output never is.
    #[test]
    fn only_the_broken_promises_are_said() {
        let kept = check("body_acc", Some(0.1), &[("nominal", 1.0, 0.5)]);
        let reported = check("body_acc", None, &[("nominal", 1.0, 2.0)]);
        let broken = |o: &str| check(o, Some(0.6), &[("nominal", 1.0, 0.5)]);
        assert!(!kept.is_broken() && !reported.is_broken());
        let text = broken_promises_text(&[kept, broken("seat_acc"), reported, broken("head_acc")]);
        let heads: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("the comfort promise"))
            .collect();
        assert_eq!(heads.len(), 2, "{text}");
        assert!(heads[0].contains("`seat_acc`") && heads[1].contains("`head_acc`"));
    }
}
