//! `ridegen generate SPEC --out DIR`: C, Rust and MATLAB/Octave code of the model and of the
//! controllers it embeds, and the designs record `DIR/designs/MODEL.toml` those come from
//! ([`codegen::generate_from_spec`]), written or (`--check`) compared; and how a code
//! generation's error reaches the user ([`codegen_error`]), which `fmu` and `build` share.

use super::{CliError, print_err};
use crate::codegen::{self, ControllerSource, Generation};
use crate::export::write::{prepare_dir, refuse_input};
use clap::Args;
use std::path::{Path, PathBuf};

/// Options of `ridegen generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// The spec file (TOML).
    pub spec: PathBuf,
    /// The output directory.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write nothing; exit with status 1 and name every stale, missing or obsolete file
    /// if DIR differs from a fresh generation.
    #[arg(long)]
    pub check: bool,
    /// Sample time (s) at which the output-feedback controller is discretized (Tustin).
    #[arg(long, value_name = "T")]
    pub sample_time: Option<f64>,
    /// Solve the H∞ designs again instead of reading DIR/designs/MODEL.toml (which is
    /// otherwise read while the spec is unchanged, so that the code does not depend on the
    /// machine's rounding), and rewrite that record.
    #[arg(long, conflicts_with = "no_controllers")]
    pub resynthesize: bool,
    /// Generate the model's code only, without controllers.
    #[arg(long)]
    pub no_controllers: bool,
    /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear
    /// model is used; default: `[synthesis] operating_point`, else the first.
    #[arg(long, value_name = "NAME")]
    pub operating_point: Option<String>,
}

/// Runs the command.
pub(super) fn run(args: GenerateArgs) -> Result<(), CliError> {
    let GenerateArgs {
        spec,
        out,
        check,
        sample_time,
        resynthesize,
        no_controllers,
        operating_point,
    } = args;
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

/// `--sample-time T`, checked the same way by every command that takes it.
pub(super) fn check_sample_time(t: f64) -> Result<(), CliError> {
    codegen::from_spec::check_sample_time(t).map_err(codegen_error)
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
        prepare_dir(out)?;
    }
    let Generation {
        files,
        model,
        command,
        failures,
    } = codegen::generate_from_spec(spec, out, sample_time, source, operating_point)
        .map_err(codegen_error)?;
    if check {
        let problems = codegen::check_freshness(out, &files, &model).map_err(codegen_error)?;
        if problems.is_empty() {
            return Ok(());
        }
        let list: Vec<String> = problems.iter().map(|p| format!("  {p}")).collect();
        return Err(CliError::Stale(format!(
            "{} is not up to date with {}:\n{}\nrun `{command}` to regenerate",
            out.display(),
            spec.display(),
            list.join("\n"),
        )));
    }
    for file in &files {
        refuse_input(&out.join(&file.path))?;
    }
    for problem in codegen::update_dir(out, &files, &model).map_err(codegen_error)? {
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

/// A code generation's error as the user reads it: the library's message, except where it
/// names an option (`--sample-time`); exit code 2 when the input explains it.
pub(super) fn codegen_error(e: codegen::CodegenError) -> CliError {
    match e {
        codegen::CodegenError::SampleTime(t) => CliError::Input(format!(
            "--sample-time must be a positive number of seconds; got {t}"
        )),
        e if e.is_input_error() => CliError::Input(e.to_string()),
        e => CliError::Internal(e.to_string()),
    }
}
