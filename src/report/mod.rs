//! Reports: the figures of a simulation, drawn as SVG and PNG, and the self-contained HTML
//! report that puts the model, its equations and matrices, the controller designs, the
//! metrics table and the figures on one page.
//!
//! * [`plot`] — figures of line panels, rendered by `plotters` to SVG and PNG;
//! * [`figures`](mod@figures) — the figures of a [`Simulation`](crate::sim::Simulation);
//! * [`mathml`] — LaTeX (the subset ridegen prints) → MathML;
//! * [`html`](mod@html) — `report.html`, and [`DesignSummary`], what the report shows of a design.

pub mod figures;
pub mod html;
pub mod mathml;
pub mod plot;

pub use figures::{FIGURE_NAMES, figures};
pub use html::{DesignSummary, Report, ReportError, RobustSummary, html};
pub use plot::{Figure, Panel, PlotError, Scale, Series};
