//! Term-by-term comparison of derived equations of motion with published ones.
//!
//! For each published equation `lhs = rhs` about a coordinate, both it and the derived equation
//! are moved to one side (`lhs − rhs`). The reference file's aliases (the paper's per-corner
//! symbols such as `k_s_RR`) are replaced by the spec expressions they stand for. Then:
//!
//! * **match** — the two sides are identical once definitions are expanded and products
//!   multiplied out;
//! * **scaled** — identical up to a nonzero factor in the parameters alone: a number (an
//!   equation multiplied through by −2) or an expression such as `m_b` (an equation divided
//!   through by a mass, `ẍ_b = (…)/m_b`, as textbooks print them). The factor is found term
//!   by term: both sides, multiplied out, are grouped by their time-varying part (a product
//!   of coordinates, their derivatives, inputs, or functions of them), each group's
//!   coefficient a polynomial in the parameters; derived = f · published holds when both
//!   have the same groups and every group's coefficients are in the same ratio f, checked
//!   by cross-multiplication so that no division of polynomials is needed;
//! * **differs** — otherwise. The report gives the exact difference, derived minus published,
//!   term by term: first with definitions kept (`2*c_s*L2*der(z4)` reads like the paper), then
//!   fully expanded in coordinates.

use crate::expr::{Expr, Node, Number, Overgrown, Symbol, SymbolKind, SymbolTable, budget};
use crate::mechanics::model::{check_definition_nesting, parse_located, reading_order};
use crate::mechanics::{Derivation, ModelError};
use crate::spec::{ReferenceFile, SourceText, SpecError};
use std::collections::HashMap;

/// How a derived equation compares with the published one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Identical.
    Match,
    /// Identical up to a constant factor.
    Scaled,
    /// Different.
    Differs,
}

impl Status {
    /// `"match"`, `"scaled"` or `"differs"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Match => "match",
            Status::Scaled => "scaled",
            Status::Differs => "differs",
        }
    }
}

/// The comparison of one published equation.
#[derive(Clone, Debug)]
pub struct EquationAudit {
    /// The publication's label, e.g. `(16)`.
    pub label: String,
    /// The coordinate.
    pub coordinate: String,
    /// The verdict.
    pub status: Status,
    /// For `Scaled`: derived = factor × published, the factor in the parameters only.
    pub factor: Option<Expr>,
    /// The published equation as transcribed (`lhs = rhs`).
    pub published: String,
    /// The derived equation (`lhs = rhs`).
    pub derived: String,
    /// Derived minus published (both moved to one side), definitions kept; `0` for a match.
    pub difference: Expr,
    /// The same difference with definitions expanded and multiplied out.
    pub difference_expanded: Expr,
}

/// The audit of a whole reference file.
#[derive(Clone, Debug)]
pub struct Audit {
    /// Title of the publication.
    pub title: String,
    /// One entry per published equation, in file order.
    pub equations: Vec<EquationAudit>,
    /// The symbol table used (the model's plus the aliases), for printing the differences.
    pub table: SymbolTable,
}

impl Audit {
    /// Number of equations with each status: (match, scaled, differs).
    pub fn counts(&self) -> (usize, usize, usize) {
        let count = |s| self.equations.iter().filter(|e| e.status == s).count();
        (
            count(Status::Match),
            count(Status::Scaled),
            count(Status::Differs),
        )
    }
}

/// Compares the derived equations of `derivation` with the published ones of `reference`.
pub fn audit(
    derivation: &Derivation,
    source: &SourceText,
    reference: &ReferenceFile,
) -> Result<Audit, ModelError> {
    let model = &derivation.model;
    let mut table = model.table.clone();
    let mut aliases = Vec::new();
    for name in reference.aliases.keys() {
        let symbol = table
            .declare(name.get_ref(), SymbolKind::Definition)
            .map_err(|e| SpecError::at(source.location(name.span().start), e.to_string()))?;
        aliases.push(symbol);
    }
    let names: Vec<_> = reference.aliases.keys().collect();
    let mut bodies = Vec::with_capacity(aliases.len());
    for text in reference.aliases.values() {
        bodies.push(parse_located(source, text, &table)?);
    }
    // The same limits as the spec's definitions: no cycles, at most MAX_DEFINITION_DEPTH
    // levels, and each alias within the engine's budgets once resolved.
    let depths =
        check_definition_nesting(&table, &aliases, &bodies).map_err(|(index, message)| {
            SpecError::at(source.location(names[index].span().start), message)
        })?;
    for (name, (symbol, body)) in names.iter().zip(aliases.iter().zip(&bodies)) {
        table
            .define(*symbol, body.clone())
            .map_err(|e| SpecError::at(source.location(name.span().start), e.to_string()))?;
    }
    // Replace aliases by what they stand for, leaving the spec's own definitions folded.
    // Resolved in order of depth, so an alias's body refers only to aliases already resolved
    // and no walk recurses from one alias into another.
    let mut order: Vec<usize> = (0..aliases.len()).collect();
    order.sort_by_key(|i| depths[*i]);
    let mut resolved: HashMap<Symbol, Expr> = HashMap::new();
    for index in order {
        let body = bodies[index].substitute(&|a| {
            (a.order == 0)
                .then(|| resolved.get(&a.symbol).cloned())
                .flatten()
        });
        budget::check(&body).map_err(|why| {
            SpecError::at(
                source.location(names[index].span().start),
                format!("alias `{}` is too large: {why}", names[index].get_ref()),
            )
        })?;
        resolved.insert(aliases[index], body);
    }
    let resolve_aliases = |e: &Expr| -> Expr {
        e.substitute(&|a| {
            (a.order == 0)
                .then(|| resolved.get(&a.symbol).cloned())
                .flatten()
        })
    };
    let fully_expanded = |e: &Expr| table.expand_definitions_within_budget(e)?.expand();

    let mut equations = Vec::new();
    for published in &reference.equations {
        let coordinate = published.coordinate.get_ref();
        let index = model.coordinates.iter().position(|c| &c.name == coordinate).ok_or_else(|| {
            SpecError::at(
                source.location(published.coordinate.span().start),
                format!("`{coordinate}` is not a coordinate of the model; expected one of its coordinates"),
            )
        })?;
        let lhs = parse_located(source, &published.lhs, &table)?;
        let rhs = parse_located(source, &published.rhs, &table)?;
        let derived = &derivation.equations.equations[index];
        let published_residual = resolve_aliases(&(&lhs - &rhs));
        let derived_residual = derived.residual();
        let difference = &derived_residual - &published_residual;
        let too_large = |why: Overgrown| {
            SpecError::at(
                source.location(published.lhs.span().start),
                format!(
                    "equation {} cannot be compared with the derived one: with the aliases \
                     resolved, {why}",
                    published.label.get_ref()
                ),
            )
        };
        let difference_expanded = fully_expanded(&difference).map_err(too_large)?;
        let (status, factor) = if difference_expanded.is_zero() {
            (Status::Match, None)
        } else {
            match parameter_factor(
                &fully_expanded(&derived_residual).map_err(too_large)?,
                &fully_expanded(&published_residual).map_err(too_large)?,
                &table,
            )
            .map_err(too_large)?
            {
                Some(factor) => (Status::Scaled, Some(factor)),
                None => (Status::Differs, None),
            }
        };
        let print = |e: &Expr| model.equation_side(e, &crate::expr::Text);
        let print_with = |e: &Expr| reading_order(e, &table, &crate::expr::Text);
        equations.push(EquationAudit {
            label: published.label.get_ref().clone(),
            coordinate: coordinate.clone(),
            status,
            factor,
            published: format!("{} = {}", print_with(&lhs), print_with(&rhs)),
            derived: format!("{} = {}", print(&derived.lhs), print(&derived.rhs)),
            difference: if status == Status::Match {
                Expr::zero()
            } else {
                difference
            },
            difference_expanded,
        });
    }
    Ok(Audit {
        title: reference.source.title.clone(),
        equations,
        table,
    })
}

/// The factor f, an expression in the parameters only, with `derived = f · published` (both
/// multiplied out and non-zero), if there is one. See the module documentation.
fn parameter_factor(
    derived: &Expr,
    published: &Expr,
    table: &SymbolTable,
) -> Result<Option<Expr>, Overgrown> {
    let (derived, published) = (by_signal(derived, table), by_signal(published, table));
    if derived.len() != published.len()
        || derived
            .iter()
            .any(|(signal, _)| !published.iter().any(|(s, _)| s == signal))
    {
        return Ok(None);
    }
    let coefficient_of = |groups: &[(Expr, Expr)], signal: &Expr| -> Expr {
        groups
            .iter()
            .find(|(s, _)| s == signal)
            .map(|(_, c)| c.clone())
            .unwrap_or_else(Expr::zero)
    };
    // The reference group: one whose published coefficient is a single term, so that the
    // factor is a plain quotient (m_b, −1/2, k/m), if there is one.
    let Some((signal, p0)) = published
        .iter()
        .find(|(_, c)| c.terms().len() == 1)
        .or(published.first())
    else {
        return Ok(None);
    };
    let d0 = coefficient_of(&derived, signal);
    for (signal, p) in &published {
        let d = coefficient_of(&derived, signal);
        if !(&d * p0 - p * &d0).expand()?.is_zero() {
            return Ok(None);
        }
    }
    let factor = (&d0 * &p0.powi(-1)).expand()?;
    Ok((!factor.is_zero()).then_some(factor))
}

/// The terms of a multiplied-out expression grouped by their time-varying part: (the product
/// of the factors that vary in time, the sum of the rest of their terms: a polynomial in the
/// parameters), in order of first appearance.
fn by_signal(e: &Expr, table: &SymbolTable) -> Vec<(Expr, Expr)> {
    let constant = |e: &Expr| {
        e.atoms()
            .iter()
            .all(|a| !table.kind(a.symbol).varies_in_time())
    };
    let mut groups: Vec<(Expr, Vec<(Number, Expr)>)> = Vec::new();
    for (coefficient, term) in e.terms() {
        let (signal, parameters) = match term.node() {
            Node::Mul(factors) => {
                let (fixed, varying): (Vec<_>, Vec<_>) = factors
                    .iter()
                    .partition(|(base, exponent)| constant(base) && constant(exponent));
                let product =
                    |f: Vec<&(Expr, Expr)>| Expr::product(f.into_iter().map(|(b, x)| b.pow(x)));
                (product(varying), product(fixed))
            }
            _ if constant(&term) => (Expr::one(), term.clone()),
            _ => (term.clone(), Expr::one()),
        };
        match groups.iter_mut().find(|(s, _)| *s == signal) {
            Some((_, terms)) => terms.push((coefficient, parameters)),
            None => groups.push((signal, vec![(coefficient, parameters)])),
        }
    }
    groups
        .into_iter()
        .map(|(signal, terms)| (signal, Expr::linear_combination(terms)))
        .collect()
}
