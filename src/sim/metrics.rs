//! Ride-comfort and handling metrics of a simulated loop, and the comparison table.
//!
//! Per loop:
//!
//! * peak and RMS acceleration of the seat heave, pitch and roll coordinates (the quantities of
//!   the paper's Fig. 3/4; which coordinates, see
//!   [`ComfortCoordinates`] picks them);
//! * the ISO 2631-1 W_k-weighted RMS and the VDV of the seat heave acceleration
//!   ([`iso2631`](super::iso2631));
//! * suspension travel, peak and RMS, per spring whose name contains `suspension` (the
//!   deviation of its extension from the static one);
//! * dynamic tyre load per spring whose name contains `tyre` or `tire`:
//!   `k_t δe + c_t δė` (with the damper of the same name, if any), its peak against the static
//!   load k_t e(q₀) at the static equilibrium;
//! * peak force of each actuator (each control).
//!
//! Extensions are linearized about the equilibrium, `δe = a·δq + b·d`, consistent with the
//! linear model they are evaluated on. RMS values are over the whole simulated time.

use super::SimError;
use super::iso2631::{Weighting, peak, rms, vdv};
use super::response::Response;
use super::scenario::{ComfortCoordinates, Simulation};
use crate::expr::{Atom, partial};
use crate::mechanics::Derivation;
use serde::Serialize;

/// Peak and RMS of a signal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PeakRms {
    /// Largest absolute value.
    pub peak: f64,
    /// Root mean square over the run.
    pub rms: f64,
}

impl PeakRms {
    fn of(signal: &[f64]) -> PeakRms {
        PeakRms {
            peak: peak(signal),
            rms: rms(signal),
        }
    }
}

/// Peak and RMS of a named quantity.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Named {
    /// Whose.
    pub name: String,
    /// Largest absolute value.
    pub peak: f64,
    /// Root mean square over the run.
    pub rms: f64,
}

/// A tyre's dynamic load.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TyreLoad {
    /// The spring's name.
    pub name: String,
    /// |k_t e(q₀)| (N).
    pub static_load: f64,
    /// Peak |dynamic load| (N).
    pub peak_dynamic: f64,
}

/// Metrics of one loop.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopMetrics {
    /// The loop's name.
    pub name: String,
    /// Seat heave acceleration (m/s²).
    pub seat_acceleration: Option<PeakRms>,
    /// Pitch acceleration (rad/s²).
    pub pitch_acceleration: Option<PeakRms>,
    /// Roll acceleration (rad/s²).
    pub roll_acceleration: Option<PeakRms>,
    /// W_k-weighted RMS seat acceleration (m/s²).
    pub seat_weighted_rms: Option<f64>,
    /// VDV of the W_k-weighted seat acceleration (m/s^1.75).
    pub seat_vdv: Option<f64>,
    /// Suspension travel per suspension spring (m).
    pub suspension_travel: Vec<Named>,
    /// Dynamic tyre load per tyre spring.
    pub tyre_load: Vec<TyreLoad>,
    /// Force per actuator (N).
    pub actuator_force: Vec<Named>,
}

/// A linear form of an extension: δe = a·δq + b·d, δė = a·q̇ + b·ḋ.
#[derive(Clone, Debug)]
pub struct Extension {
    /// The element's name.
    pub name: String,
    /// By coordinate.
    pub by_coordinate: Vec<f64>,
    /// By disturbance.
    pub by_disturbance: Vec<f64>,
    /// Value at the static equilibrium.
    pub at_equilibrium: f64,
    /// Stiffness (springs) or damping (dampers).
    pub coefficient: f64,
}

impl Extension {
    /// δe(t) and δė(t) along a response (δė zero if w carries no rates).
    pub fn along(&self, response: &Response, includes_rates: bool) -> (Vec<f64>, Vec<f64>) {
        let n = self.by_coordinate.len();
        let nd = self.by_disturbance.len();
        let mut value = Vec::with_capacity(response.time.len());
        let mut rate = Vec::with_capacity(response.time.len());
        for k in 0..response.time.len() {
            let mut e = 0.0;
            let mut r = 0.0;
            for (i, a) in self.by_coordinate.iter().enumerate() {
                e += a * response.x[(k, i)];
                r += a * response.x[(k, n + i)];
            }
            for (j, b) in self.by_disturbance.iter().enumerate() {
                e += b * response.w[(k, j)];
                if includes_rates {
                    r += b * response.w[(k, nd + j)];
                }
            }
            value.push(e);
            rate.push(r);
        }
        (value, rate)
    }
}

/// The suspension springs, tyre springs and tyre dampers of a model, linearized.
#[derive(Clone, Debug)]
pub struct Elements {
    /// Springs whose name contains `suspension`.
    pub suspensions: Vec<Extension>,
    /// Springs whose name contains `tyre` or `tire`, each with its damper (same name) if any.
    pub tyres: Vec<(Extension, Option<Extension>)>,
}

impl Elements {
    /// Finds and linearizes the elements of a derivation.
    pub fn of(derivation: &Derivation) -> Elements {
        let file_springs = &derivation_spec_elements(derivation);
        let mut suspensions = Vec::new();
        let mut tyres = Vec::new();
        for (kind, name, coefficient, extension) in file_springs {
            if *kind != ElementKind::Spring {
                continue;
            }
            let lower = name.to_lowercase();
            let linear = linear_form(derivation, name, *coefficient, extension);
            if lower.contains("suspension") {
                suspensions.push(linear);
            } else if lower.contains("tyre") || lower.contains("tire") {
                let damper = file_springs
                    .iter()
                    .find(|(k, n, _, _)| *k == ElementKind::Damper && n == name)
                    .map(|(_, n, c, e)| linear_form(derivation, n, *c, e));
                tyres.push((linear, damper));
            }
        }
        Elements { suspensions, tyres }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ElementKind {
    Spring,
    Damper,
}

/// Named springs and dampers of the model: (kind, name, coefficient value, extension).
fn derivation_spec_elements(
    derivation: &Derivation,
) -> Vec<(ElementKind, String, f64, crate::expr::Expr)> {
    derivation
        .model
        .elements
        .iter()
        .map(|e| {
            let kind = if e.is_damper {
                ElementKind::Damper
            } else {
                ElementKind::Spring
            };
            let coefficient = derivation.model.evaluate(&e.coefficient, &|_| 0.0);
            (kind, e.name.clone(), coefficient, e.extension.clone())
        })
        .collect()
}

fn linear_form(
    derivation: &Derivation,
    name: &str,
    coefficient: f64,
    extension: &crate::expr::Expr,
) -> Extension {
    let model = &derivation.model;
    let expanded = model.table.expand_definitions(extension);
    let at_point = |a: Atom| match (model.coordinate_index(a), a.order) {
        (Some(i), 0) => derivation.linear.equilibrium[i],
        _ => 0.0,
    };
    let by = |a: Atom| model.evaluate_expanded(&partial(&expanded, a, &model.table), &at_point);
    Extension {
        name: name.to_string(),
        by_coordinate: model
            .coordinates
            .iter()
            .map(|c| by(Atom::of(c.symbol)))
            .collect(),
        by_disturbance: model
            .disturbances
            .iter()
            .map(|d| by(Atom::of(d.symbol)))
            .collect(),
        at_equilibrium: model.evaluate_expanded(&expanded, &at_point),
        coefficient,
    }
}

/// The metrics of every loop of a simulation.
pub fn evaluate(
    derivation: &Derivation,
    simulation: &Simulation,
) -> Result<Vec<LoopMetrics>, SimError> {
    let elements = Elements::of(derivation);
    let includes_rates = simulation.mapping.includes_rates;
    let h = simulation.grid.step;
    let comfort: &ComfortCoordinates = &simulation.comfort;
    let control_names = &derivation.state_space.control_names;
    let wk = Weighting::wk();
    simulation
        .loops
        .iter()
        .map(|run| {
            let r = &run.response;
            let column =
                |i: usize| -> Vec<f64> { r.acceleration.column(i).iter().copied().collect() };
            let seat = comfort.seat.map(column);
            let weighted = seat.as_ref().map(|a| wk.apply(a, h));
            let suspension_travel = elements
                .suspensions
                .iter()
                .map(|s| {
                    let travel = PeakRms::of(&s.along(r, includes_rates).0);
                    Named {
                        name: s.name.clone(),
                        peak: travel.peak,
                        rms: travel.rms,
                    }
                })
                .collect();
            let tyre_load = elements
                .tyres
                .iter()
                .map(|(spring, damper)| {
                    let (e, _) = spring.along(r, includes_rates);
                    let damping = damper.as_ref().map(|d| d.along(r, includes_rates).1);
                    let load: Vec<f64> = e
                        .iter()
                        .enumerate()
                        .map(|(k, v)| {
                            spring.coefficient * v
                                + damper
                                    .as_ref()
                                    .zip(damping.as_ref())
                                    .map_or(0.0, |(d, rate)| d.coefficient * rate[k])
                        })
                        .collect();
                    TyreLoad {
                        name: spring.name.clone(),
                        static_load: (spring.coefficient * spring.at_equilibrium).abs(),
                        peak_dynamic: peak(&load),
                    }
                })
                .collect();
            let actuator_force = control_names
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    let u: Vec<f64> = r.u.column(j).iter().copied().collect();
                    Named {
                        name: name.clone(),
                        peak: peak(&u),
                        rms: rms(&u),
                    }
                })
                .collect();
            Ok(LoopMetrics {
                name: run.name.clone(),
                seat_acceleration: seat.as_deref().map(PeakRms::of),
                pitch_acceleration: comfort.pitch.map(|i| PeakRms::of(&column(i))),
                roll_acceleration: comfort.roll.map(|i| PeakRms::of(&column(i))),
                seat_weighted_rms: weighted.as_deref().map(rms),
                seat_vdv: weighted.as_deref().map(|a| vdv(a, h)),
                suspension_travel,
                tyre_load,
                actuator_force,
            })
        })
        .collect()
}

/// One row of the comparison table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricRow {
    /// What is measured.
    pub metric: String,
    /// Its unit.
    pub unit: String,
    /// One value per loop, in the table's loop order.
    pub values: Vec<f64>,
    /// (value − passive) / passive per loop (None where the passive value is 0).
    pub relative_to_passive: Vec<Option<f64>>,
}

/// Passive vs every controller, one row per metric.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricsTable {
    /// Loop names, passive first.
    pub loops: Vec<String>,
    /// The rows.
    pub rows: Vec<MetricRow>,
}

impl MetricsTable {
    /// Builds the table from the loops' metrics (the first is the reference).
    pub fn new(metrics: &[LoopMetrics]) -> MetricsTable {
        let mut rows: Vec<MetricRow> = Vec::new();
        let mut push = |metric: String, unit: &str, get: &dyn Fn(&LoopMetrics) -> Option<f64>| {
            let values: Option<Vec<f64>> = metrics.iter().map(get).collect();
            let Some(values) = values else { return };
            let reference = values.first().copied().unwrap_or(0.0);
            let relative_to_passive = values
                .iter()
                .map(|v| (reference != 0.0).then(|| (v - reference) / reference))
                .collect();
            rows.push(MetricRow {
                metric,
                unit: unit.to_string(),
                values,
                relative_to_passive,
            });
        };
        type Accessor = fn(&LoopMetrics) -> Option<PeakRms>;
        let acceleration_rows: [(&str, &str, Accessor); 3] = [
            ("seat heave acceleration", "m/s^2", |m| m.seat_acceleration),
            ("pitch acceleration", "rad/s^2", |m| m.pitch_acceleration),
            ("roll acceleration", "rad/s^2", |m| m.roll_acceleration),
        ];
        for (label, unit, get) in acceleration_rows {
            push(format!("peak {label}"), unit, &|m| get(m).map(|p| p.peak));
            push(format!("RMS {label}"), unit, &|m| get(m).map(|p| p.rms));
        }
        push("W_k-weighted RMS seat acceleration".into(), "m/s^2", &|m| {
            m.seat_weighted_rms
        });
        push("VDV seat (W_k)".into(), "m/s^1.75", &|m| m.seat_vdv);
        let Some(first) = metrics.first() else {
            return MetricsTable {
                loops: vec![],
                rows,
            };
        };
        for (i, travel) in first.suspension_travel.iter().enumerate() {
            let name = &travel.name;
            push(format!("peak travel, {name}"), "m", &|m| {
                m.suspension_travel.get(i).map(|t| t.peak)
            });
            push(format!("RMS travel, {name}"), "m", &|m| {
                m.suspension_travel.get(i).map(|t| t.rms)
            });
        }
        for (i, tyre) in first.tyre_load.iter().enumerate() {
            push(format!("peak dynamic load, {}", tyre.name), "N", &|m| {
                m.tyre_load.get(i).map(|t| t.peak_dynamic)
            });
            if tyre.static_load > 0.0 {
                push(
                    format!("peak dynamic / static load, {}", tyre.name),
                    "1",
                    &|m| m.tyre_load.get(i).map(|t| t.peak_dynamic / t.static_load),
                );
            }
        }
        for (i, force) in first.actuator_force.iter().enumerate() {
            push(format!("peak actuator force, {}", force.name), "N", &|m| {
                m.actuator_force.get(i).map(|a| a.peak)
            });
        }
        MetricsTable {
            loops: metrics.iter().map(|m| m.name.clone()).collect(),
            rows,
        }
    }

    /// The row of a metric, by its label.
    pub fn row(&self, metric: &str) -> Option<&MetricRow> {
        self.rows.iter().find(|r| r.metric == metric)
    }

    /// A plain-text rendering (aligned columns, relative changes in %).
    pub fn text(&self) -> String {
        let mut header = vec!["metric".to_string(), "unit".to_string()];
        for (i, name) in self.loops.iter().enumerate() {
            header.push(name.clone());
            if i > 0 {
                header.push("change".into());
            }
        }
        let mut lines = vec![header];
        for row in &self.rows {
            let mut line = vec![row.metric.clone(), row.unit.clone()];
            for (i, v) in row.values.iter().enumerate() {
                line.push(format_value(*v));
                if i > 0 {
                    line.push(format_change(row.relative_to_passive[i]));
                }
            }
            lines.push(line);
        }
        let columns = lines[0].len();
        let widths: Vec<usize> = (0..columns)
            .map(|c| {
                lines
                    .iter()
                    .map(|l| l[c].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut out = String::new();
        for line in &lines {
            let cells: Vec<String> = line
                .iter()
                .enumerate()
                .map(|(c, cell)| {
                    let pad = widths[c] - cell.chars().count();
                    if c < 2 {
                        format!("{cell}{}", " ".repeat(pad))
                    } else {
                        format!("{}{cell}", " ".repeat(pad))
                    }
                })
                .collect();
            out.push_str(cells.join("  ").trim_end());
            out.push('\n');
        }
        out
    }
}

/// A value with four significant digits.
pub fn format_value(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10().floor() as i32;
    if (-3..5).contains(&magnitude) {
        let decimals = (3 - magnitude).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

/// A relative change in percent, signed.
pub fn format_change(change: Option<f64>) -> String {
    match change {
        Some(c) => format!("{:+.1} %", 100.0 * c),
        None => "–".into(),
    }
}
