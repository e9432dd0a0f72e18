//! `ridegen generate SPEC --out DIR`: C, Rust and MATLAB/Octave code of the model and of the
//! controllers it embeds, and the designs record `DIR/designs/MODEL.toml` those come from;
//! also what `fmu` and the freshness test of `generated/` take from it.

use super::derive::derive_at;
use super::synth::robust_failure;
use super::{CliError, print_err};
use crate::codegen;
use crate::control::Controller;
use crate::escape;
use crate::export::write::{prepare_dir, refuse_input};
use crate::mechanics::Derivation;
use crate::spec;
use crate::synthesis::Formulation;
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

/// Where `ridegen generate` takes its controllers from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerSource {
    /// The record `OUT/designs/MODEL.toml` while the spec is unchanged, else a new synthesis
    /// ([`codegen::Designs`]).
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
    let bytes = spec::read_input_file(spec, spec::MAX_FILE_BYTES)
        .map_err(|e| CliError::Input(format!("{}: cannot read the spec: {e}", spec.display())))?;
    let digest = codegen::designs::digest(&bytes);
    // A record is of one operating point: designs at another one are not its.
    let operating_point = derivation.declared_point_name().map(str::to_string);
    let record = out.join(codegen::designs::record_path(&derivation.model.name));
    if source == ControllerSource::Record
        && let Ok(bytes) = spec::read_input_file(&record, spec::MAX_FILE_BYTES)
        && let Ok(text) = String::from_utf8(bytes)
    {
        let designs = codegen::designs::Designs::parse(&text, &record)
            .map_err(|e| CliError::Input(e.to_string()))?;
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

/// The controllers of `designs` (none without), read as from the record under `out`.
pub(crate) fn designs_controllers(
    derivation: &Derivation,
    out: &Path,
    designs: &Option<codegen::designs::Designs>,
) -> Result<GenerationControllers, CliError> {
    let record = out.join(codegen::designs::record_path(&derivation.model.name));
    let Some(d) = designs else {
        return Ok(GenerationControllers::default());
    };
    let malformed = |e: codegen::designs::RecordError| CliError::Input(e.to_string());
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

/// Sample time of the generated discrete output-feedback controller when none is given, s
/// (`--sample-time`'s default for `generate`, `fmu` and `build`).
pub const DEFAULT_SAMPLE_TIME: f64 = 1e-3;

/// `--sample-time T`, checked the same way by every command that takes it.
pub(crate) fn check_sample_time(t: f64) -> Result<(), CliError> {
    if t.is_finite() && t > 0.0 {
        Ok(())
    } else {
        Err(CliError::Input(format!(
            "--sample-time must be a positive number of seconds; got {t}"
        )))
    }
}

/// Refuses controllers of the wrong shape for the model, located in the record under `out`
/// that they were read from (a synthesized design always fits; `fmu` lets the robust loop
/// alone fail, [`super::fmu`]).
fn check_record_shapes(
    derivation: &Derivation,
    out: &Path,
    designs: &codegen::designs::Designs,
) -> Result<(), CliError> {
    match record_shape_errors(derivation, out, designs)?
        .into_iter()
        .flatten()
        .next()
    {
        Some(mismatch) => Err(CliError::Input(mismatch.to_string())),
        None => Ok(()),
    }
}

/// The controllers of `designs` that do not fit the model, each located in the record under
/// `out` that they were read from, in the order state feedback, output feedback, robust state
/// feedback ([`codegen::designs::Designs::shape_errors`]; none without a readable record).
pub(crate) fn record_shape_errors(
    derivation: &Derivation,
    out: &Path,
    designs: &codegen::designs::Designs,
) -> Result<[Option<codegen::designs::RecordError>; 3], CliError> {
    let record = out.join(codegen::designs::record_path(&derivation.model.name));
    // Read as generation_designs reads it (a regular file, bounded); anything else is not
    // where the designs came from.
    let Some(text) = spec::read_input_file(&record, spec::MAX_FILE_BYTES)
        .ok()
        .and_then(|bytes| String::from_utf8(bytes).ok())
    else {
        return Ok([None, None, None]);
    };
    let ss = &derivation.state_space;
    let sizes = (ss.a.nrows(), ss.b.ncols(), ss.measured.c.nrows());
    designs
        .shape_errors(&text, &record, sizes)
        .map_err(|e| CliError::Input(e.to_string()))
}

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
    if let Some(t) = sample_time {
        check_sample_time(t)?;
    }
    let derivation = derive_at(spec, operating_point)?;
    let designs = generation_designs(&derivation, spec, out, source)?;
    if let Some(designs) = &designs {
        check_record_shapes(&derivation, out, designs)?;
    }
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
    let mut options = codegen::GenerateOptions::new(path_text(spec), path_text(out));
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
        prepare_dir(out)?;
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
            "{} is not up to date with {}:\n{}\nrun `{command}` to regenerate",
            out.display(),
            spec.display(),
            list.join("\n"),
        )));
    }
    for file in &files {
        refuse_input(&out.join(&file.path))?;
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
            CliError::Internal(e.to_string())
        }
    }
}
