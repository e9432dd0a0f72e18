//! H∞ synthesis from a derivation: the library entry point behind `ridegen synth`.
//!
//! [`synthesize`] builds the generalized plant of a [`Formulation`] ([`super::plant`]), checks
//! (A, B₂) stabilizable and, for output feedback, (A, C₂) detectable by the PBH test
//! ([`crate::control::pbh`]) — explaining which mode fails *before* any solver runs — and then designs
//!
//! * `paper`: state feedback by Theorem 1 (eq. 37) and output feedback by Theorem 2
//!   (eq. 53–54), see [`crate::control::paper`];
//! * `realizable`: state feedback by [`realizable_state_feedback`] (with the spec's optional
//!   gain bound and decay rate) and full-order output feedback by
//!   [`realizable_output_feedback`] (with the decay rate): the Riccati central controllers at
//!   a 1 % back-off from the optimum, the LMIs where only they apply ([`crate::control::realizable`]).
//!
//! Every design is verified independently of how it was made (closed-loop eigenvalues and the
//! Bruinsma–Steinbuch H∞ norm, inside the design functions): a closed loop that is unstable or
//! whose norm exceeds γ is an error, never a result. Each design succeeds or fails on its own:
//! [`Synthesis`] holds a `Result` for each. Beside each γ the
//! result holds the passive (open-loop, u = 0) norm of the same plant, the largest gain entry,
//! and the *physical* norm: from the road to the paper's performance outputs with their true
//! feedthrough (z_p = C_z x + D_zu u + D_zd w), one measure on which every design and the
//! passive car can be compared.
//!
//! Controllers are returned as [`Controller`] values in the model's units (u = Kx; ẋc = Ac xc +
//! Bc y, u = Cc xc + Dc y with y the spec's measured outputs).

use nalgebra::DMatrix;
use thiserror::Error;

use crate::control::controller::Controller;
use crate::control::hinf_norm::{HinfError, hinf_norm};
use crate::control::lmi::{LmiError, SolverStatus};

use super::plant::{Formulation, NamedPlant, PlantError, generalized_plant, physical_outputs};
use crate::control::design::{DesignError, Requirement};
use crate::control::output_feedback::{OfForm, OutputFeedbackDesign, OutputFeedbackOptions};
use crate::control::paper::{paper_output_feedback, paper_state_feedback};
use crate::control::pbh::{HiddenMode, undetectable_modes_at, unstabilizable_modes_at};
use crate::control::realizable::{
    DesignMethod, MethodChoice, realizable_output_feedback, realizable_state_feedback,
};
use crate::control::state_feedback::{
    StateFeedbackDesign, StateFeedbackOptions, hinf_state_feedback_lmi,
};
use crate::control::system::{OutputFeedbackPlant, StateSpace, SystemError};
use crate::mechanics::Derivation;
use crate::spec::SynthesisSettings;
use crate::spec::synthesis::Setting;

/// Errors of [`synthesize`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SynthesisError {
    /// The generalized plant could not be built from the spec.
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// (A, B₂) is not stabilizable (with decay rate α > 0: some mode with Re λ ≥ −α is not
    /// reachable): no controller can meet the requirement.
    #[error("{}", stabilizability_message(.modes, *.decay_rate))]
    NotStabilizable {
        /// The modes, described.
        modes: String,
        /// The decay rate required (0: plain stability).
        decay_rate: f64,
    },
    /// (A, C₂) is not detectable (with α > 0: some mode with Re λ ≥ −α is not seen).
    #[error("{}", detectability_message(.modes, *.decay_rate))]
    NotDetectable {
        /// The modes, described.
        modes: String,
        /// The decay rate required (0: plain stability).
        decay_rate: f64,
    },
    /// None of the spec's disturbances enters the model (or it declares none): there is
    /// nothing for an H∞ design to attenuate (sensor noise alone is not a design goal).
    #[error("{}", no_disturbance_message(.model, .declared))]
    NoDisturbance {
        /// The model's name.
        model: String,
        /// The disturbances the spec declares.
        declared: Vec<String>,
    },
    /// A state-feedback design failed (infeasible, solver failure, failed verification).
    #[error("{formulation} state feedback ({method}): {source}{}", hint(.source))]
    StateFeedback {
        /// The formulation.
        formulation: &'static str,
        /// The LMI used.
        method: &'static str,
        /// The reason.
        source: DesignError,
    },
    /// An output-feedback design failed.
    #[error("{formulation} output feedback ({method}): {source}{}", hint(.source))]
    OutputFeedback {
        /// The formulation.
        formulation: &'static str,
        /// The LMI used.
        method: &'static str,
        /// The reason.
        source: DesignError,
    },
    /// A norm or eigenvalue computation for the report failed.
    #[error(transparent)]
    Hinf(#[from] HinfError),
    /// Matrix dimensions (a bug).
    #[error(transparent)]
    System(#[from] SystemError),
}

fn no_disturbance_message(model: &str, declared: &[String]) -> String {
    let quoted: Vec<String> = declared.iter().map(|n| format!("`{n}`")).collect();
    let why = match quoted.as_slice() {
        [] => "it declares none".to_string(),
        [one] => format!("{one} enters neither the equations of motion nor the outputs"),
        many => format!(
            "none of {} enters the equations of motion or the outputs",
            many.join(", ")
        ),
    };
    format!(
        "`{model}` has no disturbance that enters the model: an H∞ design attenuates the effect \
         of the spec's [[disturbances]] (a road height, a force) on its performance outputs, and \
         {why}; declare one in [[disturbances]] and use it in an element"
    )
}

fn stabilizability_message(modes: &str, decay_rate: f64) -> String {
    if decay_rate > 0.0 {
        format!(
            "no control can give the loop the decay rate {decay_rate}/s (every Re λ < \
             −{decay_rate}): no actuator reaches {modes}; expected an actuator that acts on \
             these modes, or a smaller `decay_rate` in [synthesis]"
        )
    } else {
        format!(
            "(A, B) is not stabilizable, so no controller can stabilize the loop: no actuator \
             reaches {modes}; expected an actuator that acts on these modes, or a spring or \
             damper that makes them stable"
        )
    }
}

fn detectability_message(modes: &str, decay_rate: f64) -> String {
    if decay_rate > 0.0 {
        format!(
            "no output-feedback controller can give the loop the decay rate {decay_rate}/s: \
             the measured outputs do not see {modes}; expected a sensor ([[measured_outputs]]) \
             that sees these modes, or a smaller `decay_rate` in [synthesis]"
        )
    } else {
        format!(
            "(A, C_y) is not detectable, so no output-feedback controller can stabilize the \
             loop: the measured outputs do not see {modes}; expected a sensor \
             ([[measured_outputs]]) that sees these modes"
        )
    }
}

/// A hint after a failure that a setting can mend: after a solver failure, which requirements
/// can make an LMI infeasible without Clarabel proving it; after the paper's decay floor
/// (which the model sets, not a setting), what can change instead.
fn hint(e: &DesignError) -> &'static str {
    if misses_paper_decay_floor(e) {
        return "; the floor follows from the model's slowest mode, not from a setting: other \
                outputs in `paper_outputs` in [synthesis], or the realizable formulation (whose \
                rate `decay_rate` in [synthesis] sets), may give a loop that keeps it";
    }
    match e {
        DesignError::Lmi(LmiError::SolverFailed { .. }) => {
            "; the problem may be infeasible or badly posed (a `gain_bound` and a `decay_rate` \
             in [synthesis] that the actuators cannot meet together are the usual cause: try a \
             larger bound or a smaller rate)"
        }
        DesignError::Lmi(LmiError::Infeasible { .. }) => {
            "; what [synthesis] asks cannot be met (a `gain_bound` and a `decay_rate` that the \
             actuators cannot meet together are the usual cause: try a larger bound or a \
             smaller rate)"
        }
        _ => "",
    }
}

/// Whether a design failed on the paper's decay floor: its controller, or the last level its
/// back-off tried (and the minimizing solution before it).
fn misses_paper_decay_floor(e: &DesignError) -> bool {
    match e {
        DesignError::RequirementNotMet { requirement, .. } => {
            *requirement == Requirement::PaperDecayFloor
        }
        DesignError::NoVerifiedLevel { first, last, .. } => {
            misses_paper_decay_floor(first) || misses_paper_decay_floor(last)
        }
        _ => false,
    }
}

impl SynthesisError {
    /// The `[synthesis]` setting that the failure points at, if one does: an entry that names
    /// nothing or has a bad value, a table missing an entry, or the requirement (`gain_bound`,
    /// `decay_rate`) that the design could not meet, or that the solver could not meet
    /// together with another (the first one set, in the order the hint names them). `None`
    /// for failures the settings do not explain.
    pub fn blames(&self, settings: &SynthesisSettings) -> Option<Setting> {
        let requirement = |formulation: &str, state_feedback: bool| {
            if formulation != Formulation::Realizable.name() {
                None
            } else if state_feedback && settings.gain_bound.is_some() {
                Some(Setting::GainBound)
            } else {
                (settings.decay_rate > 0.0).then_some(Setting::DecayRate)
            }
        };
        match self {
            SynthesisError::Plant(plant) => plant.blames(),
            SynthesisError::NotStabilizable { decay_rate, .. }
            | SynthesisError::NotDetectable { decay_rate, .. } => {
                (*decay_rate > 0.0).then_some(Setting::DecayRate)
            }
            SynthesisError::NoDisturbance { .. } => None,
            SynthesisError::StateFeedback {
                formulation,
                source,
                ..
            }
            | SynthesisError::OutputFeedback {
                formulation,
                source,
                ..
            } => match source {
                DesignError::RequirementNotMet { requirement, .. } => match requirement {
                    Requirement::GainBound => Some(Setting::GainBound),
                    Requirement::DecayRate => Some(Setting::DecayRate),
                    // Output limits belong to the robust design ([synthesis.robust]), whose
                    // errors are `RobustError`s that blame their own settings.
                    Requirement::OutputPeak | Requirement::Stabilizable => None,
                    // The model sets the floor; `hint` says what can change instead.
                    Requirement::PaperDecayFloor => None,
                },
                DesignError::Lmi(LmiError::Infeasible { .. } | LmiError::SolverFailed { .. }) => {
                    requirement(
                        formulation,
                        matches!(self, SynthesisError::StateFeedback { .. }),
                    )
                }
                _ => None,
            },
            SynthesisError::Hinf(_) | SynthesisError::System(_) => None,
        }
    }

    /// Whether the error is explained by the input (the spec or the options) rather than by a
    /// numerical failure: bad settings, an unstabilizable or undetectable plant, an infeasible
    /// LMI, a plant that does not fit the formulation.
    pub fn is_input_error(&self) -> bool {
        match self {
            SynthesisError::Plant(PlantError::System(_)) => false,
            SynthesisError::Plant(_)
            | SynthesisError::NotStabilizable { .. }
            | SynthesisError::NotDetectable { .. }
            | SynthesisError::NoDisturbance { .. } => true,
            SynthesisError::StateFeedback { source, .. }
            | SynthesisError::OutputFeedback { source, .. } => {
                matches!(
                    source,
                    DesignError::Lmi(LmiError::Infeasible { .. })
                        | DesignError::Unsupported(_)
                        | DesignError::InvalidOption(_)
                )
            }
            SynthesisError::Hinf(_) | SynthesisError::System(_) => false,
        }
    }
}

/// Options of [`synthesize`]. `Default` gives the settings `ridegen synth` uses.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthesisOptions {
    /// Options of the state-feedback LMI. Its `gain_bound`, if set, overrides the spec's
    /// `[synthesis] gain_bound` (which applies to the realizable formulation only).
    pub state_feedback: StateFeedbackOptions,
    /// Options of the output-feedback LMI (its `form` is chosen by the formulation).
    pub output_feedback: OutputFeedbackOptions,
    /// Design the output-feedback controller too (if the model has measured outputs).
    pub with_output_feedback: bool,
    /// Riccati or LMI for the realizable designs (`control/realizable.rs`); the paper's
    /// formulation always uses its LMIs.
    pub method: MethodChoice,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        SynthesisOptions {
            state_feedback: StateFeedbackOptions::default(),
            output_feedback: OutputFeedbackOptions::default(),
            with_output_feedback: true,
            method: MethodChoice::Auto,
        }
    }
}

/// How the solver ended: `Solved`, or `AlmostSolved` (accepted because every design is
/// verified independently, see `formulation_options`); any other status is an error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverInfo {
    /// Clarabel's status.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's solve time in seconds.
    pub solve_time: f64,
}

/// A verified state-feedback design.
#[derive(Debug, Clone, PartialEq)]
pub struct StateFeedbackSynthesis {
    /// The method used (e.g. "Theorem 1, eq. 37"), in words.
    pub method: &'static str,
    /// Riccati or LMI.
    pub design_method: DesignMethod,
    /// The design: K, γ, verified norm, stability, ‖K‖₂, …
    pub design: StateFeedbackDesign,
    /// The bound ‖K‖₂ ≤ κ imposed, if any.
    pub gain_bound: Option<f64>,
    /// The decay rate α imposed (Re λ ≤ −α; 0: none).
    pub decay_rate: f64,
    /// max |K_ij|.
    pub max_abs_gain: f64,
    /// ‖road → z_p‖∞ of the closed loop (module docs).
    pub physical_hinf: f64,
    /// Solver status, iterations, time.
    pub solver: SolverInfo,
}

impl StateFeedbackSynthesis {
    /// The controller u = Kx.
    pub fn controller(&self) -> Controller {
        Controller::StateFeedback {
            k: self.design.k.clone(),
        }
    }

    /// (γ − ‖T_zw‖∞)/γ: how far below the LMI bound the verified norm is (≥ −verify_tol).
    pub fn margin(&self) -> f64 {
        relative_margin(self.design.gamma, self.design.closed_loop_norm)
    }
}

/// A verified output-feedback design.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFeedbackSynthesis {
    /// The method used, in words.
    pub method: &'static str,
    /// Riccati or LMI.
    pub design_method: DesignMethod,
    /// The design: Ac, Bc, Cc, Dc, γ, verified norm, stability, …
    pub design: OutputFeedbackDesign,
    /// max |entry| of Ac, Bc, Cc, Dc.
    pub max_abs_entries: [f64; 4],
    /// The decay rate α imposed (0: none).
    pub decay_rate: f64,
    /// ‖road → z_p‖∞ of the closed loop.
    pub physical_hinf: f64,
    /// Solver status, iterations, time.
    pub solver: SolverInfo,
}

impl OutputFeedbackSynthesis {
    /// The controller ẋc = Ac xc + Bc y, u = Cc xc + Dc y.
    pub fn controller(&self) -> Controller {
        Controller::OutputFeedback {
            ac: self.design.ac.clone(),
            bc: self.design.bc.clone(),
            cc: self.design.cc.clone(),
            dc: self.design.dc.clone(),
        }
    }

    /// (γ − ‖T_zw‖∞)/γ.
    pub fn margin(&self) -> f64 {
        relative_margin(self.design.gamma, self.design.closed_loop_norm)
    }
}

fn relative_margin(gamma: f64, norm: f64) -> f64 {
    if gamma > 0.0 {
        (gamma - norm) / gamma
    } else {
        0.0
    }
}

/// Everything [`synthesize`] produces.
#[derive(Debug, Clone, PartialEq)]
pub struct Synthesis {
    /// The formulation.
    pub formulation: Formulation,
    /// The generalized plant used (unscaled), with signal names.
    pub plant: NamedPlant,
    /// ‖T_zw‖∞ of the plant with u = 0 (the passive car on this plant's z and w).
    pub open_loop_hinf: f64,
    /// Names of the physical outputs z_p (the paper's performance outputs).
    pub physical_outputs: Vec<String>,
    /// ‖road → z_p‖∞ of the passive car.
    pub physical_open_loop_hinf: f64,
    /// The state-feedback design, or why it failed (each design succeeds or fails on its own).
    pub state_feedback: Result<StateFeedbackSynthesis, SynthesisError>,
    /// The output-feedback design, or why it failed (`None` if not asked for or the model has
    /// no measured outputs).
    pub output_feedback: Option<Result<OutputFeedbackSynthesis, SynthesisError>>,
    /// Remarks on the problem (singularity, what limits γ), in plain words.
    pub notes: Vec<String>,
}

impl Synthesis {
    /// The state-feedback controller, if the design succeeded.
    pub fn state_feedback_controller(&self) -> Option<Controller> {
        self.state_feedback.as_ref().ok().map(|r| r.controller())
    }

    /// The output-feedback controller, if designed and the design succeeded.
    pub fn output_feedback_controller(&self) -> Option<Controller> {
        self.output_feedback
            .as_ref()
            .and_then(|r| r.as_ref().ok())
            .map(|o| o.controller())
    }

    /// The designs that succeeded.
    pub fn successful(
        &self,
    ) -> (
        Option<&StateFeedbackSynthesis>,
        Option<&OutputFeedbackSynthesis>,
    ) {
        (
            self.state_feedback.as_ref().ok(),
            self.output_feedback.as_ref().and_then(|r| r.as_ref().ok()),
        )
    }

    /// The designs that failed, and why.
    pub fn failures(&self) -> Vec<&SynthesisError> {
        let mut failed = Vec::new();
        if let Err(e) = &self.state_feedback {
            failed.push(e);
        }
        if let Some(Err(e)) = &self.output_feedback {
            failed.push(e);
        }
        failed
    }
}

/// Designs the state- and output-feedback controllers of a formulation with the derivation's
/// `[synthesis]` settings and default options.
pub fn synthesize(d: &Derivation, formulation: Formulation) -> Result<Synthesis, SynthesisError> {
    synthesize_with(d, formulation, &d.synthesis, &SynthesisOptions::default())
}

/// [`synthesize`] for several formulations: the derivation is read on this thread, the
/// formulations are solved side by side, the results come in the given order (each solver
/// runs on one thread, so they are those of [`synthesize`]).
pub fn synthesize_all(
    d: &Derivation,
    formulations: &[Formulation],
) -> Vec<Result<Synthesis, SynthesisError>> {
    let problems: Vec<_> = formulations
        .iter()
        .map(|&f| SynthesisProblem::new(d, f, &d.synthesis, &SynthesisOptions::default()))
        .collect();
    crate::control::side_by_side(problems, |problem| {
        problem.and_then(SynthesisProblem::solve)
    })
}

/// [`synthesize`] in two halves, so that the solve can run on another thread: the problem of
/// a formulation, read from the derivation here (which is not `Sync`), is `Send`, and
/// [`SynthesisProblem::solve`] solves it (`ridegen build` solves the paper's formulation
/// beside its other stages this way).
pub fn prepare(
    d: &Derivation,
    formulation: Formulation,
) -> Result<SynthesisProblem, SynthesisError> {
    SynthesisProblem::new(d, formulation, &d.synthesis, &SynthesisOptions::default())
}

/// [`synthesize`] with explicit settings and options.
pub fn synthesize_with(
    d: &Derivation,
    formulation: Formulation,
    settings: &SynthesisSettings,
    opts: &SynthesisOptions,
) -> Result<Synthesis, SynthesisError> {
    SynthesisProblem::new(d, formulation, settings, opts)?.solve()
}

/// What a synthesis takes from the derivation, checked: the generalized plant, the options of
/// both designs and the physical outputs, all plain numbers and names. The derivation's
/// symbolic expressions are not `Sync`; a problem is `Send`, so that several formulations can
/// be solved on threads of their own ([`synthesize_all`], [`prepare`]).
pub struct SynthesisProblem {
    formulation: Formulation,
    plant: NamedPlant,
    sf_opts: StateFeedbackOptions,
    of_opts: OutputFeedbackOptions,
    /// Output feedback asked for and possible (the model has measured outputs).
    with_of: bool,
    /// Asked for (for the note when the model has no measured outputs).
    of_requested: bool,
    /// Riccati or LMI for the realizable designs.
    method: MethodChoice,
    /// Why the output feedback cannot be designed, found before any solver runs (modes the
    /// sensors do not see, or the actuators do not reach, at the decay rate).
    of_precheck: Option<SynthesisError>,
    /// (C_z, D_zu, D_zd) of the paper's physical outputs, and their names.
    physical: (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
    physical_names: Vec<String>,
}

// `synthesize_all` moves problems and their results between threads: a compile-time check.
const _: fn() = || {
    fn send<T: Send>() {}
    send::<SynthesisProblem>();
    send::<Result<Synthesis, SynthesisError>>();
};

impl SynthesisProblem {
    /// The problem of a formulation, after the checks that need no solver (stabilizability
    /// and detectability at the decay rate).
    fn new(
        d: &Derivation,
        formulation: Formulation,
        settings: &SynthesisSettings,
        opts: &SynthesisOptions,
    ) -> Result<SynthesisProblem, SynthesisError> {
        let plant = generalized_plant(d, formulation, settings)?;
        let p = &plant.plant;
        let road = plant.road_disturbances;
        let enters = |m: &DMatrix<f64>| m.columns(0, road).iter().any(|&v| v != 0.0);
        if !enters(p.plant().b1()) && !enters(p.plant().d11()) {
            return Err(SynthesisError::NoDisturbance {
                model: d.model.name.clone(),
                declared: plant.disturbances[..road].to_vec(),
            });
        }
        let (sf_opts, of_opts) = formulation_options(formulation, settings, opts);
        check_reachable(&plant, sf_opts.decay_rate)?;
        let with_of = opts.with_output_feedback && p.nmeasured() > 0;
        let mut of_precheck = None;
        if with_of {
            let alpha = of_opts.decay_rate;
            let modes = undetectable_modes_at(p.plant().a(), p.c2(), alpha)?;
            of_precheck = if !modes.is_empty() {
                Some(SynthesisError::NotDetectable {
                    modes: describe_modes(&modes, &plant.states),
                    decay_rate: alpha,
                })
            } else {
                check_reachable(&plant, alpha).err()
            };
        }
        let physical = physical_outputs(d, &plant);
        let physical_names = plant
            .paper_outputs
            .iter()
            .map(|&i| d.state_space.performance.names[i].clone())
            .collect();
        Ok(SynthesisProblem {
            formulation,
            plant,
            sf_opts,
            of_opts,
            with_of,
            of_requested: opts.with_output_feedback,
            method: opts.method,
            of_precheck,
            physical,
            physical_names,
        })
    }

    /// Solves both designs and verifies them.
    pub fn solve(self) -> Result<Synthesis, SynthesisError> {
        let SynthesisProblem {
            formulation,
            plant,
            sf_opts,
            of_opts,
            with_of,
            of_requested,
            method,
            of_precheck,
            physical,
            physical_names,
        } = self;
        let p = &plant.plant;
        let mut notes = Vec::new();
        let road = plant.road_disturbances;

        let open = p.plant().open_loop();
        let open_loop_hinf = norm_or_infinity(&open)?;
        let physical_open = StateSpace::new(
            p.plant().a().clone(),
            p.plant().b1().columns(0, road).into_owned(),
            physical.0.clone(),
            physical.2.clone(),
        )?;
        let physical_open_loop_hinf = norm_or_infinity(&physical_open)?;

        // The two designs are independent solves: the output feedback runs on a thread of its
        // own (each solver on one thread, so the results do not depend on it).
        let with_of = with_of && of_precheck.is_none();
        let (sf_design, of_design) = std::thread::scope(|scope| {
            let of_design = with_of.then(|| {
                scope.spawn(|| match formulation {
                    Formulation::Paper => {
                        paper_output_feedback(p, &of_opts).map(|d| (d, DesignMethod::Lmi))
                    }
                    Formulation::Realizable => realizable_output_feedback(p, &of_opts, method),
                })
            });
            let sf_design = match formulation {
                Formulation::Paper => {
                    paper_state_feedback(p.plant(), &sf_opts).map(|d| (d, DesignMethod::Lmi))
                }
                Formulation::Realizable => realizable_state_feedback(p.plant(), &sf_opts, method),
            };
            let of_design = of_design.map(|thread| {
                thread
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            });
            (sf_design, of_design)
        });
        let state_feedback = sf_design
            .map_err(|source| SynthesisError::StateFeedback {
                formulation: formulation.name(),
                method: sf_method_name(formulation, None),
                source,
            })
            .and_then(|(design, used)| {
                state_feedback_result(p, &physical, road, &sf_opts, design, used, formulation)
            });

        let output_feedback = match (of_design, of_precheck) {
            (_, Some(precheck)) => Some(Err(precheck)),
            (Some(design), None) => Some(
                design
                    .map_err(|source| SynthesisError::OutputFeedback {
                        formulation: formulation.name(),
                        method: of_method_name(formulation, None),
                        source,
                    })
                    .and_then(|(design, used)| {
                        let physical_hinf = physical_closed_loop(p, &design, &physical, road)?;
                        Ok(OutputFeedbackSynthesis {
                            method: of_method_name(formulation, Some((design.form, used))),
                            design_method: used,
                            decay_rate: of_opts.decay_rate,
                            max_abs_entries: [
                                design.ac.amax(),
                                design.bc.amax(),
                                design.cc.amax(),
                                design.dc.amax(),
                            ],
                            physical_hinf,
                            solver: SolverInfo {
                                status: design.status,
                                iterations: design.iterations,
                                solve_time: design.solve_time,
                            },
                            design,
                        })
                    }),
            ),
            (None, None) => {
                if of_requested {
                    notes.push(
                        "the model has no measured outputs: no output-feedback design (add \
                         [[measured_outputs]] for one)"
                            .to_string(),
                    );
                }
                None
            }
        };

        notes.extend(problem_notes(
            &plant,
            state_feedback.as_ref().ok(),
            output_feedback.as_ref().and_then(|r| r.as_ref().ok()),
            physical_open_loop_hinf,
        ));
        Ok(Synthesis {
            formulation,
            plant,
            open_loop_hinf,
            physical_outputs: physical_names,
            physical_open_loop_hinf,
            state_feedback,
            output_feedback,
            notes,
        })
    }
}

/// The name of the state-feedback method, once known (`used`).
fn sf_method_name(formulation: Formulation, used: Option<DesignMethod>) -> &'static str {
    match (formulation, used) {
        (Formulation::Paper, _) => "Theorem 1, eq. 37",
        (Formulation::Realizable, Some(DesignMethod::Riccati)) => "Riccati central gain (DGKF)",
        (Formulation::Realizable, Some(DesignMethod::Lmi)) => "bounded-real LMI",
        (Formulation::Realizable, None) => "Riccati or bounded-real LMI",
    }
}

/// The name of the output-feedback method, once known.
fn of_method_name(formulation: Formulation, used: Option<(OfForm, DesignMethod)>) -> &'static str {
    match (formulation, used) {
        (Formulation::Paper, _) => "Theorem 2, eq. 53-54",
        (_, Some((_, DesignMethod::Riccati))) => "Riccati central controller (DGKF)",
        (_, Some((OfForm::Elimination, _))) => {
            "elimination LMI (Gahinet-Apkarian), explicit controller"
        }
        (_, Some(_)) => "Scherer/Gahinet-Apkarian LMI",
        (_, None) => "Riccati or output-feedback LMI",
    }
}

/// A verified state-feedback design with what the report adds: the physical norm, the
/// largest gain.
fn state_feedback_result(
    p: &OutputFeedbackPlant,
    physical: &(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
    road: usize,
    opts: &StateFeedbackOptions,
    design: StateFeedbackDesign,
    used: DesignMethod,
    formulation: Formulation,
) -> Result<StateFeedbackSynthesis, SynthesisError> {
    let k = &design.k;
    let physical_hinf = {
        let acl = p.plant().a() + p.plant().b2() * k;
        let b = p.plant().b1().columns(0, road).into_owned();
        hinf_norm(&StateSpace::new(
            acl,
            b,
            &physical.0 + &physical.1 * k,
            physical.2.clone(),
        )?)?
        .value
    };
    Ok(StateFeedbackSynthesis {
        method: sf_method_name(formulation, Some(used)),
        design_method: used,
        gain_bound: opts.gain_bound,
        decay_rate: opts.decay_rate,
        max_abs_gain: k.amax(),
        physical_hinf,
        solver: SolverInfo {
            status: design.status,
            iterations: design.iterations,
            solve_time: design.solve_time,
        },
        design,
    })
}

/// The options of the two designs of a formulation: the realizable one takes the spec's gain
/// bound (unless the options set one) and decay rate. Both accept Clarabel's `AlmostSolved`
/// and rely on the independent verification, which every design must pass: the paper's
/// optimum is not attained (see [`crate::control::paper`]), and a realizable problem near its optimum
/// may end a few digits short of full accuracy (γ to about 1e-5) depending on the rounding of
/// the machine's BLAS; the solver status is reported either way.
fn formulation_options(
    formulation: Formulation,
    settings: &SynthesisSettings,
    opts: &SynthesisOptions,
) -> (StateFeedbackOptions, OutputFeedbackOptions) {
    let mut sf = opts.state_feedback.clone();
    let mut of = opts.output_feedback.clone();
    match formulation {
        Formulation::Realizable => {
            if sf.gain_bound.is_none() {
                sf.gain_bound = settings.gain_bound;
            }
            if sf.decay_rate == 0.0 {
                sf.decay_rate = settings.decay_rate;
            }
            if of.decay_rate == 0.0 {
                of.decay_rate = settings.decay_rate;
            }
        }
        Formulation::Paper => {}
    }
    sf.solver.accept_almost_solved = true;
    of.solver.accept_almost_solved = true;
    (sf, of)
}

/// The PBH test of (A, B₂) for decay rate α (0: stabilizability).
fn check_reachable(plant: &NamedPlant, alpha: f64) -> Result<(), SynthesisError> {
    let p = plant.plant.plant();
    let modes = unstabilizable_modes_at(p.a(), p.b2(), alpha)?;
    if modes.is_empty() {
        Ok(())
    } else {
        Err(SynthesisError::NotStabilizable {
            modes: describe_modes(&modes, &plant.states),
            decay_rate: alpha,
        })
    }
}

/// ‖G‖∞, or +∞ if G is not stable.
fn norm_or_infinity(g: &StateSpace) -> Result<f64, SynthesisError> {
    match hinf_norm(g) {
        Ok(n) => Ok(n.value),
        Err(HinfError::Unstable { .. }) => Ok(f64::INFINITY),
        Err(e) => Err(e.into()),
    }
}

/// ‖road → z_p‖∞ with an output-feedback controller in the loop.
fn physical_closed_loop(
    p: &OutputFeedbackPlant,
    design: &OutputFeedbackDesign,
    physical: &(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
    road: usize,
) -> Result<f64, SynthesisError> {
    let base = p.plant();
    let b1 = base.b1().columns(0, road).into_owned();
    let phys = crate::control::system::GeneralizedPlant::new(
        base.a().clone(),
        b1,
        base.b2().clone(),
        physical.0.clone(),
        physical.2.clone(),
        physical.1.clone(),
    )?;
    let phys = OutputFeedbackPlant::new(
        phys,
        p.c2().clone(),
        p.d21().columns(0, road).into_owned(),
        p.d22().clone(),
    )?;
    let cl = phys.closed_loop(&design.ac, &design.bc, &design.cc, &design.dc)?;
    Ok(hinf_norm(&cl)?.value)
}

/// Plain-words remarks on what limits the designs.
fn problem_notes(
    plant: &NamedPlant,
    sf: Option<&StateFeedbackSynthesis>,
    of: Option<&OutputFeedbackSynthesis>,
    physical_open_loop_hinf: f64,
) -> Vec<String> {
    let mut notes = Vec::new();
    let p = &plant.plant;
    let d12_rank_deficient = {
        let d12 = p.plant().d12();
        d12.ncols() > 0
            && crate::linalg::sym_eig_range(&(d12.transpose() * d12))
                .is_none_or(|(lo, hi)| !(lo > 1e-12 * hi.max(f64::MIN_POSITIVE)))
    };
    if let (true, Some(sf)) = (d12_rank_deficient, sf) {
        notes.push(format!(
            "singular problem: D12 does not have full column rank (z does not weight every \
             control), so γ can be pushed towards its infimum only with unbounded gains; the \
             γ = {:.4e} reported is where the interior-point solver stopped (its tolerances, \
             and floating-point precision at such gains: max |K| = {:.3e}, ‖K‖₂ = {:.3e}), \
             not a property of the plant — see `--sweep` for γ against a bound on ‖K‖₂",
            sf.design.gamma, sf.max_abs_gain, sf.design.gain_norm
        ));
    }
    if let (Formulation::Paper, Some(sf)) = (plant.formulation, sf) {
        notes.push(format!(
            "z = C_z x omits the actuators' own contribution D_zu·u to the outputs; with it, \
             the road-to-output norm of the closed loop is {:.4e} with the state feedback{} \
             against {:.4e} for the passive system",
            sf.physical_hinf,
            of.map_or(String::new(), |o| format!(
                " and {:.4e} with the output feedback",
                o.physical_hinf
            )),
            physical_open_loop_hinf
        ));
    }
    if of.is_some() {
        let d21 = p.d21();
        let deficient = d21.nrows() > 0
            && crate::linalg::sym_eig_range(&(d21 * d21.transpose()))
                .is_none_or(|(lo, hi)| !(lo > 1e-12 * hi.max(f64::MIN_POSITIVE)));
        if deficient {
            notes.push(
                "singular output-feedback problem: D21 does not have full row rank (some \
                 measured outputs are noise-free), so the estimator part may become \
                 arbitrarily fast; give every sensor a level in [synthesis.sensor_noise] for \
                 a regular problem"
                    .to_string(),
            );
        }
    }
    notes
}

/// "λ = … on z_s, z_s_dot; λ = …".
fn describe_modes(modes: &[HiddenMode], states: &[String]) -> String {
    modes
        .iter()
        .map(|m| {
            let on: Vec<&str> = m
                .main_states()
                .into_iter()
                .map(|i| states.get(i).map_or("?", String::as_str))
                .collect();
            let l = m.eigenvalue;
            let value = if l.im.abs() > 1e-12 * (1.0 + l.re.abs()) {
                format!("{:.4e} ± {:.4e}j", l.re, l.im.abs())
            } else {
                format!("{:.4e}", l.re)
            };
            format!("mode λ = {value} (mostly on {})", on.join(", "))
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// One point of a gain-bound sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct GainSweepPoint {
    /// The bound κ on ‖K‖₂.
    pub bound: f64,
    /// The verified design at that bound, or why there is none (e.g. infeasible).
    pub outcome: Result<SweepValue, String>,
}

/// The numbers of a design of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepValue {
    /// γ of the LMI.
    pub gamma: f64,
    /// Verified closed-loop norm.
    pub verified_hinf: f64,
    /// ‖K‖₂.
    pub gain_norm: f64,
    /// max |K_ij|.
    pub max_abs_gain: f64,
}

/// The state-feedback γ of a formulation against a bound ‖K‖₂ ≤ κ, for each κ of `bounds`
/// (Remark 1's "suboptimal but realizable" gains, made precise by the LMI gain bound).
pub fn gain_sweep(
    d: &Derivation,
    formulation: Formulation,
    settings: &SynthesisSettings,
    opts: &StateFeedbackOptions,
    bounds: &[f64],
) -> Result<Vec<GainSweepPoint>, SynthesisError> {
    let plant = generalized_plant(d, formulation, settings)?;
    let p = plant.plant.plant();
    let (base, _) = formulation_options(
        formulation,
        settings,
        &SynthesisOptions {
            state_feedback: opts.clone(),
            ..SynthesisOptions::default()
        },
    );
    check_reachable(&plant, base.decay_rate)?;
    Ok(bounds
        .iter()
        .map(|&bound| {
            let o = StateFeedbackOptions {
                gain_bound: Some(bound),
                ..base.clone()
            };
            let r = match formulation {
                Formulation::Paper => paper_state_feedback(p, &o),
                Formulation::Realizable => hinf_state_feedback_lmi(p, &o),
            };
            GainSweepPoint {
                bound,
                outcome: r
                    .map(|d| SweepValue {
                        gamma: d.gamma,
                        verified_hinf: d.closed_loop_norm,
                        gain_norm: d.gain_norm,
                        max_abs_gain: d.k.amax(),
                    })
                    .map_err(|e| e.to_string()),
            }
        })
        .collect())
}

/// `points` bounds spaced logarithmically from `from` down to `from / ratio`.
pub fn sweep_bounds(from: f64, ratio: f64, points: usize) -> Vec<f64> {
    match points {
        0 => Vec::new(),
        1 => vec![from],
        _ => (0..points)
            .map(|i| from * ratio.powf(-(i as f64) / (points - 1) as f64))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design::check_paper_decay_floor;

    /// Theorem 2's controllers slower than the paper's floor: the message names the floor
    /// (not a `decay_rate` the user never wrote), blames no setting, and says what the user
    /// can change instead.
    #[test]
    fn the_paper_s_decay_floor_failure_says_what_can_change() {
        let floor = check_paper_decay_floor(-6e-7, 0.065).unwrap_err();
        let e = SynthesisError::OutputFeedback {
            formulation: Formulation::Paper.name(),
            method: "Theorem 2, eq. 53-54",
            source: DesignError::NoVerifiedLevel {
                gamma_reached: 24.6,
                first: Box::new(floor.clone()),
                last: Box::new(floor),
            },
        };
        let message = e.to_string();
        assert!(
            message.contains("slower than the floor −6.5000e-2"),
            "{message}"
        );
        assert!(!message.contains("decay_rate ="), "{message}");
        assert!(
            message.contains("`paper_outputs` in [synthesis]"),
            "{message}"
        );
        assert!(message.contains("the realizable formulation"), "{message}");
        let settings = SynthesisSettings {
            decay_rate: 0.5,
            ..SynthesisSettings::default()
        };
        assert_eq!(e.blames(&settings), None);
        // A requirement of the user's own keeps its message and its setting.
        let own = SynthesisError::OutputFeedback {
            formulation: Formulation::Realizable.name(),
            method: "LMI",
            source: DesignError::RequirementNotMet {
                requirement: Requirement::DecayRate,
                message: "slower than decay_rate = 0.5".into(),
            },
        };
        assert!(!own.to_string().contains("paper_outputs"), "{own}");
        assert_eq!(own.blames(&settings), Some(Setting::DecayRate));
    }
}
