//! The `ridegen` command line: argument parsing, running a command, exit codes.
//!
//! Commands: `derive`, `audit`, `generate`, `fmu`, `simulate`, `build`, `synth`, `schema`.
//!
//! Exit codes: 0 success; 2 a problem with the user's input (spec, reference file, arguments;
//! the message names the file, line and column); 1 an internal error (a failed write, or a
//! bug — a panic is caught and reported as one, never shown raw), or `generate --check` found
//! stale files.

mod build;
pub mod controllers;
pub mod fmu;
mod output;
mod schema;
mod simulate;
pub mod synth;

use crate::audit::{self, render};
use crate::codegen;
use crate::control::Controller;
use crate::escape;
use crate::mechanics::{Derivation, ModelError};
use crate::spec::{self, SpecError};
use crate::synthesis::{Formulation, SynthError, SynthOptions};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

/// From a TOML spec of a lumped mechanical system to audited equations of motion and
/// state-space models.
#[derive(Debug, Parser)]
#[command(name = "ridegen", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Derive the equations of motion and the state-space model of a spec and print them.
    Derive {
        /// The spec file (TOML).
        spec: PathBuf,
        /// Also write the machine-readable model (JSON) to this file.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Also write a standalone LaTeX document to this file.
        #[arg(long, value_name = "FILE")]
        latex: Option<PathBuf>,
        /// Also write a Markdown document to this file.
        #[arg(long, value_name = "FILE")]
        markdown: Option<PathBuf>,
        /// Do not print the report on the terminal.
        #[arg(long, short)]
        quiet: bool,
        /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear
        /// model is printed and exported; default: `[synthesis] operating_point`, else the
        /// first. Every point's equilibrium and stability is reported either way.
        #[arg(long, value_name = "NAME")]
        operating_point: Option<String>,
    },
    /// Compare the derived equations with published ones, term by term.
    Audit {
        /// The spec file (TOML).
        spec: PathBuf,
        /// The published equations (TOML); defaults to the spec's `[model] reference`.
        #[arg(long, value_name = "FILE")]
        against: Option<PathBuf>,
        /// Also write the result (JSON) to this file.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Generate C, Rust and MATLAB/Octave code of the model (and its controllers) under
    /// OUT/{c,rust,matlab}/.
    Generate {
        /// The spec file (TOML).
        spec: PathBuf,
        /// The output directory.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Write nothing; exit with status 1 and name every stale, missing or obsolete file
        /// if DIR differs from a fresh generation.
        #[arg(long)]
        check: bool,
        /// Sample time (s) at which the output-feedback controller is discretized (Tustin).
        #[arg(long, value_name = "T")]
        sample_time: Option<f64>,
        /// Solve the H∞ designs again instead of reading DIR/designs/MODEL.toml (which is
        /// otherwise read while the spec is unchanged, so that the code does not depend on the
        /// machine's rounding), and rewrite that record.
        #[arg(long, conflicts_with = "no_controllers")]
        resynthesize: bool,
        /// Generate the model's code only, without controllers.
        #[arg(long)]
        no_controllers: bool,
        /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear
        /// model is used; default: `[synthesis] operating_point`, else the first.
        #[arg(long, value_name = "NAME")]
        operating_point: Option<String>,
    },
    /// Export the plant and its closed loops as FMI 2.0 FMUs (Model Exchange and
    /// Co-Simulation) into DIR, for Simulink, Dymola, OpenModelica and other FMI tools.
    Fmu(fmu::FmuArgs),
    /// Simulate the passive car (and any given controllers) on a road scenario: metrics table,
    /// plots and an HTML report.
    Simulate(simulate::SimulateArgs),
    /// The whole pipeline: derive, audit, synthesize, simulate, generate code, and write
    /// DIR/report.html.
    Build(build::BuildArgs),
    /// Design H∞ controllers (state feedback, dynamic output feedback) by LMIs, verify them
    /// independently and print them.
    Synth {
        /// The spec file (TOML).
        spec: PathBuf,
        /// `paper`: Theorems 1 and 2 of the paper as printed (z = C_z x, no control
        /// weighting); `realizable`: weighted outputs with feedthrough, control effort and
        /// sensor noise from the spec's `[synthesis]`.
        #[arg(long, value_enum, default_value_t = FormulationArg::Realizable)]
        formulation: FormulationArg,
        /// Also write the designs (JSON) to this file.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Instead of the designs, print the state-feedback γ against a bound on ‖K‖₂.
        #[arg(long)]
        sweep: bool,
        /// Instead of the designs, the robust design's γ against a limit of
        /// `[[synthesis.robust.limits]]`: `KIND[:NAME]=FROM..TO:N` sets every limit of that kind
        /// (`output`, `travel`, `tyre_load`, `control`), or only the one on NAME, to N values
        /// evenly from FROM to TO, designs each and says where feasibility breaks, e.g.
        /// `control=1000..6000:6`.
        #[arg(long, value_name = "KIND[:NAME]=FROM..TO:N", conflicts_with = "sweep")]
        sweep_limit: Option<String>,
        /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear
        /// model is used; default: `[synthesis] operating_point`, else the first.
        #[arg(long, value_name = "NAME")]
        operating_point: Option<String>,
    },
    /// Print the JSON Schema of spec files (for editors: completion and checking), of
    /// reference files, or the reference page of every key.
    Schema(schema::SchemaArgs),
}

/// `--formulation` of `synth`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormulationArg {
    /// Theorems 1 and 2 of the paper, exactly.
    Paper,
    /// Weighted outputs with feedthrough, control effort, sensor noise.
    Realizable,
}

impl From<FormulationArg> for Formulation {
    fn from(f: FormulationArg) -> Self {
        match f {
            FormulationArg::Paper => Formulation::Paper,
            FormulationArg::Realizable => Formulation::Realizable,
        }
    }
}

/// Errors of a command, split by who can act on them.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The user's input is wrong (exit code 2).
    #[error("{0}")]
    Input(String),
    /// Something failed that the input does not explain (exit code 1).
    #[error("error: {0}")]
    Internal(String),
    /// `generate --check` found files that are not up to date (exit code 1).
    #[error("{0}")]
    Stale(String),
}

impl From<SpecError> for CliError {
    fn from(e: SpecError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<ModelError> for CliError {
    fn from(e: ModelError) -> Self {
        CliError::Input(e.to_string())
    }
}

/// Turns transparent huge pages off for this process (Linux; elsewhere nothing to do).
///
/// The binary's allocator (mimalloc, `src/main.rs`) advises huge pages for its memory and
/// returns freed memory to the kernel after 10 ms; the LMI solves allocate and free their
/// KKT matrices and factors (megabytes) at every interior-point iteration, so that each new
/// allocation faulted fresh 2 MiB pages in, which the kernel zeroes first. Measured on
/// `ridegen build specs/full_car_8dof_seat.toml`: 0.7–1.8 s of system time (a quarter of
/// the process's CPU, in `clear_page_erms`), 0.1–0.2 s without huge pages, the same user
/// time (README, "Speed").
pub fn without_transparent_huge_pages() {
    #[cfg(target_os = "linux")]
    // SAFETY: a plain system call with integer arguments; it only sets a flag of this process.
    unsafe {
        libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
    }
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) | CliError::Stale(_) => 1,
        }
    }
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    without_transparent_huge_pages();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version on stdout, usage errors (which quote the arguments) on stderr.
            let text = e.render().to_string();
            if e.use_stderr() {
                eprint!("{}", escape::terminal_text(&text));
                return 2;
            }
            return if print_out(&text).is_ok() { 0 } else { 1 };
        }
    };
    std::panic::set_hook(Box::new(|info| {
        print_err(&format!(
            "error: internal error (a bug in ridegen; please report it): {info}"
        ));
    }));
    // A large stack for the recursive symbolic work, as defence in depth behind the spec
    // limits on nesting (expressions, definitions).
    let worker = std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(move || run(cli));
    match worker.map(|handle| handle.join()) {
        Ok(Ok(Ok(()))) => 0,
        Ok(Ok(Err(e))) => {
            print_err(&e.to_string());
            e.exit_code()
        }
        Ok(Err(_)) => 1,
        Err(e) => {
            print_err(&format!(
                "error: internal error: cannot start the worker thread: {e}"
            ));
            1
        }
    }
}

/// Writes a report to stdout; every character outside the terminal's allow-list (escape
/// sequences, bells, bidirectional controls from the spec's text) is shown as `<U+XXXX>`. A
/// closed pipe (`ridegen derive … | head`) is not an error.
pub(crate) fn print_out(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let text = escape::terminal_text(text);
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CliError::Internal(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// Writes one line to stderr (progress, errors), escaped as by [`print_out`].
pub(crate) fn print_err(line: &str) {
    eprintln!("{}", escape::terminal_text(line));
}

/// The paths of a command's arguments: the files it reads, the files it writes and the
/// directories it writes into.
struct Paths<'a> {
    inputs: Vec<&'a Path>,
    files: Vec<&'a Path>,
    dirs: Vec<&'a Path>,
}

/// The paths a command reads and writes.
fn command_paths<'a>(command: &'a Command) -> Paths<'a> {
    fn some<'a>(paths: &[&'a Option<PathBuf>]) -> Vec<&'a Path> {
        paths.iter().filter_map(|p| p.as_deref()).collect()
    }
    let paths = |inputs: Vec<&'a Path>, files, dirs| Paths {
        inputs,
        files,
        dirs,
    };
    match command {
        Command::Derive {
            spec,
            json,
            latex,
            markdown,
            ..
        } => paths(vec![spec], some(&[json, latex, markdown]), Vec::new()),
        Command::Audit {
            spec,
            against,
            json,
        } => {
            let mut inputs = vec![spec.as_path()];
            inputs.extend(against.as_deref());
            paths(inputs, some(&[json]), Vec::new())
        }
        Command::Synth { spec, json, .. } => paths(vec![spec], some(&[json]), Vec::new()),
        Command::Generate { spec, out, .. } => paths(vec![spec], Vec::new(), vec![out]),
        Command::Fmu(args) => paths(vec![&args.spec], Vec::new(), vec![&args.out]),
        Command::Simulate(args) => {
            let mut inputs = vec![args.spec.as_path()];
            inputs.extend(args.controllers.as_deref());
            paths(inputs, some(&[&args.json]), some(&[&args.out]))
        }
        Command::Build(args) => paths(vec![&args.spec], Vec::new(), vec![&args.out]),
        Command::Schema(args) => paths(Vec::new(), some(&[&args.out]), Vec::new()),
    }
}

/// Runs one parsed command.
pub fn run(cli: Cli) -> Result<(), CliError> {
    // Output paths are checked before any work, so a wrong `--out` costs no simulation. No
    // output may replace an input: checked here for the files named on the command line, and
    // by every write (`output::write_atomic`) for the files of output directories.
    let paths = command_paths(&cli.command);
    for input in &paths.inputs {
        output::add_input(input);
    }
    for path in &paths.files {
        output::refuse_input(path)?;
        output::check_file_path(path)?;
    }
    for dir in &paths.dirs {
        output::check_dir(dir)?;
    }
    match cli.command {
        Command::Derive {
            spec,
            json,
            latex,
            markdown,
            quiet,
            operating_point,
        } => {
            let derivation = derive_at(&spec, operating_point.as_deref())?;
            if !quiet {
                print_out(&render::derivation_text(&derivation))?;
            }
            if let Some(path) = json {
                output::write_json(&path, &audit::export::derivation_json(&derivation))?;
            }
            if let Some(path) = latex {
                output::write_atomic(&path, render::derivation_latex(&derivation).as_bytes())?;
            }
            if let Some(path) = markdown {
                output::write_atomic(&path, render::derivation_markdown(&derivation).as_bytes())?;
            }
            Ok(())
        }
        Command::Audit {
            spec,
            against,
            json,
        } => {
            let loaded = spec::load(&spec)?;
            let reference_path = against.or_else(|| loaded.reference_path()).ok_or_else(|| {
                CliError::Input(format!(
                    "error: {}: no published equations to audit against; expected `--against FILE` \
                     or `reference = \"...\"` in [model]",
                    spec.display()
                ))
            })?;
            output::add_input(&reference_path);
            let (source, reference) = spec::load_reference(&reference_path)?;
            loaded.check_reference(&source, &reference)?;
            let derivation = Derivation::from_spec(&loaded)?;
            let result = audit::audit(&derivation, &source, &reference)?;
            print_out(&render::audit_text(&result))?;
            if let Some(path) = json {
                output::write_json(&path, &audit::export::audit_json(&result))?;
            }
            Ok(())
        }
        Command::Synth {
            spec,
            formulation,
            json,
            sweep,
            sweep_limit,
            operating_point,
        } => {
            let loaded = spec::load(&spec)?;
            let derivation = Derivation::at_operating_point(&loaded, operating_point.as_deref())?;
            let formulation = Formulation::from(formulation);
            let failed = |e: SynthError| synthesis_failure(&spec, &derivation, &[&e]);
            let model = derivation.model.name.clone();
            if let Some(arg) = sweep_limit {
                let (selector, values) = synth::parse_limit_sweep(&arg)
                    .map_err(|e| CliError::Input(format!("error: --sweep-limit {arg}: {e}")))?;
                let points =
                    crate::synthesis::robust::limit_sweep(&loaded, &derivation, &selector, &values)
                        .map_err(|e| robust_failure(&spec, &derivation, &e))?;
                print_out(&synth::limit_sweep_text(&model, &selector, &points))?;
                if let Some(path) = json {
                    output::write_json(
                        &path,
                        &synth::limit_sweep_json(&model, &selector, &points),
                    )?;
                }
                return Ok(());
            }
            if sweep {
                let (header, points) =
                    run_sweep(&derivation, formulation, &model).map_err(failed)?;
                print_out(&synth::sweep_text(&header, &points))?;
                if let Some(path) = json {
                    output::write_json(&path, &synth::sweep_json(&header, &points))?;
                }
                return Ok(());
            }
            let result = crate::synthesis::synthesize(&derivation, formulation).map_err(failed)?;
            // The robust design is built on the realizable formulation's plant: shown with it.
            let robust = (formulation == Formulation::Realizable
                && derivation.synthesis.robust.is_some())
            .then(|| crate::synthesis::robust_design(&loaded, &derivation));
            // The nominal output feedback analysed over the robust design's box.
            let analysis = match (&robust, result.output_feedback_controller()) {
                (Some(Ok(r)), Some(of)) => {
                    Some(crate::synthesis::robust_analysis::output_feedback_over_box(
                        &loaded,
                        &derivation,
                        &of,
                        r.energy,
                    ))
                }
                _ => None,
            };
            let mut text = synth::synthesis_text(&model, &result);
            if let Some(robust) = &robust {
                text.push_str(&synth::robust_text(robust));
            }
            if let Some(analysis) = &analysis {
                text.push_str(&synth::robust_output_feedback_text(analysis));
            }
            print_out(&text)?;
            if let Some(path) = json {
                let mut document =
                    synth::synthesis_json(&model, derivation.declared_point_name(), &result);
                if let Some(robust) = &robust {
                    document["robust"] = synth::robust_json(robust);
                }
                if let Some(analysis) = &analysis {
                    document["robust_output_feedback"] =
                        synth::robust_output_feedback_json(analysis);
                }
                output::write_json(&path, &document)?;
            }
            // The designs that worked are reported and exported; a failed one ends the
            // command with its reason (exit 2 when the input explains it, else 1).
            let mut failure = match result.failures().as_slice() {
                [] => None,
                failures => Some(synthesis_failure(&spec, &derivation, failures)),
            };
            if let Some(Err(e)) = &robust {
                failure = Some(merge_failures(
                    failure,
                    robust_failure(&spec, &derivation, e),
                ));
            }
            failure.map_or(Ok(()), Err)
        }
        Command::Generate {
            spec,
            out,
            check,
            sample_time,
            resynthesize,
            no_controllers,
            operating_point,
        } => {
            let source = if no_controllers {
                ControllerSource::None
            } else if resynthesize {
                ControllerSource::Resynthesize
            } else {
                ControllerSource::Record
            };
            generate(
                &spec,
                &out,
                check,
                sample_time,
                source,
                operating_point.as_deref(),
            )
        }
        Command::Fmu(args) => fmu::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Build(args) => build::run(&args),
        Command::Schema(args) => schema::run(&args),
    }
}

/// Where `ridegen generate` takes its controllers from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerSource {
    /// The record `OUT/designs/MODEL.toml` while the spec is unchanged, else a new synthesis
    /// ([`codegen::designs`]).
    Record,
    /// A new synthesis, whatever the record says.
    Resynthesize,
    /// No controllers.
    None,
}

/// The designs `ridegen generate` embeds: the realizable H∞ state feedback and output
/// feedback when the spec has `[synthesis]` settings for them (control weights), none
/// otherwise, and the robust state feedback when it declares `[synthesis.robust]`; read from the record under `out` while it matches the spec, else synthesized.
/// Each design succeeds or fails on its own; a synthesis that fails as a whole (e.g. an
/// unstabilizable plant) is a record of two failed designs.
pub fn generation_designs(
    derivation: &Derivation,
    spec: &Path,
    out: &Path,
    source: ControllerSource,
) -> Result<Option<codegen::designs::Designs>, CliError> {
    if derivation.synthesis.control_weights.is_empty() || source == ControllerSource::None {
        return Ok(None);
    }
    let bytes = spec::read_input_file(spec, spec::MAX_FILE_BYTES).map_err(|e| {
        CliError::Input(format!(
            "error: {}: cannot read the spec: {e}",
            spec.display()
        ))
    })?;
    let digest = codegen::designs::digest(&bytes);
    // A record is of one operating point: designs at another one are not its.
    let operating_point = derivation.declared_point_name().map(str::to_string);
    let record = out.join(codegen::designs::record_path(&derivation.model.name));
    if source == ControllerSource::Record
        && let Ok(bytes) = spec::read_input_file(&record, spec::MAX_FILE_BYTES)
        && let Ok(text) = String::from_utf8(bytes)
    {
        let designs = codegen::designs::Designs::parse(&text, &record)
            .map_err(|e| CliError::Input(format!("error: {e}")))?;
        if designs.spec_digest == digest && designs.operating_point == operating_point {
            return Ok(Some(designs));
        }
    }
    let designs = match crate::synthesis::synthesize(derivation, Formulation::Realizable) {
        Ok(result) => codegen::designs::Designs::of(&result, digest, operating_point),
        Err(e) => {
            let failed =
                codegen::designs::Designs::of_failure(&e.to_string(), digest, operating_point);
            if e.is_input_error() {
                failed
            } else {
                return Err(CliError::Internal(e.to_string()));
            }
        }
    };
    if derivation.synthesis.robust.is_none() {
        return Ok(Some(designs));
    }
    let loaded = spec::load(spec)?;
    let robust = crate::synthesis::robust_design(&loaded, derivation).and_then(|result| {
        let controller = crate::synthesis::robust_controller(derivation, &result)?;
        Ok((result, controller))
    });
    Ok(Some(match robust {
        Ok((result, controller)) => designs.with_robust(Ok((&result, &controller))),
        Err(e) if e.is_input_error() => designs.with_robust(Err(e.to_string())),
        Err(e) => return Err(robust_failure(spec, derivation, &e)),
    }))
}

/// A synthesis error as the user reads it: the spec's file, and the line and column of the
/// `[synthesis]` setting it blames where it blames one.
pub(crate) fn located_synthesis_error(
    spec: &Path,
    derivation: &Derivation,
    e: &SynthError,
) -> String {
    let settings = &derivation.synthesis;
    match e.blames(settings).and_then(|s| settings.locations.of(&s)) {
        Some(location) => format!("{location}: {e}"),
        None => format!("{}: {e}", spec.display()),
    }
}

/// The error that ends a command whose designs failed: each failure on its own line, located
/// where a setting explains it; exit code 2 when the input explains every one, else 1.
fn synthesis_failure(spec: &Path, derivation: &Derivation, failures: &[&SynthError]) -> CliError {
    let lines: Vec<String> = failures
        .iter()
        .map(|e| located_synthesis_error(spec, derivation, e))
        .collect();
    if failures.iter().all(|e| e.is_input_error()) {
        let lines: Vec<String> = lines.iter().map(|l| format!("error: {l}")).collect();
        CliError::Input(lines.join("\n"))
    } else {
        CliError::Internal(lines.join("\nerror: "))
    }
}

/// The controllers of `designs` (none without), read as from the record under `out`.
fn designs_controllers(
    derivation: &Derivation,
    out: &Path,
    designs: &Option<codegen::designs::Designs>,
) -> Result<GenerationControllers, CliError> {
    let record = out.join(codegen::designs::record_path(&derivation.model.name));
    let Some(d) = designs else {
        return Ok(GenerationControllers::default());
    };
    let malformed = |e: codegen::designs::DesignsError| CliError::Input(format!("error: {e}"));
    let (state_feedback, output_feedback) = d.controllers(&record).map_err(malformed)?;
    Ok(GenerationControllers {
        state_feedback,
        output_feedback,
        robust: d.robust_controller(&record).map_err(malformed)?,
        failures: d.failures(),
    })
}

/// The controllers `ridegen generate` embeds.
#[derive(Clone, Debug, Default)]
pub struct GenerationControllers {
    /// The state feedback, unless its design failed (or there is none).
    pub state_feedback: Option<Controller>,
    /// The output feedback, likewise.
    pub output_feedback: Option<Controller>,
    /// The robust state feedback of `[synthesis.robust]`, likewise.
    pub robust: Option<Controller>,
    /// The designs that failed, named with the reason.
    pub failures: Vec<String>,
}

/// The controllers `ridegen generate` would embed ([`generation_designs`]).
pub fn generation_controllers(
    derivation: &Derivation,
    spec: &Path,
    out: &Path,
    source: ControllerSource,
) -> Result<GenerationControllers, CliError> {
    let designs = generation_designs(derivation, spec, out, source)?;
    designs_controllers(derivation, out, &designs)
}

/// A robust design's failure as the user reads it: located at the `[synthesis.robust]`
/// setting it blames; exit code 2 when the spec explains it.
pub(crate) fn robust_failure(
    spec: &Path,
    derivation: &Derivation,
    e: &crate::synthesis::RobustError,
) -> CliError {
    let located = match e
        .blames()
        .and_then(|s| derivation.synthesis.locations.of(&s))
    {
        Some(location) => format!("error: {location}: robust state feedback: {e}"),
        None => format!("error: {}: robust state feedback: {e}", spec.display()),
    };
    if e.is_input_error() {
        CliError::Input(located)
    } else {
        CliError::Internal(located.trim_start_matches("error: ").to_string())
    }
}

/// Two failures of one command as one: both messages, exit 2 only if both are input errors.
fn merge_failures(first: Option<CliError>, second: CliError) -> CliError {
    match (first, second) {
        (None, second) => second,
        (Some(CliError::Input(a)), CliError::Input(b)) => CliError::Input(format!("{a}\n{b}")),
        (Some(a), b) => {
            let text = |e: CliError| e.to_string().trim_start_matches("error: ").to_string();
            CliError::Internal(format!("{}\nerror: {}", text(a), text(b)))
        }
    }
}

/// Sample time of the generated discrete output-feedback controller when none is given, s.
pub const DEFAULT_SAMPLE_TIME: f64 = 1e-3;

/// What `ridegen generate` produces.
pub struct Generation {
    /// The files (code, and the designs record when there are controllers).
    pub files: Vec<codegen::GeneratedFile>,
    /// The model's name.
    pub model: String,
    /// The command that regenerates them.
    pub command: String,
    /// The designs that failed, named with the reason (their controllers are missing).
    pub failures: Vec<String>,
}

/// What `ridegen generate SPEC --out OUT [--sample-time T] [--operating-point NAME]`
/// produces. The freshness test of `generated/` calls this too, so it checks exactly what the
/// command would write.
pub fn generated_files(
    spec: &Path,
    out: &Path,
    sample_time: Option<f64>,
    source: ControllerSource,
    operating_point: Option<&str>,
) -> Result<Generation, CliError> {
    if let Some(t) = sample_time
        && !(t.is_finite() && t > 0.0)
    {
        return Err(CliError::Input(format!(
            "error: --sample-time must be a positive number of seconds; got {t}"
        )));
    }
    let derivation = derive_at(spec, operating_point)?;
    let designs = generation_designs(&derivation, spec, out, source)?;
    let embedded = designs_controllers(&derivation, out, &designs)?;
    // A discretized dynamic controller needs a sample time: 1 ms unless given.
    let dynamic = embedded.output_feedback.is_some()
        || embedded.robust.as_ref().is_some_and(|c| c.order() > 0);
    let sample_time = sample_time.or(dynamic.then_some(DEFAULT_SAMPLE_TIME));
    let controllers = codegen::Controllers {
        state_feedback: embedded.state_feedback.as_ref(),
        output_feedback: embedded.output_feedback.as_ref(),
        robust: embedded.robust.as_ref(),
    };
    let mut options = codegen::Options::new(path_text(spec), path_text(out));
    options.sample_time = sample_time;
    options.operating_point = operating_point.map(str::to_string);
    let mut files =
        codegen::generate(&derivation, &controllers, &options).map_err(codegen_error)?;
    let command = options.command();
    let mut failures = Vec::new();
    if let Some(designs) = &designs {
        let banner = format!(
            "# {} from {} (model {}). Do not edit by hand; regenerate: {} --resynthesize",
            codegen::BANNER_MARKER,
            escape::toml_comment(&path_text(spec)),
            derivation.model.name,
            escape::toml_comment(&command)
        );
        files.push(codegen::GeneratedFile::sealed(
            codegen::designs::record_path(&derivation.model.name),
            designs.to_text(&banner),
        ));
        failures = designs.failures();
    }
    Ok(Generation {
        files,
        model: derivation.model.name.clone(),
        command,
        failures,
    })
}

/// `ridegen generate`: writes (or with `check`, compares) the generated files. The model's
/// code is written even when a design fails; the failure then ends the command with exit
/// code 1, naming the design and why.
fn generate(
    spec: &Path,
    out: &Path,
    check: bool,
    sample_time: Option<f64>,
    source: ControllerSource,
    operating_point: Option<&str>,
) -> Result<(), CliError> {
    if !check {
        output::prepare_dir(out)?;
    }
    let Generation {
        files,
        model,
        command,
        failures,
    } = generated_files(spec, out, sample_time, source, operating_point)?;
    if check {
        let problems = codegen::sync::check(out, &files, &model).map_err(codegen_error)?;
        if problems.is_empty() {
            return Ok(());
        }
        let list: Vec<String> = problems.iter().map(|p| format!("  {p}")).collect();
        return Err(CliError::Stale(format!(
            "error: {} is not up to date with {}:\n{}\nrun `{command}` to regenerate",
            out.display(),
            spec.display(),
            list.join("\n"),
        )));
    }
    for file in &files {
        output::refuse_input(&out.join(&file.path))?;
    }
    for problem in codegen::sync::write(out, &files, &model).map_err(codegen_error)? {
        let verb = match problem.kind {
            codegen::ProblemKind::Stale => "updated",
            codegen::ProblemKind::Missing => "created",
            codegen::ProblemKind::Obsolete => "removed",
        };
        print_err(&format!("{verb} {}", problem.path.display()));
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(CliError::Internal(format!(
            "{}: the model's code is written, without these controllers:\n  {}",
            spec.display(),
            failures.join("\n  ")
        )))
    }
}

/// A path as the user wrote it, with `/` separators (for the banner of generated files).
pub(crate) fn path_text(path: &Path) -> String {
    path.to_string_lossy().replace('\\', "/")
}

pub(crate) fn codegen_error(e: codegen::CodegenError) -> CliError {
    match e {
        codegen::CodegenError::Unsupported(_)
        | codegen::CodegenError::Controller(_)
        | codegen::CodegenError::NotGenerated(_)
        | codegen::CodegenError::Edited(_) => CliError::Input(e.to_string()),
        codegen::CodegenError::Template { .. } | codegen::CodegenError::Io { .. } => {
            CliError::Internal(e.to_string().trim_start_matches("error: ").to_string())
        }
    }
}

/// The state-feedback design without a gain bound, then γ for bounds from its ‖K‖₂ down to
/// 10⁻⁴ of it (two points per decade).
fn run_sweep<'a>(
    d: &'a Derivation,
    formulation: Formulation,
    model: &'a str,
) -> Result<(synth::SweepHeader<'a>, Vec<crate::synthesis::SweepPoint>), SynthError> {
    let mut settings = d.synthesis.clone();
    settings.gain_bound = None;
    let opts = SynthOptions {
        with_output_feedback: false,
        ..SynthOptions::default()
    };
    let free = crate::synthesis::synthesize_with(d, formulation, &settings, &opts)?;
    let sf = free.state_feedback.as_ref().map_err(Clone::clone)?;
    let bounds = crate::synthesis::sweep_bounds(sf.design.gain_norm, 1e4, 9);
    let points =
        crate::synthesis::gain_sweep(d, formulation, &settings, &opts.state_feedback, &bounds)?;
    let header = synth::SweepHeader {
        model,
        operating_point: d.declared_point_name(),
        formulation: formulation.name(),
        passive: free.open_loop_hinf,
        gamma: sf.design.gamma,
        verified: sf.design.closed_loop_norm,
        gain_norm: sf.design.gain_norm,
        max_abs_gain: sf.max_abs_gain,
    };
    Ok((header, points))
}

/// Loads a spec and runs every mechanics phase.
pub fn derive(path: &Path) -> Result<Derivation, CliError> {
    derive_at(path, None)
}

/// Loads a spec and runs every mechanics phase, the linear model used downstream about the
/// operating point `choice` (`--operating-point NAME`; `None`: the spec's choice).
pub fn derive_at(path: &Path, choice: Option<&str>) -> Result<Derivation, CliError> {
    let loaded = spec::load(path)?;
    Ok(Derivation::at_operating_point(&loaded, choice)?)
}
