//! A spec file's generated code, as `ridegen generate SPEC --out OUT` writes it: the model's
//! code and the controllers it embeds, taken from the designs record under `OUT` while it
//! matches the spec, else synthesized ([`ControllerSource`]); and those controllers alone
//! ([`embedded_controllers`]), which the FMU export (`fmu::build_from_spec`) and the freshness
//! test of `generated/` take from here, so they embed exactly what the command would write.

use super::designs::{self, Designs, RecordError};
use super::{BANNER_MARKER, CodegenError, Controllers, GenerateOptions, GeneratedFile, generate};
use crate::control::Controller;
use crate::escape;
use crate::mechanics::Derivation;
use crate::spec;
use crate::synthesis::{self, Formulation};
use std::path::{Path, PathBuf};

/// Sample time of the generated discrete controllers (the output feedback, a robust state
/// feedback with filter states) when none is given, s (`--sample-time`'s default for
/// `generate`, `fmu` and `build`).
pub const DEFAULT_SAMPLE_TIME: f64 = 1e-3;

/// Where the generation takes its controllers from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerSource {
    /// The record `OUT/designs/MODEL.toml` while the spec is unchanged, else a new synthesis
    /// ([`Designs`]).
    Record,
    /// A new synthesis, whatever the record says.
    Resynthesize,
    /// No controllers.
    None,
}

/// The controllers a spec's generated code embeds ([`embedded_controllers`]).
#[derive(Clone, Debug, Default)]
pub struct EmbeddedControllers {
    /// The state feedback, unless its design failed (or there is none).
    pub state_feedback: Option<Controller>,
    /// The output feedback, likewise.
    pub output_feedback: Option<Controller>,
    /// The robust state feedback of `[synthesis.robust]`, likewise.
    pub robust: Option<Controller>,
    /// The designs that failed, named with the reason.
    pub failures: Vec<String>,
}

impl EmbeddedControllers {
    /// The controllers, borrowed as code generation takes them.
    pub fn borrowed(&self) -> Controllers<'_> {
        Controllers {
            state_feedback: self.state_feedback.as_ref(),
            output_feedback: self.output_feedback.as_ref(),
            robust: self.robust.as_ref(),
        }
    }

    /// The sample time of the discrete controllers: `given`, else [`DEFAULT_SAMPLE_TIME`]
    /// when a dynamic controller is to be discretized (none otherwise).
    pub fn sample_time(&self, given: Option<f64>) -> Option<f64> {
        let dynamic =
            self.output_feedback.is_some() || self.robust.as_ref().is_some_and(|c| c.order() > 0);
        given.or(dynamic.then_some(DEFAULT_SAMPLE_TIME))
    }
}

/// What the generation of a spec produces ([`generate_from_spec`]).
#[derive(Clone, Debug)]
pub struct Generation {
    /// The files (code, and the designs record when there are controllers).
    pub files: Vec<GeneratedFile>,
    /// The model's name.
    pub model: String,
    /// The command that regenerates them.
    pub command: String,
    /// The designs that failed, named with the reason (their controllers are missing).
    pub failures: Vec<String>,
}

/// Refuses a sample time that is not a positive number of seconds.
pub(crate) fn check_sample_time(t: f64) -> Result<(), CodegenError> {
    if t.is_finite() && t > 0.0 {
        Ok(())
    } else {
        Err(CodegenError::SampleTime(t))
    }
}

/// Loads the spec at `path` and derives it about the operating point `choice` (`None`: the
/// spec's choice).
pub(crate) fn derive_at(path: &Path, choice: Option<&str>) -> Result<Derivation, CodegenError> {
    let loaded = spec::load(path)?;
    Ok(Derivation::at_operating_point(&loaded, choice)?)
}

/// The designs the generated code embeds: the realizable H∞ state feedback and output
/// feedback when the spec has `[synthesis]` settings for them (control weights), none
/// otherwise, and the robust state feedback when it declares `[synthesis.robust]`; read from
/// the record under `out` while it matches the spec, else synthesized. Each design succeeds
/// or fails on its own; a synthesis that fails as a whole (e.g. an unstabilizable plant) is a
/// record of two failed designs.
fn embedded_designs(
    derivation: &Derivation,
    spec: &Path,
    out: &Path,
    source: ControllerSource,
) -> Result<Option<Designs>, CodegenError> {
    if derivation.synthesis.control_weights.is_empty() || source == ControllerSource::None {
        return Ok(None);
    }
    let bytes =
        spec::read_input_file(spec, spec::MAX_FILE_BYTES).map_err(|e| CodegenError::ReadSpec {
            path: spec.to_path_buf(),
            source: e,
        })?;
    let digest = designs::digest(&bytes);
    // A record is of one operating point: designs at another one are not its.
    let operating_point = derivation.declared_point_name().map(str::to_string);
    let record = out.join(designs::record_path(&derivation.model.name));
    if source == ControllerSource::Record
        && let Ok(bytes) = spec::read_input_file(&record, spec::MAX_FILE_BYTES)
        && let Ok(text) = String::from_utf8(bytes)
    {
        let designs = Designs::parse(&text, &record)?;
        if designs.spec_digest == digest && designs.operating_point == operating_point {
            return Ok(Some(designs));
        }
    }
    let designs = match synthesis::synthesize(derivation, Formulation::Realizable) {
        Ok(result) => Designs::of(&result, digest, operating_point),
        Err(e) if e.is_input_error() => {
            Designs::of_failure(&e.to_string(), digest, operating_point)
        }
        Err(e) => return Err(CodegenError::Synthesis(Box::new(e))),
    };
    if derivation.synthesis.robust.is_none() {
        return Ok(Some(designs));
    }
    let loaded = spec::load(spec)?;
    let robust = synthesis::robust_design(&loaded, derivation).and_then(|result| {
        let controller = synthesis::robust_controller(derivation, &result)?;
        Ok((result, controller))
    });
    Ok(Some(match robust {
        Ok((result, controller)) => designs.with_robust(Ok((&result, &controller))),
        Err(e) if e.is_input_error() => designs.with_robust(Err(e.to_string())),
        Err(e) => {
            return Err(CodegenError::Robust {
                at: e.place(spec, &derivation.synthesis),
                source: Box::new(e),
            });
        }
    }))
}

/// The controllers of `designs` (none without), read as from the record under `out`.
fn designs_controllers(
    derivation: &Derivation,
    out: &Path,
    designs: &Option<Designs>,
) -> Result<EmbeddedControllers, RecordError> {
    let record = out.join(designs::record_path(&derivation.model.name));
    let Some(d) = designs else {
        return Ok(EmbeddedControllers::default());
    };
    let (state_feedback, output_feedback) = d.controllers(&record)?;
    Ok(EmbeddedControllers {
        state_feedback,
        output_feedback,
        robust: d.robust_controller(&record)?,
        failures: d.failures(),
    })
}

/// The controllers the code generated for `derivation` (of the spec at `spec`) embeds, from
/// `source`: the record under `out` or a synthesis. A design that fails is named in
/// [`EmbeddedControllers::failures`], not an error; a synthesis that fails for a reason the
/// spec does not explain is.
pub fn embedded_controllers(
    derivation: &Derivation,
    spec: &Path,
    out: &Path,
    source: ControllerSource,
) -> Result<EmbeddedControllers, CodegenError> {
    let designs = embedded_designs(derivation, spec, out, source)?;
    Ok(designs_controllers(derivation, out, &designs)?)
}

/// The controllers for the FMU export's loops: those the generated code embeds
/// ([`embedded_controllers`]), where a controller of the record under `out` that does not
/// fit the model is refused located in the record: the robust state feedback's as a failure
/// of its loops alone (named in [`EmbeddedControllers::failures`]), any other as the error.
pub(crate) fn controllers_for_loops(
    derivation: &Derivation,
    spec: &Path,
    out: &Path,
    source: ControllerSource,
) -> Result<EmbeddedControllers, CodegenError> {
    let designs = embedded_designs(derivation, spec, out, source)?;
    let [state_feedback, output_feedback, robust] = match &designs {
        Some(designs) => record_shape_errors(derivation, out, designs)?,
        None => [None, None, None],
    };
    if let Some(mismatch) = state_feedback.or(output_feedback) {
        return Err(mismatch.into());
    }
    let mut controllers = designs_controllers(derivation, out, &designs)?;
    if let Some(mismatch) = robust {
        controllers.robust = None;
        controllers
            .failures
            .push(format!("robust state feedback: {mismatch}"));
    }
    Ok(controllers)
}

/// Refuses controllers of the wrong shape for the model, located in the record under `out`
/// that they were read from (a synthesized design always fits; the FMU export lets the
/// robust loop alone fail, [`controllers_for_loops`]).
fn check_record_shapes(
    derivation: &Derivation,
    out: &Path,
    designs: &Designs,
) -> Result<(), RecordError> {
    match read_record(derivation, out) {
        Some((text, record)) => designs.check_shapes(&text, &record, model_sizes(derivation)),
        None => Ok(()),
    }
}

/// The controllers of `designs` that do not fit the model, each located in the record under
/// `out` that they were read from, in the order state feedback, output feedback, robust state
/// feedback ([`Designs::shape_errors`]; none without a readable record).
fn record_shape_errors(
    derivation: &Derivation,
    out: &Path,
    designs: &Designs,
) -> Result<[Option<RecordError>; 3], RecordError> {
    match read_record(derivation, out) {
        Some((text, record)) => designs.shape_errors(&text, &record, model_sizes(derivation)),
        None => Ok([None, None, None]),
    }
}

/// The text and path of the designs record under `out`, read as `embedded_designs` reads it
/// (a regular file, bounded, UTF-8); `None` otherwise, which is not where designs came from.
fn read_record(derivation: &Derivation, out: &Path) -> Option<(String, PathBuf)> {
    let record = out.join(designs::record_path(&derivation.model.name));
    let text = spec::read_input_file(&record, spec::MAX_FILE_BYTES)
        .ok()
        .and_then(|bytes| String::from_utf8(bytes).ok())?;
    Some((text, record))
}

/// The model's (states, controls, measured outputs), the shapes a controller must fit.
fn model_sizes(derivation: &Derivation) -> (usize, usize, usize) {
    let ss = &derivation.state_space;
    (ss.a.nrows(), ss.b.ncols(), ss.measured.c.nrows())
}

/// A path as the user wrote it, with `/` separators (for the banner of generated files).
pub(crate) fn path_text(path: &Path) -> String {
    path.to_string_lossy().replace('\\', "/")
}

/// The files `ridegen generate SPEC --out OUT [--sample-time T] [--operating-point NAME]`
/// writes: the spec loaded and derived about `operating_point`, its controllers from
/// `source`, the code and (with controllers) the designs record. A design that fails leaves
/// its controller out and is named in [`Generation::failures`]; the model's code is
/// generated either way.
pub fn generate_from_spec(
    spec: &Path,
    out: &Path,
    sample_time: Option<f64>,
    source: ControllerSource,
    operating_point: Option<&str>,
) -> Result<Generation, CodegenError> {
    if let Some(t) = sample_time {
        check_sample_time(t)?;
    }
    let derivation = derive_at(spec, operating_point)?;
    let designs = embedded_designs(&derivation, spec, out, source)?;
    if let Some(designs) = &designs {
        check_record_shapes(&derivation, out, designs)?;
    }
    let embedded = designs_controllers(&derivation, out, &designs)?;
    let mut options = GenerateOptions::new(path_text(spec), path_text(out));
    options.sample_time = embedded.sample_time(sample_time);
    options.operating_point = operating_point.map(str::to_string);
    let mut files = generate(&derivation, &embedded.borrowed(), &options)?;
    let command = options.command();
    let mut failures = Vec::new();
    if let Some(designs) = &designs {
        let banner = format!(
            "# {BANNER_MARKER} from {} (model {}). Do not edit by hand; regenerate: {} \
             --resynthesize",
            escape::toml_comment(&path_text(spec)),
            derivation.model.name,
            escape::toml_comment(&command)
        );
        files.push(GeneratedFile::sealed(
            designs::record_path(&derivation.model.name),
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
