//! The `ridegen` command line: argument parsing, dispatch to a command, exit codes.
//!
//! Commands: `derive`, `audit`, `generate`, `fmu`, `simulate`, `build`, `synth`, `schema`,
//! each in a file of its own (`derive.rs`, …, with its options and its `run`), as cargo's
//! are; this file has the parser, the checks of the paths every command names, and the
//! dispatch; `stack.rs` the stack a command runs on.
//!
//! Exit codes: 0 success; 2 a problem with the user's input (spec, reference file, arguments;
//! the message names the file, line and column); 1 an internal error (a failed write, or a
//! bug — a panic, or an overflow of the command's stack, is reported as one, never shown
//! raw), or `generate --check` found stale files.

mod audit;
mod build;
pub(crate) mod controllers;
mod derive;
mod fmu;
mod generate;
mod schema;
mod simulate;
mod stack;
pub(crate) mod synth;

pub use audit::AuditArgs;
pub use build::BuildArgs;
pub use derive::DeriveArgs;
pub use fmu::FmuArgs;
pub use generate::GenerateArgs;
pub use schema::SchemaArgs;
pub use simulate::SimulateArgs;
pub use synth::FormulationArg;
pub use synth::SynthArgs;

use crate::escape;
use crate::export::{self, WriteError};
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

/// Errors of a command, split by who can act on them. Each holds its message as the
/// library's errors give theirs (no `error: ` prefix): [`CliError::report`] adds that, for
/// the user.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The user's input is wrong (exit code 2).
    #[error("{0}")]
    Input(String),
    /// Something failed that the input does not explain (exit code 1).
    #[error("{0}")]
    Internal(String),
    /// `generate --check` found files that are not up to date (exit code 1).
    #[error("{0}")]
    Stale(String),
    /// Several failures of one command (designs that failed each for its own reason), one
    /// message a line.
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
    Several(Vec<CliError>),
}

impl From<SpecError> for CliError {
    fn from(e: SpecError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<WriteError> for CliError {
    fn from(e: WriteError) -> Self {
        if e.is_input_error() {
            CliError::Input(e.to_string())
        } else {
            CliError::Internal(e.to_string())
        }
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
/// KKT matrices and factors (megabytes) at every interior-point iteration, so that with huge
/// pages each new allocation faults fresh 2 MiB pages in, which the kernel zeroes first:
/// system time for nothing (README, "Speed", has the figures).
pub fn without_transparent_huge_pages() {
    #[cfg(target_os = "linux")]
    // SAFETY: a plain system call with integer arguments; it only sets a flag of this process.
    unsafe {
        libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
    }
}

impl CliError {
    /// The process exit code: 2 when the input explains the failure (every one of several),
    /// else 1.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) | CliError::Stale(_) => 1,
            CliError::Several(errors) if errors.iter().all(|e| e.exit_code() == 2) => 2,
            CliError::Several(_) => 1,
        }
    }

    /// The text the user reads: each message after `error: ` (several, one a line).
    pub fn report(&self) -> String {
        match self {
            CliError::Several(errors) => errors
                .iter()
                .map(CliError::report)
                .collect::<Vec<_>>()
                .join("\n"),
            other => error_line(&other.to_string()),
        }
    }

    /// Both failures of one command as one (their messages in order); exit code 2 only if
    /// the input explains both.
    pub fn and(self, second: CliError) -> CliError {
        let mut errors = match self {
            CliError::Several(errors) => errors,
            first => vec![first],
        };
        match second {
            CliError::Several(more) => errors.extend(more),
            second => errors.push(second),
        }
        CliError::Several(errors)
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
        print_error(&format!(
            "internal error (a bug in ridegen; please report it): {info}"
        ));
    }));
    run_on_command_stack(|| run(cli))
}

/// Runs a command on the command stack (`stack.rs`) and returns the process exit code. A panic
/// is reported by the hook `main` sets and caught here: exit code 1.
fn run_on_command_stack(command: impl FnOnce() -> Result<(), CliError>) -> i32 {
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        stack::on_command_stack(command)
    }));
    match outcome {
        Ok(Ok(())) => 0,
        Ok(Err(e)) => {
            print_err(&e.report());
            e.exit_code()
        }
        Err(_) => 1,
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

/// Writes an error that ends the process without a [`CliError`] (a panic, a failed start)
/// to stderr, as [`CliError::report`] words the others.
pub fn print_error(message: &str) {
    print_err(&error_line(message));
}

/// An error as the user reads it: the one place that puts `error: ` before a message.
fn error_line(message: &str) -> String {
    format!("error: {message}")
}

/// The paths of a command's arguments: the files it reads, the files it writes, the
/// directories it writes into, and the output directories it only compares with (`generate
/// --check`, which must work in a folder it may not write into).
struct Paths<'a> {
    inputs: Vec<&'a Path>,
    files: Vec<&'a Path>,
    dirs: Vec<&'a Path>,
    compared_dirs: Vec<&'a Path>,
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
        compared_dirs: Vec::new(),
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
        Command::Generate(args) if args.check => Paths {
            compared_dirs: vec![&args.out],
            ..paths(vec![&args.spec], Vec::new(), Vec::new())
        },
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
    // by every write (`export::write_file`) for the files of output directories.
    let paths = command_paths(&cli.command);
    for input in &paths.inputs {
        export::write::add_input(input);
    }
    for path in &paths.files {
        export::write::refuse_input(path)?;
        export::write::check_output_file(path)?;
    }
    for dir in &paths.dirs {
        export::write::check_output_dir(dir)?;
    }
    for dir in &paths.compared_dirs {
        export::write::check_dir(dir)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{Location, SpecError};

    /// A library error's message reaches the user once prefixed, whichever way it became a
    /// command's error.
    #[test]
    fn the_report_puts_error_before_each_message_once() {
        let location = Location {
            file: "car.toml".into(),
            line: 3,
            column: 7,
        };
        let spec = CliError::from(SpecError::at(location, "bad; expected good"));
        assert_eq!(spec.to_string(), "car.toml:3:7: bad; expected good");
        assert_eq!(spec.report(), "error: car.toml:3:7: bad; expected good");
        assert_eq!(spec.exit_code(), 2);
        let internal = CliError::Internal("cannot write `x`: disk full".into());
        assert_eq!(internal.report(), "error: cannot write `x`: disk full");
        assert_eq!(internal.exit_code(), 1);
        // A stale listing: one error, its continuation lines unprefixed.
        let stale =
            CliError::Stale("out is not up to date with s.toml:\n  missing: a\nrun `x`".into());
        assert_eq!(
            stale.report(),
            "error: out is not up to date with s.toml:\n  missing: a\nrun `x`"
        );
        assert_eq!(stale.exit_code(), 1);
    }

    /// An error that quotes a located one (a robust design's re-derivation at a corner of its
    /// box) carries no prefix of its own inside: the user reads `error: ` once, at the start.
    #[test]
    fn a_quoted_error_has_no_prefix_inside() {
        let location = Location {
            file: "car.toml".into(),
            line: 3,
            column: 7,
        };
        let quoted = crate::synthesis::RobustError::Model {
            at: "m_s = 0".into(),
            source: crate::mechanics::ModelError::from(SpecError::at(location, "bad")),
        };
        let error = CliError::Input(format!("car.toml: robust state feedback: {quoted}"));
        assert_eq!(
            error.report(),
            "error: car.toml: robust state feedback: re-deriving the model with m_s = 0: \
             car.toml:3:7: bad"
        );
    }

    /// A command runs on a stack far deeper than a thread's default: 64 MiB of frames, which
    /// would overflow the 2 MiB of the test's thread (and the 8 MiB of a usual main thread).
    #[test]
    fn a_command_runs_on_its_own_deep_stack() {
        fn nested(levels: usize) -> usize {
            let frame = std::hint::black_box([levels as u8; 1024]);
            if levels == 0 {
                0
            } else {
                1 + nested(levels - 1) + usize::from(frame[levels % 1024] == 1)
            }
        }
        let levels = (64 << 20) / 1024;
        assert_eq!(
            run_on_command_stack(|| {
                assert!(nested(levels) >= levels);
                Ok(())
            }),
            0
        );
    }

    /// A command's error gives its exit code, and a panic exit code 1 (the hook that `main`
    /// sets reports it; here the default hook prints it).
    #[test]
    fn a_command_s_error_and_panic_give_their_exit_codes() {
        assert_eq!(
            run_on_command_stack(|| Err(CliError::Input("s.toml:1:1: bad".into()))),
            2
        );
        assert_eq!(run_on_command_stack(|| panic!("a bug, on purpose")), 1);
    }

    /// Several failures of one command: each on its own line after `error: `, exit code 2
    /// only when the input explains every one; nested ones flatten.
    #[test]
    fn several_failures_are_reported_one_a_line() {
        let input = |m: &str| CliError::Input(m.to_string());
        let both = input("s.toml:1:1: a").and(input("s.toml:2:1: b"));
        assert_eq!(both.report(), "error: s.toml:1:1: a\nerror: s.toml:2:1: b");
        assert_eq!(both.to_string(), "s.toml:1:1: a\ns.toml:2:1: b");
        assert_eq!(both.exit_code(), 2);
        let mixed = both.and(CliError::Internal("solver failed".into()));
        assert_eq!(
            mixed.report(),
            "error: s.toml:1:1: a\nerror: s.toml:2:1: b\nerror: solver failed"
        );
        assert_eq!(mixed.exit_code(), 1);
        let nested = input("x").and(input("y").and(input("z")));
        assert!(matches!(&nested, CliError::Several(errors) if errors.len() == 3));
        assert_eq!(nested.report(), "error: x\nerror: y\nerror: z");
    }
}
