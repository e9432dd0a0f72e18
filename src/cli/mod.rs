//! The `ridegen` command line: argument parsing, dispatch to a command, exit codes.
//!
//! Commands: `derive`, `audit`, `generate`, `fmu`, `simulate`, `build`, `synth`, `schema`,
//! each in a file of its own (`derive.rs`, …, with its options and its `run`), as cargo's
//! are; this file has the parser, the checks of the paths every command names, and the
//! dispatch.
//!
//! Exit codes: 0 success; 2 a problem with the user's input (spec, reference file, arguments;
//! the message names the file, line and column); 1 an internal error (a failed write, or a
//! bug — a panic is caught and reported as one, never shown raw), or `generate --check` found
//! stale files.

mod audit;
mod build;
pub mod controllers;
mod derive;
pub mod fmu;
mod generate;
mod output;
mod schema;
mod simulate;
pub mod synth;

pub use derive::{derive, derive_at};
pub use generate::{
    ControllerSource, DEFAULT_SAMPLE_TIME, Generation, GenerationControllers, generated_files,
    generation_controllers, generation_designs,
};
pub use synth::FormulationArg;

use crate::escape;
use crate::mechanics::ModelError;
use crate::spec::SpecError;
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
    Derive(derive::DeriveArgs),
    /// Compare the derived equations with published ones, term by term.
    Audit(audit::AuditArgs),
    /// Generate C, Rust and MATLAB/Octave code of the model (and its controllers) under
    /// OUT/{c,rust,matlab}/.
    Generate(generate::GenerateArgs),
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
    Synth(synth::SynthArgs),
    /// Print the JSON Schema of spec files (for editors: completion and checking), of
    /// reference files, or the reference page of every key.
    Schema(schema::SchemaArgs),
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
        Command::Derive(args) => paths(
            vec![&args.spec],
            some(&[&args.json, &args.latex, &args.markdown]),
            Vec::new(),
        ),
        Command::Audit(args) => {
            let mut inputs = vec![args.spec.as_path()];
            inputs.extend(args.against.as_deref());
            paths(inputs, some(&[&args.json]), Vec::new())
        }
        Command::Synth(args) => paths(vec![&args.spec], some(&[&args.json]), Vec::new()),
        Command::Generate(args) => paths(vec![&args.spec], Vec::new(), vec![&args.out]),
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
        Command::Derive(args) => derive::run(args),
        Command::Audit(args) => audit::run(args),
        Command::Synth(args) => synth::run(args),
        Command::Generate(args) => generate::run(args),
        Command::Fmu(args) => fmu::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Build(args) => build::run(&args),
        Command::Schema(args) => schema::run(&args),
    }
}
