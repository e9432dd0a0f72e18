//! The robust and constrained state feedback of a spec's `[synthesis.robust]`: the glue
//! between the spec (parameter box, fault modes, limits, weights) and the numerics of
//! [`crate::control::robust`].
//!
//! # The vertices
//!
//! The model is re-derived at every corner of the parameter box ([`derive_with_parameters`]:
//! the spec's values replaced, every phase run again, about the same operating point as the
//! nominal derivation). At each corner the plant is the realizable formulation's
//! ([`super::plant`]) with the robust `output_weights` overrides, its road columns only (the
//! sensor-noise channels do not reach a state feedback), and for each fault mode
//! ([`crate::control::robust::fault_modes`]) the failed actuators' columns of B₂ and D₁₂ scaled
//! by their `effectiveness` (not in the `effort_*` rows: the command is what it was). Then the
//! frequency weights are added by state augmentation ([`crate::control::weighting`]): W_k on
//! each output of `wk`, and a first-order actuator on each control of `actuator_bandwidth`,
//! whose command is weighed by the control's ρ. The corners are 2^k in spec order (the first
//! parameter varying slowest), each with the fault modes in the order of `fault_modes`.
//!
//! # The limits
//!
//! Each limit is a row z = c x + d u of the same augmented plant: a performance output (C_z,
//! D_zu rows, its D_zu columns scaled by a fault like the plant's), a suspension travel (the
//! linear form of its extension about the operating point), a tyre's dynamic load k δe + c δė
//! over its static load, or a control (the actuator's force state when it has a bandwidth). A
//! signal the road reaches directly (D_zd ≠ 0, e.g. a tyre deflection when w is the road
//! height) has no finite peak over disturbances of bounded energy and is refused.
//!
//! # The road
//!
//! With `road = "height"` (the default) w is the model's road heights. A signal the road
//! reaches directly then has no finite peak, and a tyre's load is such a signal. With
//! `road = "velocity"` each road height is the state of ISO 8608's first-order road,
//! ż_r = −a z_r + w, a = 2π n₀ v (n₀ `cutoff_wavenumber`, v the `[simulation]` speed), and w,
//! in m/s, is the road's velocity above the cut-off (Chen & Guo 2005; Gao, Lam & Wang 2006
//! take the road velocity as the disturbance). Pure integrators (a = 0) would leave the
//! heights an uncontrollable marginal mode, for which no Lyapunov matrix exists, and on a
//! four-wheel car a road warp of bounded-energy velocity would give an unbounded static
//! deflection; the filter's pole a is stable, and must be faster than the decay rate (the
//! one Lyapunov matrix proves the rate for the filter's states too). The filter's states
//! follow the model's (`road_<disturbance>`); the model's rate inputs, if it takes them,
//! become −a z_r + w, so only a signal of the rates (a tyre damper's force) keeps w in it
//! directly.
//!
//! # Shared inputs
//!
//! `shared_inputs` lists groups of disturbances that are one input of the design: the
//! plant's disturbance columns (B₁, D₁₁; per block of heights and of rates) are summed per
//! group ([`share_inputs`]), the inputs in the order of each group's first member, so that
//! one w drives every member alike. A car's four independent road inputs let a disturbance of
//! bounded energy put all of it into the road's warp, which a rigid body cannot follow
//! (README, "The 8-DOF goal"); one input per axle leaves heave and pitch inputs only. The
//! bump must drive every member of a group alike for its energy and check to be of an input
//! the design has; a road scenario's samples are each group's mean.
//!
//! # The energy bound
//!
//! `energy = E`, or `energy_from = "bump"`: the energy of the very input the simulator feeds
//! for the speed breaker. It holds w(t_k) over [t_k, t_k+1) (exact zero-order-hold
//! discretization, [`crate::sim::response`]), so that input's ∫wᵀw dt is exactly
//! Σ_k |w(t_k)|² h over every step but the last sample's; the bump is then a disturbance the
//! guarantee covers, and its simulated peaks must stay below the guaranteed ones. With the
//! road filter the bound is on the filter's input: the w_k held over each step that makes the
//! filter, discretized exactly, pass through the bump's heights at every sample,
//! w_k = (z_{k+1} − e^{−ah} z_k)/g with g = (1 − e^{−ah})/a, and E = Σ_k |w_k|² h; the design's
//! own bump check simulates that w_k (between samples its road follows the filter, not the
//! simulator's held heights: the two differ by O(h)).
//!
//! # Verification (each promise independently of the LMI solver)
//!
//! * At every vertex: stability (decay rate), ‖T_zw‖∞ ≤ γ and each limit's exact worst-case
//!   peak ≤ limit (inside [`robust_state_feedback`]).
//! * Inside the box: the 3^k grid of each parameter at min, middle and max (the points that
//!   are not corners), in every fault mode: ‖T_zw‖∞ ≤ γ and worst-case peaks ≤ limits. The
//!   vertices' argument covers the box only where the model is affine in the parameters (a
//!   mass enters A through 1/m), so this is a check, not a proof.
//! * In time: the closed loop of every vertex simulated on the bump with the simulator's
//!   discretization; each limit's simulated peak, ≤ its guaranteed peak when the bump's energy
//!   is within the bound. On a road scenario (`[simulation] scenario = "iso8608:X"`) the peaks
//!   are reported, not promised (a random road over seconds has far more energy than a bound
//!   that keeps limits).
//! * Comfort: each output of `wk` and `comfort_reduction`, W_k-weighted, its RMS with the
//!   exported controller against the passive car's at every vertex on the bump (and the ISO
//!   road); a `comfort_reduction` not reached at a vertex is a broken promise
//!   ([`super::robust_comfort`]).
//!
//! With `limits_proof = "per_vertex"` the LMIs may hold the limits raised (where one
//! Lyapunov matrix cannot prove the declared ones together; [`crate::control::robust`],
//! "Limits per vertex"); every check above is then against the declared limits, and the
//! report says what proves them ([`RobustSynthesis::limits_proof`]).
//!
//! A promise not kept is an error naming it ([`RobustError::Promise`]; a comfort promise
//! [`RobustError::ComfortPromise`], with every vertex's figures).

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use super::plant::{PlantError, realizable_plant};
use super::robust_comfort::{ComfortCheck, comfort_checks};
use crate::control::design::DesignError;
use crate::control::hinf_norm::{HinfError, hinf_norm};
use crate::control::robust::{
    LimitsProof, PeakLimit, RobustDesign, RobustOptions, Vertex, actuator_fault, fault_modes,
    robust_state_feedback, worst_case_peak,
};
use crate::control::system::{GeneralizedPlant, StateSpace, SystemError};
use crate::control::weighting::{actuator_bandwidth, weight_output};
use crate::mechanics::{Derivation, ModelError};
use crate::sim::iso2631::Weighting;
use crate::sim::metrics::Elements;
use crate::sim::response::disturbance_input;
use crate::sim::scenario::{ScenarioKind, ScenarioSettings, input_mapping};
use crate::sim::{SimError, discretize};
use crate::spec::Spec;
use crate::spec::robust::{EnergyBound, LimitTarget, RobustSettings};
use crate::spec::synthesis::{Setting, SynthesisSettings};

/// Errors of [`robust_design`].
#[derive(Debug, Error)]
pub enum RobustError {
    /// The spec has no `[synthesis.robust]`.
    #[error("the spec has no [synthesis.robust]; expected one to design a robust controller")]
    NotDeclared,
    /// The model could not be re-derived at a corner of the box.
    #[error("re-deriving the model with {at}: {source}")]
    Model {
        /// The parameter values.
        at: String,
        /// Why.
        source: ModelError,
    },
    /// The plant could not be built.
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// A setting of `[synthesis.robust]` does not fit the model.
    #[error("{message}")]
    Setting {
        /// What it blames.
        setting: Setting,
        /// What is wrong; expected what.
        message: String,
    },
    /// The design failed (infeasible, solver, or a promise the final gain does not keep at a
    /// vertex).
    #[error("{0}")]
    Design(#[from] DesignError),
    /// A promise that fails where the solver did not look: inside the box, or in time.
    #[error("{message}")]
    Promise {
        /// The setting whose promise fails.
        setting: Setting,
        /// Which promise, where, by how much.
        message: String,
    },
    /// A comfort promise (`comfort_reduction`) the verified design does not keep at some
    /// vertex on some scenario: each broken one (output and scenario) with every vertex's
    /// figures as a table ([`ComfortCheck::broken_promise_text`]).
    #[error("{}", super::robust_comfort::broken_promises_text(checks))]
    ComfortPromise {
        /// Every comfort check of the design, as [`RobustSynthesis::comfort`] would hold them,
        /// the passing ones too; at least one is broken ([`ComfortCheck::is_broken`]).
        checks: Vec<ComfortCheck>,
    },
    /// A norm could not be computed.
    #[error(transparent)]
    Hinf(#[from] HinfError),
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Matrix dimensions (a bug).
    #[error(transparent)]
    System(#[from] SystemError),
}

impl RobustError {
    /// The setting the error points at, if one explains it.
    pub fn blames(&self) -> Option<Setting> {
        match self {
            RobustError::Plant(p) => p.blames(),
            RobustError::Setting { setting, .. } | RobustError::Promise { setting, .. } => {
                Some(setting.clone())
            }
            RobustError::ComfortPromise { checks } => checks
                .iter()
                .find(|c| c.is_broken())
                .map(|c| Setting::RobustComfort(c.output.clone())),
            RobustError::Design(DesignError::RequirementNotMet { .. })
            | RobustError::Design(DesignError::Unsupported(_))
            | RobustError::Design(DesignError::Lmi(_)) => Some(Setting::Robust),
            _ => None,
        }
    }

    /// Where the user looks for the error's cause, as messages name it: the
    /// `[synthesis.robust]` setting it blames (`FILE:LINE:COLUMN`), else the spec file.
    pub fn place(&self, spec: &std::path::Path, settings: &SynthesisSettings) -> String {
        match self.blames().and_then(|s| settings.locations.of(&s)) {
            Some(location) => location.to_string(),
            None => spec.display().to_string(),
        }
    }

    /// Whether the spec explains the error (rather than a numerical failure).
    pub fn is_input_error(&self) -> bool {
        match self {
            RobustError::NotDeclared
            | RobustError::Setting { .. }
            | RobustError::Promise { .. }
            | RobustError::ComfortPromise { .. }
            | RobustError::Model { .. } => true,
            RobustError::Plant(p) => !matches!(p, PlantError::System(_)),
            RobustError::Design(e) => matches!(
                e,
                DesignError::RequirementNotMet { .. }
                    | DesignError::Lmi(crate::control::LmiError::Infeasible { .. })
                    | DesignError::Unsupported(_)
                    | DesignError::InvalidOption(_)
            ),
            _ => false,
        }
    }
}

/// One limit, checked at one vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCheck {
    /// The signal, as reports name it.
    pub name: String,
    /// The limit.
    pub limit: f64,
    /// The exact worst case over every disturbance of energy at most the bound.
    pub guaranteed: f64,
    /// The peak simulated on the bump (`None` if the bump drives no input of the model).
    pub bump_peak: Option<f64>,
    /// The peak simulated on the spec's road scenario, if it declares one.
    pub road_peak: Option<f64>,
}

impl LimitCheck {
    /// Whether the limit holds: its guarantee, and on the bump when the bump is within the
    /// energy bound `energy` (`bump_energy` its own).
    pub fn passes(&self, energy: f64, bump_energy: Option<f64>) -> bool {
        let on_bump = match (self.bump_peak, bump_energy) {
            (Some(peak), Some(e)) if e <= energy => peak <= self.limit,
            _ => true,
        };
        self.guaranteed <= self.limit && on_bump
    }
}

/// One vertex of the design, verified.
#[derive(Debug, Clone, PartialEq)]
pub struct VertexReport {
    /// Its name: the parameter values and the failed actuators.
    pub name: String,
    /// ‖T_zw‖∞ of its closed loop.
    pub closed_loop_norm: f64,
    /// ‖T_zw‖∞ of the passive plant (u = 0) there.
    pub passive_norm: f64,
    /// Largest Re λ of its closed loop.
    pub max_real: f64,
    /// Each limit, in spec order.
    pub limits: Vec<LimitCheck>,
}

/// The check inside the parameter box.
#[derive(Debug, Clone, PartialEq)]
pub struct InteriorCheck {
    /// How many plants were checked (grid points that are not corners, times fault modes).
    pub plants: usize,
    /// The largest ‖T_zw‖∞ among them, and where.
    pub worst_norm: Option<(f64, String)>,
    /// The largest worst-case peak of each limit relative to the limit, and where.
    pub worst_limit_ratio: Option<(f64, String)>,
}

/// A verified robust design and its report.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSynthesis {
    /// The design: K (in the augmented plant's states), γ, and the solver's view.
    pub design: RobustDesign,
    /// The state names of the augmented plant (the model's, then the filters').
    pub states: Vec<String>,
    /// The energy bound E used.
    pub energy: f64,
    /// Where E comes from (`energy` or the scenario).
    pub energy_source: String,
    /// The energy of the bump's w(t) (`None` if the bump drives no input of the model).
    pub bump_energy: Option<f64>,
    /// The road scenario the road peaks are of, if any.
    pub road: Option<String>,
    /// The pole a (rad/s) of the road filter ż_r = −a z_r + w of `road = "velocity"`, whose
    /// input is then w; `None`: w is the road heights.
    pub road_pole: Option<f64>,
    /// Every vertex.
    pub vertices: Vec<VertexReport>,
    /// Inside the box.
    pub interior: InteriorCheck,
    /// The W_k-weighted RMS of each comfort output against the passive car at every vertex,
    /// per scenario, with its promise ([`ComfortCheck`](super::ComfortCheck)); empty without one.
    pub comfort: Vec<ComfortCheck>,
    /// Wall time of the solves, s.
    pub solve_time: f64,
}

impl RobustSynthesis {
    /// What proves the design's limits, as the reports say it (`None` without limits): the
    /// common Lyapunov matrix on the hull of the vertices, with how far phase 1 says the
    /// limits could be lowered together; or, with `limits_proof = "per_vertex"` where that
    /// matrix cannot prove them, each vertex's and grid point's own closed loop.
    pub fn limits_proof(&self) -> Option<String> {
        if self.vertices.first().is_none_or(|v| v.limits.is_empty()) {
            return None;
        }
        let d = &self.design;
        Some(match (d.limits_raised, d.limits_factor) {
            (Some(raised), factor) => format!(
                "the declared limits are verified on each vertex's and grid point's own closed \
                 loop (limits_proof = \"per_vertex\"); the one Lyapunov matrix of the LMIs \
                 proves them only raised by {raised:.4}{}, so between the vertices and grid \
                 points nothing is proved below that",
                factor.map_or(String::new(), |f| format!(
                    " (2 % above {f:.4}, the least factor it proves them with)"
                )),
            ),
            (None, Some(factor)) => format!(
                "the one Lyapunov matrix of the LMIs proves every limit on the hull of the \
                 vertices' data; at some H∞ level it would prove them all scaled by {factor:.4}"
            ),
            (None, None) => "the one Lyapunov matrix of the LMIs proves every limit on the hull \
                             of the vertices' data"
                .to_string(),
        })
    }
}

/// The spec with the given parameter values, derived again about the operating point the
/// nominal derivation `nominal` is about.
pub fn derive_with_parameters(
    spec: &Spec,
    nominal: &Derivation,
    values: &[(String, f64)],
) -> Result<Derivation, ModelError> {
    let mut changed = spec.clone();
    for (name, value) in values {
        if let Some((_, p)) = changed
            .file
            .parameters
            .iter_mut()
            .find(|(k, _)| k.get_ref() == name)
        {
            *p.value.get_mut() = *value;
        }
    }
    let choice = nominal
        .declares_operating_points
        .then(|| nominal.selected_point().name().to_string());
    Derivation::at_operating_point(&changed, choice.as_deref())
}

/// The parameter values of the 2^k corners of the box, the first parameter varying slowest.
pub(crate) fn corners(box_: &[(String, f64, f64)]) -> Vec<Vec<(String, f64)>> {
    grid(box_, &[0.0, 1.0])
}

/// The points of a grid with the given fractions of each range (0: min, 1: max).
fn grid(box_: &[(String, f64, f64)], fractions: &[f64]) -> Vec<Vec<(String, f64)>> {
    let mut points = vec![Vec::new()];
    for (name, min, max) in box_ {
        points = points
            .into_iter()
            .flat_map(|p| {
                fractions.iter().map(move |&f| {
                    let mut q: Vec<(String, f64)> = p.clone();
                    // The ends exactly (min + 1·(max − min) may round off max): corners are
                    // told from interior points by equality.
                    let value = match f {
                        0.0 => *min,
                        1.0 => *max,
                        _ => min + f * (max - min),
                    };
                    q.push((name.clone(), value));
                    q
                })
            })
            .collect();
    }
    points
}

/// The robust plant at one derivation and fault mode, with its limits, and the names of its
/// states.
struct BuiltVertex {
    plant: GeneralizedPlant,
    peaks: Vec<PeakLimit>,
    states: Vec<String>,
}

/// What every vertex shares: the settings, resolved.
struct Recipe<'a> {
    settings: SynthesisSettings,
    robust: &'a RobustSettings,
    /// The pole a = 2π n₀ v (rad/s) of the road filter of `road = "velocity"`.
    road_pole: Option<f64>,
    /// The design's inputs as groups of the model's disturbances ([`input_groups`]).
    inputs: Vec<Vec<usize>>,
}

impl<'a> Recipe<'a> {
    /// The recipe of `nominal`'s `[synthesis.robust]` (`robust`, with the vertices' synthesis
    /// `settings`, [`robust_settings`]) and its road filter's pole.
    fn new(
        nominal: &Derivation,
        robust: &'a RobustSettings,
        settings: SynthesisSettings,
        road_pole: Option<f64>,
    ) -> Recipe<'a> {
        Recipe {
            settings,
            robust,
            road_pole,
            inputs: input_groups(robust, nominal.state_space.disturbance_displacements()),
        }
    }

    /// The plant of `d` with the actuators `failed` (indices of controls), weighted.
    fn vertex(&self, d: &Derivation, failed: &[usize]) -> Result<BuiltVertex, RobustError> {
        let named = realizable_plant(d, &self.settings)?;
        let full = named.plant.plant();
        let road = named.road_disturbances;
        let ss = &d.state_space;
        let (n, nu) = (full.nstates(), full.ncontrols());
        let plant = GeneralizedPlant::new(
            full.a().clone(),
            full.b1().columns(0, road).into_owned(),
            full.b2().clone(),
            full.c1().clone(),
            full.d11().columns(0, road).into_owned(),
            full.d12().clone(),
        )?;
        let heights = ss.disturbance_displacements().len();
        let plant = match self.road_pole {
            Some(a) => road_filter(&plant, heights, ss.includes_rates, a)?,
            None => plant,
        };
        let plant = share_inputs(&plant, &self.inputs, heights)?;
        if let Some(row) = (0..plant.nperformance()).find(|&r| plant.d11().row(r).amax() != 0.0) {
            let name = &named.performance[row];
            return Err(RobustError::Setting {
                setting: Setting::Robust,
                message: format!(
                    "the road reaches performance output `{name}` directly (D₁₁ ≠ 0), and the \
                     robust design needs D₁₁ = 0; expected `{name} = 0` in `output_weights` of \
                     [synthesis.robust]"
                ),
            });
        }
        // The rows ρ·u, which a fault leaves as they are (the command is unchanged).
        let effort: Vec<usize> = (plant.nperformance() - nu..plant.nperformance()).collect();
        let effectiveness = self.robust.faults.as_ref().map_or(0.0, |f| f.effectiveness);
        let mut plant = plant;
        for &a in failed {
            plant = actuator_fault(&plant, a, effectiveness, &effort)?;
        }
        let mut peaks = self.limits(d, failed, effectiveness)?;
        let mut states = ss.state_names.clone();
        debug_assert_eq!(states.len(), n);
        if self.road_pole.is_some() {
            states.extend(
                ss.disturbance_displacements()
                    .iter()
                    .map(|w| format!("road_{w}")),
            );
        }
        for output in &self.robust.wk {
            let row = named
                .performance
                .iter()
                .position(|p| p == output)
                .ok_or_else(|| RobustError::Setting {
                    setting: Setting::Robust,
                    message: format!(
                        "`{output}` of `wk` in [synthesis.robust] is not in the robust design \
                         (its weight is 0); expected a weight > 0"
                    ),
                })?;
            let filter = balanced_wk()?;
            plant = weight_output(&plant, row, &filter)?;
            for p in &mut peaks {
                p.c = nalgebra::stack![p.c, DMatrix::zeros(1, filter.nstates())];
            }
            states.extend((1..=filter.nstates()).map(|i| format!("wk_{output}_{i}")));
        }
        for (control, &omega) in &self.robust.actuator_bandwidth {
            let j = control_index(ss, control);
            let rho = self.settings.control_weights[control];
            plant = actuator_bandwidth(&plant, j, omega, rho)?;
            for p in &mut peaks {
                let dj = p.d[(0, j)];
                p.c = nalgebra::stack![p.c, DMatrix::from_element(1, 1, dj)];
                p.d[(0, j)] = 0.0;
            }
            states.push(format!("actuator_{control}"));
        }
        Ok(BuiltVertex {
            plant,
            peaks,
            states,
        })
    }

    /// The limits as rows c x + d u of the model's state space (before any weight).
    fn limits(
        &self,
        d: &Derivation,
        failed: &[usize],
        effectiveness: f64,
    ) -> Result<Vec<PeakLimit>, RobustError> {
        let ss = &d.state_space;
        let (n, nu) = (ss.a.nrows(), ss.b.ncols());
        let ncoord = n / 2;
        let heights = ss.disturbance_displacements().len();
        let elements = Elements::of(d);
        let mut peaks = Vec::new();
        for (index, limit) in self.robust.limits.iter().enumerate() {
            let blame = |message: String| RobustError::Setting {
                setting: Setting::RobustLimit(index),
                message,
            };
            let direct = |what: &str| {
                blame(format!(
                    "the {what} depends on the road input directly, so it has no finite peak \
                     over disturbances of bounded energy (a road height of finite energy can \
                     be as high as it likes for a short time); expected a limit on a signal \
                     of the states and controls only"
                ))
            };
            let direct_rate = |what: &str| {
                blame(format!(
                    "the {what} depends on the road's rate (through a damper), and with `road = \
                     \"velocity\"` that rate has the disturbance in it directly, so it has no \
                     finite peak over disturbances of bounded energy; expected a limit on a \
                     signal of the road heights, states and controls only"
                ))
            };
            let what: String;
            let (mut c, mut dd) = (DMatrix::zeros(1, n), DMatrix::zeros(1, nu));
            // The signal's coefficients on the road heights and on their rates.
            let (mut by_height, mut by_rate) = (vec![0.0; heights], vec![0.0; heights]);
            match &limit.target {
                LimitTarget::Output(name) => {
                    let i = ss
                        .performance
                        .names
                        .iter()
                        .position(|p| p == name)
                        .expect("validated: a performance output");
                    let d_w = ss.performance.d_w.row(i);
                    by_height.copy_from_slice(
                        &d_w.columns(0, heights).iter().copied().collect::<Vec<_>>(),
                    );
                    if ss.includes_rates {
                        by_rate.copy_from_slice(
                            &d_w.columns(heights, heights)
                                .iter()
                                .copied()
                                .collect::<Vec<_>>(),
                        );
                    }
                    what = format!("output `{name}`");
                    c.copy_from(&ss.performance.c.rows(i, 1));
                    dd.copy_from(&ss.performance.d_u.rows(i, 1));
                    // The actuator's own contribution to a physical output fails with it.
                    for &a in failed {
                        dd[(0, a)] *= effectiveness;
                    }
                }
                LimitTarget::Travel(name) => {
                    let e = elements
                        .suspensions
                        .iter()
                        .find(|e| &e.name == name)
                        .ok_or_else(|| {
                            blame(format!("`{name}` is not a suspension of the model"))
                        })?;
                    by_height.copy_from_slice(&e.by_disturbance);
                    what = format!("travel of `{name}`");
                    for (i, a) in e.by_coordinate.iter().enumerate() {
                        c[(0, i)] = *a;
                    }
                }
                LimitTarget::TyreLoad(name) => {
                    let tyre = elements
                        .tyres
                        .iter()
                        .find(|t| &t.spring.name == name)
                        .ok_or_else(|| blame(format!("`{name}` is not a tyre of the model")))?;
                    what = format!("dynamic load of tyre `{name}`");
                    let static_load = tyre.static_load();
                    if !(static_load > 0.0) {
                        return Err(blame(format!(
                            "tyre `{name}` carries no static load at the operating point, so \
                             its load ratio is undefined; expected a tyre that gravity loads"
                        )));
                    }
                    // k δe + c δė over the static load, δe = a·q + b·d, δė = a·q̇ + b·ḋ.
                    let k = tyre.spring.coefficient / static_load;
                    for (i, a) in tyre.spring.by_coordinate.iter().enumerate() {
                        c[(0, i)] += k * a;
                    }
                    for (j, b) in tyre.spring.by_disturbance.iter().enumerate() {
                        by_height[j] += k * b;
                    }
                    if let Some(damper) = &tyre.damper {
                        let cd = damper.coefficient / static_load;
                        for (i, a) in damper.by_coordinate.iter().enumerate() {
                            c[(0, ncoord + i)] += cd * a;
                        }
                        for (j, b) in damper.by_disturbance.iter().enumerate() {
                            by_rate[j] += cd * b;
                        }
                    }
                }
                LimitTarget::Control(name) => {
                    let j = ss
                        .control_names
                        .iter()
                        .position(|c| c == name)
                        .expect("validated: a control");
                    dd[(0, j)] = 1.0;
                    what = format!("control `{name}`");
                }
            }
            let reaches = |row: &[f64]| row.iter().any(|&b| b != 0.0);
            // With the road heights as w, a signal of them has no finite peak; with the road
            // filter they are states (its coefficients on them join c) and only a signal of
            // their rates, ż_r = −a z_r + w, has the input w in it directly.
            let c = match self.road_pole {
                None if reaches(&by_height) || reaches(&by_rate) => return Err(direct(&what)),
                None => c,
                Some(_) if reaches(&by_rate) => return Err(direct_rate(&what)),
                Some(_) => nalgebra::stack![c, DMatrix::from_row_slice(1, heights, &by_height)],
            };
            peaks.push(PeakLimit {
                name: limit.target.to_string(),
                c,
                d: dd,
                limit: limit.limit,
            });
        }
        Ok(peaks)
    }
}

/// The plant driven through the first-order road filter ż_r = −a z_r + w under each of its
/// `heights` road inputs (module docs, "The road"): the heights become states after the
/// model's, with their rates (when the plant takes them, `rates`) −a z_r + w.
fn road_filter(
    plant: &GeneralizedPlant,
    heights: usize,
    rates: bool,
    a: f64,
) -> Result<GeneralizedPlant, RobustError> {
    let (n, nz) = (plant.nstates(), plant.nperformance());
    let b_h = plant.b1().columns(0, heights).into_owned();
    let d_h = plant.d11().columns(0, heights).into_owned();
    let (b_r, d_r) = if rates {
        (
            plant.b1().columns(heights, heights).into_owned(),
            plant.d11().columns(heights, heights).into_owned(),
        )
    } else {
        (DMatrix::zeros(n, heights), DMatrix::zeros(nz, heights))
    };
    let eye = DMatrix::<f64>::identity(heights, heights);
    Ok(GeneralizedPlant::new(
        nalgebra::stack![
            plant.a(), &b_h - &b_r * a;
            DMatrix::zeros(heights, n), &eye * -a
        ],
        nalgebra::stack![b_r; eye],
        nalgebra::stack![plant.b2(); DMatrix::zeros(heights, plant.ncontrols())],
        nalgebra::stack![plant.c1(), &d_h - &d_r * a],
        d_r,
        plant.d12().clone(),
    )?)
}

/// The design's inputs as groups of the model's disturbances (indices into `disturbances`),
/// in the order of each group's first member: a group of `shared_inputs` is one input, every
/// other disturbance its own.
fn input_groups(robust: &RobustSettings, disturbances: &[String]) -> Vec<Vec<usize>> {
    let index = |name: &String| disturbances.iter().position(|d| d == name);
    let mut inputs: Vec<Vec<usize>> = Vec::new();
    for i in 0..disturbances.len() {
        if inputs.iter().any(|g| g.contains(&i)) {
            continue;
        }
        let shared = robust
            .shared_inputs
            .iter()
            .find(|g| g.iter().any(|n| index(n) == Some(i)));
        inputs.push(match shared {
            Some(group) => {
                let mut members: Vec<usize> = group.iter().filter_map(index).collect();
                members.sort_unstable();
                members
            }
            None => vec![i],
        });
    }
    inputs
}

/// The index among the model's controls of `control`, a name the spec's validation checked.
fn control_index(ss: &crate::mechanics::NumericStateSpace, control: &str) -> usize {
    ss.control_names
        .iter()
        .position(|c| c == control)
        .expect("validated: a control")
}

/// The control behind each actuator state of `nominal`'s robust design, in the order the
/// design appends those states after all others: `actuator_bandwidth`'s order (empty without
/// a `[synthesis.robust]`).
pub(super) fn actuator_controls(nominal: &Derivation) -> Vec<usize> {
    nominal
        .synthesis
        .robust
        .as_ref()
        .map_or_else(Vec::new, |robust| {
            robust
                .actuator_bandwidth
                .keys()
                .map(|control| control_index(&nominal.state_space, control))
                .collect()
        })
}

/// The design's inputs of `nominal`'s `[synthesis.robust]` ([`input_groups`]; every
/// disturbance its own without it).
pub(super) fn design_inputs(nominal: &Derivation) -> Vec<Vec<usize>> {
    let names = nominal.state_space.disturbance_displacements();
    match &nominal.synthesis.robust {
        Some(robust) => input_groups(robust, names),
        None => (0..names.len()).map(|i| vec![i]).collect(),
    }
}

/// The 0/1 matrix from the design's inputs to `repeats` blocks of the model's `heights`
/// disturbances (the heights, then their rates when the plant takes them): column g of each
/// block has a one at each member of group g.
pub(super) fn sharing_matrix(
    inputs: &[Vec<usize>],
    heights: usize,
    repeats: usize,
) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(heights * repeats, inputs.len() * repeats);
    for block in 0..repeats {
        for (j, group) in inputs.iter().enumerate() {
            for &i in group {
                g[(block * heights + i, block * inputs.len() + j)] = 1.0;
            }
        }
    }
    g
}

/// The plant with its disturbance columns (the model's `heights` road inputs, or those and
/// their rates) combined into the design's inputs: B₁G and D₁₁G ([`sharing_matrix`]). The
/// plant itself when every disturbance is its own input.
fn share_inputs(
    plant: &GeneralizedPlant,
    inputs: &[Vec<usize>],
    heights: usize,
) -> Result<GeneralizedPlant, RobustError> {
    if inputs.len() == heights {
        return Ok(plant.clone());
    }
    let g = sharing_matrix(inputs, heights, plant.ndisturbances() / heights);
    Ok(GeneralizedPlant::new(
        plant.a().clone(),
        plant.b1() * &g,
        plant.b2().clone(),
        plant.c1().clone(),
        plant.d11() * &g,
        plant.d12().clone(),
    )?)
}

/// Samples of the model's disturbances (one row per sample; `repeats` blocks of one column
/// per disturbance) as samples of the design's inputs: each group's mean. With `check` (the
/// disturbances' names and the spec's `shared_inputs`), a scenario that is not the same
/// under every member of a group is an error at that group: it is not an input the design
/// has.
fn shared_samples(
    samples: &DMatrix<f64>,
    inputs: &[Vec<usize>],
    repeats: usize,
    check: Option<(&[String], &[Vec<String>])>,
) -> Result<DMatrix<f64>, RobustError> {
    let heights = samples.ncols() / repeats.max(1);
    if inputs.len() == heights {
        return Ok(samples.clone());
    }
    let mut out = DMatrix::zeros(samples.nrows(), inputs.len() * repeats);
    // The members come from the same profile at the same place: equal but for rounding.
    let tolerance = 1e-9 * samples.amax();
    for block in 0..repeats {
        for (j, group) in inputs.iter().enumerate() {
            let column = |i: usize| samples.column(block * heights + i);
            let mut mean = DVector::zeros(samples.nrows());
            for &i in group {
                mean += column(i);
            }
            mean /= group.len() as f64;
            if let Some((names, shared)) = check
                && let Some(&i) = group
                    .iter()
                    .find(|&&i| (column(i) - &mean).amax() > tolerance)
            {
                let in_spec = shared.iter().position(|g| g.contains(&names[i]));
                return Err(RobustError::Setting {
                    setting: in_spec.map_or(Setting::Robust, Setting::RobustSharedInputs),
                    message: format!(
                        "the bump under `{}` differs from the mean of its group by up to \
                         {:.3e} (`{}` … `{}`), so the bump is not an input the design has; \
                         expected disturbances that the bump drives alike in each group of \
                         `shared_inputs`",
                        names[i],
                        (column(i) - &mean).amax(),
                        names[group[0]],
                        names[*group.last().unwrap_or(&group[0])]
                    ),
                });
            }
            out.set_column(block * inputs.len() + j, &mean);
        }
    }
    Ok(out)
}

/// The input w of the road filter ż_r = −a z_r + w, held over each step of `h`, that
/// reproduces the road heights `heights` (one row per sample) exactly at every sample, and
/// the filter's state at the first sample: with φ = e^{−ah} and g = (1 − φ)/a the exact
/// discretization is z_{k+1} = φ z_k + g w_k, so w_k = (z_{k+1} − φ z_k)/g (the last
/// sample's w is 0: no step follows it).
fn filter_input(heights: &DMatrix<f64>, h: f64, a: f64) -> (DMatrix<f64>, DVector<f64>) {
    let phi = (-a * h).exp();
    // (1 − e^{−ah})/a without the cancellation of a small ah.
    let g = -(-a * h).exp_m1() / a;
    let steps = heights.nrows();
    let mut w = DMatrix::zeros(steps, heights.ncols());
    for k in 0..steps.saturating_sub(1) {
        for j in 0..heights.ncols() {
            w[(k, j)] = (heights[(k + 1, j)] - phi * heights[(k, j)]) / g;
        }
    }
    let start = if steps > 0 {
        heights.row(0).transpose()
    } else {
        DVector::zeros(heights.ncols())
    };
    (w, start)
}

/// The W_k weighting as a state space whose states carry comparable energy: its cascade
/// form has entries from 1 to ω² ≈ 4·10⁵ (the 100 Hz section), which left the LMIs of the
/// augmented plant badly scaled (Clarabel's `NumericalError` at its first iteration on the
/// quarter car). A diagonal similarity T = diag(√W_ii), W the filter's controllability
/// Gramian, gives every state unit variance under white noise; the transfer function is
/// the same.
fn balanced_wk() -> Result<StateSpace, RobustError> {
    let (a, b, c, d) = Weighting::wk().state_space();
    let gramian = crate::control::riccati::lyapunov(&a.transpose(), &(&b * b.transpose()))
        .map_err(|e| DesignError::Reconstruction(format!("W_k's Gramian: {e}")))?;
    let t = DVector::from_fn(a.nrows(), |i, _| {
        gramian[(i, i)].max(f64::MIN_POSITIVE).sqrt()
    });
    let (tm, ti) = (
        DMatrix::from_diagonal(&t),
        DMatrix::from_diagonal(&t.map(|v| 1.0 / v)),
    );
    Ok(StateSpace::new(
        &ti * a * &tm,
        &ti * b,
        c * &tm,
        DMatrix::from_element(1, 1, d),
    )?)
}

/// The name of a vertex: its parameter values and failed actuators.
pub(crate) fn vertex_name(
    values: &[(String, f64)],
    failed: &[usize],
    controls: &[String],
    effectiveness: f64,
) -> String {
    let mut parts: Vec<String> = values.iter().map(|(n, v)| format!("{n} = {v}")).collect();
    if failed.is_empty() {
        if parts.is_empty() {
            parts.push("nominal".into());
        }
    } else {
        let names: Vec<&str> = failed.iter().map(|&a| controls[a].as_str()).collect();
        parts.push(if effectiveness > 0.0 {
            format!("{} at {} %", names.join(", "), 100.0 * effectiveness)
        } else {
            format!("{} failed", names.join(", "))
        });
    }
    parts.join(", ")
}

/// The bump's settings and its w(t) samples, with the energy of the input the simulator
/// feeds (module docs, "The energy bound").
fn scenario_input(
    spec: &Spec,
    d: &Derivation,
    kind: Option<ScenarioKind>,
    road_pole: Option<f64>,
    inputs: &[Vec<usize>],
) -> Result<ScenarioInput, RobustError> {
    let mut settings = ScenarioSettings::from_spec(spec, &d.model)
        .map_err(ModelError::from)
        .map_err(|source| RobustError::Model {
            at: "the scenario of [simulation]".into(),
            source,
        })?;
    if let Some(kind) = kind {
        settings.kind = kind;
    }
    let excitation = settings.excitation(&d.model)?;
    let grid = settings.grid()?;
    let mapping = input_mapping(&d.model, &settings, d.state_space.includes_rates)?;
    let w = disturbance_input(&excitation, &mapping, &grid);
    let h = grid.step;
    let heights = mapping.sources.len();
    // A bump (the energy's source, a promise's check) must be an input the design has; a
    // road scenario's peaks are information, of its mean under each group.
    let names = d.state_space.disturbance_displacements();
    let shared = d
        .synthesis
        .robust
        .as_ref()
        .map_or(&[][..], |r| r.shared_inputs.as_slice());
    let check = (settings.kind == ScenarioKind::Bump).then_some((names, shared));
    let (w, start) = match road_pole {
        Some(a) => {
            let heights = shared_samples(&w.columns(0, heights).into_owned(), inputs, 1, check)?;
            let (input, start) = filter_input(&heights, h, a);
            // The filter's states are one per disturbance, each starting where its input's.
            let start = DVector::from_fn(names.len(), |i, _| {
                start[inputs.iter().position(|g| g.contains(&i)).unwrap_or(i)]
            });
            (input, Some(start))
        }
        None => (
            shared_samples(&w, inputs, w.ncols() / heights.max(1), check)?,
            None,
        ),
    };
    let energy = (0..w.nrows().saturating_sub(1))
        .map(|k| w.row(k).norm_squared() * h)
        .sum();
    Ok(ScenarioInput {
        w,
        h,
        energy,
        filter_start: start,
    })
}

/// A scenario's input as the robust design's w: samples held over each step.
struct ScenarioInput {
    /// One row per sample: the model's w, or the road filter's input.
    w: DMatrix<f64>,
    /// The step, s.
    h: f64,
    /// Σ |w_k|² h over every step.
    energy: f64,
    /// With the road filter: its state at the first sample (the road heights there).
    filter_start: Option<DVector<f64>>,
}

/// Peaks of each limited output of a closed loop ẋ = (A + B₂K)x + B₁w driven by samples `w`
/// held over each step of `h` (the simulator's exact discretization), from rest.
fn simulated_peaks(
    plant: &GeneralizedPlant,
    k: &DMatrix<f64>,
    peaks: &[PeakLimit],
    input: &ScenarioInput,
    model_states: usize,
) -> Result<Vec<f64>, RobustError> {
    let (w, h) = (&input.w, input.h);
    let cl = plant.closed_loop(k)?;
    let (phi, gamma) = discretize(cl.a(), cl.b(), h)?;
    let rows: Vec<DMatrix<f64>> = peaks.iter().map(|p| &p.c + &p.d * k).collect();
    let mut x = DVector::zeros(plant.nstates());
    // The road filter's states follow the model's.
    if let Some(start) = &input.filter_start {
        x.rows_mut(model_states, start.len()).copy_from(start);
    }
    let mut out = vec![0.0f64; peaks.len()];
    for step in 0..w.nrows() {
        for (o, r) in out.iter_mut().zip(&rows) {
            *o = o.max((r * &x)[(0, 0)].abs());
        }
        let wk = w.row(step).transpose();
        x = &phi * &x + &gamma * wk;
        if !x.iter().all(|v| v.is_finite()) {
            return Err(SimError::Diverged(step as f64 * h).into());
        }
    }
    Ok(out)
}

/// The robust design's plant at the nominal parameters of `nominal` with no actuator failed
/// (the model's states, then the weights' filters', as in [`RobustSynthesis::states`]): the
/// plant the exported controller runs its filters from ([`super::robust_controller`]).
pub(crate) fn nominal_robust_plant(
    nominal: &Derivation,
    road_pole: Option<f64>,
) -> Result<GeneralizedPlant, RobustError> {
    Ok(robust_plant_at(nominal, nominal, &[], road_pole)?.0)
}

/// `nominal`'s `[synthesis.robust]` and the synthesis settings of its vertices: the spec's
/// `[synthesis]` with the robust `output_weights` over its own.
fn robust_settings(
    nominal: &Derivation,
) -> Result<(&RobustSettings, SynthesisSettings), RobustError> {
    let robust = nominal
        .synthesis
        .robust
        .as_ref()
        .ok_or(RobustError::NotDeclared)?;
    let mut settings = nominal.synthesis.clone();
    settings
        .output_weights
        .extend(robust.output_weights.iter().map(|(k, v)| (k.clone(), *v)));
    Ok((robust, settings))
}

/// The robust design's plant (with the weights' filters) and its limits for the derivation
/// `d` (the spec re-derived somewhere in the box) with the actuators `failed` (indices of
/// controls), built with `nominal`'s `[synthesis.robust]` settings as the design builds its
/// vertices (`road_pole`: the design's [`RobustSynthesis::road_pole`]).
pub fn robust_plant_at(
    nominal: &Derivation,
    d: &Derivation,
    failed: &[usize],
    road_pole: Option<f64>,
) -> Result<(GeneralizedPlant, Vec<PeakLimit>), RobustError> {
    let (robust, settings) = robust_settings(nominal)?;
    let built = Recipe::new(nominal, robust, settings, road_pole).vertex(d, failed)?;
    Ok((built.plant, built.peaks))
}

/// The fault modes of `robust` over the model's `controls` (each mode's failed actuators as
/// control indices, the healthy mode first) and the failed actuators' effectiveness.
pub(super) fn fault_modes_of(
    robust: &RobustSettings,
    controls: &[String],
) -> (Vec<Vec<usize>>, f64) {
    let faults = robust.faults.as_ref();
    let may_fail: Vec<usize> = faults.map_or_else(Vec::new, |f| {
        f.may_fail
            .iter()
            .filter_map(|n| controls.iter().position(|c| c == n))
            .collect()
    });
    let modes = fault_modes(&may_fail, faults.map_or(0, |f| f.at_once));
    (modes, faults.map_or(0.0, |f| f.effectiveness))
}

/// The model at the point `values` of the box, re-derived (the nominal one for a box without
/// parameters).
pub(super) fn derive_at(
    spec: &Spec,
    nominal: &Derivation,
    values: &[(String, f64)],
) -> Result<Derivation, RobustError> {
    if values.is_empty() {
        return Ok(nominal.clone());
    }
    derive_with_parameters(spec, nominal, values).map_err(|source| RobustError::Model {
        at: values
            .iter()
            .map(|(n, v)| format!("{n} = {v}"))
            .collect::<Vec<_>>()
            .join(", "),
        source,
    })
}

/// The points of the 3^k grid of the box (each parameter at min, middle and max) that are
/// not corners, as the design's check inside the box takes them.
pub(crate) fn interior_points(box_: &[(String, f64, f64)]) -> Vec<Vec<(String, f64)>> {
    grid(box_, &[0.0, 0.5, 1.0])
        .into_iter()
        .filter(|values| {
            !values
                .iter()
                .zip(box_)
                .all(|((_, v), (_, min, max))| v == min || v == max)
        })
        .collect()
}

/// The scenario settings of the spec's `[simulation]`.
fn scenario_of(spec: &Spec, nominal: &Derivation) -> Result<ScenarioSettings, RobustError> {
    ScenarioSettings::from_spec(spec, &nominal.model)
        .map_err(ModelError::from)
        .map_err(|source| RobustError::Model {
            at: "the scenario of [simulation]".into(),
            source,
        })
}

/// The pole a (rad/s) of the road filter of `nominal`'s `road = "velocity"` (module docs,
/// "The road"): a = 2π n₀ v, the filter's corner in time for its cut-off n₀ in space at the
/// `[simulation]` speed v; `None` on the road height.
pub(crate) fn road_pole(spec: &Spec, nominal: &Derivation) -> Result<Option<f64>, RobustError> {
    let (robust, _) = robust_settings(nominal)?;
    match robust.road_cutoff {
        None => Ok(None),
        Some(n0) => Ok(Some(
            2.0 * std::f64::consts::PI * n0 * scenario_of(spec, nominal)?.speed,
        )),
    }
}

/// Designs, verifies and reports the robust state feedback of the spec's `[synthesis.robust]`
/// on the nominal derivation `nominal` of `spec` (module docs).
pub fn robust_design(spec: &Spec, nominal: &Derivation) -> Result<RobustSynthesis, RobustError> {
    let (robust, settings) = robust_settings(nominal)?;
    let scenario = scenario_of(spec, nominal)?;
    let road_pole = road_pole(spec, nominal)?;
    // The filter's mode is the road's: no feedback moves it, and the one Lyapunov matrix that
    // proves the decay rate proves it for every state, the filter's too.
    if let Some(a) = road_pole
        && a <= settings.decay_rate
    {
        return Err(RobustError::Setting {
            setting: Setting::Robust,
            message: format!(
                "the road filter of `road = \"velocity\"` has its pole at 2π·n₀·v = {a:.4e} \
                 rad/s (n₀ = {} cycles/m, v = {} m/s), not faster than `decay_rate` = {} of \
                 [synthesis]; no feedback moves the road's mode, and the decay rate is proved \
                 for every state; expected `cutoff_wavenumber` > {:.4e} in [synthesis.robust] \
                 (or a lower decay rate)",
                robust.road_cutoff.unwrap_or(0.0),
                scenario.speed,
                settings.decay_rate,
                settings.decay_rate / (2.0 * std::f64::consts::PI * scenario.speed),
            ),
        });
    }
    let recipe = Recipe::new(nominal, robust, settings, road_pole);
    let controls = &nominal.state_space.control_names;
    let (modes, effectiveness) = fault_modes_of(robust, controls);

    let bump = match scenario_input(
        spec,
        nominal,
        Some(ScenarioKind::Bump),
        road_pole,
        &recipe.inputs,
    ) {
        Ok(bump) => Some(bump),
        // A model the bump drives nothing of (no road input) has no check on it; its bound,
        // if it needs one, is a number.
        Err(RobustError::Sim(_)) if !matches!(robust.energy, Some(EnergyBound::Of(_))) => None,
        Err(e) => return Err(e),
    };
    let bump_energy = bump.as_ref().map(|b| b.energy);
    let (energy, energy_source) = match robust.energy {
        Some(EnergyBound::Value(e)) => (e, "`energy` of [synthesis.robust]".to_string()),
        Some(EnergyBound::Of(_)) => (bump_energy.unwrap_or(0.0), "the bump's w(t)".to_string()),
        // Without limits the bound is not used.
        None => (bump_energy.unwrap_or(0.0), "unused: no limits".to_string()),
    };
    let needs_bound = !robust.limits.is_empty();
    let usable_bound = energy.is_finite() && energy > 0.0;
    if needs_bound && !usable_bound {
        return Err(RobustError::Setting {
            setting: Setting::RobustEnergy,
            message: format!(
                "the bump's disturbance energy is {energy:e}; expected > 0 (the bump drives no \
                 disturbance of the model): set `energy` in [synthesis.robust]"
            ),
        });
    }
    let road = match scenario.kind {
        ScenarioKind::Iso8608(_) => Some((
            scenario.kind.label(),
            scenario_input(spec, nominal, None, road_pole, &recipe.inputs)?,
        )),
        _ => None,
    };

    // The vertices: corners × fault modes.
    let mut vertices = Vec::new();
    let mut states = Vec::new();
    for values in corners(&robust.parameters) {
        let d = derive_at(spec, nominal, &values)?;
        for mode in &modes {
            let built = recipe.vertex(&d, mode)?;
            states = built.states;
            vertices.push(Vertex {
                name: vertex_name(&values, mode, controls, effectiveness),
                plant: built.plant,
                peaks: built.peaks,
            });
        }
    }
    let started = std::time::Instant::now();
    let design = robust_state_feedback(
        &vertices,
        &RobustOptions {
            disturbance_energy: (!robust.limits.is_empty()).then_some(energy),
            decay_rate: recipe.settings.decay_rate,
            gain_bound: recipe.settings.gain_bound,
            // The road filter's states (the road heights under the wheels), which no sensor
            // of the car measures: the gain may not use them (module docs, "The road").
            unmeasured_states: match road_pole {
                Some(_) => {
                    let n = nominal.state_space.state_names.len();
                    (n..n + nominal.state_space.disturbance_displacements().len()).collect()
                }
                None => Vec::new(),
            },
            limits_proof: if robust.limits_per_vertex {
                LimitsProof::PerVertex
            } else {
                LimitsProof::CommonLyapunov
            },
            ..RobustOptions::default()
        },
    )?;
    let solve_time = started.elapsed().as_secs_f64();

    // In time, at every vertex.
    let model_states = nominal.state_space.state_names.len();
    let mut reports = Vec::with_capacity(vertices.len());
    for (v, check) in vertices.iter().zip(&design.vertices) {
        let bump_peaks = match &bump {
            Some(input) => Some(simulated_peaks(
                &v.plant,
                &design.k,
                &v.peaks,
                input,
                model_states,
            )?),
            None => None,
        };
        let road_peaks = match &road {
            Some((_, input)) => Some(simulated_peaks(
                &v.plant,
                &design.k,
                &v.peaks,
                input,
                model_states,
            )?),
            None => None,
        };
        let mut limits = Vec::with_capacity(v.peaks.len());
        for (i, (p, c)) in v.peaks.iter().zip(&check.peaks).enumerate() {
            // On the bump, within the bound, the guarantee holds (to the simulation's
            // rounding): a peak above the limit is a broken promise.
            let bump_peak = bump_peaks.as_ref().map(|b| b[i]);
            if let (Some(peak), Some(bump_energy)) = (bump_peak, bump_energy)
                && bump_energy <= energy
                && peak > p.limit
            {
                return Err(RobustError::Promise {
                    setting: Setting::RobustLimit(i),
                    message: format!(
                        "at vertex `{}`, {} reaches {peak:.6e} on the bump, above its limit {}",
                        v.name, p.name, p.limit
                    ),
                });
            }
            limits.push(LimitCheck {
                name: p.name.clone(),
                limit: p.limit,
                guaranteed: c.worst_peak,
                bump_peak,
                road_peak: road_peaks.as_ref().map(|r| r[i]),
            });
        }
        reports.push(VertexReport {
            name: v.name.clone(),
            closed_loop_norm: check.closed_loop_norm,
            passive_norm: hinf_norm(&v.plant.open_loop())?.value,
            max_real: check.max_real,
            limits,
        });
    }

    // Inside the box.
    let mut interior = InteriorCheck {
        plants: 0,
        worst_norm: None,
        worst_limit_ratio: None,
    };
    for values in interior_points(&robust.parameters) {
        let d = derive_at(spec, nominal, &values)?;
        for mode in &modes {
            let built = recipe.vertex(&d, mode)?;
            let name = vertex_name(&values, mode, controls, effectiveness);
            let cl = built.plant.closed_loop(&design.k)?;
            let norm = hinf_norm(&cl)?.value;
            interior.plants += 1;
            if interior.worst_norm.as_ref().is_none_or(|(w, _)| norm > *w) {
                interior.worst_norm = Some((norm, name.clone()));
            }
            if norm > design.gamma {
                return Err(RobustError::Promise {
                    setting: Setting::Robust,
                    message: format!(
                        "inside the parameter box, at `{name}`, ‖T_zw‖∞ = {norm:.6e} exceeds \
                         the level γ = {:.6e} guaranteed at the corners (the model is not \
                         affine in the parameters there); expected a smaller box",
                        design.gamma
                    ),
                });
            }
            for (i, p) in built.peaks.iter().enumerate() {
                let peak = worst_case_peak(cl.a(), cl.b(), &(&p.c + &p.d * &design.k), energy)
                    .map_err(RobustError::Design)?;
                let ratio = peak / p.limit;
                if interior
                    .worst_limit_ratio
                    .as_ref()
                    .is_none_or(|(w, _)| ratio > *w)
                {
                    interior.worst_limit_ratio = Some((ratio, format!("{}, {name}", p.name)));
                }
                if ratio > 1.0 {
                    return Err(RobustError::Promise {
                        setting: Setting::RobustLimit(i),
                        message: format!(
                            "inside the parameter box, at `{name}`, {} reaches {peak:.6e} for \
                             a disturbance of energy {energy:.4e}, above its limit {}",
                            p.name, p.limit
                        ),
                    });
                }
            }
        }
    }

    let mut result = RobustSynthesis {
        design,
        states,
        energy,
        energy_source,
        bump_energy,
        road: road.map(|(label, _)| label),
        road_pole,
        vertices: reports,
        interior,
        comfort: Vec::new(),
        solve_time,
    };
    // In time, what a passenger feels: the exported controller at every vertex.
    if !robust.comfort_outputs().is_empty() {
        let controller = super::robust_controller(nominal, &result)?;
        result.comfort = comfort_checks(spec, nominal, &result, &controller)?;
    }
    Ok(result)
}

/// Which limits a sweep changes: every `[[synthesis.robust.limits]]` entry on a signal of
/// this kind (`output`, `travel`, `tyre_load`, `control`), or only the one named.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LimitSelector {
    /// The limit's key: `output`, `travel`, `tyre_load` or `control`.
    pub kind: String,
    /// The signal's name; `None`: every limit of the kind.
    pub name: Option<String>,
}

impl LimitSelector {
    /// Whether it selects a limit on `target`.
    pub fn selects(&self, target: &LimitTarget) -> bool {
        let (kind, name) = match target {
            LimitTarget::Output(n) => ("output", n),
            LimitTarget::Travel(n) => ("travel", n),
            LimitTarget::TyreLoad(n) => ("tyre_load", n),
            LimitTarget::Control(n) => ("control", n),
        };
        kind == self.kind && self.name.as_ref().is_none_or(|m| m == name)
    }
}

/// One point of a limit sweep: the value the selected limits were set to, and the design.
#[derive(Debug)]
pub struct LimitSweepPoint {
    /// The limit, in the signal's unit.
    pub limit: f64,
    /// The design at that limit, or why there is none.
    pub outcome: Result<RobustSynthesis, RobustError>,
}

/// The trade-off of γ against a limit: the robust design of the spec with the selected
/// limits set to each value in turn (every other setting as declared), each designed and
/// verified as [`robust_design`] does. An error if the selector names no declared limit.
pub fn limit_sweep(
    spec: &Spec,
    nominal: &Derivation,
    selector: &LimitSelector,
    values: &[f64],
) -> Result<Vec<LimitSweepPoint>, RobustError> {
    let robust = nominal
        .synthesis
        .robust
        .as_ref()
        .ok_or(RobustError::NotDeclared)?;
    if !robust.limits.iter().any(|l| selector.selects(&l.target)) {
        return Err(RobustError::Setting {
            setting: Setting::Robust,
            message: format!(
                "no [[synthesis.robust.limits]] entry is on {} {}; expected the kind and name \
                 of a declared limit",
                selector.kind,
                selector.name.as_deref().unwrap_or("(any)")
            ),
        });
    }
    Ok(values
        .iter()
        .map(|&value| {
            let mut changed = nominal.clone();
            if let Some(r) = changed.synthesis.robust.as_mut() {
                for l in &mut r.limits {
                    if selector.selects(&l.target) {
                        l.limit = value;
                    }
                }
            }
            LimitSweepPoint {
                limit: value,
                outcome: robust_design(spec, &changed),
            }
        })
        .collect())
}

/// Where a sweep's feasibility breaks: the pairs of neighbouring values (in the order swept)
/// of which one has a design and the other none.
pub fn feasibility_breaks(points: &[LimitSweepPoint]) -> Vec<(f64, f64)> {
    points
        .windows(2)
        .filter(|p| p[0].outcome.is_ok() != p[1].outcome.is_ok())
        .map(|p| (p[0].limit, p[1].limit))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_vary_the_first_parameter_slowest() {
        let b = vec![("a".to_string(), 1.0, 2.0), ("b".to_string(), 10.0, 20.0)];
        let c = corners(&b);
        let values: Vec<Vec<f64>> = c
            .iter()
            .map(|p| p.iter().map(|(_, v)| *v).collect())
            .collect();
        assert_eq!(
            values,
            vec![
                vec![1.0, 10.0],
                vec![1.0, 20.0],
                vec![2.0, 10.0],
                vec![2.0, 20.0]
            ]
        );
        assert_eq!(grid(&b, &[0.0, 0.5, 1.0]).len(), 9);
        assert_eq!(corners(&[]), vec![Vec::<(String, f64)>::new()]);
        // −1 + (0.1 − (−1)) rounds to 0.10000000000000009: the corner is 0.1 itself.
        let range = [("m".to_string(), -1.0, 0.1)];
        assert_ne!(-1.0 + (0.1 - -1.0), 0.1);
        assert_eq!(corners(&range)[1][0].1, 0.1);
        assert_eq!(grid(&range, &[0.0, 0.5, 1.0]).len(), 3);
    }
}
