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

use super::robust::{RobustError, RobustSynthesis, corners, derive_at, fault_modes_of};
use crate::control::Controller;
use crate::mechanics::Derivation;
use crate::sim::metrics::{self, LoopMetrics};
use crate::sim::{Integrator, ScenarioSettings};
use crate::spec::Spec;
use crate::spec::robust::RobustSettings;

/// The model at one vertex of the robust design.
#[derive(Debug, Clone)]
pub struct VertexModel {
    /// The vertex's name, as the design names it.
    pub name: String,
    /// The model there: re-derived at the corner, with the failed actuators' columns scaled.
    pub derivation: Derivation,
}

/// `nominal`'s `[synthesis.robust]`, its fault modes and the failed actuators' effectiveness.
fn fault_setup(
    nominal: &Derivation,
) -> Result<(&RobustSettings, Vec<Vec<usize>>, f64), RobustError> {
    let robust = nominal
        .synthesis
        .robust
        .as_ref()
        .ok_or(RobustError::NotDeclared)?;
    let (modes, effectiveness) = fault_modes_of(robust, &nominal.state_space.control_names);
    Ok((robust, modes, effectiveness))
}

/// Every vertex of `nominal`'s `[synthesis.robust]` (corners in the design's order, each with
/// its fault modes), named as in `result` (the design of the same spec).
pub fn vertex_models(
    spec: &Spec,
    nominal: &Derivation,
    result: &RobustSynthesis,
) -> Result<Vec<VertexModel>, RobustError> {
    let (robust, modes, effectiveness) = fault_setup(nominal)?;
    let mut models = Vec::new();
    let mut names = result.vertices.iter().map(|v| v.name.clone());
    for values in corners(&robust.parameters) {
        let corner = derive_at(spec, nominal, &values)?;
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

/// A vertex's name and its loops' metrics (passive, robust).
pub(crate) type VertexMetrics = (String, Vec<LoopMetrics>);

/// The robust closed loop's metrics at every vertex, worst per metric (module docs); the
/// loops' metrics per vertex (passive, robust) are returned too.
pub fn worst_case_metrics(
    vertices: &[VertexModel],
    controller: &Controller,
    settings: &ScenarioSettings,
) -> Result<(Vec<WorstCase>, Vec<VertexMetrics>), RobustError> {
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

/// Where an analysed plant lies in the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Place {
    /// A corner of the box (in a fault mode).
    Vertex,
    /// A point of the 3^k grid that is not a corner.
    Interior,
}

/// The nominal output feedback at one plant of the box.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutputFeedbackPoint {
    /// The plant's name (parameter values, failed actuators).
    pub name: String,
    /// A corner or a grid point.
    pub place: Place,
    /// Largest Re λ of the closed loop (certified).
    pub max_real: f64,
    /// Whether the closed loop is stable (max Re λ < 0).
    pub stable: bool,
    /// ‖T_zw‖∞ of the closed loop (w the road, z the robust design's weighted outputs);
    /// `None` when unstable.
    pub norm: Option<f64>,
    /// Each limit's exact worst-case peak over disturbances of energy ≤ E, in spec order;
    /// `None` when unstable or when the road reaches the signal directly through the
    /// controller's feedthrough (no finite peak).
    pub peaks: Vec<Option<f64>>,
}

/// The nominal realizable output feedback analysed over the robust design's box: at every
/// vertex (corner × fault mode) and on the 3^k grid. An analysis, not a guarantee: the
/// controller was designed for the nominal plant only, and nothing holds between the points.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutputFeedbackAnalysis {
    /// The limits' names and values, in spec order.
    pub limits: Vec<(String, f64)>,
    /// The energy bound E the peaks are for.
    pub energy: f64,
    /// Every plant analysed: the vertices in the design's order, then the interior points.
    pub points: Vec<OutputFeedbackPoint>,
}

impl OutputFeedbackAnalysis {
    /// Whether the closed loop is stable at every point analysed.
    pub fn stable_everywhere(&self) -> bool {
        self.points.iter().all(|p| p.stable)
    }

    /// The largest norm over the stable points, and where.
    pub fn worst_norm(&self) -> Option<(f64, &str)> {
        self.points
            .iter()
            .filter_map(|p| p.norm.map(|n| (n, p.name.as_str())))
            .max_by(|a, b| a.0.total_cmp(&b.0))
    }
}

/// Analyses the output feedback `controller` (ẋc = Ac xc + Bc y, u = Cc xc + Dc y, the
/// model's measured outputs) on the robust design's plants (module docs of
/// `synthesis/robust.rs`): at each point its closed loop with the plant's measurements
/// y = C_y x + D_yu u + D_yd w (the failed actuators' D_yu columns scaled; an actuator with a
/// bandwidth measured through its force state; the weights' filters unmeasured), certified
/// stability, ‖T_zw‖∞ by [`hinf_norm`](crate::control::hinf_norm::hinf_norm), and each
/// limit's worst-case peak for the design's energy bound `energy`. On `road = "velocity"`
/// the plant has the road filter's states z_r, which the controller does not see: the
/// sensors' road terms D_yh z_r + D_yr ż_r, ż_r = −a z_r + w, are (D_yh − a D_yr) z_r in C₂
/// and D_yr w in D₂₁.
pub fn output_feedback_over_box(
    spec: &Spec,
    nominal: &Derivation,
    controller: &Controller,
    energy: f64,
) -> Result<OutputFeedbackAnalysis, RobustError> {
    // On `road = "velocity"` the plant has the road filter's states (the heights under the
    // wheels): the sensors measure what they measure of them, the controller does not see
    // them.
    let road_pole = super::robust::road_pole(spec, nominal)?;
    use super::robust::{interior_points, robust_plant_at, vertex_name};
    let Controller::OutputFeedback { ac, bc, cc, dc } = controller else {
        return Err(RobustError::Setting {
            setting: crate::spec::synthesis::Setting::Robust,
            message: "the analysis over the box is of an output feedback; expected one".into(),
        });
    };
    let (robust, modes, effectiveness) = fault_setup(nominal)?;
    let controls = &nominal.state_space.control_names;
    let mut places: Vec<(Vec<(String, f64)>, Place)> = corners(&robust.parameters)
        .into_iter()
        .map(|v| (v, Place::Vertex))
        .collect();
    places.extend(
        interior_points(&robust.parameters)
            .into_iter()
            .map(|v| (v, Place::Interior)),
    );
    let mut points = Vec::new();
    let mut limits = Vec::new();
    for (values, place) in places {
        let d = derive_at(spec, nominal, &values)?;
        for mode in &modes {
            let (plant, peaks) = robust_plant_at(nominal, &d, mode, road_pole)?;
            if limits.is_empty() {
                limits = peaks.iter().map(|p| (p.name.clone(), p.limit)).collect();
            }
            let name = vertex_name(&values, mode, controls, effectiveness);
            points.push(analyse_point(
                &d,
                &plant,
                &peaks,
                mode,
                effectiveness,
                nominal,
                road_pole,
                (ac, bc, cc, dc),
                energy,
                name,
                place,
            )?);
        }
    }
    Ok(OutputFeedbackAnalysis {
        limits,
        energy,
        points,
    })
}

/// One point of [`output_feedback_over_box`].
#[allow(clippy::too_many_arguments)]
fn analyse_point(
    d: &Derivation,
    plant: &crate::control::GeneralizedPlant,
    peaks: &[crate::control::robust::PeakLimit],
    failed: &[usize],
    effectiveness: f64,
    nominal: &Derivation,
    road_pole: Option<f64>,
    (ac, bc, cc, dc): (
        &nalgebra::DMatrix<f64>,
        &nalgebra::DMatrix<f64>,
        &nalgebra::DMatrix<f64>,
        &nalgebra::DMatrix<f64>,
    ),
    energy: f64,
    name: String,
    place: Place,
) -> Result<OutputFeedbackPoint, RobustError> {
    use nalgebra::DMatrix;
    let measured = &d.state_space.measured;
    let (n, total, nu) = (d.state_space.a.nrows(), plant.nstates(), plant.ncontrols());
    let ny = measured.c.nrows();
    let road = plant.ndisturbances();
    let mut d_yu = measured.d_u.clone();
    for &a in failed {
        d_yu.column_mut(a).scale_mut(effectiveness);
    }
    let mut c2 = DMatrix::zeros(ny, total);
    c2.columns_mut(0, n).copy_from(&measured.c);
    // An actuator with a bandwidth is its force state: the sensors see the force, not the
    // command (the last states, in `actuator_bandwidth` order, as the design appends them).
    let actuators = super::robust::actuator_controls(nominal);
    let first = total - actuators.len();
    for (i, &j) in actuators.iter().enumerate() {
        c2.column_mut(first + i).copy_from(&d_yu.column(j));
        d_yu.column_mut(j).fill(0.0);
    }
    // The design's inputs may each drive several disturbances (`shared_inputs`).
    let inputs = super::robust::design_inputs(nominal);
    let heights = nominal.state_space.disturbance_displacements().len();
    let d21 = match road_pole {
        // w is the road heights (and their rates): D_yd on the design's inputs.
        None if inputs.len() != heights && !inputs.is_empty() => {
            let repeats = road / inputs.len();
            measured.d_w.columns(0, heights * repeats)
                * super::robust::sharing_matrix(&inputs, heights, repeats)
        }
        None => measured
            .d_w
            .columns(0, road.min(measured.d_w.ncols()))
            .into_owned(),
        // The heights z_r are states after the model's and their rates −a z_r + w: the
        // sensors' D_yh z_r + D_yr ż_r is (D_yh − a D_yr) z_r in C₂ and D_yr w in D₂₁, w the
        // filters' inputs (one per group of `shared_inputs`).
        Some(a) => {
            let d_h = measured.d_w.columns(0, heights).into_owned();
            let d_r = if d.state_space.includes_rates {
                measured.d_w.columns(heights, heights).into_owned()
            } else {
                DMatrix::zeros(ny, heights)
            };
            c2.columns_mut(n, heights).copy_from(&(&d_h - &d_r * a));
            d_r * super::robust::sharing_matrix(&inputs, heights, 1)
        }
    };
    let d21 = if d21.ncols() == road {
        d21
    } else {
        let mut padded = DMatrix::zeros(ny, road);
        padded.columns_mut(0, d21.ncols()).copy_from(&d21);
        padded
    };
    let of_plant = crate::control::OutputFeedbackPlant::new(
        plant.clone(),
        c2.clone(),
        d21.clone(),
        d_yu.clone(),
    )?;
    let cl = of_plant.closed_loop(ac, bc, cc, dc)?;
    let max_real =
        crate::control::design::certified_max_real(cl.a()).map_err(RobustError::Design)?;
    let stable = max_real < 0.0;
    if !stable {
        return Ok(OutputFeedbackPoint {
            name,
            place,
            max_real,
            stable,
            norm: None,
            peaks: vec![None; peaks.len()],
        });
    }
    let norm = crate::control::hinf_norm::hinf_norm(&cl)?.value;
    // u = ux x + uc xc + uw w, from the loop u = Cc xc + Dc (C₂ x + D₂₁ w + D₂₂ u).
    let r = crate::linalg::inverse_cofactor_or_lu(DMatrix::identity(nu, nu) - dc * &d_yu)
        .ok_or(crate::control::SystemError::IllPosedLoop)?;
    let (ux, uc, uw) = (&r * dc * &c2, &r * cc, &r * dc * &d21);
    let mut values = Vec::with_capacity(peaks.len());
    for p in peaks {
        let direct = &p.d * &uw;
        if direct.amax() != 0.0 {
            values.push(None);
            continue;
        }
        let row = nalgebra::stack![&p.c + &p.d * &ux, &p.d * &uc];
        values.push(Some(
            crate::control::robust::worst_case_peak(cl.a(), cl.b(), &row, energy)
                .map_err(RobustError::Design)?,
        ));
    }
    Ok(OutputFeedbackPoint {
        name,
        place,
        max_real,
        stable,
        norm: Some(norm),
        peaks: values,
    })
}
