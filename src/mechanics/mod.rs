//! Mechanics: from a spec to equations of motion and a state-space model, in named phases
//! (after SymPy's `LagrangesMethod` and linearizer):
//!
//! 1. `model.rs` — [`Model::from_spec`]: symbols, parsed expressions, energy terms T, V, D,
//!    actuators and outputs;
//! 2. `lagrange.rs` — [`EquationsOfMotion::derive`]: the Euler–Lagrange equation per coordinate;
//! 3. `linearize.rs` — [`linearize()`]: the operating point
//!    (`operating_point.rs`: the static equilibrium, or the spec's `[operating_point]`s), then
//!    M, C, K, F, G, G_rate (symbolic and numeric);
//! 4. `state_space.rs` — [`SymbolicStateSpace`]: A, B, E and the output matrices symbolic in
//!    the parameters (what codegen prints), their evaluation [`NumericStateSpace`], and the operating
//!    point's [`Stability`].
//!
//! [`Derivation::from_spec`] runs all four, phases 3 and 4 once per operating point.

pub(crate) mod error;
pub(crate) mod lagrange;
pub(crate) mod linearize;
pub(crate) mod model;
pub(crate) mod operating_point;
pub(crate) mod state_space;

pub use error::ModelError;
pub use lagrange::Contribution;
pub use lagrange::{Equation, EquationsOfMotion};
pub use linearize::{LinearModel, SymbolicMatrix, linearize};
pub use model::Model;
pub use model::VariableInfo;
pub use model::{Actuator, ElasticElement, OutputInfo, ParameterInfo, Term};
pub use operating_point::{OperatingPoint, Stability, Verdict};
pub use state_space::{NumericStateSpace, OutputMatrices, SymbolicOutput, SymbolicStateSpace};

use crate::expr::{Atom, Expr};
use crate::spec::{Spec, SynthesisSettings};

/// Everything derived from one spec.
#[derive(Clone, Debug)]
pub struct Derivation {
    /// The symbolic model.
    pub model: Model,
    /// Its equations of motion.
    pub equations: EquationsOfMotion,
    /// The linearization about the operating point `synth`, `simulate`, `generate` and the
    /// report use: the [`selected`](Self::selected) one of
    /// [`operating_points`](Self::operating_points).
    pub linear: LinearModel,
    /// Its state-space model: the evaluation of [`symbolic`](Self::symbolic).
    pub state_space: NumericStateSpace,
    /// The symbolic state space about the same point, which codegen prints.
    pub symbolic: SymbolicStateSpace,
    /// Every operating point's linear model, in spec order: one, the static equilibrium, for
    /// a spec without `[operating_point]` sections.
    pub operating_points: Vec<LinearizedPoint>,
    /// Whether the spec declares its operating points (else the one is the default static
    /// equilibrium).
    pub declares_operating_points: bool,
    /// The index in [`operating_points`](Self::operating_points) of the one
    /// [`linear`](Self::linear), [`state_space`](Self::state_space) and
    /// [`symbolic`](Self::symbolic) are about: chosen by `--operating-point NAME` or
    /// `[synthesis] operating_point`, else the first.
    pub selected: usize,
    /// The spec's `[synthesis]` settings (defaults if it has none), for the H∞ synthesis.
    pub synthesis: SynthesisSettings,
    /// The symbolic linearization (the Jacobians before an operating point is put in), for
    /// [`symbolic_about`](Self::symbolic_about).
    linearization: std::rc::Rc<linearize::Linearization>,
}

impl Derivation {
    /// Runs every phase on a validated spec; the model used downstream is about the operating
    /// point `[synthesis] operating_point` chooses, else the first.
    pub fn from_spec(spec: &Spec) -> Result<Derivation, ModelError> {
        Derivation::at_operating_point(spec, None)
    }

    /// Runs every phase on a validated spec, with the model used downstream about the
    /// operating point `choice` (a command's `--operating-point NAME`), else as
    /// [`from_spec`](Self::from_spec). An unknown name is an error at the spec's first
    /// operating point (or its first line) listing the names.
    pub fn at_operating_point(spec: &Spec, choice: Option<&str>) -> Result<Derivation, ModelError> {
        let declared = spec.operating_points();
        let selected = selected_index(spec, choice, &declared)?;
        let model = Model::from_spec(spec)?;
        let equations = EquationsOfMotion::derive(&model);
        let linearization = linearize::Linearization::of(&model, &equations)?;
        let requests: Vec<Option<&crate::spec::OperatingPointSpec>> = if declared.is_empty() {
            vec![None]
        } else {
            declared.iter().map(Some).collect()
        };
        let mut operating_points = Vec::with_capacity(requests.len());
        for request in requests {
            let point = operating_point::solve(&model, &linearization.statics(), request)?;
            let linear = linearization.at(&model, &point)?;
            let symbolic = SymbolicStateSpace::of(&model, &equations, &linearization, &linear);
            let state_space = symbolic.evaluate(&model)?;
            let stability = Stability::of(&state_space.a);
            operating_points.push(LinearizedPoint {
                linear,
                symbolic,
                state_space,
                stability,
            });
        }
        let chosen = &operating_points[selected];
        Ok(Derivation {
            linear: chosen.linear.clone(),
            state_space: chosen.state_space.clone(),
            symbolic: chosen.symbolic.clone(),
            selected,
            model,
            equations,
            operating_points,
            declares_operating_points: !declared.is_empty(),
            synthesis: SynthesisSettings::from_spec(spec),
            linearization: std::rc::Rc::new(linearization),
        })
    }

    /// The stability of the selected operating point (the one [`linear`](Self::linear) is
    /// about); `None` if its eigenvalues could not be computed.
    pub fn stability(&self) -> Option<&Stability> {
        self.operating_points[self.selected].stability.as_ref()
    }

    /// The symbolic state space about an operating point given symbolically: `value(atom)`
    /// replaces each coordinate, control and disturbance (at order 0) by its value there (a
    /// number, or a symbol that generated code computes, e.g. an equilibrium solved at run
    /// time), and every time derivative must be replaced by zero (at rest).
    pub fn symbolic_about(&self, value: &dyn Fn(Atom) -> Option<Expr>) -> SymbolicStateSpace {
        let matrices = self.linearization.matrices_about(value);
        let [m, c, k, f, g, g_rate] = matrices.each_ref();
        SymbolicStateSpace::from_matrices(
            &self.model,
            &self.equations,
            &self.linearization,
            [m, c, k, f, g, g_rate],
            &|e| e.substitute(value),
        )
    }

    /// The statics about an operating point given as in [`symbolic_about`](Self::symbolic_about):
    /// the residuals r of the equations of motion and ∂r/∂q, ∂r/∂u, ∂r/∂d, multiplied out; and
    /// whether the statics are nonlinear (their Jacobian depends on q, u or d).
    pub fn statics_about(
        &self,
        value: &dyn Fn(Atom) -> Option<Expr>,
    ) -> (Vec<Expr>, [SymbolicMatrix; 3], bool) {
        let (residuals, jacobians) = self.linearization.statics_about(value);
        (residuals, jacobians, self.linearization.statics_nonlinear())
    }

    /// The selected operating point.
    pub fn selected_point(&self) -> &LinearizedPoint {
        &self.operating_points[self.selected]
    }

    /// The name of the selected operating point when the spec declares operating points
    /// (`None`: the static equilibrium of a spec that declares none). What the designs record
    /// and the JSON of `derive`, `synth` and `simulate` name.
    pub fn declared_point_name(&self) -> Option<&str> {
        self.declares_operating_points
            .then(|| self.selected_point().name())
    }
}

/// The index of the operating point `choice` names, else the one `[synthesis]
/// operating_point` names, else 0; an unknown `choice` is an error at the first declared
/// point (or the spec's first line) that lists the names.
fn selected_index(
    spec: &Spec,
    choice: Option<&str>,
    declared: &[crate::spec::OperatingPointSpec],
) -> Result<usize, ModelError> {
    let names = spec.operating_point_names();
    let Some(name) = choice else {
        // Validated with the spec: a chosen name is one of them.
        return Ok(spec
            .chosen_operating_point()
            .and_then(|(chosen, _)| names.iter().position(|n| *n == chosen))
            .unwrap_or(0));
    };
    names
        .iter()
        .position(|n| n == name)
        .ok_or_else(|| ModelError::Unsupported {
            location: declared
                .first()
                .map_or_else(|| spec.location(0), |p| p.location.clone()),
            message: format!(
                "`{name}` (--operating-point) is not an operating point of the spec; expected \
                 one of: {}",
                names.join(", ")
            ),
        })
}

/// One operating point's linear model.
#[derive(Clone, Debug)]
pub struct LinearizedPoint {
    /// The linearization (its [`point`](LinearModel::point) says where).
    pub linear: LinearModel,
    /// Its symbolic state space.
    pub symbolic: SymbolicStateSpace,
    /// Its state-space model, the evaluation of [`symbolic`](Self::symbolic).
    pub state_space: NumericStateSpace,
    /// The eigenvalues of its A and what they say; `None` if they could not be computed.
    pub stability: Option<Stability>,
}

impl LinearizedPoint {
    /// The operating point's name.
    pub fn name(&self) -> &str {
        &self.linear.point.name
    }
}
