//! `ridegen simulate SPEC`: the passive car and every given controller on one scenario (a road,
//! or steps of the disturbances).
//!
//! Prints the metrics table; with `--out DIR` writes the figures (SVG and PNG) and
//! `report.html`; with `--json FILE` the scenario, the metrics table and the per-loop metrics.
//! Scenario settings: defaults, then the spec's `[simulation]`, then the options here.

use super::CliError;
use super::controllers::read_controllers;
use crate::export;
use crate::mechanics::Derivation;
use crate::report::{self, DesignSummary, Report};
use crate::sim::metrics::{self, MetricsTable};
use crate::sim::{InputSource, Integrator, ScenarioKind, ScenarioSettings, SimError, Simulation};
use crate::spec;
use clap::Args;
use std::path::{Path, PathBuf};

/// Options of `ridegen simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The spec file (TOML).
    pub spec: PathBuf,
    /// Scenario: `bump` (speed breaker), `iso8608:X` (random road of class A-H), `sweep`, or
    /// `step` (the steps of the spec's `[simulation] step`).
    #[arg(long, value_name = "SCENARIO")]
    pub scenario: Option<String>,
    /// Vehicle speed (m/s).
    #[arg(long, value_name = "V")]
    pub speed: Option<f64>,
    /// Simulated time (s).
    #[arg(long, value_name = "T")]
    pub duration: Option<f64>,
    /// Time step (s).
    #[arg(long, value_name = "H")]
    pub time_step: Option<f64>,
    /// Seed of the random road.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Integrate the full (nonlinear) equations of motion by RK4 instead of the exact
    /// discretization of the linear model.
    #[arg(long)]
    pub nonlinear: bool,
    /// Controllers to simulate besides the passive car (JSON: `state_feedback.K`,
    /// `output_feedback.{Ac,Bc,Cc,Dc}`).
    #[arg(long, value_name = "FILE")]
    pub controllers: Option<PathBuf>,
    /// Write the figures (SVG, PNG) and report.html into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write the metrics (JSON) to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear model
    /// is used; default: `[synthesis] operating_point`, else the first.
    #[arg(long, value_name = "NAME")]
    pub operating_point: Option<String>,
}

impl From<SimError> for CliError {
    fn from(e: SimError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<report::ReportError> for CliError {
    fn from(e: report::ReportError) -> Self {
        CliError::Internal(e.to_string())
    }
}

/// Runs the command.
pub(super) fn run(args: &SimulateArgs) -> Result<(), CliError> {
    let loaded = spec::load(&args.spec)?;
    let derivation = Derivation::at_operating_point(&loaded, args.operating_point.as_deref())?;
    let mut settings = ScenarioSettings::from_spec(&loaded, &derivation.model)?;
    let bad = CliError::Input;
    if let Some(s) = &args.scenario {
        settings.kind = ScenarioKind::parse(s).map_err(|e| bad(format!("--scenario: {e}")))?;
    }
    if let Some(v) = args.speed {
        settings.speed = v;
    }
    if let Some(t) = args.duration {
        settings.duration = Some(t);
    }
    if let Some(h) = args.time_step {
        settings.time_step = h;
    }
    if let Some(seed) = args.seed {
        settings.seed = seed;
    }
    let controllers = match &args.controllers {
        Some(path) => read_controllers(&derivation, path)?,
        None => Vec::new(),
    };
    let pairs: Vec<_> = controllers
        .iter()
        .map(|c| (c.name.clone(), c.controller.clone()))
        .collect();
    let integrator = if args.nonlinear {
        Integrator::Nonlinear
    } else {
        Integrator::Linear
    };
    let simulation = crate::sim::run_with(&derivation, &settings, &pairs, integrator)?;
    let loop_metrics = metrics::evaluate(&derivation, &simulation)?;
    let table = MetricsTable::new(&loop_metrics);
    let mut text = format!(
        "{}: {} ({} s, step {} s, {})\n",
        derivation.model.name,
        simulation.excitation.describe(),
        simulation.grid.duration,
        simulation.grid.step,
        match integrator {
            Integrator::Linear => "linear model, exact discretization",
            Integrator::Nonlinear => "full equations of motion, RK4",
        }
    );
    text.push('\n');
    let lines_before = text.len();
    let comfort = &simulation.comfort;
    // With declared metrics, the line only when `[simulation]` names comfort coordinates
    // (the plots' titles still follow them).
    let named_comfort = comfort.seat.or(comfort.pitch).or(comfort.roll).is_some();
    if settings.metrics.is_none() || named_comfort {
        let coordinate =
            |i: Option<usize>| i.map(|i| derivation.model.coordinates[i].name.as_str());
        text.push_str(&format!(
            "seat heave: {}, pitch: {}, roll: {}\n",
            coordinate(comfort.seat).unwrap_or("none"),
            coordinate(comfort.pitch).unwrap_or("none"),
            coordinate(comfort.roll).unwrap_or("none")
        ));
    }
    let held: Vec<&str> = simulation
        .mapping
        .sources
        .iter()
        .filter(|(_, source)| *source == InputSource::Zero)
        .map(|(name, _)| name.as_str())
        .collect();
    if !held.is_empty() {
        text.push_str(&format!("held at 0: {}\n", held.join(", ")));
    }
    if text.len() > lines_before {
        text.push('\n');
    }
    text.push_str(&table.text());
    super::print_out(&text)?;
    let document = export::metrics::metrics_json(&derivation, &simulation, &table, &loop_metrics);
    if let Some(dir) = &args.out {
        let designs = controllers
            .iter()
            .filter_map(|c| {
                c.gamma.map(|gamma| {
                    let structure = match c.controller {
                        crate::control::Controller::StateFeedback { .. } => "state feedback",
                        crate::control::Controller::OutputFeedback { .. } => "output feedback",
                        crate::control::Controller::DynamicStateFeedback { .. } => {
                            "dynamic state feedback"
                        }
                    };
                    DesignSummary::of_controller(&c.name, structure, &c.controller, gamma, None)
                })
            })
            .collect();
        write_outputs(dir, &derivation, &simulation, table, designs, None)?;
    }
    if let Some(path) = &args.json {
        export::write_document(path, &document)?;
    }
    Ok(())
}

/// Writes the figures and report.html into `dir`.
pub(super) fn write_outputs(
    dir: &Path,
    derivation: &Derivation,
    simulation: &Simulation,
    table: MetricsTable,
    designs: Vec<DesignSummary>,
    robust: Option<report::RobustSummary>,
) -> Result<Vec<PathBuf>, CliError> {
    export::write::prepare_dir(dir)?;
    let mut written = Vec::new();
    let figures = report::figures(derivation, simulation)?;
    // Each figure is drawn on a thread of its own (plain data in, bytes out), the files
    // written in the figures' order.
    let drawn: Vec<_> = std::thread::scope(|scope| {
        let threads: Vec<_> = figures
            .iter()
            .map(|figure| {
                scope.spawn(move || Ok::<_, report::ReportError>((figure.svg()?, figure.png()?)))
            })
            .collect();
        threads
            .into_iter()
            .map(|t| {
                t.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    });
    for (figure, drawn) in figures.iter().zip(drawn) {
        let (svg, png) = drawn?;
        let path = dir.join(format!("{}.svg", figure.name));
        export::write_file(&path, svg.as_bytes())?;
        written.push(path);
        let path = dir.join(format!("{}.png", figure.name));
        export::write_file(&path, &png)?;
        written.push(path);
    }
    let page = report::html(&Report {
        title: format!("ridegen: {}", derivation.model.name),
        derivation,
        designs,
        scenario: Some(simulation.excitation.describe()),
        metrics: Some(table),
        figures,
        robust,
    })?;
    let path = dir.join("report.html");
    export::write_file(&path, page.as_bytes())?;
    written.push(path);
    Ok(written)
}
