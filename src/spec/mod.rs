//! Loading and validation of spec files.
//!
//! A spec is a TOML file describing a lumped mechanical system by its elements (masses,
//! inertias, springs, gravity, dampers, actuators) in generalized coordinates; its layout is
//! documented in `schema.rs` (from [`SpecFile`] down), and the files in `specs/` are commented examples. Loading is three
//! steps, each of which stops at the first problem with a located error
//! (`FILE:LINE:COLUMN: what is wrong; expected what`):
//!
//! 1. read the file (at most [`MAX_FILE_BYTES`], UTF-8);
//! 2. parse the TOML, refuse control characters, bidirectional controls and line separators
//!    anywhere in it (`text.rs` says which and why), and deserialize it into [`SpecFile`] — unknown keys, missing keys
//!    and values of the wrong type are errors;
//! 3. validate what serde cannot: every declared name is an identifier that Rust, C, C++,
//!    MATLAB/Octave and the expression language leave free, is declared once, parameter values
//!    are finite (and positive where declared so), there is at least one coordinate, sizes are
//!    within limits, generalized forces name coordinates, and the optional `[synthesis]`
//!    section names outputs and controls the spec declares (`synthesis.rs`), and the
//!    declarations for `simulate` (element roles, road inputs, `[[metrics]]`) name things of
//!    the right kind (`roles.rs`). Of several validation errors the first in the file is
//!    reported.
//!
//! Expression strings are *not* parsed here; they keep their spans (`ExprText`) so that
//! the expression parser can locate its errors with [`SourceText::offset_in_string`] and report
//! them with [`SpecError::at`].
//!
//! Names: a `*Section` type is a TOML section as written and deserialized
//! (`SynthesisSection`, `RobustSection`), and a `*Settings` type its
//! resolved, validated form ([`SynthesisSettings`], `RobustSettings`).
//!
//! ```
//! use std::path::Path;
//! let text = r#"
//! [model]
//! name = "mass_spring"
//!
//! [parameters]
//! m = { value = 1.0, unit = "kg", positive = true }
//! k = { value = 4.0, unit = "N/m", positive = true }
//!
//! [[coordinates]]
//! name = "x"
//! unit = "m"
//!
//! [[masses]]
//! mass = "m"
//! position = "x"
//!
//! [[springs]]
//! stiffness = "k"
//! extension = "x"
//! "#;
//! let spec = ridegen::spec::from_str(Path::new("mass_spring.toml"), text).unwrap();
//! assert_eq!(spec.file.coordinates[0].name.get_ref(), "x");
//!
//! let error = ridegen::spec::from_str(Path::new("bad.toml"), &text.replace("stiffness", "stifness"))
//!     .unwrap_err();
//! assert_eq!(
//!     error.to_string(),
//!     "bad.toml:18:1: unknown key `stifness` in [[springs]] #1; \
//!      expected one of: name, stiffness, extension, role (did you mean `stiffness`?)"
//! );
//! ```

mod error;
pub mod json_schema;
pub(crate) mod operating_point;
pub(crate) mod reference;
mod reserved;
pub(crate) mod robust;
pub(crate) mod roles;
pub(crate) mod schema;
mod source;
pub(crate) mod synthesis;
mod tables_only;
mod text;
mod validate;

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use toml::Spanned;
use toml::de::DeTable;

pub use error::SpecError;
pub use operating_point::{DEFAULT_OPERATING_POINT, OperatingPointSpec};
pub use reference::{ReferenceEquation, ReferenceFile, ReferenceSource};
pub(crate) use reserved::generated_reservation;
pub use reserved::{
    EXPRESSION_FUNCTIONS, Reservation, generated_identifiers, generated_public_identifiers,
    reserved_by, reserved_in_model,
};
pub use robust::{EnergyBound, Faults, Limit, LimitTarget, RobustSettings};
pub use roles::{declares_element_roles, declares_road_inputs};
pub use schema::{
    ActuatorElement, DamperElement, Disturbance, ElementRole, EnergyScenario, FaultSection,
    GravityElement, InertiaElement, LimitDeclaration, LimitsProofDeclaration, MassElement,
    ModelSection, OperatingPointSection, Parameter, RawEnergies, RoadInput, RoadModel,
    RobustSection, SimulationSection, SpringElement, SynthesisSection, Track,
};
pub use schema::{MetricDeclaration, MetricKind, Output, SpecFile, VariableDeclaration};
pub use source::{Location, SourceText};
pub use synthesis::Setting;
pub use synthesis::SettingLocations;
pub use synthesis::SynthesisSettings;
pub use validate::{
    MAX_COORDINATES, MAX_DECLARATIONS, MAX_ELEMENTS, MAX_EXPRESSION_CHARS, MAX_FILE_BYTES,
    MAX_NAME_CHARS,
};

/// A loaded and validated spec.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The path it was loaded from (as given).
    pub path: PathBuf,
    /// Its text, for locating positions.
    pub source: SourceText,
    /// Its content.
    pub file: schema::SpecFile,
}

impl Spec {
    /// The location of a byte offset of the spec file (e.g. `expr.span().start`).
    pub fn location(&self, byte_offset: usize) -> Location {
        self.source.location(byte_offset)
    }

    /// The path of the reference file named by `[model] reference`, resolved against the
    /// directory of the spec file.
    pub fn reference_path(&self) -> Option<PathBuf> {
        let reference = self.file.model.reference.as_ref()?;
        let directory = self.path.parent().unwrap_or(Path::new(""));
        Some(directory.join(reference.get_ref()))
    }

    /// Checks that a reference file fits this spec: every equation is about one of its
    /// coordinates, and no alias redefines a name the spec declares.
    pub fn check_reference(
        &self,
        source: &SourceText,
        reference: &ReferenceFile,
    ) -> Result<(), SpecError> {
        let coordinates: Vec<&str> = self
            .file
            .coordinates
            .iter()
            .map(|c| c.name.get_ref().as_str())
            .collect();
        let mut errors = Vec::new();
        for (i, equation) in reference.equations.iter().enumerate() {
            let name = equation.coordinate.get_ref();
            if !coordinates.contains(&name.as_str()) {
                let mut message = format!(
                    "`{name}` in [[equations]] #{} is not a coordinate of {}; expected one of: {}",
                    i + 1,
                    self.path.display(),
                    coordinates.join(", ")
                );
                if let Some(close) = error::closest(name, &coordinates) {
                    message.push_str(&format!(" (did you mean `{close}`?)"));
                }
                errors.push(SpecError::Structure {
                    location: source.location(equation.coordinate.span().start),
                    message,
                });
            }
        }
        for alias in reference.aliases.keys() {
            if let Some(first) = self.declaration(alias.get_ref()) {
                errors.push(SpecError::Duplicate {
                    location: source.location(alias.span().start),
                    name: alias.get_ref().clone(),
                    message: format!(
                        "alias `{alias}` redefines a name declared in the spec at {first}; \
                         expected aliases only for names the spec does not declare"
                    ),
                    first: Box::new(first),
                });
            }
        }
        first_in_file(errors)
    }

    /// Where the spec declares `name` (a parameter, coordinate, control, disturbance or
    /// definition), if it does.
    pub fn declaration(&self, name: &str) -> Option<Location> {
        let file = &self.file;
        let span = file
            .parameters
            .get_key_value(name)
            .map(|(k, _)| k.span())
            .or_else(|| file.definitions.get_key_value(name).map(|(k, _)| k.span()))
            .or_else(|| {
                [&file.coordinates, &file.controls]
                    .into_iter()
                    .flatten()
                    .map(|v| &v.name)
                    .chain(file.disturbances.iter().map(|d| &d.name))
                    .find(|n| n.get_ref() == name)
                    .map(|n| n.span())
            })?;
        Some(self.source.location(span.start))
    }
}

/// The keys of the top level of a spec file.
const SPEC_KEYS: &[&str] = &[
    "model",
    "parameters",
    "coordinates",
    "controls",
    "disturbances",
    "definitions",
    "masses",
    "inertias",
    "springs",
    "gravity",
    "dampers",
    "actuators",
    "energies",
    "generalized_forces",
    "performance_outputs",
    "measured_outputs",
    "simulation",
    "metrics",
    "synthesis",
    "operating_point",
    "operating_points",
];

/// The keys of the top level of a reference file.
const REFERENCE_KEYS: &[&str] = &["source", "aliases", "equations"];

/// Reads, parses and validates the spec file at `path`.
pub fn load(path: &Path) -> Result<Spec, SpecError> {
    let text = read(path)?;
    from_str(path, &text)
}

/// Parses and validates a spec whose text is given; `path` is what locations name (and what
/// [`Spec::reference_path`] resolves against).
pub fn from_str(path: &Path, text: &str) -> Result<Spec, SpecError> {
    let source = SourceText::new(path.display().to_string(), text);
    let file = {
        let (file, tree) = parse::<schema::SpecFile>(&source, SPEC_KEYS)?;
        first_in_file(validate::validate(&file, &source, tree.get_ref()))?;
        file
    };
    Ok(Spec {
        path: path.to_path_buf(),
        source,
        file,
    })
}

/// Reads, parses and validates the reference file at `path` (see [`ReferenceFile`]).
pub fn load_reference(path: &Path) -> Result<(SourceText, ReferenceFile), SpecError> {
    let text = read(path)?;
    reference_from_str(path, &text)
}

/// Parses and validates a reference file whose text is given.
pub fn reference_from_str(
    path: &Path,
    text: &str,
) -> Result<(SourceText, ReferenceFile), SpecError> {
    let source = SourceText::new(path.display().to_string(), text);
    let (reference, _) = parse::<ReferenceFile>(&source, REFERENCE_KEYS)?;
    first_in_file(validate_reference(&source, &reference))?;
    Ok((source, reference))
}

/// Checks of a reference file on its own: names, sizes, at least one equation, each label and
/// each coordinate at most once.
fn validate_reference(source: &SourceText, reference: &ReferenceFile) -> Vec<SpecError> {
    let mut errors = Vec::new();
    for alias in reference.aliases.keys() {
        errors.extend(validate::check_name(source, alias, "an alias"));
    }
    if reference.equations.is_empty() {
        errors.push(SpecError::Structure {
            location: source.location(0),
            message: "no equations; expected at least one [[equations]] table".to_string(),
        });
    }
    let mut labels = Vec::new();
    let mut coordinates = Vec::new();
    for equation in &reference.equations {
        errors.extend(validate::check_name(
            source,
            &equation.coordinate,
            "the coordinate of an equation",
        ));
        labels.push((&equation.label, "the label of an equation"));
        coordinates.push((&equation.coordinate, "the coordinate of an equation"));
    }
    errors.extend(validate::duplicates(source, &labels, "among [[equations]]"));
    errors.extend(validate::duplicates(
        source,
        &coordinates,
        "among [[equations]] (one equation per coordinate)",
    ));
    let expressions = reference.aliases.values().chain(
        reference
            .equations
            .iter()
            .flat_map(|equation| [&equation.lhs, &equation.rhs]),
    );
    for expr in expressions {
        let chars = expr.get_ref().chars().count();
        if chars > MAX_EXPRESSION_CHARS {
            errors.push(SpecError::Limit {
                location: source.location(expr.span().start),
                message: format!(
                    "expression is {chars} characters long; expected at most \
                     {MAX_EXPRESSION_CHARS}"
                ),
            });
        }
    }
    errors
}

/// Why [`read_input_file`] refused a file.
#[derive(Debug, thiserror::Error)]
pub enum InputFileError {
    /// The file could not be opened or read.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The path names a FIFO, a device, a socket or a directory.
    #[error(
        "it is not a regular file (a FIFO, a device, a socket or a directory); expected a file"
    )]
    NotRegular,
    /// The file has more bytes than the limit.
    #[error("the file has more than {0} bytes; expected at most {0}")]
    TooLarge(usize),
}

/// The bytes of an input file: a regular file of at most `limit` bytes. Checked before anything
/// is read (`stat`, which does not block on a FIFO the way opening one does), and the read
/// itself stops after `limit + 1` bytes, so `/dev/zero`, a FIFO or a file that grows while it
/// is read costs neither memory nor time.
pub fn read_input_file(path: &Path, limit: usize) -> Result<Vec<u8>, InputFileError> {
    use std::io::Read;
    if !std::fs::metadata(path)?.is_file() {
        return Err(InputFileError::NotRegular);
    }
    let file = std::fs::File::open(path)?;
    // The path may have been replaced between the two calls; the opened file decides.
    let metadata = file.metadata()?;
    if !metadata.is_file() {
        return Err(InputFileError::NotRegular);
    }
    // Sized from the file's length (a few reads instead of a dozen doubling ones); the limit
    // still bounds it, whatever the length says.
    let expected = usize::try_from(metadata.len()).map_or(limit, |len| len.min(limit));
    let mut bytes = Vec::with_capacity(expected + 1);
    file.take(limit as u64 + 1).read_to_end(&mut bytes)?;
    if bytes.len() > limit {
        return Err(InputFileError::TooLarge(limit));
    }
    Ok(bytes)
}

/// The text of a file: at most [`MAX_FILE_BYTES`], UTF-8.
fn read(path: &Path) -> Result<String, SpecError> {
    let name = path.display().to_string();
    let bytes = match read_input_file(path, MAX_FILE_BYTES) {
        Ok(bytes) => bytes,
        Err(InputFileError::Io(source)) => {
            return Err(SpecError::Read {
                path: path.to_path_buf(),
                source,
            });
        }
        Err(refused) => {
            return Err(SpecError::Limit {
                location: SourceText::new(name, "").location(0),
                message: refused.to_string(),
            });
        }
    };
    String::from_utf8(bytes).map_err(|error| {
        let valid = error.utf8_error().valid_up_to();
        let prefix = String::from_utf8_lossy(&error.as_bytes()[..valid]).into_owned();
        let byte = error.as_bytes()[valid];
        SpecError::Toml {
            location: SourceText::new(name, prefix).location(valid),
            message: format!(
                "invalid UTF-8 (byte 0x{byte:02x}); expected UTF-8 text, as TOML requires"
            ),
        }
    })
}

/// Parses TOML into `T`, keeping the parsed tree (for locating things serde does not keep).
fn parse<'s, T: DeserializeOwned>(
    source: &'s SourceText,
    top_level_keys: &[&str],
) -> Result<(T, Spanned<DeTable<'s>>), SpecError> {
    let (tree, syntax_errors) = DeTable::parse_recoverable(source.text());
    if let Some(first) = syntax_errors.first() {
        return Err(error::from_toml(
            source,
            Some(tree.get_ref()),
            first,
            top_level_keys,
        ));
    }
    if let Some(error) = text::check(source, tree.get_ref()) {
        return Err(error);
    }
    // Deserialize from the tree already parsed (a clone is cheaper than parsing again); the tree
    // itself is kept for the validation messages that name tables.
    // Structs come from tables only (serde would also take a sequence, fields by position).
    let value = T::deserialize(tables_only::TablesOnly(toml::de::Deserializer::from(
        tree.clone(),
    )))
    .map_err(|e| error::from_toml(source, Some(tree.get_ref()), &e, top_level_keys))?;
    Ok((value, tree))
}

/// `Ok` if there are no errors, else the one that comes first in the file.
fn first_in_file(errors: Vec<SpecError>) -> Result<(), SpecError> {
    match errors
        .into_iter()
        .min_by_key(|e| e.location().map(|l| (l.line, l.column)))
    {
        Some(error) => Err(error),
        None => Ok(()),
    }
}
