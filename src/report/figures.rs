//! The figures of a simulation, as [`Figure`]s: the road input (like the paper's Fig. 2), the
//! seat heave, pitch and roll accelerations of every loop on shared axes (Fig. 3/4), actuator
//! forces, suspension travel, and σ_max of the road → seat-acceleration response.

use super::plot::{Figure, Panel, Scale, Series};
use crate::mechanics::Derivation;
use crate::sim::frequency::{log_frequencies, singular_values};
use crate::sim::metrics::Elements;
use crate::sim::{SimError, Simulation};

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

/// Road height under each wheel.
pub fn road(derivation: &Derivation, sim: &Simulation) -> Figure {
    let time = &sim.loops[0].response.time;
    let w = &sim.loops[0].response.w;
    let series = sim
        .mapping
        .wheels
        .iter()
        .enumerate()
        .map(|(j, (name, wheel))| Series {
            // Right-track wheels dashed: on a bump across the road they cover the left ones.
            dashed: wheel.side == crate::sim::road::Side::Right,
            ..Series::new(format!("{name} ({wheel})"), time.clone(), column(w, j, 1.0))
        })
        .collect();
    Figure {
        name: "road".into(),
        caption: format!(
            "Road input of `{}`: {}; rear wheels delayed by wheelbase / speed.",
            derivation.model.name,
            sim.road.describe()
        ),
        panels: vec![Panel::linear(
            "Road displacement under each wheel",
            "time (s)",
            "road height (m)",
            series,
        )],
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
    for (what, index, unit) in [
        ("Seat heave acceleration", sim.comfort.seat, "m/s²"),
        ("Pitch acceleration", sim.comfort.pitch, "rad/s²"),
        ("Roll acceleration", sim.comfort.roll, "rad/s²"),
    ] {
        let Some(i) = index else { continue };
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
        caption: "Seat heave, pitch and roll accelerations, passive vs controlled (cf. Fig. 3/4 \
                  of the paper); where some loop's peak is more than three times the passive \
                  one, a second panel shows the others on their own scale."
            .into(),
        panels,
    })
}

/// Actuator forces of each controlled loop, in kN.
pub fn actuator_forces(derivation: &Derivation, sim: &Simulation) -> Option<Figure> {
    let names = &derivation.state_space.control_names;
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
                        column(&run.response.u, j, 1e-3),
                    )
                })
                .collect();
            Panel::linear(
                &format!("Actuator forces, {}", run.name),
                "time (s)",
                "force (kN)",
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

/// Suspension travel per suspension spring, all loops on shared axes, in mm.
pub fn suspension_travel(derivation: &Derivation, sim: &Simulation) -> Option<Figure> {
    let elements = Elements::of(derivation);
    let panels: Vec<Panel> = elements
        .suspensions
        .iter()
        .map(|spring| {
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
                            .map(|v| v * 1e3)
                            .collect(),
                    )
                })
                .collect();
            Panel::linear(
                &format!("Suspension travel, {}", spring.name),
                "time (s)",
                "travel (mm)",
                series,
            )
        })
        .collect();
    (!panels.is_empty()).then(|| Figure {
        name: "suspension_travel".into(),
        caption: "Suspension travel (deviation of each suspension spring's extension from the \
                  static one)."
            .into(),
        panels,
    })
}

/// σ_max of road heights → seat heave acceleration over 0.1–100 Hz.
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
    Ok(Some(Figure {
        name: "singular_values".into(),
        caption: format!(
            "Largest singular value of the frequency response from the road heights (all \
             wheels) to the seat heave acceleration d²{}/dt².",
            derivation.model.coordinates[seat].name
        ),
        panels: vec![Panel {
            title: "σ_max, road height → seat heave acceleration".into(),
            x_label: "frequency (Hz)".into(),
            y_label: "σ_max ((m/s²)/m)".into(),
            series,
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        }],
    }))
}
