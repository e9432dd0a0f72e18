//! Ride-comfort and handling metrics of a simulated loop, and the comparison table.
//!
//! What is reported is a list of [`MetricRequest`]s, one per row of the table. A spec with a
//! `[[metrics]]` list gets exactly those rows ([`MetricKind`]); one without
//! gets the default rows:
//!
//! * peak and RMS acceleration of the seat heave, pitch and roll coordinates (the quantities of
//!   the paper's Fig. 3/4; `ComfortCoordinates` picks them);
//! * the ISO 2631-1 W_k-weighted RMS and the VDV of the seat heave acceleration
//!   ([`iso2631`](super::iso2631)), if the seat coordinate is in m;
//! * peak and RMS travel (the deviation of the extension from the static one) of every
//!   suspension spring, and of every suspension damper without a spring of its name;
//! * the peak dynamic load `k_t δe + c_t δė` of every tyre spring (with the damper of the same
//!   name, if any), and its ratio to the static load |k_t e(q₀)| at the operating point;
//! * the peak of each control (actuator force).
//!
//! Which elements are suspensions and tyres: their declared `role`, or, in a spec that declares
//! none, the name rules of `named_role` in `spec/roles.rs`.
//!
//! Units come from the spec: an acceleration's is its coordinate's unit per s², a control's
//! its own; an extension's is the unit of the coordinates and inputs it follows one to one
//! (∂e/∂v a nonzero number), empty when there is none or they disagree; a load's is the
//! stiffness parameter's `"F/L"` unit times the extension's `"L"`.
//!
//! Extensions are linearized about the operating point, `δe = a·δq + b·δd`, consistent with
//! the linear model they are evaluated on. RMS values are over the whole simulated time.

use super::SimError;
use super::iso2631::{Weighting, peak, rms, vdv};
use super::response::Response;
use super::scenario::{ComfortCoordinates, DeclaredMetric, Simulation};
use crate::expr::{Atom, SymbolKind, partial};
use crate::mechanics::Derivation;
use crate::mechanics::model::ElasticElement;
use crate::spec::roles::{MetricTarget, is_metres, named_role};
use crate::spec::schema::{ElementRole, MetricKind};
use serde::Serialize;

/// A linear form of an extension: δe = a·δq + b·δd, δė = a·q̇ + b·ḋ.
#[derive(Clone, Debug)]
pub struct Extension {
    /// The element's name.
    pub name: String,
    /// By coordinate.
    pub by_coordinate: Vec<f64>,
    /// By disturbance.
    pub by_disturbance: Vec<f64>,
    /// Value at the operating point.
    pub at_equilibrium: f64,
    /// Stiffness (springs) or damping (dampers).
    pub coefficient: f64,
    /// Unit of the extension (see the module docs; empty if unknown).
    pub unit: String,
    /// Unit of the force `coefficient · extension` of a spring (empty if unknown).
    pub force_unit: String,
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

/// A tyre: its spring and, if there is one, its damper.
#[derive(Clone, Debug)]
pub struct Tyre {
    /// The spring.
    pub spring: Extension,
    /// The damper of the same name.
    pub damper: Option<Extension>,
}

impl Tyre {
    /// Its dynamic load k δe + c δė along a response.
    pub fn dynamic_load(&self, response: &Response, includes_rates: bool) -> Vec<f64> {
        let (e, _) = self.spring.along(response, includes_rates);
        let damping = self
            .damper
            .as_ref()
            .map(|d| (d.coefficient, d.along(response, includes_rates).1));
        e.iter()
            .enumerate()
            .map(|(k, v)| {
                self.spring.coefficient * v + damping.as_ref().map_or(0.0, |(c, rate)| c * rate[k])
            })
            .collect()
    }

    /// |k e(q₀)|.
    pub fn static_load(&self) -> f64 {
        (self.spring.coefficient * self.spring.at_equilibrium).abs()
    }
}

/// The suspensions and tyres of a model, linearized.
#[derive(Clone, Debug)]
pub struct Elements {
    /// Suspension springs, and suspension dampers without a spring of their name.
    pub suspensions: Vec<Extension>,
    /// Tyre springs, each with its damper (same name) if any.
    pub tyres: Vec<Tyre>,
}

impl Elements {
    /// Finds (by role, or by the name rules when no element declares one) and linearizes the
    /// elements of a derivation.
    pub fn of(derivation: &Derivation) -> Elements {
        let elements = &derivation.model.elements;
        let declared = elements.iter().any(|e| e.role.is_some());
        let role = |e: &ElasticElement| {
            if declared {
                e.role
            } else {
                named_role(&e.name)
            }
        };
        let spring_named = |name: &str, wanted: Option<ElementRole>| {
            elements
                .iter()
                .any(|e| !e.is_damper && e.name == name && role(e) == wanted)
        };
        let mut suspensions = Vec::new();
        let mut tyres = Vec::new();
        for e in elements {
            match (role(e), e.is_damper) {
                (Some(ElementRole::Suspension), false) => {
                    suspensions.push(linear_form(derivation, e));
                }
                // Under the name rules only springs count.
                (Some(ElementRole::Suspension), true)
                    if declared && !spring_named(&e.name, Some(ElementRole::Suspension)) =>
                {
                    suspensions.push(linear_form(derivation, e));
                }
                (Some(ElementRole::Tyre), false) => tyres.push(Tyre {
                    spring: linear_form(derivation, e),
                    damper: tyre_damper(derivation, e, declared),
                }),
                _ => {}
            }
        }
        Elements { suspensions, tyres }
    }
}

/// The damper that joins a tyre spring's load: the damper of its name (with role `tyre` when
/// roles are declared).
fn tyre_damper(
    derivation: &Derivation,
    spring: &ElasticElement,
    declared: bool,
) -> Option<Extension> {
    derivation
        .model
        .elements
        .iter()
        .find(|d| {
            d.is_damper && d.name == spring.name && (!declared || d.role == Some(ElementRole::Tyre))
        })
        .map(|d| linear_form(derivation, d))
}

/// The linear form of an element's extension about the operating point, with its units.
pub fn linear_form(derivation: &Derivation, element: &ElasticElement) -> Extension {
    let model = &derivation.model;
    let point = &derivation.linear.point;
    let expanded = model.table.expand_definitions(&element.extension);
    let at_point = |a: Atom| point.value(model, a).unwrap_or(0.0);
    let by = |a: Atom| model.evaluate_expanded(&partial(&expanded, a, &model.table), &at_point);
    // The variables the extension follows one to one: ∂e/∂v a nonzero number.
    let mut units: Vec<&str> = Vec::new();
    for v in model.coordinates.iter().chain(&model.disturbances) {
        let derivative = partial(&expanded, Atom::of(v.symbol), &model.table);
        if derivative.as_number().is_some_and(|n| !n.is_zero()) {
            units.push(v.unit.trim());
        }
    }
    let unit = match units.split_first() {
        Some((first, rest)) if !first.is_empty() && rest.iter().all(|u| u == first) => {
            first.to_string()
        }
        _ => String::new(),
    };
    // A stiffness parameter in "N/m" on an extension in "m" gives a force in "N".
    let force_unit = element
        .coefficient
        .as_atom()
        .filter(|a| a.order == 0 && model.table.kind(a.symbol) == SymbolKind::Parameter)
        .and_then(|a| model.parameters.iter().find(|p| p.symbol == a.symbol))
        .and_then(|p| {
            let (force, length) = p.unit.rsplit_once('/')?;
            (!unit.is_empty() && length.trim() == unit).then(|| force.trim().to_string())
        })
        .unwrap_or_default();
    Extension {
        name: element.name.clone(),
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
        coefficient: model.evaluate(&element.coefficient, &at_point),
        unit,
        force_unit,
    }
}

/// A unit per second squared: `m` gives `m/s^2`, `N m` gives `(N m)/s^2`, none gives `1/s^2`.
pub fn per_second_squared(unit: &str) -> String {
    let unit = unit.trim();
    if unit.is_empty() {
        "1/s^2".to_string()
    } else if unit.contains([' ', '/', '*', '^']) {
        format!("({unit})/s^2")
    } else {
        format!("{unit}/s^2")
    }
}

/// The signal a metric is computed from.
#[derive(Clone, Debug)]
pub enum Signal {
    /// A coordinate's acceleration, by index.
    Acceleration(usize),
    /// A coordinate's W_k-weighted acceleration, by index.
    WeightedAcceleration(usize),
    /// An element's δe.
    Travel(Extension),
    /// A tyre's dynamic load.
    TyreLoad(Tyre),
    /// A control, by index.
    Control(usize),
}

/// How a signal is reduced to one number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Statistic {
    /// Largest absolute value.
    Peak,
    /// Root mean square over the run.
    Rms,
    /// Vibration dose value, (∫ a⁴ dt)^¼.
    Vdv,
}

/// One row of the table: what is computed, its label and unit.
#[derive(Clone, Debug)]
pub struct MetricRequest {
    /// The row's label.
    pub label: String,
    /// Its unit.
    pub unit: String,
    /// Of what.
    pub signal: Signal,
    /// How.
    pub statistic: Statistic,
    /// The statistic is divided by this (a tyre's static load for a load ratio; else 1).
    pub divisor: f64,
}

/// The rows to report for a simulation: the declared `[[metrics]]`, or the default rows.
pub fn requests(
    derivation: &Derivation,
    simulation: &Simulation,
) -> Result<Vec<MetricRequest>, SimError> {
    let elements = Elements::of(derivation);
    match &simulation.settings.metrics {
        Some(declared) => declared
            .iter()
            .map(|m| declared_request(derivation, &elements, m))
            .collect(),
        None => Ok(default_requests(derivation, &elements, &simulation.comfort)),
    }
}

fn default_requests(
    derivation: &Derivation,
    elements: &Elements,
    comfort: &ComfortCoordinates,
) -> Vec<MetricRequest> {
    let model = &derivation.model;
    let mut out = Vec::new();
    let request = |label: String, unit: String, signal: Signal, statistic| MetricRequest {
        label,
        unit,
        signal,
        statistic,
        divisor: 1.0,
    };
    for (what, index) in [
        ("seat heave acceleration", comfort.seat),
        ("pitch acceleration", comfort.pitch),
        ("roll acceleration", comfort.roll),
    ] {
        let Some(i) = index else { continue };
        let unit = per_second_squared(&model.coordinates[i].unit);
        for (prefix, statistic) in [("peak", Statistic::Peak), ("RMS", Statistic::Rms)] {
            out.push(request(
                format!("{prefix} {what}"),
                unit.clone(),
                Signal::Acceleration(i),
                statistic,
            ));
        }
    }
    if let Some(seat) = comfort
        .seat
        .filter(|&i| is_metres(&model.coordinates[i].unit))
    {
        out.push(request(
            "W_k-weighted RMS seat acceleration".into(),
            "m/s^2".into(),
            Signal::WeightedAcceleration(seat),
            Statistic::Rms,
        ));
        out.push(request(
            "VDV seat (W_k)".into(),
            "m/s^1.75".into(),
            Signal::WeightedAcceleration(seat),
            Statistic::Vdv,
        ));
    }
    for travel in &elements.suspensions {
        for (prefix, statistic) in [("peak", Statistic::Peak), ("RMS", Statistic::Rms)] {
            out.push(request(
                format!("{prefix} travel, {}", travel.name),
                travel.unit.clone(),
                Signal::Travel(travel.clone()),
                statistic,
            ));
        }
    }
    for tyre in &elements.tyres {
        let name = &tyre.spring.name;
        out.push(request(
            format!("peak dynamic load, {name}"),
            tyre.spring.force_unit.clone(),
            Signal::TyreLoad(tyre.clone()),
            Statistic::Peak,
        ));
        let static_load = tyre.static_load();
        if static_load > 0.0 {
            out.push(MetricRequest {
                divisor: static_load,
                ..request(
                    format!("peak dynamic / static load, {name}"),
                    "1".into(),
                    Signal::TyreLoad(tyre.clone()),
                    Statistic::Peak,
                )
            });
        }
    }
    for (j, control) in model.controls.iter().enumerate() {
        out.push(request(
            format!("peak actuator force, {}", control.name),
            control.unit.clone(),
            Signal::Control(j),
            Statistic::Peak,
        ));
    }
    out
}

fn declared_request(
    derivation: &Derivation,
    elements: &Elements,
    metric: &DeclaredMetric,
) -> Result<MetricRequest, SimError> {
    let model = &derivation.model;
    let at = &metric.location;
    let missing = |what: &str| {
        SimError::Model(format!(
            "{at}: `{}` is not {what} of `{}`",
            metric.of, model.name
        ))
    };
    let coordinate = || {
        model
            .coordinates
            .iter()
            .position(|c| c.name == metric.of)
            .ok_or_else(|| missing("a coordinate"))
    };
    let statistic = match metric.kind {
        MetricKind::PeakAcceleration
        | MetricKind::PeakTravel
        | MetricKind::PeakTyreLoad
        | MetricKind::PeakTyreLoadRatio
        | MetricKind::PeakControl => Statistic::Peak,
        MetricKind::WkVdv => Statistic::Vdv,
        _ => Statistic::Rms,
    };
    let mut divisor = 1.0;
    let (signal, unit) = match MetricTarget::of(metric.kind) {
        MetricTarget::Coordinate => {
            let i = coordinate()?;
            (
                Signal::Acceleration(i),
                per_second_squared(&model.coordinates[i].unit),
            )
        }
        MetricTarget::TranslationalCoordinate => {
            let unit = if statistic == Statistic::Vdv {
                "m/s^1.75"
            } else {
                "m/s^2"
            };
            (
                Signal::WeightedAcceleration(coordinate()?),
                unit.to_string(),
            )
        }
        MetricTarget::Element => {
            // The spring of that name, else the damper (names checked unique at load).
            let element = model
                .elements
                .iter()
                .find(|e| !e.is_damper && e.name == metric.of)
                .or_else(|| model.elements.iter().find(|e| e.name == metric.of))
                .ok_or_else(|| missing("a spring or damper"))?;
            let travel = linear_form(derivation, element);
            let unit = travel.unit.clone();
            (Signal::Travel(travel), unit)
        }
        MetricTarget::Tyre => {
            let tyre = elements
                .tyres
                .iter()
                .find(|t| t.spring.name == metric.of)
                .ok_or_else(|| missing("a tyre spring"))?;
            let ratio = matches!(
                metric.kind,
                MetricKind::PeakTyreLoadRatio | MetricKind::RmsTyreLoadRatio
            );
            if ratio {
                divisor = tyre.static_load();
                if !(divisor > 0.0 && divisor.is_finite()) {
                    return Err(SimError::Model(format!(
                        "{at}: the static load of tyre `{}` at the operating point is {divisor}, \
                         so its dynamic-to-static load ratio is undefined; expected a tyre that \
                         carries a load (gravity on the masses above it), or kind = \
                         \"peak_tyre_load\" for its dynamic load",
                        metric.of
                    )));
                }
            }
            let unit = if ratio {
                "1".to_string()
            } else {
                tyre.spring.force_unit.clone()
            };
            (Signal::TyreLoad(tyre.clone()), unit)
        }
        MetricTarget::Control => {
            let j = model
                .controls
                .iter()
                .position(|c| c.name == metric.of)
                .ok_or_else(|| missing("a control"))?;
            (Signal::Control(j), model.controls[j].unit.clone())
        }
    };
    Ok(MetricRequest {
        label: metric.name.clone(),
        unit: metric.unit.clone().unwrap_or(unit),
        signal,
        statistic,
        divisor,
    })
}

/// One metric of one loop.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricValue {
    /// Its label.
    pub metric: String,
    /// Its unit.
    pub unit: String,
    /// The value.
    pub value: f64,
}

/// Metrics of one loop, in the order of the requests.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopMetrics {
    /// The loop's name.
    pub name: String,
    /// Its metrics.
    pub metrics: Vec<MetricValue>,
}

impl LoopMetrics {
    /// The value of a metric, by its label.
    pub fn get(&self, metric: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|m| m.metric == metric)
            .map(|m| m.value)
    }
}

/// The metrics of every loop of a simulation.
pub fn evaluate(
    derivation: &Derivation,
    simulation: &Simulation,
) -> Result<Vec<LoopMetrics>, SimError> {
    let requests = requests(derivation, simulation)?;
    let includes_rates = simulation.mapping.includes_rates;
    let h = simulation.grid.step;
    let wk = Weighting::wk();
    simulation
        .loops
        .iter()
        .map(|run| {
            let r = &run.response;
            let column = |m: &nalgebra::DMatrix<f64>, i: usize| -> Vec<f64> {
                m.column(i).iter().copied().collect()
            };
            let metrics = requests
                .iter()
                .map(|request| {
                    let signal = match &request.signal {
                        Signal::Acceleration(i) => column(&r.acceleration, *i),
                        Signal::WeightedAcceleration(i) => {
                            wk.apply(&column(&r.acceleration, *i), h)?
                        }
                        Signal::Travel(e) => e.along(r, includes_rates).0,
                        Signal::TyreLoad(tyre) => tyre.dynamic_load(r, includes_rates),
                        Signal::Control(j) => column(&r.u, *j),
                    };
                    let value = match request.statistic {
                        Statistic::Peak => peak(&signal),
                        Statistic::Rms => rms(&signal),
                        Statistic::Vdv => vdv(&signal, h),
                    };
                    Ok(MetricValue {
                        metric: request.label.clone(),
                        unit: request.unit.clone(),
                        value: value / request.divisor,
                    })
                })
                .collect::<Result<_, SimError>>()?;
            Ok(LoopMetrics {
                name: run.name.clone(),
                metrics,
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
    /// Builds the table from the loops' metrics (the first loop is the reference; the rows are
    /// its metrics, in order).
    pub fn new(metrics: &[LoopMetrics]) -> MetricsTable {
        let Some(first) = metrics.first() else {
            return MetricsTable {
                loops: vec![],
                rows: vec![],
            };
        };
        let rows = first
            .metrics
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let values: Vec<f64> = metrics.iter().map(|l| l.metrics[i].value).collect();
                let reference = values[0];
                let relative_to_passive = values
                    .iter()
                    .map(|v| (reference != 0.0).then(|| (v - reference) / reference))
                    .collect();
                MetricRow {
                    metric: m.metric.clone(),
                    unit: m.unit.clone(),
                    values,
                    relative_to_passive,
                }
            })
            .collect();
        MetricsTable {
            loops: metrics.iter().map(|m| m.name.clone()).collect(),
            rows,
        }
    }

    /// The table with two more columns for a design's worst case over several plants (e.g.
    /// the vertices of a robust design's parameter box): per row, `worst[row]` is (the
    /// passive car's value at the plant where the design is worst, the design's worst
    /// value). The passive column's change is against the table's first loop, the worst
    /// case's against that passive value (the same plant).
    pub fn with_worst_case(mut self, name: &str, worst: &[(f64, f64)]) -> MetricsTable {
        let change =
            |v: f64, reference: f64| (reference != 0.0).then(|| (v - reference) / reference);
        self.loops.push(format!("passive where {name} is worst"));
        self.loops.push(format!("{name}, worst case"));
        for (row, &(passive, design)) in self.rows.iter_mut().zip(worst) {
            let nominal = row.values.first().copied().unwrap_or(0.0);
            row.values.push(passive);
            row.relative_to_passive.push(change(passive, nominal));
            row.values.push(design);
            row.relative_to_passive.push(change(design, passive));
        }
        self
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_per_second_squared() {
        assert_eq!(per_second_squared("m"), "m/s^2");
        assert_eq!(per_second_squared(" rad "), "rad/s^2");
        assert_eq!(per_second_squared("N m"), "(N m)/s^2");
        assert_eq!(per_second_squared(""), "1/s^2");
    }

    /// The unit of an extension is that of the variables it follows one to one; a stiffness
    /// in "F/L" on it gives a force in "F".
    #[test]
    fn extension_and_force_units_come_from_the_spec() {
        let text = r#"
[model]
name = "units"
[parameters]
m = { value = 1, positive = true }
a = { value = 0.5, unit = "m" }
k = { value = 100, unit = "N/m" }
kt = { value = 10, unit = "N m/rad" }
[[coordinates]]
name = "z"
unit = "m"
[[coordinates]]
name = "th"
unit = "rad"
[[disturbances]]
name = "r"
unit = "m"
[[masses]]
mass = "m"
position = "z"
[[inertias]]
inertia = "m"
angle = "th"
[[springs]]
name = "linear"
stiffness = "k"
extension = "z - r + a*th"
[[springs]]
name = "torsion"
stiffness = "kt"
extension = "th"
[[springs]]
name = "geometric"
stiffness = "k"
extension = "a*sin(th) + th^2"
[[springs]]
name = "mixed"
stiffness = "2*k"
extension = "z + th"
"#;
        let spec = crate::spec::from_str(std::path::Path::new("units.toml"), text).unwrap();
        let d = Derivation::from_spec(&spec).unwrap();
        let units: Vec<(String, String)> = d
            .model
            .elements
            .iter()
            .map(|e| {
                let form = linear_form(&d, e);
                (form.unit, form.force_unit)
            })
            .collect();
        let expected = [("m", "N"), ("rad", "N m"), ("", ""), ("", "")];
        assert_eq!(units, expected.map(|(u, f)| (u.to_string(), f.to_string())));
    }
}
