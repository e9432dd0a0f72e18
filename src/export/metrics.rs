//! The simulation's document: `simulate --json` and `build`'s `metrics.json`: the scenario,
//! where each input of the model comes from, the comfort coordinates, the metrics table and
//! the metrics of each loop.

use crate::mechanics::Derivation;
use crate::sim::metrics::{self, MetricsTable};
use crate::sim::{InputSource, Integrator, Simulation};
use serde_json::json;

/// The JSON document of a simulation and its metrics.
pub fn metrics_json(
    derivation: &Derivation,
    simulation: &Simulation,
    table: &MetricsTable,
    loops: &[metrics::LoopMetrics],
) -> serde_json::Value {
    let s = &simulation.settings;
    let coordinate = |i: Option<usize>| i.map(|i| derivation.model.coordinates[i].name.clone());
    json!({
        "model": derivation.model.name,
        "operating_point": derivation.declared_point_name(),
        "scenario": {
            "kind": s.kind.label(),
            "description": simulation.excitation.describe(),
            "speed": s.speed,
            "wheelbase": s.wheelbase,
            "duration": simulation.grid.duration,
            "time_step": simulation.grid.step,
            "seed": s.seed,
            "integrator": match simulation.integrator {
                Integrator::Linear => "linear model, exact discretization",
                Integrator::Nonlinear => "full equations of motion, RK4",
            },
        },
        "inputs": simulation.mapping.sources.iter().map(|(name, source)| match source {
            InputSource::Road(point) => json!({
                "name": name,
                "source": "road",
                "behind_front_axle": point.behind,
                "track": match point.side {
                    crate::sim::road::Side::Left => "left",
                    crate::sim::road::Side::Right => "right",
                },
            }),
            InputSource::Step(value) => json!({ "name": name, "source": "step", "value": value }),
            InputSource::Zero => json!({ "name": name, "source": "held at 0" }),
        }).collect::<Vec<_>>(),
        "comfort_coordinates": {
            "seat": coordinate(simulation.comfort.seat),
            "pitch": coordinate(simulation.comfort.pitch),
            "roll": coordinate(simulation.comfort.roll),
        },
        "loops": table.loops,
        "table": table.rows,
        "per_loop": loops,
    })
}

/// `build`'s `metrics.json` with a robust design: [`metrics_json`] of the table with the
/// robust loop's worst case over its vertices (`table` from
/// [`MetricsTable::with_worst_case`]), then `"robust_worst_case"`, the metric and vertex of
/// each worst case.
pub fn metrics_with_worst_case_json(
    derivation: &Derivation,
    simulation: &Simulation,
    table: &MetricsTable,
    loops: &[metrics::LoopMetrics],
    worst: &[crate::synthesis::robust_analysis::WorstCase],
) -> serde_json::Value {
    let mut document = metrics_json(derivation, simulation, table, loops);
    document["robust_worst_case"] = json!(worst);
    document
}
