//! Readable renderings of a derivation and an audit: plain text for the terminal, Markdown,
//! and a standalone LaTeX document.

use super::compare::{Audit, Status};
use crate::escape::{latex_text, markdown_text};
use crate::expr::{Dialect, Expr, Latex, Text};
use crate::mechanics::{Derivation, LinearModel, NumericStateSpace, SymbolicMatrix};
use nalgebra::DMatrix;
use std::fmt::Write;

/// Formats a number in at most `digits` significant digits, the shorter of fixed and
/// exponent notation (like C's `%g`), so that matrices stay readable and deterministic.
pub(crate) fn format_g(value: f64, digits: usize) -> String {
    if value == 0.0 {
        return "0".into();
    }
    if !value.is_finite() {
        return format!("{value}");
    }
    let exponent = value.abs().log10().floor() as i32;
    if exponent < -4 || exponent >= digits as i32 {
        let text = format!("{:.*e}", digits.saturating_sub(1), value);
        let (mantissa, power) = text.split_once('e').unwrap_or((&text, "0"));
        let mantissa = trim_zeros(mantissa);
        format!("{mantissa}e{power}")
    } else {
        let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
        trim_zeros(&format!("{value:.decimals$}")).to_string()
    }
}

fn trim_zeros(text: &str) -> &str {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        text
    }
}

/// A numeric matrix as aligned text rows, with row and column names.
pub(crate) fn matrix_text(m: &DMatrix<f64>, rows: &[String], cols: &[String]) -> String {
    if m.nrows() == 0 || m.ncols() == 0 {
        return "  (empty)\n".into();
    }
    let cells: Vec<Vec<String>> = (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| format_g(m[(i, j)], 6)).collect())
        .collect();
    let row_width = rows.iter().map(|r| r.len()).max().unwrap_or(0);
    let widths: Vec<usize> = (0..m.ncols())
        .map(|j| {
            cells
                .iter()
                .map(|r| r[j].len())
                .chain([cols[j].len()])
                .max()
                .unwrap_or(1)
        })
        .collect();
    let mut out = String::new();
    push_cell(&mut out, "", row_width, Align::Left);
    for (j, c) in cols.iter().enumerate() {
        push_cell(&mut out, c, widths[j], Align::Right);
    }
    out.push('\n');
    for (i, row) in cells.iter().enumerate() {
        push_cell(&mut out, &rows[i], row_width, Align::Left);
        for (j, cell) in row.iter().enumerate() {
            push_cell(&mut out, cell, widths[j], Align::Right);
        }
        out.push('\n');
    }
    out
}

/// Where a cell's text stands in its column.
#[derive(Clone, Copy, PartialEq)]
enum Align {
    Left,
    Right,
}

/// Pushes two spaces and `text` padded with spaces to `width` characters, as `{:width$}` and
/// `{:>width$}` format it (without going through the formatter for every cell).
fn push_cell(out: &mut String, text: &str, width: usize, align: Align) {
    let padding = width.saturating_sub(text.chars().count());
    out.push_str("  ");
    if align == Align::Right {
        out.extend(std::iter::repeat_n(' ', padding));
    }
    out.push_str(text);
    if align == Align::Left {
        out.extend(std::iter::repeat_n(' ', padding));
    }
}

/// The non-zero entries of a symbolic matrix, one per line: `K[phi, phi] = …`.
pub(crate) fn symbolic_entries(
    name: &str,
    m: &SymbolicMatrix,
    rows: &[String],
    cols: &[String],
    print: &dyn Fn(&Expr) -> String,
) -> Vec<String> {
    let mut out = Vec::new();
    for (i, row) in m.iter().enumerate() {
        for (j, entry) in row.iter().enumerate() {
            if !entry.is_zero() {
                out.push(format!(
                    "{name}[{}, {}] = {}",
                    rows[i],
                    cols[j],
                    print(entry)
                ));
            }
        }
    }
    out
}

/// Names used for the rows and columns of every matrix of a derivation.
pub(crate) struct Names {
    /// Coordinates.
    pub coordinates: Vec<String>,
    /// Controls.
    pub controls: Vec<String>,
    /// Disturbances (displacements).
    pub disturbances: Vec<String>,
    /// Disturbance rates.
    pub rates: Vec<String>,
}

impl Names {
    /// The names of a derivation.
    pub(crate) fn of(d: &Derivation) -> Names {
        let m = &d.model;
        Names {
            coordinates: m.coordinates.iter().map(|c| c.name.clone()).collect(),
            controls: m.controls.iter().map(|c| c.name.clone()).collect(),
            disturbances: m.disturbances.iter().map(|c| c.name.clone()).collect(),
            rates: m
                .disturbances
                .iter()
                .map(|c| format!("{}_dot", c.name))
                .collect(),
        }
    }
}

/// The named second-order matrices of a derivation: (name, symbolic, numeric, column names).
pub(crate) fn second_order_matrices<'a>(
    l: &'a LinearModel,
    names: &'a Names,
) -> Vec<(
    &'static str,
    &'a SymbolicMatrix,
    &'a DMatrix<f64>,
    &'a [String],
)> {
    vec![
        ("M", &l.m_sym, &l.m, &names.coordinates[..]),
        ("C", &l.c_sym, &l.c, &names.coordinates[..]),
        ("K", &l.k_sym, &l.k, &names.coordinates[..]),
        ("F", &l.f_sym, &l.f, &names.controls[..]),
        ("G", &l.g_sym, &l.g, &names.disturbances[..]),
        ("G_rate", &l.g_rate_sym, &l.g_rate, &names.rates[..]),
    ]
}

/// The state-space and output matrices: (name, matrix, row names, column names).
#[allow(clippy::type_complexity)]
pub(crate) fn first_order_matrices(
    s: &NumericStateSpace,
) -> Vec<(&'static str, &DMatrix<f64>, &[String], &[String])> {
    let (z, y) = (&s.performance, &s.measured);
    vec![
        ("A", &s.a, &s.state_names[..], &s.state_names[..]),
        ("B", &s.b, &s.state_names[..], &s.control_names[..]),
        ("E", &s.e, &s.state_names[..], &s.disturbance_names[..]),
        ("C_z", &z.c, &z.names[..], &s.state_names[..]),
        ("D_zu", &z.d_u, &z.names[..], &s.control_names[..]),
        ("D_zd", &z.d_w, &z.names[..], &s.disturbance_names[..]),
        ("C_y", &y.c, &y.names[..], &s.state_names[..]),
        ("D_yu", &y.d_u, &y.names[..], &s.control_names[..]),
        ("D_yd", &y.d_w, &y.names[..], &s.disturbance_names[..]),
    ]
}

/// An equation of motion printed in a dialect, `lhs = rhs`.
pub(crate) fn equation(d: &Derivation, index: usize, dialect: &dyn Dialect) -> String {
    let e = &d.equations.equations[index];
    format!(
        "{} = {}",
        d.model.equation_side(&e.lhs, dialect),
        d.model.equation_side(&e.rhs, dialect)
    )
}

/// The operating points of `ridegen derive`: the static equilibrium (or each declared point,
/// with its constant inputs), and the verdict of the eigenvalues of its A.
fn operating_points_text(d: &Derivation) -> String {
    let m = &d.model;
    let mut out = String::new();
    let with_unit = |value: f64, unit: &str| {
        if unit.is_empty() {
            format_g(value, 6)
        } else {
            format!("{} {unit}", format_g(value, 6))
        }
    };
    if d.declares_operating_points {
        let _ = writeln!(
            out,
            "\nOperating points (the matrices below are about `{}`, which synth, simulate and \
             generate use: the first unless `--operating-point` or [synthesis] operating_point \
             chooses another)",
            d.selected_point().name()
        );
    } else {
        let _ = writeln!(
            out,
            "\nStatic equilibrium (deflections under constant loads such as gravity)"
        );
    }
    for point in &d.operating_points {
        let p = &point.linear.point;
        let indent = if d.declares_operating_points {
            let _ = writeln!(out, "  `{}`", p.name);
            "    "
        } else {
            "  "
        };
        for (c, value) in m.coordinates.iter().zip(&p.coordinates) {
            let _ = writeln!(out, "{indent}{} = {}", c.name, with_unit(*value, &c.unit));
        }
        for (list, values) in [
            (&m.controls, &p.controls),
            (&m.disturbances, &p.disturbances),
        ] {
            for (input, value) in list.iter().zip(values) {
                let trimmed = p.trimmed.contains(&input.name);
                if *value != 0.0 || trimmed {
                    let _ = writeln!(
                        out,
                        "{indent}{} = {}{}",
                        input.name,
                        with_unit(*value, &input.unit),
                        if trimmed {
                            " (trim)"
                        } else {
                            " (constant input)"
                        }
                    );
                }
            }
        }
        let _ = writeln!(
            out,
            "{indent}stability: {}",
            point
                .stability
                .as_ref()
                .map_or("eigenvalues not computed".to_string(), |s| s.summary())
        );
    }
    out
}

/// The terminal report of `ridegen derive`.
pub fn derivation_text(d: &Derivation) -> String {
    let m = &d.model;
    let names = Names::of(d);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Model `{}`{}",
        m.name,
        if m.description.is_empty() {
            String::new()
        } else {
            format!(": {}", m.description)
        }
    );
    let list = |v: &[crate::mechanics::model::VariableInfo]| {
        v.iter()
            .map(|c| {
                if c.unit.is_empty() {
                    c.name.clone()
                } else {
                    format!("{} [{}]", c.name, c.unit)
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(out, "  coordinates q:   {}", list(&m.coordinates));
    let _ = writeln!(out, "  controls u:      {}", list(&m.controls));
    let _ = writeln!(out, "  disturbances d:  {}", list(&m.disturbances));
    if !m.definitions.is_empty() {
        let _ = writeln!(out, "\nDefinitions");
        for s in &m.definitions {
            let body = m.table.body(*s).map(|b| m.text(b)).unwrap_or_default();
            let _ = writeln!(out, "  {} = {}", m.table.name(*s), body);
        }
    }
    let _ = writeln!(
        out,
        "\nEquations of motion (Euler-Lagrange: d/dt dL/dq' - dL/dq + dD/dq' = Q)"
    );
    for (i, c) in names.coordinates.iter().enumerate() {
        let _ = writeln!(out, "  [{c}]  {}", equation(d, i, &Text));
    }
    out.push_str(&operating_points_text(d));
    let _ = writeln!(
        out,
        "\nLinearized: M q'' + C q' + K q = F u + G d + G_rate d'  (symbolic, non-zero entries)"
    );
    for (name, symbolic, _, cols) in second_order_matrices(&d.linear, &names) {
        for line in symbolic_entries(name, symbolic, &names.coordinates, cols, &|e| m.text(e)) {
            let _ = writeln!(out, "  {line}");
        }
    }
    for (name, _, numeric, cols) in second_order_matrices(&d.linear, &names) {
        if name == "G_rate" && numeric.iter().all(|v| *v == 0.0) {
            let _ = writeln!(
                out,
                "\nG_rate = 0 (no tyre damping: the road rates do not enter)"
            );
            continue;
        }
        let _ = writeln!(
            out,
            "\n{name} =\n{}",
            matrix_text(numeric, &names.coordinates, cols)
        );
    }
    let s = &d.state_space;
    let _ = writeln!(
        out,
        "State space: x' = A x + B u + E w,  x = [{}],  w = [{}]",
        s.state_names.join(", "),
        s.disturbance_names.join(", ")
    );
    let _ = writeln!(
        out,
        "  z = C_z x + D_zu u + D_zd w,  y = C_y x + D_yu u + D_yd w"
    );
    for (name, matrix, rows, cols) in first_order_matrices(&d.state_space) {
        if rows.is_empty() {
            continue;
        }
        let _ = writeln!(out, "\n{name} =\n{}", matrix_text(matrix, rows, cols));
    }
    out
}

/// A Markdown document of the derivation (equations as LaTeX math, matrices as tables).
pub(crate) fn derivation_markdown(d: &Derivation) -> String {
    let m = &d.model;
    let names = Names::of(d);
    // Names are identifiers (the spec loader checks them), safe in a code span as they are.
    let mut out = format!(
        "# Model `{}`\n\n{}\n\n",
        m.name,
        markdown_text(&m.description)
    );
    out.push_str("## Equations of motion\n\n");
    for (i, c) in names.coordinates.iter().enumerate() {
        let _ = writeln!(out, "**{c}**\n\n$$\n{}\n$$\n", equation(d, i, &Latex));
    }
    out.push_str("## Static equilibrium\n\n| coordinate | value | unit |\n|---|---|---|\n");
    for (c, v) in m.coordinates.iter().zip(&d.linear.equilibrium) {
        let _ = writeln!(
            out,
            "| {} | {} | {} |",
            c.name,
            format_g(*v, 6),
            markdown_text(&c.unit)
        );
    }
    if let Some(stability) = d.stability() {
        let _ = writeln!(out, "\nStability: {}", markdown_text(&stability.summary()));
    }
    out.push_str("\n## Linearized equations: symbolic entries\n\n");
    for (name, symbolic, _, cols) in second_order_matrices(&d.linear, &names) {
        for line in symbolic_entries(name, symbolic, &names.coordinates, cols, &|e| m.text(e)) {
            let _ = writeln!(out, "- `{line}`");
        }
    }
    out.push('\n');
    let table =
        |out: &mut String, name: &str, matrix: &DMatrix<f64>, rows: &[String], cols: &[String]| {
            if rows.is_empty() || cols.is_empty() {
                return;
            }
            let _ = writeln!(
                out,
                "### {name}\n\n| | {} |\n|---|{}",
                cols.join(" | "),
                "---|".repeat(cols.len())
            );
            for (i, r) in rows.iter().enumerate() {
                let cells: Vec<String> = (0..matrix.ncols())
                    .map(|j| format_g(matrix[(i, j)], 6))
                    .collect();
                let _ = writeln!(out, "| {r} | {} |", cells.join(" | "));
            }
            out.push('\n');
        };
    out.push_str("## Matrices\n\n");
    for (name, _, numeric, cols) in second_order_matrices(&d.linear, &names) {
        table(&mut out, name, numeric, &names.coordinates, cols);
    }
    for (name, matrix, rows, cols) in first_order_matrices(&d.state_space) {
        table(&mut out, name, matrix, rows, cols);
    }
    out
}

/// A standalone LaTeX document of the derivation.
pub(crate) fn derivation_latex(d: &Derivation) -> String {
    let m = &d.model;
    let names = Names::of(d);
    let mut out = String::from(
        "\\documentclass{article}\n\\usepackage{amsmath}\n\\usepackage[margin=2cm]{geometry}\n\\allowdisplaybreaks\n\\begin{document}\n",
    );
    let _ = writeln!(
        out,
        "\\section*{{Model \\texttt{{{}}}}}\n{}\n",
        latex_text(&m.name),
        latex_text(&m.description)
    );
    out.push_str("\\subsection*{Equations of motion}\n\\begin{align}\n");
    let lines: Vec<String> = (0..names.coordinates.len())
        .map(|i| {
            let e = &d.equations.equations[i];
            format!(
                "{} &= {}",
                m.equation_side(&e.lhs, &Latex),
                m.equation_side(&e.rhs, &Latex)
            )
        })
        .collect();
    out.push_str(&lines.join(" \\\\\n"));
    out.push_str("\n\\end{align}\n");
    let bmatrix = |matrix: &DMatrix<f64>| {
        let rows: Vec<String> = (0..matrix.nrows())
            .map(|i| {
                (0..matrix.ncols())
                    .map(|j| format_g(matrix[(i, j)], 4))
                    .collect::<Vec<_>>()
                    .join(" & ")
            })
            .collect();
        format!(
            "\\begin{{bmatrix}}\n{}\n\\end{{bmatrix}}",
            rows.join(" \\\\\n")
        )
    };
    out.push_str("\\subsection*{Matrices}\n\\setcounter{MaxMatrixCols}{40}\n{\\tiny\n");
    for (name, _, numeric, _) in second_order_matrices(&d.linear, &names) {
        let _ = writeln!(out, "\\[ {} = {} \\]", latex_text(name), bmatrix(numeric));
    }
    for (name, matrix, rows, cols) in first_order_matrices(&d.state_space) {
        if !rows.is_empty() && !cols.is_empty() {
            let _ = writeln!(out, "\\[ {} = {} \\]", latex_text(name), bmatrix(matrix));
        }
    }
    out.push_str("}\n\\end{document}\n");
    out
}

/// The terminal report of `ridegen audit`.
pub(crate) fn audit_text(audit: &Audit) -> String {
    let mut out = format!("Audit against: {}\n", audit.title);
    let print = |e: &Expr| crate::expr::print(e, &audit.table, &Text);
    for e in &audit.equations {
        let verdict = match (e.status, &e.factor) {
            (Status::Match, _) => "matches".to_string(),
            (Status::Scaled, Some(f)) => {
                format!(
                    "matches up to a factor: derived = ({}) x published",
                    print(f)
                )
            }
            (Status::Scaled, None) => "matches up to a factor".to_string(),
            (Status::Differs, _) => "DIFFERS".to_string(),
        };
        let _ = writeln!(out, "\n{} [{}] {verdict}", e.label, e.coordinate);
        let _ = writeln!(out, "  published: {}", e.published);
        let _ = writeln!(out, "  derived:   {}", e.derived);
        if e.status != Status::Match {
            let _ = writeln!(out, "  derived - published, term by term:");
            for (c, t) in e.difference.terms() {
                let _ = writeln!(out, "    {}", signed(&print(&t.scale(c))));
            }
            let _ = writeln!(out, "  the same, expanded in the coordinates:");
            for (c, t) in e.difference_expanded.terms() {
                let _ = writeln!(out, "    {}", signed(&print(&t.scale(c))));
            }
        }
    }
    let (matches, scaled, differs) = audit.counts();
    let _ = writeln!(
        out,
        "\nSummary: {matches} match, {scaled} scaled, {differs} differ (of {})",
        audit.equations.len()
    );
    out
}

fn signed(term: &str) -> String {
    if term.starts_with('-') {
        term.to_string()
    } else {
        format!("+{term}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_padded_as_the_formatter_pads_them() {
        for text in ["", "x", "z_s_dot", "θ", "1.5e-07", "a_very_long_name"] {
            for width in [0, 1, 3, 8, 12] {
                let mut left = String::new();
                push_cell(&mut left, text, width, Align::Left);
                assert_eq!(left, format!("  {text:width$}"));
                let mut right = String::new();
                push_cell(&mut right, text, width, Align::Right);
                assert_eq!(right, format!("  {text:>width$}"));
            }
        }
    }
}
