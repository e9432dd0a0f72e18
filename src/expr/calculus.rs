//! Differentiation: partial derivatives and the total time derivative.
//!
//! Both are one structural recursion (sum, product and chain rules) that differs only in what the
//! derivative of an atom is:
//!
//! * partial derivative by an atom `x`: `∂x/∂x = 1`, any other coordinate, input, parameter or
//!   time derivative gives 0, and a definition `z` (or `der(z, n)`) gives the partial derivative
//!   of its body (differentiated n times in time). Definitions therefore stay unexpanded in the
//!   result, as in the paper's equations: `∂(½·k·z1²)/∂φ = k·z1·w1`;
//! * total time derivative: `d/dt der(x, n) = der(x, n + 1)` for every quantity that varies in
//!   time (coordinates, inputs, definitions) and 0 for parameters.

use super::Expr;
use super::budget::Overgrown;
use super::node::{Func, Node, symbol_bit};
use super::number::Number;
use super::symbols::{Atom, SymbolKind, SymbolTable};
use std::collections::HashMap;

/// `∂e/∂x`, with definitions of `table` differentiated through their bodies.
pub fn partial(e: &Expr, x: Atom, table: &SymbolTable) -> Expr {
    let definition_bits = table.definition_mask();
    let rule = |a: Atom| {
        if a == x {
            Expr::one()
        } else if table.kind(a.symbol) == SymbolKind::Definition {
            partial(&table.definition_value(a), x, table)
        } else {
            Expr::zero()
        }
    };
    let cannot_depend = |e: &Expr| e.mask() & (symbol_bit(x.symbol) | definition_bits) == 0;
    differentiate(e, &rule, &cannot_depend)
}

/// `d e / dt`: total time derivative through every time-varying atom.
pub fn time_derivative(e: &Expr, table: &SymbolTable) -> Expr {
    let rule = |a: Atom| {
        if table.kind(a.symbol).varies_in_time() {
            Expr::atom(a.differentiated())
        } else {
            Expr::zero()
        }
    };
    differentiate(e, &rule, &|_| false)
}

/// The structural derivative with the given derivative of atoms; `cannot_depend` may say early
/// that a subexpression has derivative zero.
fn differentiate(
    e: &Expr,
    atom_rule: &dyn Fn(Atom) -> Expr,
    cannot_depend: &dyn Fn(&Expr) -> bool,
) -> Expr {
    if cannot_depend(e) {
        return Expr::zero();
    }
    let d = |e: &Expr| differentiate(e, atom_rule, cannot_depend);
    match e.node() {
        Node::Num(_) => Expr::zero(),
        Node::Atom(a) => atom_rule(*a),
        Node::Add(terms, _) => Expr::linear_combination(terms.iter().map(|(t, c)| (*c, d(t)))),
        Node::Mul(factors) => {
            let powers: Vec<Expr> = factors
                .iter()
                .map(|(b, x)| if x.is_one() { b.clone() } else { b.pow(x) })
                .collect();
            let mut terms = Vec::new();
            for (i, (base, exponent)) in factors.iter().enumerate() {
                let derivative = power_derivative(base, exponent, &d);
                if derivative.is_zero() {
                    continue;
                }
                let others = powers
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, p)| p.clone());
                terms.push(Expr::product(others.chain([derivative])));
            }
            Expr::sum(terms)
        }
        Node::Func(f, arg) => {
            let inner = d(arg);
            if inner.is_zero() {
                return Expr::zero();
            }
            let outer = match f {
                Func::Sin => arg.apply(Func::Cos),
                Func::Cos => -arg.apply(Func::Sin),
                Func::Tan => arg.apply(Func::Cos).powi(-2),
                Func::Exp => arg.apply(Func::Exp),
                Func::Ln => arg.powi(-1),
            };
            outer * inner
        }
    }
}

/// `d(b^x)` given the derivative `d` of the parts.
fn power_derivative(base: &Expr, exponent: &Expr, d: &dyn Fn(&Expr) -> Expr) -> Expr {
    let d_base = d(base);
    if exponent.as_number().is_some() {
        if d_base.is_zero() {
            return Expr::zero();
        }
        let lowered = Expr::sum([exponent.clone(), Expr::int(-1)]);
        return Expr::product([exponent.clone(), base.pow(&lowered), d_base]);
    }
    // b^x = exp(x·ln b): d(b^x) = b^x·(dx·ln b + x·db/b).
    let d_exponent = d(exponent);
    let log_part = Expr::product([d_exponent, base.apply(Func::Ln)]);
    let base_part = Expr::product([exponent.clone(), d_base, base.powi(-1)]);
    Expr::product([base.pow(exponent), Expr::sum([log_part, base_part])])
}

/// `n`-th total time derivative.
pub(crate) fn nth_time_derivative(e: &Expr, n: u8, table: &SymbolTable) -> Expr {
    (0..n).fold(e.clone(), |acc, _| time_derivative(&acc, table))
}

/// The coefficient form `e = Σ cᵢ·aᵢ + r` of an expression linear in the atoms `aᵢ`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearForm {
    /// Coefficient of each atom, in the order asked for.
    pub coefficients: Vec<Expr>,
    /// What is left: the terms with none of the atoms.
    pub remainder: Expr,
}

/// Why [`linear_coefficients`] has no linear form.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NotLinear {
    /// This term is not linear in the atoms (a product of two of them, a power, or one
    /// inside a function).
    #[error("a term is not linear in the atoms: {0:?}")]
    Term(Expr),
    /// The expression is too large to multiply out.
    #[error(transparent)]
    Overgrown(#[from] Overgrown),
}

/// Extracts the coefficients of the given atoms from `e` after expanding definitions and
/// products. Fails with the offending term when `e` is not linear in them (a product of two of
/// them, a power, or one inside a function).
pub fn linear_coefficients(
    e: &Expr,
    atoms: &[Atom],
    table: &SymbolTable,
) -> Result<LinearForm, NotLinear> {
    let expanded = table.expand_definitions_within_budget(e)?.expand()?;
    let mut coefficients: Vec<Vec<(Number, Expr)>> = vec![Vec::new(); atoms.len()];
    let mut remainder = Vec::new();
    for (c, term) in expanded.terms() {
        let present: Vec<Atom> = term
            .atoms()
            .into_iter()
            .filter(|a| atoms.contains(a))
            .collect();
        match present.as_slice() {
            [] => remainder.push((c, term)),
            [a] => {
                let index = atoms.iter().position(|x| x == a).unwrap_or(0);
                let rest = term.clone() / Expr::atom(*a);
                if rest.atoms().contains(a) {
                    return Err(NotLinear::Term(term.scale(c)));
                }
                coefficients[index].push((c, rest));
            }
            _ => return Err(NotLinear::Term(term.scale(c))),
        }
    }
    Ok(LinearForm {
        coefficients: coefficients
            .into_iter()
            .map(Expr::linear_combination)
            .collect(),
        remainder: Expr::linear_combination(remainder),
    })
}

/// The partial derivatives of `e` by every atom of an index (atom → position) at once,
/// only the non-zero ones as `(position, derivative)`, sorted by position: one pass over the
/// terms of `e`, so a Jacobian costs about as much as its rows have terms. A term
/// `c·Π bᵢ^eᵢ` in which an atom appears only as a plain factor `a^k` is differentiated
/// directly (`c·k·a^(k−1)·Π others`); any other term goes through [`partial`].
pub(crate) fn sparse_gradient(
    e: &Expr,
    index: &HashMap<Atom, usize>,
    table: &SymbolTable,
) -> Vec<(usize, Expr)> {
    let mut parts: std::collections::BTreeMap<usize, Vec<(Number, Expr)>> =
        std::collections::BTreeMap::new();
    for (coefficient, term) in e.terms() {
        for atom in term.atoms() {
            let Some(&position) = index.get(&atom) else {
                continue;
            };
            let derivative = plain_factor_derivative(&term, atom, table)
                .unwrap_or_else(|| partial(&term, atom, table));
            parts
                .entry(position)
                .or_default()
                .push((coefficient, derivative));
        }
    }
    parts
        .into_iter()
        .map(|(position, terms)| (position, Expr::linear_combination(terms)))
        .filter(|(_, d)| !d.is_zero())
        .collect()
}

/// `∂term/∂a` when `a` is a plain factor of the term (`a` or `a^k`, `k` a number) and nothing
/// else in it can depend on `a`.
fn plain_factor_derivative(term: &Expr, a: Atom, table: &SymbolTable) -> Option<Expr> {
    if term.mask() & table.definition_mask() != 0 {
        return None;
    }
    match term.node() {
        Node::Atom(x) if *x == a => Some(Expr::one()),
        Node::Mul(factors) => {
            let bit = symbol_bit(a.symbol);
            let mut found = None;
            for (i, (base, exponent)) in factors.iter().enumerate() {
                if base.as_atom() == Some(a) && exponent.as_number().is_some() {
                    found = Some(i);
                } else if (base.mask() | exponent.mask()) & bit != 0 {
                    return None;
                }
            }
            let i = found?;
            let exponent = factors[i].1.clone();
            let lowered = Expr::sum([exponent.clone(), Expr::int(-1)]);
            let others = factors
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, (b, x))| b.pow(x));
            Some(Expr::product(
                others.chain([exponent, Expr::atom(a).pow(&lowered)]),
            ))
        }
        _ => None,
    }
}
