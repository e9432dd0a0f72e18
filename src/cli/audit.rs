//! `ridegen audit SPEC`: the derived equations compared with published ones, term by term.

use super::{CliError, print_out};
use crate::audit::{self, render};
use crate::export;
use crate::mechanics::Derivation;
use crate::spec;
use clap::Args;
use std::path::PathBuf;

/// Options of `ridegen audit`.
#[derive(Debug, Args)]
pub struct AuditArgs {
    /// The spec file (TOML).
    pub spec: PathBuf,
    /// The published equations (TOML); defaults to the spec's `[model] reference`.
    #[arg(long, value_name = "FILE")]
    pub against: Option<PathBuf>,
    /// Also write the result (JSON) to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// Runs the command.
pub(super) fn run(args: AuditArgs) -> Result<(), CliError> {
    let AuditArgs {
        spec,
        against,
        json,
    } = args;
    let loaded = spec::load(&spec)?;
    let reference_path = against.or_else(|| loaded.reference_path()).ok_or_else(|| {
        CliError::Input(format!(
            "{}: no published equations to audit against; expected `--against FILE` \
             or `reference = \"...\"` in [model]",
            spec.display()
        ))
    })?;
    export::write::add_input(&reference_path);
    let (source, reference) = spec::load_reference(&reference_path)?;
    loaded.check_reference(&source, &reference)?;
    let derivation = Derivation::from_spec(&loaded)?;
    let result = audit::audit(&derivation, &source, &reference)?;
    print_out(&render::audit_text(&result))?;
    if let Some(path) = json {
        export::write_document(&path, &export::audit::audit_json(&result))?;
    }
    Ok(())
}
