//! The TOML schema of a ridegen spec, as serde types.
//!
//! Every string that holds an expression is kept as a [`Spanned`] value so that a parse error
//! inside it can point at the file, line and column of the offending character. Unknown keys are
//! rejected (`deny_unknown_fields`): a typo in a key is an error, never silently ignored.
//!
//! The layout of a spec file:
//!
//! ```toml
//! [model]
//! name = "quarter_car"                 # identifier; prefix of generated code
//! description = "Quarter car"
//! reference = "paper_equations.toml"   # optional: published equations to audit against
//!
//! [parameters]
//! m_s = { value = 350, unit = "kg", description = "Sprung mass", positive = true }
//!
//! [[coordinates]]                     # one table per coordinate, in state order
//! name = "z_s"
//! unit = "m"
//! description = "Body heave"
//!
//! [[controls]]                         # inputs: same keys as a coordinate
//! name = "f"
//! unit = "N"
//!
//! [[disturbances]]
//! name = "zr"
//! unit = "m"
//! road = { behind = "0", track = "left" }   # optional: a road height under a wheel, this far
//!                                          #   (m, expression) behind the front axle
//!
//! [definitions]                        # named intermediate expressions (eq. 2-10)
//! defl = "z_s - z_u"
//!
//! [[masses]]     # T += 1/2 mass * (d/dt position)^2
//! [[inertias]]   # T += 1/2 inertia * (d/dt angle)^2
//! [[springs]]    # V += 1/2 stiffness * extension^2   (optional role = "suspension" | "tyre")
//! [[gravity]]    # V += mass * g * height
//! [[dampers]]    # D += 1/2 damping * (d/dt extension)^2  (optional role, as springs)
//! [[actuators]]  # Q_i += force * d(along)/dq_i  (virtual work)
//!
//! [energies]     # optional raw expressions, added to what the elements give
//! kinetic = "..."; potential = "..."; dissipation = "..."
//! [generalized_forces]                 # optional raw Q_i per coordinate
//! z_s = "f"
//!
//! [[performance_outputs]]  # z: { name, expr, unit }
//! [[measured_outputs]]     # y: { name, expr, unit }
//!
//! [simulation]             # optional scenario defaults for `ridegen simulate`
//! scenario = "bump"        # "bump", "iso8608:C" (class A-H) or "sweep"
//! speed = 5.0              # m/s
//! wheelbase = "L1 + L2"    # expression in the parameters; needed with rear wheels
//! seat = "z_seat"          # comfort coordinates (defaults z_seat/z_s, theta, phi)
//! [[metrics]]              # optional: the rows `ridegen simulate` reports (default: comfort,
//! name = "seat comfort"    #   travel, tyre load, actuator rows)
//! kind = "wk_rms_acceleration"
//! of = "z_seat"
//! [synthesis]              # optional: settings of `ridegen synth` (H∞ design)
//! paper_outputs = ["seat_acc"]         # outputs of the `paper` formulation (default: all)
//! gain_bound = 2e5                     # optional bound on ‖K‖₂ of the realizable state feedback
//! decay_rate = 0.5                     # optional: realizable closed loops have Re λ ≤ −0.5
//! [synthesis.output_weights]           # realizable: performance output → weight (default 1;
//! seat_acc = 1.0                       #   0 leaves the output out)
//! [synthesis.control_weights]          # realizable: control → ρ > 0 (z gets ρ·u); required
//! f = 1e-3                             #   for every control by the realizable formulation
//! [synthesis.sensor_noise]             # realizable output feedback: measured output → noise
//! defl = 1e-3                          #   level (y gets + level·v, v a new disturbance)
//! [operating_point]        # optional: where to linearize (default: the static equilibrium
//! name = "loaded"          #   found by Newton from q = 0 with zero inputs); or several
//! guess = { th = 3.1 }     #   [[operating_points]], each with a `name`
//! fixed = { x = 0 }        # coordinates held at a value (solved for the others)
//! inputs = { F = 100 }     # constant controls / disturbances (default 0)
//! trim = ["F"]             # inputs whose constant value the statics solve for
//! ```
//!
//! The keys of `[simulation]` are those of [`SimulationSection`]; every one is optional; those
//! of `[operating_point]` are those of [`OperatingPointSection`]; those of `[[metrics]]` are
//! those of [`MetricDeclaration`].
//!
//! The arrays may also be written inline (`coordinates = [{ name = "z_s" }, ...]`), but then
//! before the first `[table]` header: TOML puts every `key = value` that follows a header into
//! that table.
//!
//! The whole file is the top-level [`SpecFile`].

use indexmap::IndexMap;
use serde::Deserialize;
use toml::Spanned;

/// A string holding an expression, with its position in the spec file.
pub type ExprText = Spanned<String>;

/// The whole spec file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecFile {
    /// `[model]`: name and description.
    pub model: ModelSection,
    /// `[parameters]`, in file order.
    #[serde(default)]
    pub parameters: IndexMap<Spanned<String>, Parameter>,
    /// Generalized coordinates, in order; that order is the order of the state vector.
    pub coordinates: Vec<Variable>,
    /// Control inputs (actuator forces).
    #[serde(default)]
    pub controls: Vec<Variable>,
    /// Disturbance inputs (road heights, external forces).
    #[serde(default)]
    pub disturbances: Vec<Disturbance>,
    /// Named intermediate expressions, in file order.
    #[serde(default)]
    pub definitions: IndexMap<Spanned<String>, ExprText>,
    /// Point masses: kinetic energy of translation.
    #[serde(default)]
    pub masses: Vec<MassElement>,
    /// Rotational inertias: kinetic energy of rotation.
    #[serde(default)]
    pub inertias: Vec<InertiaElement>,
    /// Linear springs: potential energy.
    #[serde(default)]
    pub springs: Vec<SpringElement>,
    /// Gravity on a mass: potential energy `mass * g * height`.
    #[serde(default)]
    pub gravity: Vec<GravityElement>,
    /// Linear viscous dampers: Rayleigh dissipation.
    #[serde(default)]
    pub dampers: Vec<DamperElement>,
    /// Forces acting along an expression: generalized forces by virtual work.
    #[serde(default)]
    pub actuators: Vec<ActuatorElement>,
    /// Raw energy expressions, added to those of the elements.
    #[serde(default)]
    pub energies: Option<RawEnergies>,
    /// Raw generalized forces, coordinate name → expression, added to those of the actuators.
    #[serde(default)]
    pub generalized_forces: IndexMap<Spanned<String>, ExprText>,
    /// Performance outputs z (what a controller should keep small).
    #[serde(default)]
    pub performance_outputs: Vec<Output>,
    /// Measured outputs y (what sensors give an output-feedback controller).
    #[serde(default)]
    pub measured_outputs: Vec<Output>,
    /// Optional defaults of the scenario for `ridegen simulate`.
    #[serde(default)]
    pub simulation: Option<SimulationSection>,
    /// What `ridegen simulate` reports (default: the ride-comfort rows, see [`MetricDeclaration`]).
    #[serde(default)]
    pub metrics: Vec<MetricDeclaration>,
    /// Settings of the H∞ synthesis (`ridegen synth`).
    #[serde(default)]
    pub synthesis: Option<SynthesisSection>,
    /// One operating point to linearize about (instead of the default static equilibrium).
    #[serde(default)]
    pub operating_point: Option<Spanned<OperatingPointSection>>,
    /// Several named operating points; each gives one linear model (the first is the one
    /// `synth`, `simulate`, `generate` and the report use).
    #[serde(default)]
    pub operating_points: Vec<Spanned<OperatingPointSection>>,
}

/// `[model]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// Identifier; later the prefix of generated code.
    pub name: Spanned<String>,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Optional path (relative to the spec file) of published equations to audit against.
    #[serde(default)]
    pub reference: Option<Spanned<String>>,
}

/// One entry of `[parameters]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Numeric value (SI units).
    pub value: Spanned<f64>,
    /// Unit, free text (e.g. `"kg"`, `"N/m"`).
    #[serde(default)]
    pub unit: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Declares that the value must be strictly positive (a mass, a length, ...).
    #[serde(default)]
    pub positive: bool,
}

/// A coordinate, control or disturbance.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variable {
    /// Identifier.
    pub name: Spanned<String>,
    /// Unit, free text.
    #[serde(default)]
    pub unit: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
}

/// A disturbance input: a coordinate's keys, and where it is on the road if it is a road
/// height.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// Identifier.
    pub name: Spanned<String>,
    /// Unit, free text; a road input's is `"m"` (or left out).
    #[serde(default)]
    pub unit: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Declares the disturbance the road height under a wheel, and where that wheel is
    /// (`road = { behind = "L1 + L2", track = "right" }`; `road = {}` is a front-left wheel).
    /// Once any disturbance declares `road`, the others are not road inputs (a road scenario
    /// holds them at 0) and the name rules (`_FL` … `_RR`, `_F`, `_R` suffixes, rear wheels a
    /// `[simulation] wheelbase` behind) are off.
    #[serde(default)]
    pub road: Option<Spanned<RoadInput>>,
}

impl Disturbance {
    /// Its name, unit and description, as for a coordinate or control.
    pub fn variable(&self) -> Variable {
        Variable {
            name: self.name.clone(),
            unit: self.unit.clone(),
            description: self.description.clone(),
        }
    }
}

/// `road = { ... }` of a disturbance: where its wheel meets the road.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadInput {
    /// Distance of the wheel behind the front axle (m), an expression in the parameters
    /// (default `"0"`, the front axle); the wheel meets the road profile `behind / speed` after
    /// the front wheels. It must be ≥ 0 and, if `[simulation] wheelbase` is given, at most the
    /// wheelbase.
    #[serde(default)]
    pub behind: Option<ExprText>,
    /// The wheel's track, `"left"` or `"right"` (default `"left"`): the two tracks of a random
    /// road are independent; the speed breaker and the sweep are the same on both.
    #[serde(default)]
    pub track: Option<Spanned<Track>>,
}

/// A track of the road (`track = "left" | "right"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Track {
    /// The left wheels' track.
    Left,
    /// The right wheels' track.
    Right,
}

/// `[[metrics]]`: one quantity that `ridegen simulate` reports per loop. Once the spec has a
/// `[[metrics]]` list, the table holds exactly these rows, in this order (without one, the
/// default rows: seat, pitch and roll accelerations, suspension travels, tyre loads, actuator
/// forces).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricDeclaration {
    /// The row's label in tables, plots and JSON (free text, unique among the metrics).
    pub name: Spanned<String>,
    /// What is computed (see [`MetricKind`]).
    pub kind: Spanned<MetricKind>,
    /// What it is computed of: a coordinate (accelerations), a spring or damper by its `name`
    /// (travel), a tyre spring by its `name` (tyre load), or a control (control input).
    pub of: Spanned<String>,
}

/// `kind = "..."` of a `[[metrics]]` entry. Units come from the spec: a coordinate's unit per
/// s², a control's unit, an extension's unit (that of the coordinates it follows one to one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MetricKind {
    /// Largest |q̈| of a coordinate over the run.
    PeakAcceleration,
    /// RMS of q̈ of a coordinate over the run.
    RmsAcceleration,
    /// RMS of the ISO 2631-1 W_k-weighted acceleration of a coordinate in m (m/s²).
    WkRmsAcceleration,
    /// Vibration dose value of the W_k-weighted acceleration of a coordinate in m (m/s^1.75).
    WkVdv,
    /// Largest |δe| of an element's extension (its deviation from the static one).
    PeakTravel,
    /// RMS of δe of an element's extension.
    RmsTravel,
    /// Largest |k δe + c δė| of a tyre spring (and its tyre damper) over its static load.
    PeakTyreLoadRatio,
    /// RMS of the dynamic load of a tyre over its static load.
    RmsTyreLoadRatio,
    /// Largest |u| of a control.
    PeakControl,
    /// RMS of a control.
    RmsControl,
}

/// `[[masses]]`: `T += 1/2 * mass * der(position)^2`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassElement {
    /// Optional label used in reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Mass expression (usually a parameter).
    pub mass: ExprText,
    /// Position of the mass (an expression in the coordinates).
    pub position: ExprText,
}

/// `[[inertias]]`: `T += 1/2 * inertia * der(angle)^2`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaElement {
    /// Optional label used in reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Moment of inertia expression.
    pub inertia: ExprText,
    /// Rotation angle (an expression in the coordinates).
    pub angle: ExprText,
}

/// `[[springs]]`: `V += 1/2 * stiffness * extension^2`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringElement {
    /// Optional label used in reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Stiffness expression.
    pub stiffness: ExprText,
    /// Extension of the spring from its free length.
    pub extension: ExprText,
    /// What the spring is in a vehicle, for the metrics of `ridegen simulate`: `"suspension"`
    /// (its travel is reported) or `"tyre"` (its dynamic load is reported). Once any spring or
    /// damper declares a role, the name rules (`suspension`, `tyre`/`tire` in the name) are off.
    #[serde(default)]
    pub role: Option<Spanned<ElementRole>>,
}

/// `[[gravity]]`: `V += mass * g * height`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityElement {
    /// Optional label used in reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Mass expression.
    pub mass: ExprText,
    /// Height of the mass, positive upwards against gravity.
    pub height: ExprText,
    /// Gravitational acceleration; defaults to the parameter `g`.
    #[serde(default)]
    pub g: Option<ExprText>,
}

/// `[[dampers]]`: `D += 1/2 * damping * der(extension)^2`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamperElement {
    /// Optional label used in reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Damping coefficient expression.
    pub damping: ExprText,
    /// Extension whose rate the damper resists.
    pub extension: ExprText,
    /// What the damper is in a vehicle: `"tyre"` (its force joins the dynamic load of the tyre
    /// spring of the same name, which must have role `"tyre"` too) or `"suspension"` (its travel
    /// is reported when no suspension spring has its name).
    #[serde(default)]
    pub role: Option<Spanned<ElementRole>>,
}

/// The role of a spring or damper in a vehicle (`role = "..."`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ElementRole {
    /// Between body and wheel: its travel (the deviation of its extension from the static
    /// one) is a metric.
    Suspension,
    /// Between wheel and road: its dynamic load `k δe + c δė` against the static load is a
    /// metric.
    Tyre,
}

/// `[[actuators]]`: a force acting along an expression; `Q_i += force * d(along)/dq_i`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorElement {
    /// Optional label used in reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Force expression (usually a control input; may also be a disturbance).
    pub force: ExprText,
    /// The displacement the force does work along.
    pub along: ExprText,
}

/// `[energies]`: raw T, V, D expressions.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEnergies {
    /// Kinetic energy T.
    #[serde(default)]
    pub kinetic: Option<ExprText>,
    /// Potential energy V.
    #[serde(default)]
    pub potential: Option<ExprText>,
    /// Rayleigh dissipation function D.
    #[serde(default)]
    pub dissipation: Option<ExprText>,
}

/// A performance or measured output.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Identifier.
    pub name: Spanned<String>,
    /// Expression in the coordinates, their first and second derivatives and the inputs.
    pub expr: ExprText,
    /// Unit, free text.
    #[serde(default)]
    pub unit: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
}

/// `[simulation]`: defaults of the scenario (every key optional; the command line
/// overrides them). Times in s, lengths in m, frequencies in Hz.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// `"bump"`, `"iso8608:X"` with X a class A–H, or `"sweep"` (road scenarios: they drive the
    /// road inputs), or `"step"` (a step of the disturbances listed in `step`; for models whose
    /// disturbances are not road heights); default `"bump"`.
    #[serde(default)]
    pub scenario: Option<Spanned<String>>,
    /// Vehicle speed (default 5 m/s).
    #[serde(default)]
    pub speed: Option<Spanned<f64>>,
    /// Simulated time (default 3 s for the bump, 10 s otherwise).
    #[serde(default)]
    pub duration: Option<Spanned<f64>>,
    /// Time step (default 0.001 s).
    #[serde(default)]
    pub time_step: Option<Spanned<f64>>,
    /// Wheelbase, an expression in the parameters (e.g. `"L1 + L2"`); needed when the model
    /// has rear wheels.
    #[serde(default)]
    pub wheelbase: Option<ExprText>,
    /// Speed-breaker height (default 0.1 m).
    #[serde(default)]
    pub bump_height: Option<Spanned<f64>>,
    /// Speed-breaker length along the road (default 0.6 m).
    #[serde(default)]
    pub bump_length: Option<Spanned<f64>>,
    /// Time at which the front wheels reach the speed breaker (default 0.2 s).
    #[serde(default)]
    pub bump_start: Option<Spanned<f64>>,
    /// Seed of the random road's phases (default 1).
    #[serde(default)]
    pub seed: Option<Spanned<i64>>,
    /// Sine-sweep amplitude (default 0.005 m).
    #[serde(default)]
    pub sweep_amplitude: Option<Spanned<f64>>,
    /// Sine-sweep start frequency (default 0.5 Hz).
    #[serde(default)]
    pub sweep_start: Option<Spanned<f64>>,
    /// Sine-sweep end frequency (default 20 Hz).
    #[serde(default)]
    pub sweep_end: Option<Spanned<f64>>,
    /// Coordinate whose acceleration is the seat heave (default `z_seat`, else `z_s`).
    #[serde(default)]
    pub seat: Option<Spanned<String>>,
    /// Pitch angle coordinate (default `theta` if there is one).
    #[serde(default)]
    pub pitch: Option<Spanned<String>>,
    /// Roll angle coordinate (default `phi` if there is one).
    #[serde(default)]
    pub roll: Option<Spanned<String>>,
    /// The `step` scenario: disturbance → final value of its step, in the disturbance's unit
    /// (those not listed stay 0), e.g. `step = { tau = 2.0 }`.
    #[serde(default)]
    pub step: IndexMap<Spanned<String>, Spanned<f64>>,
    /// When the steps start (default 0.2 s).
    #[serde(default)]
    pub step_start: Option<Spanned<f64>>,
    /// Rise time of the steps, a (1 − cos) ramp so that their rates are finite (default 0.01 s).
    #[serde(default)]
    pub step_rise: Option<Spanned<f64>>,
}

/// `[synthesis]`: settings of the H∞ synthesis (see [`crate::spec::SynthesisSettings`] for
/// their meaning). Every key is optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthesisSection {
    /// Performance outputs used by the `paper` formulation (z = C_z x); default: all.
    #[serde(default)]
    pub paper_outputs: Option<Spanned<Vec<Spanned<String>>>>,
    /// Bound κ on the spectral norm of the realizable state-feedback gain, ‖K‖₂ ≤ κ.
    #[serde(default)]
    pub gain_bound: Option<Spanned<f64>>,
    /// Guaranteed decay rate α ≥ 0 (1/s) of the realizable closed loops: Re λ ≤ −α.
    #[serde(default)]
    pub decay_rate: Option<Spanned<f64>>,
    /// Realizable formulation: performance output name → weight ≥ 0 (default 1).
    #[serde(default)]
    pub output_weights: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Realizable formulation: control name → weight ρ > 0 of the output ρ·u.
    #[serde(default)]
    pub control_weights: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Realizable output feedback: measured output name → noise level ≥ 0.
    #[serde(default)]
    pub sensor_noise: IndexMap<Spanned<String>, Spanned<f64>>,
    /// The operating point (a `name` of `[[operating_points]]`) whose linear model the
    /// synthesis, the simulation, the generated code and the report use; default: the first.
    #[serde(default)]
    pub operating_point: Option<Spanned<String>>,
}

/// `[operating_point]` or one of `[[operating_points]]`: where the model is linearized. The
/// statics `∂V/∂q = Q` (at rest: q̇ = q̈ = ḋ = 0) are solved by a globalized Newton method for
/// the coordinates not `fixed` and the `trim` inputs, starting from `guess`. Values are in the
/// units the spec's expressions use for that coordinate or input (an angle that enters
/// `sin(th)` is in radians): nothing is converted. Every key is optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPointSection {
    /// Name (an identifier); required in `[[operating_points]]`, default `"default"`.
    #[serde(default)]
    pub name: Option<Spanned<String>>,
    /// Coordinate → starting value of Newton's method (default 0).
    #[serde(default)]
    pub guess: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Coordinate → value it is held at (not solved for).
    #[serde(default)]
    pub fixed: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Control or disturbance → constant value (default 0); for a `trim` input, the starting
    /// value of Newton's method.
    #[serde(default)]
    pub inputs: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Controls or disturbances whose constant values are unknowns of the statics (the trim
    /// force that holds a fixed coordinate).
    #[serde(default)]
    pub trim: Vec<Spanned<String>>,
}
