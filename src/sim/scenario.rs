//! Scenario settings and the run of every loop on one scenario.
//!
//! Settings come from three places, later ones overriding earlier ones: the defaults of the
//! issue (the paper's speed breaker: 0.1 m high, 0.6 m long, 5 m/s, front wheels at 0.2 s, 3 s
//! simulated), the spec's optional `[simulation]` section
//! ([`SimulationSection`](crate::spec::schema::SimulationSection)), and the command line.
//!
//! [`run`] simulates the passive loop first, then each named controller, all on the same road
//! input, by exact discretization of the linear model; [`run_with`] can integrate the full
//! equations of motion by RK4 instead.

use super::SimError;
use super::closed_loop::ClosedLoop;
use super::nonlinear::NonlinearPlant;
use super::response::{Method, Response, TimeGrid, road_input, simulate};
use super::road::{Bump, RandomRoad, Road, RoadClass, RoadError, RoadMapping, RoadProfile, Sweep};
use crate::control::Controller;
use crate::mechanics::model::parse_located;
use crate::mechanics::{Derivation, Model};
use crate::spec::{Spec, SpecError};

/// Which road.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioKind {
    /// The speed breaker.
    Bump,
    /// An ISO 8608 random road of a class.
    Iso8608(RoadClass),
    /// A sine sweep.
    Sweep,
}

impl ScenarioKind {
    /// Parses `bump`, `sweep` or `iso8608:X` (X = A…H).
    pub fn parse(text: &str) -> Result<ScenarioKind, RoadError> {
        let text = text.trim();
        match text {
            "bump" => Ok(ScenarioKind::Bump),
            "sweep" => Ok(ScenarioKind::Sweep),
            _ => match text.strip_prefix("iso8608:") {
                Some(class) => Ok(ScenarioKind::Iso8608(RoadClass::parse(class)?)),
                None => Err(RoadError::Parameter(format!(
                    "unknown scenario `{text}`; expected bump, sweep or iso8608:X with X a road \
                     class A-H (e.g. iso8608:C)"
                ))),
            },
        }
    }

    /// The name as written on the command line.
    pub fn label(&self) -> String {
        match self {
            ScenarioKind::Bump => "bump".into(),
            ScenarioKind::Sweep => "sweep".into(),
            ScenarioKind::Iso8608(class) => format!("iso8608:{}", class.letter()),
        }
    }
}

/// Simulated time of the speed-breaker scenario without a `duration`, s.
pub const BUMP_DURATION: f64 = 3.0;

/// Simulated time of the random road and the sweep without a `duration`, s.
pub const ROAD_DURATION: f64 = 10.0;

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
        }
    }
}

/// Writes the defaults of [`ScenarioSettings::default`] into the JSON Schema of
/// `[simulation]` ([`SimulationSection`](crate::spec::schema::SimulationSection)), so that the
/// schema and the reference page state the defaults the simulator really uses.
pub fn document_defaults(schema: &mut schemars::Schema) {
    let d = ScenarioSettings::default();
    let defaults: [(&str, serde_json::Value); 10] = [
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
        let mut s = ScenarioSettings::default();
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
        if let Some(seed) = &section.seed {
            s.seed = (*seed.get_ref()).max(0) as u64;
        }
        let name = |v: &Option<toml::Spanned<String>>| v.as_ref().map(|v| v.get_ref().clone());
        s.seat = name(&section.seat);
        s.pitch = name(&section.pitch);
        s.roll = name(&section.roll);
        if let Some(text) = &section.wheelbase {
            let location = spec.location(text.span().start);
            let expr = parse_located(&spec.source, text, &model.table)?;
            // Definitions substituted within the engine's budgets, as for every other
            // expression of the spec (so evaluating it is bounded too); then only parameters
            // may remain (a definition in the parameters, `L = "L1 + L2"`, is one).
            let expanded = model
                .table
                .expand_definitions_within_budget(&expr)
                .map_err(|why| {
                    SpecError::at(
                        location.clone(),
                        format!("the wheelbase is too large: {why}"),
                    )
                })?;
            if expanded
                .atoms()
                .iter()
                .any(|a| model.table.kind(a.symbol).varies_in_time())
            {
                return Err(SpecError::at(
                    location,
                    "the wheelbase must be an expression in the parameters only; expected e.g. \
                     \"L1 + L2\"",
                ));
            }
            let value = model.evaluate_expanded(&expanded, &|_| 0.0);
            if !(value.is_finite() && value > 0.0) {
                return Err(SpecError::at(
                    location,
                    format!("the wheelbase evaluates to {value}; expected a length > 0"),
                ));
            }
            s.wheelbase = Some(value);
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

    /// The road.
    pub fn road(&self) -> Result<Road, SimError> {
        let profile = match self.kind {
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
    /// Resolves the settings' names (or the defaults) in a model.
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
        Ok(ComfortCoordinates {
            seat: chosen(&settings.seat, &["z_seat", "z_s"])?,
            pitch: chosen(&settings.pitch, &["theta"])?,
            roll: chosen(&settings.roll, &["phi"])?,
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
    /// The road.
    pub road: Road,
    /// Disturbances → wheels.
    pub mapping: RoadMapping,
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
    let road = settings.road()?;
    let grid = settings.grid()?;
    let names: Vec<String> = derivation
        .model
        .disturbances
        .iter()
        .map(|d| d.name.clone())
        .collect();
    let mapping = RoadMapping::from_names(&names, ss.includes_rates, road.wheelbase)?;
    let comfort = ComfortCoordinates::resolve(&derivation.model, settings)?;
    let w = road_input(&road, &mapping, &grid);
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
            None => simulate(&closed_loop, &w, &grid, Method::Exact)?,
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
        road,
        mapping,
        grid,
        comfort,
        integrator,
        loops,
    })
}
