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
//!
//! The types also derive `JsonSchema`: `ridegen schema` turns them into the JSON Schema of a
//! spec and the reference page `docs/spec.md` ([`super::json_schema`]), so each field's doc
//! comment is the description users read there. A field also says, in `#[schemars(...)]`, its
//! unit (`extend("x-unit" = "m")`), an example, the range the validation enforces, and for a
//! `Spanned<T>` the type it holds (`with = "T"`; an expression string: `with = "Expression"`).

use indexmap::IndexMap;
use schemars::JsonSchema;
use serde::Deserialize;
use toml::Spanned;

/// A string holding an expression, with its position in the spec file.
pub(crate) type ExprText = Spanned<String>;

/// How an [`ExprText`] appears in the JSON Schema: a string of the expression language (the
/// schema cannot parse it; the loader does).
pub(crate) struct Expression;

impl JsonSchema for Expression {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Expression".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({ "type": "string", "x-ridegen-type": "expression" })
    }
}

/// A ridegen spec: a lumped mechanical system described by its elements in generalized
/// coordinates (see `ridegen schema --markdown` for every key).
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "ridegen spec")]
pub struct SpecFile {
    /// Name and description of the model.
    pub model: ModelSection,
    /// The parameters, name → value and metadata, in file order.
    #[serde(default)]
    #[schemars(with = "IndexMap<String, Parameter>", extend("x-key" = "name"))]
    pub parameters: IndexMap<Spanned<String>, Parameter>,
    /// Generalized coordinates, in order; that order is the order of the state vector. At least
    /// one.
    #[schemars(length(min = 1))]
    pub coordinates: Vec<VariableDeclaration>,
    /// Control inputs (actuator forces), in the order of the input vector u.
    #[serde(default)]
    #[schemars(example = serde_json::json!([
        { "name": "f", "unit": "N", "description": "Actuator force" }
    ]))]
    pub controls: Vec<VariableDeclaration>,
    /// Disturbance inputs (road heights, external forces), in the order of the input vector w.
    #[serde(default)]
    #[schemars(example = serde_json::json!([
        { "name": "z_r", "unit": "m", "description": "Road height under the wheel", "road": { "behind": "0" } }
    ]))]
    pub disturbances: Vec<Disturbance>,
    /// Named intermediate expressions, name → expression, in file order (a definition may use
    /// the ones before it).
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, Expression>",
        extend("x-key" = "name"),
        example = serde_json::json!({ "defl": "z_s - z_u" })
    )]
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
    /// Raw generalized forces, coordinate name → expression Q_i, added to those of the
    /// actuators.
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, Expression>",
        extend("x-key" = "coordinate"),
        example = serde_json::json!({ "z_s": "f" })
    )]
    pub generalized_forces: IndexMap<Spanned<String>, ExprText>,
    /// Performance outputs z (what a controller should keep small).
    #[serde(default)]
    pub performance_outputs: Vec<Output>,
    /// Measured outputs y (what sensors give an output-feedback controller).
    #[serde(default)]
    #[schemars(example = serde_json::json!([
        { "name": "defl", "expr": "z_s - z_u", "unit": "m", "description": "Suspension deflection" }
    ]))]
    pub measured_outputs: Vec<Output>,
    /// Defaults of the scenario for `ridegen simulate` (the command line overrides them).
    #[serde(default)]
    pub simulation: Option<SimulationSection>,
    /// What `ridegen simulate` reports (default: the ride-comfort rows, see [`MetricDeclaration`]).
    #[serde(default)]
    #[schemars(example = serde_json::json!([
        { "name": "seat W_k", "kind": "wk_rms_acceleration", "of": "z_seat" }
    ]))]
    pub metrics: Vec<MetricDeclaration>,
    /// Settings of the H∞ synthesis (`ridegen synth`).
    #[serde(default)]
    pub synthesis: Option<SynthesisSection>,
    /// One operating point to linearize about (instead of the default static equilibrium).
    /// Not together with `[[operating_points]]`.
    #[serde(default)]
    #[schemars(with = "Option<OperatingPointSection>")]
    pub operating_point: Option<Spanned<OperatingPointSection>>,
    /// Several named operating points; each gives one linear model (the one `derive`,
    /// `synth`, `simulate`, `generate` and the report use: `--operating-point NAME`, else
    /// `[synthesis] operating_point`, else the first).
    #[serde(default)]
    #[schemars(
        with = "Vec<OperatingPointSection>",
        example = serde_json::json!([{ "name": "empty" }])
    )]
    pub operating_points: Vec<Spanned<OperatingPointSection>>,
}

/// `[model]`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// Identifier; the prefix of generated code.
    #[schemars(with = "String", example = &"quarter_car")]
    pub name: Spanned<String>,
    /// Free text.
    #[serde(default)]
    #[schemars(example = &"Quarter car with an active suspension")]
    pub description: String,
    /// Path (relative to the spec file) of published equations to audit against: a reference
    /// file (see "Reference files").
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"paper_equations.toml")]
    pub reference: Option<Spanned<String>>,
}

/// One entry of `[parameters]`, usually written inline: `m_s = { value = 350, unit = "kg" }`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Numeric value, in the unit of `unit` (the equations use it as given: nothing is
    /// converted).
    #[schemars(with = "f64", example = 350.0)]
    pub value: Spanned<f64>,
    /// Unit, free text (e.g. `"kg"`, `"N/m"`); shown in reports and generated code.
    #[serde(default)]
    #[schemars(example = &"kg")]
    pub unit: String,
    /// Free text.
    #[serde(default)]
    #[schemars(example = &"Sprung mass")]
    pub description: String,
    /// Declares that the value must be strictly positive (a mass, a length, ...).
    #[serde(default)]
    #[schemars(example = true)]
    pub positive: bool,
}

/// A coordinate, control or disturbance.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VariableDeclaration {
    /// Identifier.
    #[schemars(with = "String", example = &"z_s")]
    pub name: Spanned<String>,
    /// Unit, free text (e.g. `"m"`, `"rad"`, `"N"`).
    #[serde(default)]
    #[schemars(example = &"m")]
    pub unit: String,
    /// Free text.
    #[serde(default)]
    #[schemars(example = &"Body heave")]
    pub description: String,
}

/// A disturbance input: a coordinate's keys, and where it is on the road if it is a road
/// height.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// Identifier.
    #[schemars(with = "String", example = &"z_r")]
    pub name: Spanned<String>,
    /// Unit, free text; a road input's is `"m"` (or left out).
    #[serde(default)]
    #[schemars(example = &"m")]
    pub unit: String,
    /// Free text.
    #[serde(default)]
    #[schemars(example = &"Road height under the front-left wheel")]
    pub description: String,
    /// Declares the disturbance the road height under a wheel, and where that wheel is
    /// (`road = { behind = "L1 + L2", track = "right" }`; `road = {}` is a front-left wheel).
    /// Once any disturbance declares `road`, the others are not road inputs (a road scenario
    /// holds them at 0) and the name rules (`_FL` … `_RR`, `_F`, `_R` suffixes, rear wheels a
    /// `[simulation] wheelbase` behind) are off.
    #[serde(default)]
    #[schemars(
        with = "Option<RoadInput>",
        example = serde_json::json!({ "behind": "L1 + L2", "track": "right" })
    )]
    pub road: Option<Spanned<RoadInput>>,
}

impl Disturbance {
    /// Its name, unit and description, as for a coordinate or control.
    pub fn variable(&self) -> VariableDeclaration {
        VariableDeclaration {
            name: self.name.clone(),
            unit: self.unit.clone(),
            description: self.description.clone(),
        }
    }
}

/// `road = { ... }` of a disturbance: where its wheel meets the road.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RoadInput {
    /// Distance of the wheel behind the front axle (m), an expression in the parameters
    /// (default `"0"`, the front axle); the wheel meets the road profile `behind / speed` after
    /// the front wheels. It must be ≥ 0 and, if `[simulation] wheelbase` is given, at most the
    /// wheelbase.
    #[serde(default)]
    #[schemars(with = "Option<Expression>", extend("x-unit" = "m"), example = &"L1 + L2")]
    pub behind: Option<ExprText>,
    /// The wheel's track, `"left"` or `"right"` (default `"left"`): the two tracks of a random
    /// road are independent; the speed breaker and the sweep are the same on both.
    #[serde(default)]
    #[schemars(with = "Option<Track>", example = &"right")]
    pub track: Option<Spanned<Track>>,
}

/// A track of the road (`track = "left" | "right"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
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
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MetricDeclaration {
    /// The row's label in tables, plots and JSON (free text, unique among the metrics).
    #[schemars(with = "String", example = &"seat W_k")]
    pub name: Spanned<String>,
    /// What is computed (see [`MetricKind`]).
    #[schemars(with = "MetricKind", example = &"wk_rms_acceleration")]
    pub kind: Spanned<MetricKind>,
    /// What it is computed of: a coordinate (accelerations), a spring or damper by its `name`
    /// (travel), a tyre spring by its `name` (tyre load), or a control (control input).
    #[schemars(with = "String", example = &"z_seat")]
    pub of: Spanned<String>,
    /// The unit shown with the row, instead of the one that follows from the spec (a
    /// coordinate's unit per s², a control's unit, …); a label only, the value is not
    /// converted.
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"deg")]
    pub unit: Option<Spanned<String>>,
}

/// `kind = "..."` of a `[[metrics]]` entry. Units come from the spec: a coordinate's unit per
/// s², a control's unit, an extension's unit (that of the coordinates it follows one to one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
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
    /// Largest dynamic load |k δe + c δė| of a tyre spring (and its tyre damper), in the
    /// spring's force unit.
    PeakTyreLoad,
    /// RMS of the dynamic load of a tyre.
    RmsTyreLoad,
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
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MassElement {
    /// Optional label used in reports.
    #[serde(default)]
    #[schemars(example = &"sprung mass")]
    pub name: Option<String>,
    /// Mass expression (usually a parameter), kg.
    #[schemars(with = "Expression", extend("x-unit" = "kg"), example = &"m_s")]
    pub mass: ExprText,
    /// Position of the mass (an expression in the coordinates), m.
    #[schemars(with = "Expression", extend("x-unit" = "m"), example = &"z_s")]
    pub position: ExprText,
}

/// `[[inertias]]`: `T += 1/2 * inertia * der(angle)^2`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InertiaElement {
    /// Optional label used in reports.
    #[serde(default)]
    #[schemars(example = &"body pitch")]
    pub name: Option<String>,
    /// Moment of inertia expression, kg·m².
    #[schemars(with = "Expression", extend("x-unit" = "kg·m²"), example = &"I_y")]
    pub inertia: ExprText,
    /// Rotation angle (an expression in the coordinates), rad.
    #[schemars(with = "Expression", extend("x-unit" = "rad"), example = &"theta")]
    pub angle: ExprText,
}

/// `[[springs]]`: `V += 1/2 * stiffness * extension^2`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpringElement {
    /// Optional label used in reports.
    #[serde(default)]
    #[schemars(example = &"suspension")]
    pub name: Option<String>,
    /// Stiffness expression, N/m (N·m/rad for a torsion spring whose extension is an angle).
    #[schemars(with = "Expression", extend("x-unit" = "N/m"), example = &"k_s")]
    pub stiffness: ExprText,
    /// Extension of the spring from its free length (an expression in the coordinates and
    /// disturbances), m.
    #[schemars(with = "Expression", extend("x-unit" = "m"), example = &"z_s - z_u")]
    pub extension: ExprText,
    /// What the spring is in a vehicle, for the metrics of `ridegen simulate`: `"suspension"`
    /// (its travel is reported) or `"tyre"` (its dynamic load is reported). Once any spring or
    /// damper declares a role, the name rules (`suspension`, `tyre`/`tire` in the name) are off.
    #[serde(default)]
    #[schemars(with = "Option<ElementRole>", example = &"suspension")]
    pub role: Option<Spanned<ElementRole>>,
}

/// `[[gravity]]`: `V += mass * g * height`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GravityElement {
    /// Optional label used in reports.
    #[serde(default)]
    #[schemars(example = &"bob")]
    pub name: Option<String>,
    /// Mass expression, kg.
    #[schemars(with = "Expression", extend("x-unit" = "kg"), example = &"m")]
    pub mass: ExprText,
    /// Height of the mass, positive upwards against gravity, m.
    #[schemars(with = "Expression", extend("x-unit" = "m"), example = &"-l*cos(theta)")]
    pub height: ExprText,
    /// Gravitational acceleration, m/s²; without it, the parameter `g` (which the spec must
    /// then declare).
    #[serde(default)]
    #[schemars(
        with = "Option<Expression>",
        extend("x-unit" = "m/s²"),
        example = &"9.81"
    )]
    pub g: Option<ExprText>,
}

/// `[[dampers]]`: `D += 1/2 * damping * der(extension)^2`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DamperElement {
    /// Optional label used in reports.
    #[serde(default)]
    #[schemars(example = &"suspension")]
    pub name: Option<String>,
    /// Damping coefficient expression, N·s/m.
    #[schemars(with = "Expression", extend("x-unit" = "N·s/m"), example = &"c_s")]
    pub damping: ExprText,
    /// Extension whose rate the damper resists (an expression in the coordinates and
    /// disturbances), m.
    #[schemars(with = "Expression", extend("x-unit" = "m"), example = &"z_s - z_u")]
    pub extension: ExprText,
    /// What the damper is in a vehicle: `"tyre"` (its force joins the dynamic load of the tyre
    /// spring of the same name, which must have role `"tyre"` too) or `"suspension"` (its travel
    /// is reported when no suspension spring has its name).
    #[serde(default)]
    #[schemars(with = "Option<ElementRole>", example = &"tyre")]
    pub role: Option<Spanned<ElementRole>>,
}

/// The role of a spring or damper in a vehicle (`role = "..."`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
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
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ActuatorElement {
    /// Optional label used in reports.
    #[serde(default)]
    #[schemars(example = &"active suspension")]
    pub name: Option<String>,
    /// Force expression (usually a control input; may also be a disturbance), N (N·m when
    /// `along` is an angle).
    #[schemars(with = "Expression", extend("x-unit" = "N"), example = &"f")]
    pub force: ExprText,
    /// The displacement the force does work along (an expression in the coordinates), m.
    #[schemars(with = "Expression", extend("x-unit" = "m"), example = &"z_s - z_u")]
    pub along: ExprText,
}

/// `[energies]`: raw T, V, D expressions, added to what the elements give.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawEnergies {
    /// Kinetic energy T, J.
    #[serde(default)]
    #[schemars(
        with = "Option<Expression>",
        extend("x-unit" = "J"),
        example = &"m_s*der(z_s)^2/2"
    )]
    pub kinetic: Option<ExprText>,
    /// Potential energy V, J.
    #[serde(default)]
    #[schemars(
        with = "Option<Expression>",
        extend("x-unit" = "J"),
        example = &"k_s*(z_s - z_u)^2/2"
    )]
    pub potential: Option<ExprText>,
    /// Rayleigh dissipation function D, W.
    #[serde(default)]
    #[schemars(
        with = "Option<Expression>",
        extend("x-unit" = "W"),
        example = &"c_s*(der(z_s) - der(z_u))^2/2"
    )]
    pub dissipation: Option<ExprText>,
}

/// A performance or measured output.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Identifier.
    #[schemars(with = "String", example = &"seat_acc")]
    pub name: Spanned<String>,
    /// Expression in the coordinates, their first and second derivatives and the inputs.
    #[schemars(with = "Expression", example = &"der(z_seat, 2)")]
    pub expr: ExprText,
    /// Unit, free text.
    #[serde(default)]
    #[schemars(example = &"m/s^2")]
    pub unit: String,
    /// Free text.
    #[serde(default)]
    #[schemars(example = &"Seat heave acceleration")]
    pub description: String,
}

/// `[simulation]`: defaults of the scenario (every key optional; the command line overrides
/// them). The defaults are those of `ridegen simulate` without a `[simulation]`.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(transform = crate::sim::scenario::document_defaults)]
pub struct SimulationSection {
    /// `"bump"` (the speed breaker), `"iso8608:X"` (an ISO 8608 random road of class X, A–H)
    /// or `"sweep"` (a sine sweep): road scenarios, they drive the road inputs; or `"step"` (a
    /// step of the disturbances listed in `step`, for models whose disturbances are not road
    /// heights).
    #[serde(default)]
    #[schemars(
        with = "Option<String>",
        regex(pattern = r"^\s*(bump|sweep|step|iso8608:[A-Ha-h])\s*$"),
        example = &"iso8608:C"
    )]
    pub scenario: Option<Spanned<String>>,
    /// Vehicle speed, m/s.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend("x-unit" = "m/s", "exclusiveMinimum" = 0),
        example = 10.0
    )]
    pub speed: Option<Spanned<f64>>,
    /// Simulated time, s.
    #[serde(default)]
    #[schemars(with = "Option<f64>", extend("x-unit" = "s", "exclusiveMinimum" = 0), example = 5.0)]
    pub duration: Option<Spanned<f64>>,
    /// Time step, s.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend("x-unit" = "s", "exclusiveMinimum" = 0),
        example = 0.0005
    )]
    pub time_step: Option<Spanned<f64>>,
    /// Wheelbase, an expression in the parameters, m; needed when the model has rear wheels
    /// (their road input is the front one delayed by wheelbase / speed).
    #[serde(default)]
    #[schemars(
        with = "Option<Expression>",
        extend("x-unit" = "m"),
        example = &"L1 + L2"
    )]
    pub wheelbase: Option<ExprText>,
    /// Speed-breaker height, m.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend("x-unit" = "m", "exclusiveMinimum" = 0),
        example = 0.08
    )]
    pub bump_height: Option<Spanned<f64>>,
    /// Speed-breaker length along the road, m.
    #[serde(default)]
    #[schemars(with = "Option<f64>", extend("x-unit" = "m", "exclusiveMinimum" = 0), example = 0.5)]
    pub bump_length: Option<Spanned<f64>>,
    /// Time at which the front wheels reach the speed breaker, s.
    #[serde(default)]
    #[schemars(with = "Option<f64>", range(min = 0), extend("x-unit" = "s"), example = 0.5)]
    pub bump_start: Option<Spanned<f64>>,
    /// Seed of the random road's phases, ≥ 0.
    #[serde(default)]
    #[schemars(with = "Option<i64>", range(min = 0), example = 7)]
    pub seed: Option<Spanned<i64>>,
    /// Sine-sweep amplitude, m.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend("x-unit" = "m", "exclusiveMinimum" = 0),
        example = 0.01
    )]
    pub sweep_amplitude: Option<Spanned<f64>>,
    /// Sine-sweep start frequency, Hz.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend("x-unit" = "Hz", "exclusiveMinimum" = 0),
        example = 1.0
    )]
    pub sweep_start: Option<Spanned<f64>>,
    /// Sine-sweep end frequency, Hz.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend("x-unit" = "Hz", "exclusiveMinimum" = 0),
        example = 25.0
    )]
    pub sweep_end: Option<Spanned<f64>>,
    /// Coordinate whose acceleration is the seat heave (without it: `z_seat`, else `z_s`).
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"z_seat")]
    pub seat: Option<Spanned<String>>,
    /// Pitch angle coordinate (without it: `theta` if there is one).
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"theta")]
    pub pitch: Option<Spanned<String>>,
    /// Roll angle coordinate (without it: `phi` if there is one).
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"phi")]
    pub roll: Option<Spanned<String>>,
    /// The `step` scenario: disturbance → final value of its step, in the disturbance's unit
    /// (those not listed stay 0), e.g. `step = { tau = 2.0 }`.
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "disturbance"),
        example = serde_json::json!({ "tau_d": 0.5 })
    )]
    pub step: IndexMap<Spanned<String>, Spanned<f64>>,
    /// When the steps start, s.
    #[serde(default)]
    #[schemars(with = "Option<f64>", range(min = 0), extend("x-unit" = "s"), example = 0.2)]
    pub step_start: Option<Spanned<f64>>,
    /// Rise time of the steps, a (1 − cos) ramp so that their rates are finite, s.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend("x-unit" = "s", "exclusiveMinimum" = 0),
        example = 0.01
    )]
    pub step_rise: Option<Spanned<f64>>,
}

/// `[synthesis]`: settings of the H∞ synthesis (`ridegen synth`, and the controllers of
/// `generate` and `build`). Every key is optional; the realizable designs need
/// `[synthesis.control_weights]`.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SynthesisSection {
    /// Performance outputs used by the `paper` formulation (z = C_z x), each once; without
    /// it: all of them.
    #[serde(default)]
    #[schemars(
        with = "Option<Vec<String>>",
        length(min = 1),
        example = serde_json::json!(["seat_acc", "pitch_acc"])
    )]
    pub paper_outputs: Option<Spanned<Vec<Spanned<String>>>>,
    /// Bound κ on the spectral norm of the realizable state-feedback gain, ‖K‖₂ ≤ κ, > 0
    /// (the unit of u per unit of x); without it: no bound.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend(
            "exclusiveMinimum" = 0,
            "maximum" = crate::spec::synthesis::SETTING_RANGE.1
        ),
        example = 2e5
    )]
    pub gain_bound: Option<Spanned<f64>>,
    /// Guaranteed decay rate α ≥ 0 of the realizable closed loops: Re λ ≤ −α, 1/s.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        range(min = 0, max = crate::spec::synthesis::SETTING_RANGE.1),
        extend("x-unit" = "1/s", "default" = crate::spec::synthesis::DEFAULT_DECAY_RATE),
        example = 0.5
    )]
    pub decay_rate: Option<Spanned<f64>>,
    /// Realizable formulation: performance output name → weight ≥ 0 (0 leaves the output
    /// out).
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "performance output"),
        transform = entries(serde_json::json!({
            "default": crate::spec::synthesis::DEFAULT_OUTPUT_WEIGHT,
            "minimum": 0,
            "maximum": crate::spec::synthesis::SETTING_RANGE.1,
        })),
        example = serde_json::json!({ "seat_acc": 1.0 })
    )]
    pub output_weights: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Realizable formulation: control name → weight ρ > 0 of the output ρ·u; required for
    /// every control by the realizable designs.
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "control"),
        transform = entries(serde_json::json!({
            "exclusiveMinimum": 0,
            "maximum": crate::spec::synthesis::SETTING_RANGE.1,
        })),
        example = serde_json::json!({ "f": 1e-3 })
    )]
    pub control_weights: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Realizable output feedback: measured output name → noise level ≥ 0, in the output's
    /// unit (y gets + level·v, v a new disturbance; a missing output has no noise).
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "measured output"),
        transform = entries(serde_json::json!({
            "minimum": 0,
            "maximum": crate::spec::synthesis::SETTING_RANGE.1,
        })),
        example = serde_json::json!({ "defl": 1e-3 })
    )]
    pub sensor_noise: IndexMap<Spanned<String>, Spanned<f64>>,
    /// The operating point (a `name` of `[[operating_points]]`) whose linear model the
    /// synthesis, the simulation, the generated code and the report use; without it: the
    /// first.
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"loaded")]
    pub operating_point: Option<Spanned<String>>,
    /// A robust and constrained state feedback besides the realizable designs: one gain for
    /// every corner of a parameter box and every actuator fault mode, with hard limits on
    /// outputs (see [`RobustSection`]); without it: none.
    #[serde(default)]
    pub robust: Option<RobustSection>,
}

/// `[synthesis.robust]`: one state-feedback gain u = Kx on the realizable formulation's plant
/// (its weights, with the overrides below) that keeps a common H∞ level γ at every corner of
/// the box `[synthesis.robust.parameters]` and in every fault mode of
/// `[synthesis.robust.faults]`, and every `[[synthesis.robust.limits]]` for every road
/// disturbance of energy at most `energy` (or `energy_from`). The decay rate is `[synthesis]
/// decay_rate`. Every key is optional; limits need `energy` or `energy_from`.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobustSection {
    /// The bound E on the disturbance energy ∫wᵀw dt the limits hold for, > 0, in the units
    /// of w squared times seconds: with `road = "height"` (the default) w is the derived
    /// model's disturbances (and their rates when it has them), e.g. m²·s for road heights;
    /// with `road = "velocity"` w is the input of the road filter under each wheel (the
    /// road's velocity above the cut-off), in (m/s)²·s. Not together with `energy_from`.
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend(
            "exclusiveMinimum" = 0,
            "maximum" = crate::spec::synthesis::SETTING_RANGE.1
        ),
        example = 1e-3
    )]
    pub energy: Option<Spanned<f64>>,
    /// The scenario whose disturbance energy is the bound: `"bump"`, the ∫wᵀw dt of the very
    /// w(t) that `ridegen simulate` feeds for the speed breaker of `[simulation]` (its height,
    /// length and speed); with `road = "velocity"`, of the road filter's input that makes the
    /// filter pass through the bump's heights. Not together with `energy`.
    #[serde(default)]
    #[schemars(with = "Option<EnergyScenario>", example = &"bump")]
    pub energy_from: Option<Spanned<EnergyScenario>>,
    /// What the disturbance w of the robust design is: `"height"` (the default), the model's
    /// road heights themselves; or `"velocity"`, the input of ISO 8608's first-order road
    /// ż_r = −2π n₀ v z_r + w under each wheel (v the `[simulation]` speed, n₀
    /// `cutoff_wavenumber`), so that the road heights become stable filter states, w is in
    /// m/s (the road's velocity above the cut-off), and tyre loads and deflections have no
    /// feedthrough from w. The gain does not use the filter's states (no sensor measures the
    /// road height), so the design exports like the others. Needs every disturbance of the
    /// model declared a road position.
    #[serde(default)]
    #[schemars(with = "Option<RoadModel>", example = &"velocity")]
    pub road: Option<Spanned<RoadModel>>,
    /// The cut-off wavenumber n₀ of `road = "velocity"`, cycles/m, > 0; default 0.01 (the
    /// first-order road of the constrained-suspension literature; at 20 m/s a cut-off of
    /// 1.26 rad/s).
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend(
            "exclusiveMinimum" = 0,
            "maximum" = crate::spec::synthesis::SETTING_RANGE.1
        ),
        example = 0.01
    )]
    pub cutoff_wavenumber: Option<Spanned<f64>>,
    /// Groups of disturbances that are one and the same input of the robust design: each
    /// group (two or more names, each disturbance in at most one group) gets one w, which
    /// drives all of its members; the other disturbances keep their own. E.g. the left and
    /// right wheels of each axle, for a road that is the same across the car's width (as the
    /// speed breaker is): the energy bound then holds for heave and pitch inputs, with no
    /// roll or warp input, which four independent road inputs allow and a rigid body cannot
    /// follow. `energy_from` needs the scenario the same under every member of a group.
    #[serde(default)]
    #[schemars(
        with = "Vec<Vec<String>>",
        inner(length(min = 2)),
        example = serde_json::json!([["zr_RL", "zr_RR"], ["zr_FL", "zr_FR"]])
    )]
    pub shared_inputs: Vec<Spanned<Vec<Spanned<String>>>>,
    /// Parameter name → `[min, max]`, absolute values in the parameter's unit, with min < max
    /// and the parameter's value inside; the gain must serve each of the 2^k corners of the
    /// box (the model re-derived there).
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, [f64; 2]>",
        extend("x-key" = "parameter"),
        example = serde_json::json!({ "m_s": [270.0, 375.0] })
    )]
    pub parameters: IndexMap<Spanned<String>, Spanned<Vec<Spanned<f64>>>>,
    /// Actuators that may fail; without it: none.
    #[serde(default)]
    pub faults: Option<FaultSection>,
    /// Hard limits on outputs, each for every disturbance of energy at most the bound, at
    /// every corner and in every fault mode.
    #[serde(default)]
    #[schemars(example = serde_json::json!([{ "travel": "suspension", "limit": 0.05 }]))]
    pub limits: Vec<LimitDeclaration>,
    /// What proves the limits: `"common_lyapunov"` (the default), the one Lyapunov matrix of
    /// the LMIs, which proves every limit on the convex hull of the vertices' data, and
    /// limits it cannot prove together are an error; or `"per_vertex"`, where it cannot: the
    /// LMIs then take the limits raised by the least factor the common matrix proves (and
    /// 2 %), and each vertex's and grid point's own closed loop is checked against the
    /// declared limits (the exact worst-case peak), a weaker promise that the report labels.
    /// Needs a limit.
    #[serde(default)]
    #[schemars(with = "Option<LimitsProofDeclaration>", example = &"per_vertex")]
    pub limits_proof: Option<Spanned<LimitsProofDeclaration>>,
    /// Performance outputs passed through the ISO 2631-1 W_k weighting before the norm (an
    /// acceleration in m/s², e.g. a seat's): the design targets what a passenger feels.
    #[serde(default)]
    #[schemars(with = "Vec<String>", example = serde_json::json!(["seat_acc"]))]
    pub wk: Vec<Spanned<String>>,
    /// Control name → bandwidth ω > 0 (rad/s) of a first-order actuator ω/(s + ω) between
    /// the command and the force; the command is then weighed by the control's
    /// `[synthesis.control_weights]` ρ, and a limit on the control is on the force.
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "control"),
        transform = entries(serde_json::json!({
            "exclusiveMinimum": 0,
            "maximum": crate::spec::synthesis::SETTING_RANGE.1,
        })),
        example = serde_json::json!({ "f": 300.0 })
    )]
    pub actuator_bandwidth: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Performance output name → weight ≥ 0 in the robust design instead of its
    /// `[synthesis.output_weights]` one (0 leaves it out: an output that the road reaches
    /// directly, such as a tyre deflection when w is the road height, must be left out, since
    /// the robust design needs no feedthrough from w to z).
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "performance output"),
        transform = entries(serde_json::json!({
            "minimum": 0,
            "maximum": crate::spec::synthesis::SETTING_RANGE.1,
        })),
        example = serde_json::json!({ "tyre_defl": 0.0 })
    )]
    pub output_weights: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Performance output name → the least reduction r, 0 ≤ r < 1, of its ISO 2631-1
    /// W_k-weighted RMS against the passive car that the robust design promises at every
    /// vertex (corner × fault mode): the exported controller and the passive car are
    /// simulated at each vertex on the bump of `[simulation]` (and on its ISO 8608 road when
    /// that is the scenario), and robust ≤ (1 − r) × passive must hold there, else the design
    /// fails. The output should be an acceleration in m/s² (e.g. a seat's); it need not be
    /// among `wk`. Every output of `wk` is reported the same way without a promise.
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "performance output"),
        transform = entries(serde_json::json!({
            "minimum": 0,
            "exclusiveMaximum": 1,
        })),
        example = serde_json::json!({ "seat_acc": 0.6 })
    )]
    pub comfort_reduction: IndexMap<Spanned<String>, Spanned<f64>>,
}

/// `energy_from = "..."` of `[synthesis.robust]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum EnergyScenario {
    /// The speed breaker of `[simulation]`.
    Bump,
}

/// `limits_proof = "..."` of `[synthesis.robust]`: what proves its limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LimitsProofDeclaration {
    /// The one Lyapunov matrix common to every vertex, on the hull of their data.
    CommonLyapunov,
    /// Each vertex's and grid point's own closed loop, where the common matrix cannot.
    PerVertex,
}

/// `road = "..."` of `[synthesis.robust]`: what its disturbance w is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum RoadModel {
    /// The model's road heights.
    Height,
    /// The input of a first-order road filter under each wheel, in m/s.
    Velocity,
}

/// `[synthesis.robust.faults]`: actuators that may lose effectiveness.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultSection {
    /// The controls whose actuators may fail, each once.
    #[schemars(with = "Vec<String>", length(min = 1), example = serde_json::json!(["f_FL", "f_FR"]))]
    pub may_fail: Spanned<Vec<Spanned<String>>>,
    /// The share of the force a failed actuator still delivers, in [0, 1) (0: none).
    #[serde(default)]
    #[schemars(
        with = "Option<f64>",
        extend("minimum" = 0, "exclusiveMaximum" = 1, "default" = 0.0),
        example = 0.0
    )]
    pub effectiveness: Option<Spanned<f64>>,
    /// How many of them may fail together, ≥ 1 and at most their number.
    #[serde(default)]
    #[schemars(
        with = "Option<i64>",
        extend("minimum" = 1, "default" = 1),
        example = 1
    )]
    pub at_once: Option<Spanned<i64>>,
}

/// `[[synthesis.robust.limits]]`: |signal(t)| ≤ `limit` for every disturbance of energy at
/// most the bound. Exactly one of `output`, `travel`, `tyre_load` and `control` names the
/// signal; it must not depend on the disturbance directly (its peak would be unbounded for a
/// bounded energy).
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LimitDeclaration {
    /// A performance output, by name.
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"susp_defl")]
    pub output: Option<Spanned<String>>,
    /// The travel (the deviation of the extension from the static one) of a suspension
    /// spring, by name.
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"suspension")]
    pub travel: Option<Spanned<String>>,
    /// The dynamic load of a tyre spring (with its tyre damper), by name; its `limit` is a
    /// ratio to the static load (1: the wheel just stays on the road).
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"tyre")]
    pub tyre_load: Option<Spanned<String>>,
    /// A control (the actuator force), by name.
    #[serde(default)]
    #[schemars(with = "Option<String>", example = &"f")]
    pub control: Option<Spanned<String>>,
    /// The limit, > 0: in the signal's unit (a tyre load: a ratio to the static load).
    #[schemars(
        with = "f64",
        extend(
            "exclusiveMinimum" = 0,
            "maximum" = crate::spec::synthesis::SETTING_RANGE.1
        ),
        example = 0.05
    )]
    pub limit: Spanned<f64>,
}

/// `[operating_point]` or one of `[[operating_points]]`: where the model is linearized. The
/// statics `∂V/∂q = Q` (at rest: q̇ = q̈ = ḋ = 0) are solved by a globalized Newton method for
/// the coordinates not `fixed` and the `trim` inputs, starting from `guess`. Values are in the
/// units the spec's expressions use for that coordinate or input (an angle that enters
/// `sin(th)` is in radians): nothing is converted. Every key is optional.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OperatingPointSection {
    /// Name (an identifier); required in `[[operating_points]]`.
    #[serde(default)]
    #[schemars(
        with = "Option<String>",
        extend("default" = crate::spec::DEFAULT_OPERATING_POINT),
        example = &"loaded"
    )]
    pub name: Option<Spanned<String>>,
    /// Coordinate → starting value of Newton's method (a coordinate not named starts at 0).
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "coordinate"),
        example = serde_json::json!({ "th": 3.1 })
    )]
    pub guess: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Coordinate → value it is held at (not solved for).
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "coordinate"),
        example = serde_json::json!({ "z_s": 0.0 })
    )]
    pub fixed: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Control or disturbance → constant value (an input not named is 0); for a `trim` input,
    /// the starting value of Newton's method.
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, f64>",
        extend("x-key" = "input"),
        example = serde_json::json!({ "payload": -1500.0 })
    )]
    pub inputs: IndexMap<Spanned<String>, Spanned<f64>>,
    /// Controls or disturbances whose constant values are unknowns of the statics (the trim
    /// force that holds a fixed coordinate), each once.
    #[serde(default)]
    #[schemars(with = "Vec<String>", example = serde_json::json!(["f"]))]
    pub trim: Vec<Spanned<String>>,
}

/// A schema transform for a table name → value: adds `keywords` (a JSON object) to the schema
/// of every entry (`additionalProperties`), e.g. the default of a missing entry or a range.
fn entries(keywords: serde_json::Value) -> impl FnMut(&mut schemars::Schema) {
    move |schema: &mut schemars::Schema| {
        if let (Some(entry), Some(keywords)) = (
            schema
                .get_mut("additionalProperties")
                .and_then(|v| v.as_object_mut()),
            keywords.as_object(),
        ) {
            entry.extend(keywords.clone());
        }
    }
}
