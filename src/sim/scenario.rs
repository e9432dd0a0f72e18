//! Scenario settings and the run of every loop on one scenario.
//!
//! Settings come from three places, later ones overriding earlier ones: the defaults (the
//! paper's speed breaker: 0.1 m high, 0.6 m long, 5 m/s, front wheels at 0.2 s, 3 s
//! simulated), the spec's optional `[simulation]` section
//! ([`SimulationSection`](crate::spec::schema::SimulationSection)), and the command line.
//!
//! The spec's declarations ([`crate::spec::roles`]) are resolved here too: where each road
//! input is (`road = { behind, track }`, the position evaluated with the parameters' values),
//! the steps of the `step` scenario, and the `[[metrics]]` to report. A road scenario drives
//! the road inputs and holds the other disturbances at 0; with no road input at all it is
//! refused, with an error at the first disturbance that says what to declare.
//!
//! [`run`] simulates the passive loop first, then each named controller, all on the same
//! input, by exact discretization of the linear model; [`run_with`] can integrate the full
//! equations of motion by RK4 instead.

use super::SimError;
use super::closed_loop::ClosedLoop;
use super::nonlinear::NonlinearPlant;
use super::response::{Method, Response, TimeGrid, closed_loop_response, disturbance_input};
use super::road::{
    Bump, Excitation, InputMapping, InputSource, RandomRoad, Road, RoadClass, RoadError, RoadPoint,
    RoadProfile, Side, Step, Sweep, wheel_of,
};
use crate::control::Controller;
use crate::mechanics::model::parse_located;
use crate::mechanics::{Derivation, Model};
use crate::spec::roles::is_metres;
use crate::spec::schema::{ExprText, MetricKind, Track};
use crate::spec::{Location, Spec, SpecError};

/// Which road.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioKind {
    /// The speed breaker.
    Bump,
    /// An ISO 8608 random road of a class.
    Iso8608(RoadClass),
    /// A sine sweep.
    Sweep,
    /// Steps of the disturbances listed in the settings' `steps` (not a road).
    Step,
}

impl ScenarioKind {
    /// Parses `bump`, `sweep` or `iso8608:X` (X = A…H).
    pub fn parse(text: &str) -> Result<ScenarioKind, RoadError> {
        let text = text.trim();
        match text {
            "bump" => Ok(ScenarioKind::Bump),
            "sweep" => Ok(ScenarioKind::Sweep),
            "step" => Ok(ScenarioKind::Step),
            _ => match text.strip_prefix("iso8608:") {
                Some(class) => Ok(ScenarioKind::Iso8608(RoadClass::parse(class)?)),
                None => Err(RoadError::Parameter(format!(
                    "unknown scenario `{text}`; expected bump, sweep, iso8608:X with X a road \
                     class A-H (e.g. iso8608:C), or step"
                ))),
            },
        }
    }

    /// The name as written on the command line.
    pub fn label(&self) -> String {
        match self {
            ScenarioKind::Bump => "bump".into(),
            ScenarioKind::Sweep => "sweep".into(),
            ScenarioKind::Step => "step".into(),
            ScenarioKind::Iso8608(class) => format!("iso8608:{}", class.letter()),
        }
    }
}

/// Simulated time of the speed-breaker scenario without a `duration`, s.
pub(crate) const BUMP_DURATION: f64 = 3.0;

/// Simulated time of the random road and the sweep without a `duration`, s.
pub(crate) const ROAD_DURATION: f64 = 10.0;

/// Everything that defines a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioSettings {
    /// Which road.
    pub kind: ScenarioKind,
    /// Speed (m/s).
    pub speed: f64,
    /// Simulated time (s); `None`: 3 s for the bump, 10 s otherwise.
    pub duration: Option<f64>,
    /// Time step (s).
    pub time_step: f64,
    /// Wheelbase (m), if known.
    pub wheelbase: Option<f64>,
    /// The speed breaker.
    pub bump: Bump,
    /// Seed of the random road.
    pub seed: u64,
    /// Cosines per track of the random road.
    pub road_components: usize,
    /// Sweep amplitude (m).
    pub sweep_amplitude: f64,
    /// Sweep start frequency (Hz).
    pub sweep_start_hz: f64,
    /// Sweep end frequency (Hz).
    pub sweep_end_hz: f64,
    /// Coordinate of the seat heave, by name (`None`: `z_seat`, else `z_s`).
    pub seat: Option<String>,
    /// Pitch coordinate (`None`: `theta` if present).
    pub pitch: Option<String>,
    /// Roll coordinate (`None`: `phi` if present).
    pub roll: Option<String>,
    /// Declared road points, per disturbance in model order (`None` in the list: not a road
    /// input); `None`: the spec declares none, the name rules apply.
    pub road_points: Option<Vec<Option<RoadPoint>>>,
    /// The `step` scenario: disturbance → final value.
    pub steps: Vec<(String, f64)>,
    /// The `step` scenario: start (s) and rise time (s).
    pub step: Step,
    /// Declared `[[metrics]]`; `None`: the default rows.
    pub metrics: Option<Vec<DeclaredMetric>>,
}

/// One `[[metrics]]` entry of the spec (its names checked at load).
#[derive(Clone, Debug, PartialEq)]
pub struct DeclaredMetric {
    /// Label.
    pub name: String,
    /// What is computed.
    pub kind: MetricKind,
    /// Of what (a coordinate, element or control name).
    pub of: String,
    /// The unit the spec gives the row (`None`: the one that follows from the spec).
    pub unit: Option<String>,
    /// Where `of` is written (errors found at run time point here).
    pub location: Location,
}

impl Default for ScenarioSettings {
    fn default() -> Self {
        ScenarioSettings {
            kind: ScenarioKind::Bump,
            speed: 5.0,
            duration: None,
            time_step: 1e-3,
            wheelbase: None,
            bump: Bump::default(),
            seed: 1,
            road_components: 200,
            sweep_amplitude: 0.005,
            sweep_start_hz: 0.5,
            sweep_end_hz: 20.0,
            seat: None,
            pitch: None,
            roll: None,
            road_points: None,
            steps: Vec::new(),
            step: Step {
                start: 0.2,
                rise: 0.01,
            },
            metrics: None,
        }
    }
}

/// Writes the defaults of [`ScenarioSettings::default`] into the JSON Schema of
/// `[simulation]` ([`SimulationSection`](crate::spec::schema::SimulationSection)), so that the
/// schema and the reference page state the defaults the simulator really uses.
pub(crate) fn document_defaults(schema: &mut schemars::Schema) {
    let d = ScenarioSettings::default();
    let defaults: [(&str, serde_json::Value); 12] = [
        ("scenario", d.kind.label().into()),
        ("speed", d.speed.into()),
        ("time_step", d.time_step.into()),
        ("bump_height", d.bump.height.into()),
        ("bump_length", d.bump.length.into()),
        ("bump_start", d.bump.start.into()),
        ("seed", d.seed.into()),
        ("sweep_amplitude", d.sweep_amplitude.into()),
        ("sweep_start", d.sweep_start_hz.into()),
        ("sweep_end", d.sweep_end_hz.into()),
        ("step_start", d.step.start.into()),
        ("step_rise", d.step.rise.into()),
    ];
    let Some(properties) = schema.get_mut("properties").and_then(|p| p.as_object_mut()) else {
        return;
    };
    for (key, value) in defaults {
        if let Some(property) = properties.get_mut(key).and_then(|p| p.as_object_mut()) {
            property.insert("default".into(), value);
        }
    }
    // The duration's default depends on the scenario: said in words, from the same constants.
    if let Some(duration) = properties
        .get_mut("duration")
        .and_then(|p| p.as_object_mut())
    {
        duration.insert(
            "x-default".into(),
            format!("{BUMP_DURATION} for the bump, {ROAD_DURATION} otherwise").into(),
        );
    }
}

impl ScenarioSettings {
    /// The defaults overridden by the spec's `[simulation]` section; the wheelbase
    /// expression is evaluated with the parameters' values.
    pub fn from_spec(spec: &Spec, model: &Model) -> Result<ScenarioSettings, SpecError> {
        let metrics = (!spec.file.metrics.is_empty()).then(|| {
            spec.file
                .metrics
                .iter()
                .map(|m| DeclaredMetric {
                    name: m.name.get_ref().clone(),
                    kind: *m.kind.get_ref(),
                    of: m.of.get_ref().clone(),
                    unit: m.unit.as_ref().map(|u| u.get_ref().trim().to_string()),
                    location: spec.location(spec.source.offset_in_string(m.of.span(), 0)),
                })
                .collect()
        });
        let mut s = ScenarioSettings {
            road_points: declared_road_points(spec, model)?,
            metrics,
            ..ScenarioSettings::default()
        };
        let Some(section) = &spec.file.simulation else {
            return Ok(s);
        };
        if let Some(text) = &section.scenario {
            s.kind = ScenarioKind::parse(text.get_ref())
                .map_err(|e| SpecError::at(spec.location(text.span().start), e.to_string()))?;
        }
        let number = |v: &Option<toml::Spanned<f64>>, default: f64| {
            v.as_ref().map_or(default, |v| *v.get_ref())
        };
        s.speed = number(&section.speed, s.speed);
        s.duration = section.duration.as_ref().map(|d| *d.get_ref());
        s.time_step = number(&section.time_step, s.time_step);
        s.bump.height = number(&section.bump_height, s.bump.height);
        s.bump.length = number(&section.bump_length, s.bump.length);
        s.bump.start = number(&section.bump_start, s.bump.start);
        s.sweep_amplitude = number(&section.sweep_amplitude, s.sweep_amplitude);
        s.sweep_start_hz = number(&section.sweep_start, s.sweep_start_hz);
        s.sweep_end_hz = number(&section.sweep_end, s.sweep_end_hz);
        s.step.start = number(&section.step_start, s.step.start);
        s.step.rise = number(&section.step_rise, s.step.rise);
        s.steps = section
            .step
            .iter()
            .map(|(name, value)| (name.get_ref().clone(), *value.get_ref()))
            .collect();
        if let Some(seed) = &section.seed {
            s.seed = (*seed.get_ref()).max(0) as u64;
        }
        let name = |v: &Option<toml::Spanned<String>>| v.as_ref().map(|v| v.get_ref().clone());
        s.seat = name(&section.seat);
        s.pitch = name(&section.pitch);
        s.roll = name(&section.roll);
        if let Some(text) = &section.wheelbase {
            let location = spec.location(text.span().start);
            let value = parameter_value(spec, model, text, "the wheelbase")?;
            if !(value.is_finite() && value > 0.0) {
                return Err(SpecError::at(
                    location,
                    format!("the wheelbase evaluates to {value}; expected a length > 0"),
                ));
            }
            s.wheelbase = Some(value);
        }
        if let (Some(points), Some(wheelbase), Some(wheelbase_text)) =
            (&s.road_points, s.wheelbase, &section.wheelbase)
        {
            for (point, disturbance) in points.iter().zip(&spec.file.disturbances) {
                let Some(point) = point else { continue };
                if point.behind > wheelbase {
                    let at = disturbance
                        .road
                        .as_ref()
                        .and_then(|r| r.get_ref().behind.as_ref())
                        .map_or(wheelbase_text.span().start, |b| b.span().start);
                    return Err(SpecError::at(
                        spec.location(at),
                        format!(
                            "the road input `{}` is {} m behind the front axle, beyond the \
                             wheelbase ({wheelbase} m); expected a position on the vehicle, \
                             0 ≤ behind ≤ wheelbase",
                            disturbance.name.get_ref(),
                            point.behind
                        ),
                    ));
                }
            }
        }
        // The time grid's limits, checked here so the error points at the spec's setting.
        if let Err(e) = s.grid() {
            let at = section
                .time_step
                .as_ref()
                .or(section.duration.as_ref())
                .map_or(0, |v| v.span().start);
            return Err(SpecError::at(spec.location(at), e.to_string()));
        }
        Ok(s)
    }

    /// The simulated time.
    pub fn duration(&self) -> f64 {
        self.duration.unwrap_or(match self.kind {
            ScenarioKind::Bump => BUMP_DURATION,
            _ => ROAD_DURATION,
        })
    }

    /// The time grid.
    pub fn grid(&self) -> Result<TimeGrid, SimError> {
        TimeGrid::new(self.duration(), self.time_step)
    }

    /// What the scenario excites.
    pub fn excitation(&self, model: &Model) -> Result<Excitation, SimError> {
        if self.kind == ScenarioKind::Step {
            let Step { start, rise } = self.step;
            if !(start.is_finite() && start >= 0.0) {
                return Err(SimError::Parameter(format!(
                    "the step start is {start} s; expected a finite number ≥ 0"
                )));
            }
            if !(rise.is_finite() && rise > 0.0) {
                return Err(SimError::Parameter(format!(
                    "the step rise time is {rise} s; expected a finite number > 0"
                )));
            }
            // Each target in its disturbance's unit (a name not in the model is refused
            // where the steps are mapped to inputs).
            let targets = self
                .steps
                .iter()
                .map(|(name, value)| {
                    let unit = model
                        .disturbances
                        .iter()
                        .find(|d| d.name == *name)
                        .map_or("", |d| d.unit.trim());
                    let value = crate::audit::render::format_g(*value, 6);
                    if unit.is_empty() {
                        format!("{name} to {value}")
                    } else {
                        format!("{name} to {value} {unit}")
                    }
                })
                .collect();
            return Ok(Excitation::Step {
                step: self.step.clone(),
                targets,
            });
        }
        Ok(Excitation::Road(self.road()?))
    }

    /// The road (of a road scenario; the step scenario has none).
    pub fn road(&self) -> Result<Road, SimError> {
        let profile = match self.kind {
            ScenarioKind::Step => {
                return Err(SimError::Unsupported(
                    "the step scenario has no road".to_string(),
                ));
            }
            ScenarioKind::Bump => RoadProfile::Bump(self.bump.clone()),
            ScenarioKind::Iso8608(class) => {
                RoadProfile::Random(RandomRoad::new(class, self.seed, self.road_components)?)
            }
            ScenarioKind::Sweep => RoadProfile::Sweep(Sweep {
                amplitude: self.sweep_amplitude,
                start_hz: self.sweep_start_hz,
                end_hz: self.sweep_end_hz,
                duration: self.duration(),
            }),
        };
        Ok(Road::new(profile, self.speed, self.wheelbase)?)
    }
}

/// The value of an expression in the parameters only (`what` names it in errors): definitions
/// substituted within the engine's budgets, as for every other expression of the spec (so
/// evaluating it is bounded too); then only parameters may remain (a definition in the
/// parameters, `L = "L1 + L2"`, is one).
fn parameter_value(
    spec: &Spec,
    model: &Model,
    text: &ExprText,
    what: &str,
) -> Result<f64, SpecError> {
    let location = spec.location(text.span().start);
    let expr = parse_located(&spec.source, text, &model.table)?;
    let expanded = model
        .table
        .expand_definitions_within_budget(&expr)
        .map_err(|why| SpecError::at(location.clone(), format!("{what} is too large: {why}")))?;
    if expanded
        .atoms()
        .iter()
        .any(|a| model.table.kind(a.symbol).varies_in_time())
    {
        return Err(SpecError::at(
            location,
            format!(
                "{what} must be an expression in the parameters only; expected e.g. \"L1 + L2\""
            ),
        ));
    }
    Ok(model.evaluate_expanded(&expanded, &|_| 0.0))
}

/// The road points the spec declares (`road = { behind, track }` on disturbances), per
/// disturbance; `None` if it declares none.
fn declared_road_points(
    spec: &Spec,
    model: &Model,
) -> Result<Option<Vec<Option<RoadPoint>>>, SpecError> {
    if !crate::spec::roles::declares_road_inputs(&spec.file) {
        return Ok(None);
    }
    let mut points = Vec::with_capacity(spec.file.disturbances.len());
    for disturbance in &spec.file.disturbances {
        let Some(road) = &disturbance.road else {
            points.push(None);
            continue;
        };
        let road = road.get_ref();
        let behind = match &road.behind {
            Some(text) => {
                let what = format!(
                    "the position of road input `{}`",
                    disturbance.name.get_ref()
                );
                let value = parameter_value(spec, model, text, &what)?;
                if !(value.is_finite() && value >= 0.0) {
                    return Err(SpecError::at(
                        spec.location(text.span().start),
                        format!(
                            "{what} evaluates to {value} m; expected a distance ≥ 0 behind the \
                             front axle (the front wheels are at 0)"
                        ),
                    ));
                }
                value
            }
            None => 0.0,
        };
        let side = match road.track.as_ref().map(|t| *t.get_ref()) {
            Some(Track::Right) => Side::Right,
            Some(Track::Left) | None => Side::Left,
        };
        points.push(Some(RoadPoint::declared(behind, side)));
    }
    Ok(Some(points))
}

/// What drives each disturbance of `model` in the scenario `settings` describe; refuses a
/// scenario that drives nothing, with an error at the model's first disturbance (or
/// coordinate) that says what to declare.
pub fn input_mapping(
    model: &Model,
    settings: &ScenarioSettings,
    includes_rates: bool,
) -> Result<InputMapping, SimError> {
    let at = model.disturbances.first().map_or_else(
        || model.coordinates[0].location.clone(),
        |d| d.location.clone(),
    );
    let sources: Vec<InputSource> = if settings.kind == ScenarioKind::Step {
        let sources: Vec<InputSource> = model
            .disturbances
            .iter()
            .map(|d| {
                settings
                    .steps
                    .iter()
                    .find(|(name, _)| *name == d.name)
                    .map_or(InputSource::Zero, |(_, value)| InputSource::Step(*value))
            })
            .collect();
        if let Some((name, _)) = settings
            .steps
            .iter()
            .find(|(name, _)| !model.disturbances.iter().any(|d| d.name == *name))
        {
            return Err(SimError::Model(format!(
                "{at}: the step of `{name}` is not that of a disturbance of `{}`; expected one \
                 of: {}",
                model.name,
                names(&model.disturbances)
            )));
        }
        if !sources.iter().any(|s| *s != InputSource::Zero) {
            return Err(SimError::Model(format!(
                "{at}: the step scenario steps no disturbance; expected `step = {{ NAME = VALUE \
                 }}` in [simulation] with the final value of one or more of: {}",
                names(&model.disturbances)
            )));
        }
        sources
    } else {
        let points: Vec<Option<RoadPoint>> = match &settings.road_points {
            Some(points) => points.clone(),
            None => {
                // The name rules: a disturbance in m (or without a unit) is a road height,
                // placed by its corner suffix.
                let mut points = Vec::with_capacity(model.disturbances.len());
                for d in &model.disturbances {
                    if !is_metres(&d.unit) {
                        points.push(None);
                        continue;
                    }
                    let wheel = wheel_of(&d.name);
                    if wheel.axle == super::road::Axle::Rear && settings.wheelbase.is_none() {
                        return Err(SimError::Road(RoadError::NoWheelbase(d.name.clone())));
                    }
                    points.push(Some(RoadPoint::of_wheel(
                        wheel,
                        settings.wheelbase.unwrap_or(0.0),
                    )));
                }
                points
            }
        };
        if points.iter().all(Option::is_none) {
            let what = match model.disturbances.first() {
                None => format!("`{}` has no disturbances", model.name),
                Some(d) => format!(
                    "no disturbance of `{}` is a road input (`{}` is in \"{}\")",
                    model.name, d.name, d.unit
                ),
            };
            return Err(SimError::Model(format!(
                "{at}: {what}, and the scenario `{}` drives road inputs only; expected \
                 `road = {{ behind = \"0\" }}` on each [[disturbances]] that is a road height \
                 under a wheel (in m), or scenario = \"step\" in [simulation] with `step = {{ \
                 NAME = VALUE }}` for the disturbances to step, and [[metrics]] of what to report",
                settings.kind.label()
            )));
        }
        points
            .into_iter()
            .map(|p| p.map_or(InputSource::Zero, InputSource::Road))
            .collect()
    };
    Ok(InputMapping {
        sources: model
            .disturbances
            .iter()
            .map(|d| d.name.clone())
            .zip(sources)
            .collect(),
        includes_rates,
    })
}

fn names(variables: &[crate::mechanics::model::VariableInfo]) -> String {
    variables
        .iter()
        .map(|v| v.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The coordinates the comfort metrics are about, by index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ComfortCoordinates {
    /// Seat heave.
    pub seat: Option<usize>,
    /// Pitch.
    pub pitch: Option<usize>,
    /// Roll.
    pub roll: Option<usize>,
}

impl ComfortCoordinates {
    /// Resolves the settings' names in a model; without them, and in a spec without
    /// `[[metrics]]`, the defaults `z_seat` (else `z_s`), `theta` and `phi` where they exist.
    pub fn resolve(model: &Model, settings: &ScenarioSettings) -> Result<Self, SimError> {
        let find = |name: &str| model.coordinates.iter().position(|c| c.name == name);
        let chosen = |given: &Option<String>, defaults: &[&str]| match given {
            Some(name) => find(name).map(Some).ok_or_else(|| {
                SimError::Model(format!(
                    "`{name}` is not a coordinate of `{}`; expected one of: {}",
                    model.name,
                    model
                        .coordinates
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }),
            None => Ok(defaults.iter().find_map(|d| find(d))),
        };
        // The name defaults stand in only for specs that declare no [[metrics]].
        let declared = settings.metrics.is_some();
        let defaults = |names: &'static [&'static str]| if declared { &[][..] } else { names };
        Ok(ComfortCoordinates {
            seat: chosen(&settings.seat, defaults(&["z_seat", "z_s"]))?,
            pitch: chosen(&settings.pitch, defaults(&["theta"]))?,
            roll: chosen(&settings.roll, defaults(&["phi"]))?,
        })
    }
}

/// One loop of a simulation.
#[derive(Clone, Debug)]
pub struct LoopRun {
    /// Its name (`passive`, or the controller's name).
    pub name: String,
    /// The controller (`None`: passive).
    pub controller: Option<Controller>,
    /// The closed loop.
    pub closed_loop: ClosedLoop,
    /// Its response.
    pub response: Response,
}

/// Every loop on one scenario.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// The settings.
    pub settings: ScenarioSettings,
    /// The road, or the steps.
    pub excitation: Excitation,
    /// What drives each disturbance.
    pub mapping: InputMapping,
    /// The time grid.
    pub grid: TimeGrid,
    /// Comfort coordinates.
    pub comfort: ComfortCoordinates,
    /// How the loops were integrated.
    pub integrator: Integrator,
    /// The passive loop first, then each controller in the order given.
    pub loops: Vec<LoopRun>,
}

/// How the loops are integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Exact discretization of the linear model (the default).
    Linear,
    /// RK4 on the full equations of motion ([`NonlinearPlant`]).
    Nonlinear,
}

/// Simulates the passive loop and every named controller on the scenario, on the linear model.
pub fn run(
    derivation: &Derivation,
    settings: &ScenarioSettings,
    controllers: &[(String, Controller)],
) -> Result<Simulation, SimError> {
    run_with(derivation, settings, controllers, Integrator::Linear)
}

/// [`run`] with a choice of integrator. The closed loops (for frequency responses) are those
/// of the linear model either way.
pub fn run_with(
    derivation: &Derivation,
    settings: &ScenarioSettings,
    controllers: &[(String, Controller)],
    integrator: Integrator,
) -> Result<Simulation, SimError> {
    let ss = &derivation.state_space;
    let excitation = settings.excitation(&derivation.model)?;
    let grid = settings.grid()?;
    let mapping = input_mapping(&derivation.model, settings, ss.includes_rates)?;
    let comfort = ComfortCoordinates::resolve(&derivation.model, settings)?;
    let w = disturbance_input(&excitation, &mapping, &grid);
    let plant = match integrator {
        Integrator::Linear => None,
        Integrator::Nonlinear => Some(NonlinearPlant::new(derivation)?),
    };
    let mut loops = Vec::with_capacity(controllers.len() + 1);
    let all = std::iter::once(("passive".to_string(), None)).chain(
        controllers
            .iter()
            .map(|(n, c)| (n.clone(), Some(c.clone()))),
    );
    for (name, controller) in all {
        let closed_loop = ClosedLoop::new(ss, controller.as_ref()).map_err(|e| match e {
            SimError::Controller(m) => SimError::Controller(format!("controller `{name}`: {m}")),
            e => e,
        })?;
        let response = match &plant {
            None => closed_loop_response(&closed_loop, &w, &grid, Method::Exact)?,
            Some(plant) => plant.simulate(controller.as_ref(), &w, ss.includes_rates, &grid)?,
        };
        loops.push(LoopRun {
            name,
            controller,
            closed_loop,
            response,
        });
    }
    Ok(Simulation {
        settings: settings.clone(),
        excitation,
        mapping,
        grid,
        comfort,
        integrator,
        loops,
    })
}
