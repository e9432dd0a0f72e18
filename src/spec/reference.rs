//! Reference files: published equations of motion, transcribed as printed, to audit a spec's
//! derived equations against.
//!
//! ```toml
//! [source]
//! title = "H∞ control of 8 degrees of freedom vehicle active suspension system"
//! note = "Eq. 16-23 as printed, signs included."
//!
//! [aliases]            # the paper's symbols -> expressions in the spec's names
//! m_u_RR = "m_u"
//!
//! [[equations]]
//! label = "(16)"
//! coordinate = "z_u_RR"  # the coordinate whose Euler-Lagrange equation this is
//! lhs = "m_u_RR*der(z_u_RR, 2) - k_s_RR*z2 + ..."
//! rhs = "-f_RR"
//! ```
//!
//! Expressions use the spec's expression language; names are the spec's parameters,
//! coordinates, inputs and definitions, plus the aliases.

use indexmap::IndexMap;
use schemars::JsonSchema;
use serde::Deserialize;
use toml::Spanned;

use super::schema::{ExprText, Expression};

/// A reference file: published equations of motion, transcribed as printed, to audit a spec's
/// derived equations against (`[model] reference` of the spec, or `ridegen audit --against`).
/// Its expressions use the spec's names, plus the aliases.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "ridegen reference file")]
pub struct ReferenceFile {
    /// `[source]`: where the equations come from.
    pub source: ReferenceSource,
    /// `[aliases]`: names used in the equations that the spec does not declare (the paper's
    /// per-corner symbols), each standing for an expression in the spec's names. In file order.
    #[serde(default)]
    #[schemars(
        with = "IndexMap<String, Expression>",
        extend("x-key" = "name"),
        example = serde_json::json!({ "m_u_RR": "m_u" })
    )]
    pub aliases: IndexMap<Spanned<String>, ExprText>,
    /// `[[equations]]`, in file order.
    pub equations: Vec<ReferenceEquation>,
}

/// `[source]`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSource {
    /// Title of the publication.
    #[schemars(example = &"H∞ control of 8 degrees of freedom vehicle active suspension system")]
    pub title: String,
    /// Free text: what was transcribed and how.
    #[serde(default)]
    #[schemars(example = &"Eq. 16-23 as printed, signs included.")]
    pub note: String,
}

/// One `[[equations]]` entry: `lhs = rhs` is the published equation of motion of `coordinate`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReferenceEquation {
    /// The publication's label, e.g. `"(16)"`.
    #[schemars(with = "String", example = &"(16)")]
    pub label: Spanned<String>,
    /// The coordinate whose Euler–Lagrange equation this is.
    #[schemars(with = "String", example = &"z_u_RR")]
    pub coordinate: Spanned<String>,
    /// Left-hand side, as printed.
    #[schemars(with = "Expression", example = &"m_u_RR*der(z_u_RR, 2) - k_s_RR*z2")]
    pub lhs: ExprText,
    /// Right-hand side, as printed.
    #[schemars(with = "Expression", example = &"-f_RR")]
    pub rhs: ExprText,
}
