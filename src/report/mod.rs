//! Reports: the figures of a simulation, drawn as SVG and PNG, and the self-contained HTML
//! report that puts the model, its equations and matrices, the controller designs, the
//! metrics table and the figures on one page.
//!
//! * `plot.rs` ([`Figure`]) — figures of line panels, rendered by `plotters` to SVG and PNG;
//! * [`figures`](mod@figures) — the figures of a [`Simulation`](crate::sim::Simulation);
//! * `mathml.rs` ([`latex_to_mathml`]) — LaTeX (the subset ridegen prints) → MathML;
//! * `html.rs` ([`html()`]) — `report.html`, and [`DesignSummary`], what the report shows of a design.

pub mod figures;
pub(crate) mod html;
pub(crate) mod mathml;
pub(crate) mod plot;

pub use figures::{FIGURE_NAMES, figures};
pub use html::{DesignSummary, Report, ReportError, RobustSummary, html};
pub use mathml::MathError;
pub use mathml::latex_to_mathml;
pub use plot::{Figure, Panel, PlotError, Scale, Series};
