//! The figures of a simulation, as [`Figure`]s: the road input (like the paper's Fig. 2) or
//! the disturbance steps, the seat heave, pitch and roll accelerations of every loop on shared
//! axes (Fig. 3/4; with declared `[[metrics]]`, the accelerations they are about), actuator
//! forces, suspension travel (with declared metrics, the travels they are about), and σ_max of
//! the disturbance → seat-acceleration response. Axis units are the spec's.

use super::plot::{Figure, Panel, Scale, Series};
use crate::mechanics::Derivation;
use crate::sim::frequency::{log_frequencies, singular_values};
use crate::sim::metrics::{Elements, Extension, linear_form, per_second_squared};
use crate::sim::{Excitation, InputSource, SimError, Simulation};
use crate::spec::roles::MetricTarget;

/// File stems of the figures, in report order.
pub const FIGURE_NAMES: [&str; 5] = [
    "road",
    "accelerations",
    "actuator_forces",
    "suspension_travel",
    "singular_values",
];

/// Every figure of a simulation (figures without data, e.g. actuator forces of a passive-only
/// run, are left out).
pub fn figures(derivation: &Derivation, simulation: &Simulation) -> Result<Vec<Figure>, SimError> {
    let mut out = vec![road(derivation, simulation)];
    if let Some(f) = accelerations(derivation, simulation) {
        out.push(f);
    }
    if let Some(f) = actuator_forces(derivation, simulation) {
        out.push(f);
    }
    if let Some(f) = suspension_travel(derivation, simulation) {
        out.push(f);
    }
    if let Some(f) = singular_value_plot(derivation, simulation)? {
        out.push(f);
    }
    Ok(out)
}

fn column(m: &nalgebra::DMatrix<f64>, j: usize, scale: f64) -> Vec<f64> {
    m.column(j).iter().map(|v| v * scale).collect()
}

/// A unit as plots print it (`m/s^2` as `m/s²`).
fn plotted(unit: &str) -> String {
    unit.replace("^2", "²")
}

/// The one unit every variable has, or the list of their units.
fn common_unit<'a>(units: impl Iterator<Item = &'a str>) -> String {
    let mut distinct: Vec<&str> = Vec::new();
    for unit in units {
        if !distinct.contains(&unit) {
            distinct.push(unit);
        }
    }
    distinct.join(", ")
}

/// Road height under each wheel (or the disturbance steps), for the driven disturbances.
pub fn road(derivation: &Derivation, sim: &Simulation) -> Figure {
    let time = &sim.loops[0].response.time;
    let w = &sim.loops[0].response.w;
    let disturbances = &derivation.model.disturbances;
    let driven = sim.mapping.driven();
    let series = driven
        .iter()
        .map(|&j| {
            let (name, source) = &sim.mapping.sources[j];
            match source {
                InputSource::Road(point) => Series {
                    // Right-track wheels dashed: on a bump across the road they cover the
                    // left ones.
                    dashed: point.side == crate::sim::road::Side::Right,
                    ..Series::new(
                        format!("{name} ({})", point.label),
                        time.clone(),
                        column(w, j, 1.0),
                    )
                },
                _ => Series::new(name.clone(), time.clone(), column(w, j, 1.0)),
            }
        })
        .collect();
    let (caption, title, y_label) = match &sim.excitation {
        Excitation::Road(road) => (
            format!(
                "Road input of `{}`: {}; wheels behind the front axle are delayed by their \
                 distance / speed.",
                derivation.model.name,
                road.describe()
            ),
            "Road displacement under each wheel".to_string(),
            "road height (m)".to_string(),
        ),
        Excitation::Step { .. } => (
            format!(
                "Disturbance input of `{}`: {}.",
                derivation.model.name,
                sim.excitation.describe()
            ),
            "Disturbance steps".to_string(),
            format!(
                "input ({})",
                common_unit(driven.iter().map(|&j| disturbances[j].unit.as_str()))
            ),
        ),
    };
    Figure {
        name: "road".into(),
        caption,
        panels: vec![Panel::linear(&title, "time (s)", &y_label, series)],
    }
}

/// A loop is shown again on the zoomed axes when its peak stays within this factor of the
/// passive car's.
const ZOOM_FACTOR: f64 = 3.0;

/// Seat heave, pitch and roll accelerations, all loops on shared axes; below each, when some
/// loop's peak exceeds `ZOOM_FACTOR` (3) times the passive one (the paper's designs on the
/// speed bump), the same axes with the passive car and the loops within that factor only,
/// which the others would flatten into lines at zero.
pub fn accelerations(derivation: &Derivation, sim: &Simulation) -> Option<Figure> {
    let coordinates = &derivation.model.coordinates;
    let mut panels = Vec::new();
    let comfort = [
        ("Seat heave acceleration", sim.comfort.seat),
        ("Pitch acceleration", sim.comfort.pitch),
        ("Roll acceleration", sim.comfort.roll),
    ];
    let shown: Vec<(String, usize)> = match &sim.settings.metrics {
        None => comfort
            .into_iter()
            .filter_map(|(what, index)| index.map(|i| (what.to_string(), i)))
            .collect(),
        Some(metrics) => {
            let mut shown: Vec<(String, usize)> = Vec::new();
            for m in metrics {
                if !matches!(
                    MetricTarget::of(m.kind),
                    MetricTarget::Coordinate | MetricTarget::TranslationalCoordinate
                ) {
                    continue;
                }
                if let Some(i) = coordinates.iter().position(|c| c.name == m.of)
                    && !shown.iter().any(|(_, j)| *j == i)
                {
                    // A coordinate `[simulation]` names as the seat, pitch or roll keeps
                    // that title.
                    let title = comfort
                        .iter()
                        .find(|(_, index)| *index == Some(i))
                        .map_or_else(
                            || format!("Acceleration of {}", m.of),
                            |(what, _)| what.to_string(),
                        );
                    shown.push((title, i));
                }
            }
            shown
        }
    };
    // Declared metrics of the seat, pitch and roll only: the same figure as the defaults'.
    let only_comfort = shown
        .iter()
        .all(|(_, i)| comfort.iter().any(|(_, c)| *c == Some(*i)));
    for (what, i) in shown {
        let unit = plotted(&per_second_squared(&coordinates[i].unit));
        let series: Vec<Series> = sim
            .loops
            .iter()
            .enumerate()
            .map(|(k, run)| Series {
                colour: Some(k),
                ..Series::new(
                    run.name.clone(),
                    run.response.time.clone(),
                    column(&run.response.acceleration, i, 1.0),
                )
            })
            .collect();
        let peak = |s: &Series| s.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let passive_peak = sim
            .loops
            .iter()
            .zip(&series)
            .find(|(run, _)| run.controller.is_none())
            .map(|(_, s)| peak(s));
        let title = format!("{what} (d²{}/dt²)", coordinates[i].name);
        let y_label = format!("acceleration ({unit})");
        let zoomed: Option<Vec<Series>> = passive_peak.and_then(|p| {
            let within: Vec<Series> = series
                .iter()
                .filter(|s| peak(s) <= ZOOM_FACTOR * p)
                .cloned()
                .collect();
            (within.len() < series.len() && p > 0.0).then_some(within)
        });
        panels.push(Panel::linear(&title, "time (s)", &y_label, series));
        if let Some(within) = zoomed {
            panels.push(Panel::linear(
                &format!("{title}, loops within {ZOOM_FACTOR}× the passive peak"),
                "time (s)",
                &y_label,
                within,
            ));
        }
    }
    (!panels.is_empty()).then(|| Figure {
        name: "accelerations".into(),
        caption: format!(
            "{}, passive vs controlled; where some loop's peak is more than three times the \
             passive one, a second panel shows the others on their own scale.",
            if only_comfort {
                "Seat heave, pitch and roll accelerations (cf. Fig. 3/4 of the paper)"
            } else {
                "The accelerations of the declared metrics"
            }
        ),
        panels,
    })
}

/// Actuator forces of each controlled loop, in kN (controls in N), else in the controls' units.
pub fn actuator_forces(derivation: &Derivation, sim: &Simulation) -> Option<Figure> {
    let names = &derivation.state_space.control_names;
    let controls = &derivation.model.controls;
    let (scale, y_label) = if controls.iter().all(|c| c.unit.trim() == "N") {
        (1e-3, "force (kN)".to_string())
    } else {
        (
            1.0,
            format!(
                "control ({})",
                common_unit(controls.iter().map(|c| c.unit.as_str()))
            ),
        )
    };
    let panels: Vec<Panel> = sim
        .loops
        .iter()
        .filter(|run| run.controller.is_some())
        .map(|run| {
            let series = names
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    Series::new(
                        name.clone(),
                        run.response.time.clone(),
                        column(&run.response.u, j, scale),
                    )
                })
                .collect();
            Panel::linear(
                &format!("Actuator forces, {}", run.name),
                "time (s)",
                &y_label,
                series,
            )
        })
        .collect();
    (!panels.is_empty() && !names.is_empty()).then(|| Figure {
        name: "actuator_forces".into(),
        caption: "Actuator forces of each controlled loop.".into(),
        panels,
    })
}

/// The travels to plot: the suspensions', or, with declared metrics, those they are about.
fn travels(derivation: &Derivation, sim: &Simulation) -> Vec<Extension> {
    let Some(metrics) = &sim.settings.metrics else {
        return Elements::of(derivation).suspensions;
    };
    let elements = &derivation.model.elements;
    let mut out: Vec<Extension> = Vec::new();
    for m in metrics {
        if MetricTarget::of(m.kind) != MetricTarget::Element || out.iter().any(|e| e.name == m.of) {
            continue;
        }
        let element = elements
            .iter()
            .find(|e| !e.is_damper && e.name == m.of)
            .or_else(|| elements.iter().find(|e| e.name == m.of));
        out.extend(element.map(|e| linear_form(derivation, e)));
    }
    out
}

/// Travel per suspension spring (or per declared travel metric), all loops on shared axes, in
/// mm for extensions in m, else in their unit.
pub fn suspension_travel(derivation: &Derivation, sim: &Simulation) -> Option<Figure> {
    let panels: Vec<Panel> = travels(derivation, sim)
        .iter()
        .map(|spring| {
            let (scale, y_label) = match spring.unit.as_str() {
                "m" => (1e3, "travel (mm)".to_string()),
                "" => (1.0, "travel".to_string()),
                unit => (1.0, format!("travel ({unit})")),
            };
            let series = sim
                .loops
                .iter()
                .map(|run| {
                    Series::new(
                        run.name.clone(),
                        run.response.time.clone(),
                        spring
                            .along(&run.response, sim.mapping.includes_rates)
                            .0
                            .iter()
                            .map(|v| v * scale)
                            .collect(),
                    )
                })
                .collect();
            Panel::linear(
                &format!("Suspension travel, {}", spring.name),
                "time (s)",
                &y_label,
                series,
            )
        })
        .collect();
    (!panels.is_empty()).then(|| Figure {
        name: "suspension_travel".into(),
        caption: "Travel (deviation of each element's extension from the static one)".into(),
        panels,
    })
}

/// σ_max of the disturbances (road heights) → seat heave acceleration over 0.1–100 Hz.
pub fn singular_value_plot(
    derivation: &Derivation,
    sim: &Simulation,
) -> Result<Option<Figure>, SimError> {
    let Some(seat) = sim.comfort.seat else {
        return Ok(None);
    };
    if sim.mapping.is_empty() {
        return Ok(None);
    }
    let frequencies = log_frequencies(0.1, 100.0, 400);
    let mut series = Vec::new();
    for run in &sim.loops {
        let sigma = singular_values(
            &run.closed_loop,
            &[seat],
            sim.mapping.includes_rates,
            &frequencies,
        )?;
        series.push(Series::new(run.name.clone(), frequencies.clone(), sigma));
    }
    let model = &derivation.model;
    let acceleration = plotted(&per_second_squared(&model.coordinates[seat].unit));
    let inputs = common_unit(model.disturbances.iter().map(|d| d.unit.as_str()));
    let (from, from_title) = match &sim.excitation {
        Excitation::Road(_) => ("the road heights (all wheels)", "road height"),
        Excitation::Step { .. } => ("the disturbances", "disturbances"),
    };
    Ok(Some(Figure {
        name: "singular_values".into(),
        caption: format!(
            "Largest singular value of the frequency response from {from} to the seat heave \
             acceleration d²{}/dt².",
            model.coordinates[seat].name
        ),
        panels: vec![Panel {
            title: format!("σ_max, {from_title} → seat heave acceleration"),
            x_label: "frequency (Hz)".into(),
            y_label: format!("σ_max (({acceleration})/{inputs})"),
            series,
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        }],
    }))
}
