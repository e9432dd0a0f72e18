//! Generalized plants for H∞ design, built from a derivation's state-space model
//!
//! ```text
//! ẋ = A x + B u + E w,   z_p = C_z x + D_zu u + D_zd w   (performance outputs of the spec),
//!                        y   = C_y x + D_yu u + D_yd w   (measured outputs of the spec),
//! ```
//!
//! in one of two formulations.
//!
//! # `paper` (Section 3 of the paper, eq. 24–28 and 38–40)
//!
//! w = the spec's disturbances (the road), z = C_z x for the performance outputs listed in
//! `[synthesis] paper_outputs` (default: all) — the state part only, as the paper writes
//! z = C_z x, with no feedthrough and no control weighting — and y = C_y x + D_yd w + D_yu u as
//! derived (the paper's Theorem 2 requires D_yd = D_yu = 0, which holds for the 8-DOF car's
//! sensors):
//!
//! ```text
//! B₁ = E,  B₂ = B,  C₁ = C_z,  D₁₁ = 0,  D₁₂ = 0,  C₂ = C_y,  D₂₁ = D_yd,  D₂₂ = D_yu.
//! ```
//!
//! # `realizable`
//!
//! Every performance output i with its true feedthrough and a weight W_i
//! (`[synthesis.output_weights]`, default 1; 0 leaves it out), a control-effort output ρ_j·u_j
//! for every control (`[synthesis.control_weights]`, required), and, for output feedback, sensor
//! noise: a measured output k with level σ_k > 0 (`[synthesis.sensor_noise]`) gets y_k += σ_k·v_k
//! with v_k a new disturbance. With W = diag(W_i), R = diag(ρ_j), N = [σ_k e_k]:
//!
//! ```text
//! w = [w_road; v],   z = [W z_p; R u],
//! B₁ = [E  0],   C₁ = [W C_z; 0],   D₁₁ = [W D_zd  0; 0  0],   D₁₂ = [W D_zu; R],
//! C₂ = C_y,      D₂₁ = [D_yd  N],   D₂₂ = D_yu.
//! ```
//!
//! With ρ > 0 D₁₂ has full column rank (the problem is regular for state feedback); with
//! σ_k > 0 for every measured output D₂₁ has full row rank (regular for output feedback).
//! Suspension travel or tyre deflection enter as further performance outputs with weights.

use nalgebra::DMatrix;
use thiserror::Error;

use crate::control::system::{GeneralizedPlant, OutputFeedbackPlant, SystemError};
use crate::mechanics::Derivation;
use crate::spec::SynthesisSettings;
use crate::spec::synthesis::Setting;

/// The two formulations of the H∞ problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Formulation {
    /// As the paper states it: z = C_z x, w = road, no control weighting.
    Paper,
    /// Weighted outputs with their feedthrough, control effort, sensor noise.
    Realizable,
}

impl Formulation {
    /// `"paper"` or `"realizable"`.
    pub fn name(self) -> &'static str {
        match self {
            Formulation::Paper => "paper",
            Formulation::Realizable => "realizable",
        }
    }
}

/// Errors in building a generalized plant.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlantError {
    /// The model has no control inputs.
    #[error(
        "the model has no controls; expected at least one [[controls]] entry to design a controller for"
    )]
    NoControls,
    /// No performance output enters the formulation.
    #[error(
        "no performance output enters the {formulation} formulation; expected at least one [[performance_outputs]] entry{hint}"
    )]
    NoPerformanceOutputs {
        /// The formulation's name.
        formulation: &'static str,
        /// What to change.
        hint: &'static str,
    },
    /// A settings entry names something the model does not have.
    #[error("`{name}` in {table} is not {what} of the model; expected one of: {known}")]
    UnknownName {
        /// The name.
        name: String,
        /// The settings table (or list).
        table: Setting,
        /// What it should be.
        what: &'static str,
        /// The names that exist.
        known: String,
    },
    /// The realizable formulation needs ρ > 0 for every control.
    #[error(
        "the realizable formulation needs a control weight for every control, but {missing} has none; expected `[synthesis.control_weights]` with e.g. `{example} = 1e-3` (weight ρ of the output ρ·u, in 1/unit of the control)"
    )]
    MissingControlWeight {
        /// The controls without a weight, comma-separated.
        missing: String,
        /// One of them, for the example.
        example: String,
    },
    /// A weight is not finite or has the wrong sign.
    #[error("`{name}` in {table} is {value}; expected a finite number {expected}")]
    BadWeight {
        /// The entry.
        name: String,
        /// The settings table (or list).
        table: Setting,
        /// Its value.
        value: f64,
        /// `> 0` or `≥ 0`.
        expected: &'static str,
    },
    /// Matrix dimensions (a bug).
    #[error(transparent)]
    System(#[from] SystemError),
}

impl PlantError {
    /// The `[synthesis]` setting the error is about, if it is about one.
    pub fn blames(&self) -> Option<Setting> {
        match self {
            PlantError::UnknownName { name, table, .. }
            | PlantError::BadWeight { name, table, .. } => Some(table.entry(name)),
            PlantError::MissingControlWeight { .. } => Some(Setting::ControlWeights(None)),
            PlantError::NoPerformanceOutputs { formulation, .. } => {
                Some(if *formulation == Formulation::Paper.name() {
                    Setting::PaperOutputs
                } else {
                    Setting::OutputWeights(None)
                })
            }
            PlantError::NoControls | PlantError::System(_) => None,
        }
    }
}

/// A generalized plant with the names of its signals.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedPlant {
    /// The formulation it was built for.
    pub formulation: Formulation,
    /// The matrices, unscaled.
    pub plant: OutputFeedbackPlant,
    /// State names (x).
    pub states: Vec<String>,
    /// Disturbance names (w): the spec's disturbances, then `noise_<output>` channels.
    pub disturbances: Vec<String>,
    /// Number of road (spec) disturbances at the start of w.
    pub road_disturbances: usize,
    /// Control names (u).
    pub controls: Vec<String>,
    /// Performance output names (z): spec outputs, then `effort_<control>` rows.
    pub performance: Vec<String>,
    /// The weight of each row of z (W_i, then ρ_j; 1 in the paper formulation).
    pub performance_weights: Vec<f64>,
    /// Measured output names (y).
    pub measured: Vec<String>,
    /// The spec's performance outputs selected for the paper formulation, as indices into
    /// the derivation's performance outputs (for reporting the physical accelerations).
    pub paper_outputs: Vec<usize>,
}

/// Indices of the paper's outputs in the derivation's performance outputs.
fn paper_output_indices(
    d: &Derivation,
    settings: &SynthesisSettings,
) -> Result<Vec<usize>, PlantError> {
    let names = &d.state_space.performance.names;
    match &settings.paper_outputs {
        None => Ok((0..names.len()).collect()),
        Some(list) => list
            .iter()
            .map(|n| {
                names
                    .iter()
                    .position(|m| m == n)
                    .ok_or_else(|| PlantError::UnknownName {
                        name: n.clone(),
                        table: Setting::PaperOutputs,
                        what: "a performance output",
                        known: names.join(", "),
                    })
            })
            .collect(),
    }
}

fn rows(m: &DMatrix<f64>, idx: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(idx.len(), m.ncols(), |i, j| m[(idx[i], j)])
}

/// Checks that every key of `map` is in `names`.
fn check_keys(
    map: &indexmap::IndexMap<String, f64>,
    names: &[String],
    table: Setting,
    what: &'static str,
    positive: bool,
) -> Result<(), PlantError> {
    for (k, &v) in map {
        if !names.contains(k) {
            return Err(PlantError::UnknownName {
                name: k.clone(),
                table: table.clone(),
                what,
                known: names.join(", "),
            });
        }
        let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
        if !ok {
            return Err(PlantError::BadWeight {
                name: k.clone(),
                table: table.clone(),
                value: v,
                expected: if positive { "> 0" } else { "≥ 0" },
            });
        }
    }
    Ok(())
}

/// The generalized plant of a formulation (see the module docs).
pub fn generalized_plant(
    d: &Derivation,
    formulation: Formulation,
    settings: &SynthesisSettings,
) -> Result<NamedPlant, PlantError> {
    match formulation {
        Formulation::Paper => paper_plant(d, settings),
        Formulation::Realizable => realizable_plant(d, settings),
    }
}

/// The `paper` formulation.
pub(crate) fn paper_plant(
    d: &Derivation,
    settings: &SynthesisSettings,
) -> Result<NamedPlant, PlantError> {
    let ss = &d.state_space;
    if ss.control_names.is_empty() {
        return Err(PlantError::NoControls);
    }
    let idx = paper_output_indices(d, settings)?;
    if idx.is_empty() {
        return Err(PlantError::NoPerformanceOutputs {
            formulation: "paper",
            hint: "",
        });
    }
    let n = ss.a.nrows();
    let (nu, nw) = (ss.b.ncols(), ss.e.ncols());
    let c1 = rows(&ss.performance.c, &idx);
    let nz = c1.nrows();
    let p = GeneralizedPlant::new(
        ss.a.clone(),
        ss.e.clone(),
        ss.b.clone(),
        c1,
        DMatrix::zeros(nz, nw),
        DMatrix::zeros(nz, nu),
    )?;
    let plant = OutputFeedbackPlant::new(
        p,
        ss.measured.c.clone(),
        ss.measured.d_w.clone(),
        ss.measured.d_u.clone(),
    )?;
    debug_assert_eq!(plant.plant().nstates(), n);
    Ok(NamedPlant {
        formulation: Formulation::Paper,
        plant,
        states: ss.state_names.clone(),
        disturbances: ss.disturbance_names.clone(),
        road_disturbances: nw,
        controls: ss.control_names.clone(),
        performance: idx
            .iter()
            .map(|&i| ss.performance.names[i].clone())
            .collect(),
        performance_weights: vec![1.0; idx.len()],
        measured: ss.measured.names.clone(),
        paper_outputs: idx,
    })
}

/// The `realizable` formulation.
pub(crate) fn realizable_plant(
    d: &Derivation,
    settings: &SynthesisSettings,
) -> Result<NamedPlant, PlantError> {
    let ss = &d.state_space;
    if ss.control_names.is_empty() {
        return Err(PlantError::NoControls);
    }
    let paper_outputs = paper_output_indices(d, settings)?;
    let perf = &ss.performance;
    check_keys(
        &settings.output_weights,
        &perf.names,
        Setting::OutputWeights(None),
        "a performance output",
        false,
    )?;
    check_keys(
        &settings.control_weights,
        &ss.control_names,
        Setting::ControlWeights(None),
        "a control",
        true,
    )?;
    check_keys(
        &settings.sensor_noise,
        &ss.measured.names,
        Setting::SensorNoise(None),
        "a measured output",
        false,
    )?;
    let missing: Vec<&String> = ss
        .control_names
        .iter()
        .filter(|c| !settings.control_weights.contains_key(*c))
        .collect();
    if let Some(first) = missing.first() {
        return Err(PlantError::MissingControlWeight {
            missing: missing
                .iter()
                .map(|c| format!("`{c}`"))
                .collect::<Vec<_>>()
                .join(", "),
            example: (*first).clone(),
        });
    }
    let outputs: Vec<(usize, f64)> = perf
        .names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            (
                i,
                settings
                    .output_weights
                    .get(name)
                    .copied()
                    .unwrap_or(crate::spec::synthesis::DEFAULT_OUTPUT_WEIGHT),
            )
        })
        .filter(|&(_, w)| w > 0.0)
        .collect();
    if outputs.is_empty() {
        return Err(PlantError::NoPerformanceOutputs {
            formulation: "realizable",
            hint: " with a weight > 0 in [synthesis.output_weights]",
        });
    }
    let noise: Vec<(usize, f64)> = ss
        .measured
        .names
        .iter()
        .enumerate()
        .filter_map(|(k, name)| {
            settings
                .sensor_noise
                .get(name)
                .copied()
                .filter(|&s| s > 0.0)
                .map(|s| (k, s))
        })
        .collect();

    let n = ss.a.nrows();
    let (nu, nwr, ny) = (ss.b.ncols(), ss.e.ncols(), ss.measured.c.nrows());
    let (nzp, nv) = (outputs.len(), noise.len());
    let (nw, nz) = (nwr + nv, nzp + nu);
    let mut b1 = DMatrix::zeros(n, nw);
    b1.columns_mut(0, nwr).copy_from(&ss.e);
    let mut c1 = DMatrix::zeros(nz, n);
    let mut d11 = DMatrix::zeros(nz, nw);
    let mut d12 = DMatrix::zeros(nz, nu);
    let mut names = Vec::with_capacity(nz);
    let mut weights = Vec::with_capacity(nz);
    for (row, &(i, w)) in outputs.iter().enumerate() {
        c1.row_mut(row).copy_from(&(perf.c.row(i) * w));
        d12.row_mut(row).copy_from(&(perf.d_u.row(i) * w));
        for j in 0..nwr {
            d11[(row, j)] = perf.d_w[(i, j)] * w;
        }
        names.push(perf.names[i].clone());
        weights.push(w);
    }
    for (j, control) in ss.control_names.iter().enumerate() {
        let rho = settings.control_weights[control];
        d12[(nzp + j, j)] = rho;
        names.push(format!("effort_{control}"));
        weights.push(rho);
    }
    let mut d21 = DMatrix::zeros(ny, nw);
    d21.columns_mut(0, nwr).copy_from(&ss.measured.d_w);
    let mut disturbances = ss.disturbance_names.clone();
    for (col, &(k, sigma)) in noise.iter().enumerate() {
        d21[(k, nwr + col)] = sigma;
        disturbances.push(format!("noise_{}", ss.measured.names[k]));
    }
    let p = GeneralizedPlant::new(ss.a.clone(), b1, ss.b.clone(), c1, d11, d12)?;
    let plant = OutputFeedbackPlant::new(p, ss.measured.c.clone(), d21, ss.measured.d_u.clone())?;
    Ok(NamedPlant {
        formulation: Formulation::Realizable,
        plant,
        states: ss.state_names.clone(),
        disturbances,
        road_disturbances: nwr,
        controls: ss.control_names.clone(),
        performance: names,
        performance_weights: weights,
        measured: ss.measured.names.clone(),
        paper_outputs,
    })
}

/// The physical outputs of the paper's choice with their true feedthrough, from the road
/// inputs: (C_z, D_zu, D_zd) rows of `plant.paper_outputs`, for reporting designs on one common
/// measure (the paper's z = C_z x leaves out D_zu·u, the actuator's own contribution).
pub(crate) fn physical_outputs(
    d: &Derivation,
    plant: &NamedPlant,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let perf = &d.state_space.performance;
    let idx = &plant.paper_outputs;
    (
        rows(&perf.c, idx),
        rows(&perf.d_u, idx),
        rows(&perf.d_w, idx),
    )
}
