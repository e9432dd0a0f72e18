//! Whole-expression transformations: expansion, substitution, definitions, numeric evaluation.

use super::Expr;
use super::budget::{self, ExpansionBudget, Overgrown};
use super::calculus::nth_time_derivative;
use super::node::Node;
use super::number::Number;
use super::symbols::{Atom, SymbolKind, SymbolTable};

impl Expr {
    /// Multiplies out products of sums and positive integer powers of sums, recursively
    /// (also inside function arguments and exponents). The result is a canonical sum of
    /// products with no sum left as a factor, except under negative or fractional powers.
    ///
    /// Refused ([`Overgrown`]) when the work or the result exceeds the budgets of
    /// `expr/budget.rs`: the number of terms, the term products computed, the size.
    pub fn expand(&self) -> Result<Expr, Overgrown> {
        let expanded = self.expand_within(&mut ExpansionBudget::default())?;
        budget::check(&expanded)?;
        Ok(expanded)
    }

    /// Whether [`expand`](Self::expand) succeeds, with the error it gives if not; without
    /// multiplying anything out where [`budget::expansion_bound`] shows that it succeeds
    /// (the checks of a spec's expressions, whose expansion is not kept).
    pub(crate) fn check_expansion(&self) -> Result<(), Overgrown> {
        if budget::expansion_bound(self).is_some_and(|b| b.within_budgets()) {
            return Ok(());
        }
        self.expand().map(|_| ())
    }

    fn expand_within(&self, spent: &mut ExpansionBudget) -> Result<Expr, Overgrown> {
        Ok(match self.node() {
            Node::Num(_) | Node::Atom(_) => self.clone(),
            Node::Func(f, arg) => arg.expand_within(spent)?.apply(*f),
            Node::Add(terms, constant) => {
                let mut expanded = Vec::with_capacity(terms.len() + 1);
                expanded.push((*constant, Expr::one()));
                for (t, c) in terms {
                    expanded.push((*c, t.expand_within(spent)?));
                }
                let sum = Expr::linear_combination(expanded);
                ExpansionBudget::check_terms(&sum.terms())?;
                sum
            }
            Node::Mul(factors) => {
                // Running product as a list of (coefficient, term); each factor multiplies it out.
                let mut product: Vec<(Number, Expr)> = vec![(Number::one(), Expr::one())];
                for (base, exponent) in factors {
                    let base = base.expand_within(spent)?;
                    let exponent = exponent.expand_within(spent)?;
                    let repeat = exponent
                        .as_number()
                        .and_then(|n| n.as_integer())
                        .filter(|n| *n > 0);
                    match (base.node(), repeat) {
                        (Node::Add(..), Some(n)) => {
                            let terms = base.terms();
                            // Every round multiplies by the whole sum, so a huge power runs out
                            // of work before it runs for long (each round books its products).
                            for _ in 0..n {
                                product = multiply_out(&product, &terms, spent)?;
                            }
                        }
                        _ => {
                            let factor = base.pow(&exponent);
                            product = multiply_out(&product, &factor.terms(), spent)?;
                        }
                    }
                }
                Expr::linear_combination(product)
            }
        })
    }

    /// Replaces atoms: `replace(a)` gives the new expression for atom `a`, or `None` to keep it.
    pub fn substitute(&self, replace: &dyn Fn(Atom) -> Option<Expr>) -> Expr {
        match self.node() {
            Node::Num(_) => self.clone(),
            Node::Atom(a) => replace(*a).unwrap_or_else(|| self.clone()),
            Node::Func(f, arg) => arg.substitute(replace).apply(*f),
            Node::Add(terms, constant) => Expr::linear_combination(
                std::iter::once((*constant, Expr::one()))
                    .chain(terms.iter().map(|(t, c)| (*c, t.substitute(replace)))),
            ),
            Node::Mul(factors) => Expr::product(
                factors
                    .iter()
                    .map(|(b, e)| b.substitute(replace).pow(&e.substitute(replace))),
            ),
        }
    }

    /// Numeric value, given the value of every atom.
    pub fn eval(&self, value: &dyn Fn(Atom) -> f64) -> f64 {
        match self.node() {
            Node::Num(n) => n.to_f64(),
            Node::Atom(a) => value(*a),
            Node::Func(f, arg) => f.apply(arg.eval(value)),
            Node::Add(terms, constant) => terms.iter().fold(constant.to_f64(), |acc, (t, c)| {
                acc + c.to_f64() * t.eval(value)
            }),
            Node::Mul(factors) => factors.iter().fold(1.0, |acc, (b, e)| {
                let base = b.eval(value);
                let power = match e.as_number().and_then(|n| n.as_integer()) {
                    Some(n) if n.unsigned_abs() <= i32::MAX as u128 => base.powi(n as i32),
                    _ => base.powf(e.eval(value)),
                };
                acc * power
            }),
        }
    }
}

/// Whether a product has a sum as a factor under a positive integer power.
fn has_sum_factor(e: &Expr) -> bool {
    let Node::Mul(factors) = e.node() else {
        return false;
    };
    factors.iter().any(|(base, exponent)| {
        matches!(base.node(), Node::Add(..))
            && exponent
                .as_number()
                .and_then(|n| n.as_integer())
                .is_some_and(|n| n > 0)
    })
}

/// `(Σ a) · (Σ b)` term by term, booked in `spent`.
fn multiply_out(
    left: &[(Number, Expr)],
    right: &[(Number, Expr)],
    spent: &mut ExpansionBudget,
) -> Result<Vec<(Number, Expr)>, Overgrown> {
    spent.spend(left.len(), right.len())?;
    let mut out = Vec::with_capacity(left.len() * right.len());
    for (ca, ta) in left {
        for (cb, tb) in right {
            let mut product = Expr::product([ta.clone(), tb.clone()]);
            // Merging powers may bring a sum back as a factor, `√s·√s = s`, or as the whole
            // product: `s^(3/2)·s^(3/2)` with s = k² + 4/3 is the canonical (3k² + 4)³/27, a
            // scaled term; multiply those out too.
            if has_sum_factor(&product) || matches!(product.node(), Node::Add(..)) {
                product = product.expand_within(spent)?;
            }
            out.push((ca.mul(*cb), product));
        }
    }
    // Collect like terms now so repeated multiplication does not blow up.
    let collected = Expr::linear_combination(out).terms();
    ExpansionBudget::check_terms(&collected)?;
    Ok(collected)
}

impl SymbolTable {
    /// The value of a definition atom `der(z, n)`: the body of `z` differentiated `n` times in
    /// time, with any definitions inside it left as they are. Computed once per atom.
    pub fn definition_value(&self, atom: Atom) -> Expr {
        if let Some(value) = self.definition_values.borrow().get(&atom) {
            return value.clone();
        }
        let body = self
            .body(atom.symbol)
            .cloned()
            .unwrap_or_else(|| Expr::atom(Atom::of(atom.symbol)));
        let value = nth_time_derivative(&body, atom.order, self);
        self.definition_values
            .borrow_mut()
            .insert(atom, value.clone());
        value
    }

    /// Replaces every definition (and time derivative of one) by its value, recursively, so the
    /// result is in coordinates, inputs and parameters only.
    ///
    /// Each definition atom is expanded once and the result shared, so this takes time in
    /// the size of the bodies, not of the result; the result's [`Expr::tree_size`] says how
    /// large it is to walk (see `expr/budget.rs` and
    /// [`SymbolTable::expand_definitions_within_budget`]).
    pub fn expand_definitions(&self, e: &Expr) -> Expr {
        if e.mask() & self.definition_mask() == 0 {
            return e.clone();
        }
        e.substitute(&|a| {
            (self.kind(a.symbol) == SymbolKind::Definition && self.body(a.symbol).is_some())
                .then(|| self.expanded_definition(a))
        })
    }

    /// [`expand_definitions`](Self::expand_definitions), refused when the result is too large
    /// or too deep for the engine's walks.
    pub fn expand_definitions_within_budget(&self, e: &Expr) -> Result<Expr, Overgrown> {
        let expanded = self.expand_definitions(e);
        budget::check(&expanded)?;
        Ok(expanded)
    }

    /// The fully expanded value of one definition atom, computed once.
    fn expanded_definition(&self, atom: Atom) -> Expr {
        if let Some(value) = self.expanded_definitions.borrow().get(&atom) {
            return value.clone();
        }
        let value = self.expand_definitions(&self.definition_value(atom));
        self.expanded_definitions
            .borrow_mut()
            .insert(atom, value.clone());
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::node::Func;
    use crate::expr::symbols::Symbol;
    use proptest::prelude::*;

    /// Random expressions over three atoms: sums, products, powers (of sums too, and
    /// fractional ones, which the bound does not cover) and functions.
    fn expression() -> impl Strategy<Value = Expr> {
        let leaf = prop_oneof![
            (0u32..3).prop_map(|s| Expr::symbol(Symbol(s))),
            (-3i128..4).prop_map(Expr::int),
        ];
        leaf.prop_recursive(5, 48, 4, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 1..4).prop_map(Expr::sum),
                prop::collection::vec(inner.clone(), 1..4).prop_map(Expr::product),
                (
                    inner.clone(),
                    prop_oneof![(-1i128..5).prop_map(Expr::int), Just(Expr::rational(1, 2))]
                )
                    .prop_map(|(b, e)| b.pow(&e)),
                (inner, prop_oneof![Just(Func::Sin), Just(Func::Cos)])
                    .prop_map(|(arg, f)| arg.apply(f)),
            ]
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Where the bound covers an expression, its expansion stays within it: terms, their
        /// size, the depth and the work booked; and a bound within the budgets means the
        /// expansion succeeds, so `check_expansion` gives what `expand` gives.
        #[test]
        fn expansion_stays_within_its_bound(e in expression()) {
            prop_assert_eq!(e.check_expansion(), e.expand().map(|_| ()));
            let Some(bound) = budget::expansion_bound(&e) else {
                return Ok(());
            };
            let mut spent = ExpansionBudget::default();
            let Ok(expanded) = e.expand_within(&mut spent) else {
                prop_assert!(!bound.within_budgets(), "{:?}", bound);
                return Ok(());
            };
            let terms = expanded.terms();
            prop_assert!(terms.len() as u64 <= bound.terms, "{:?} {:?}", bound, expanded);
            for (_, t) in &terms {
                prop_assert!(t.tree_size() <= bound.term_size, "{:?} {:?}", bound, t);
            }
            prop_assert!(expanded.depth() as u64 <= bound.depth, "{:?} {:?}", bound, expanded);
            prop_assert!(spent.spent() <= bound.work, "{:?} {}", bound, spent.spent());
            prop_assert!(expanded.tree_size() <= bound.largest_size, "{:?} {:?}", bound, expanded);
        }
    }

    #[test]
    fn a_large_power_is_expanded_to_find_its_error() {
        let x = Expr::symbol(Symbol(0));
        let y = Expr::symbol(Symbol(1));
        let power = (&x + &y + Expr::one()).powi(400);
        assert!(budget::expansion_bound(&power).is_some_and(|b| !b.within_budgets()));
        assert_eq!(power.check_expansion(), power.expand().map(|_| ()));
        assert!(power.check_expansion().is_err());
        // Covered and small: no expansion needed to know it fits.
        let small = (&x + &y).powi(2) * x.apply(Func::Sin);
        assert!(budget::expansion_bound(&small).is_some_and(|b| b.within_budgets()));
        assert_eq!(small.check_expansion(), Ok(()));
    }
}
