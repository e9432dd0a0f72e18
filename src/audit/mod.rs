//! The audit: derived equations in readable form, and compared with published ones.
//!
//! * `render.rs` ([`derivation_text`], …) — terminal text, Markdown and LaTeX documents of a derivation and an audit;
//! * `compare.rs` ([`audit()`]) — published equations against derived ones: match, scaled or differs, with
//!   the exact difference term by term.
//!
//! The JSON documents of a derivation and an audit are [`crate::export`]'s.

pub(crate) mod compare;
pub(crate) mod render;

pub use compare::{Audit, EquationAudit, Status, audit};
pub use render::derivation_text;
