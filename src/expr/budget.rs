//! The engine's budgets: how large, deep and costly an expression may become before the engine
//! refuses it with an [`Overgrown`] error instead of running for minutes or exhausting memory.
//!
//! The engine's walks (substitution, differentiation, expansion, evaluation, printing) visit
//! the tree with shared subtrees counted each time they occur, and they recurse once per level.
//! So every expression the pipeline passes on is checked for
//!
//! * its **tree size** ([`Expr::tree_size`], at most [`MAX_TREE_SIZE`] nodes): a chain of
//!   definitions each using the previous one twice (`e_i = sin(e_{i-1}) + cos(e_{i-1})`) doubles
//!   with every link, and the walks' time with it;
//! * its **depth** ([`Expr::depth`], at most [`MAX_DEPTH`] levels): the walks recurse once per
//!   level, and the command line runs a command on a stack for this many;
//!
//! and [`Expr::expand`] counts its work: at most [`MAX_EXPANSION_TERMS`] terms in any
//! intermediate or final sum, and at most [`MAX_EXPANSION_WORK`] term-by-term products in all
//! (`(z + 1)^1000000000` would otherwise multiply a growing sum a billion times).
//!
//! The limits are far above what real models need: the 8-DOF car with seat's largest equation
//! of motion, definitions substituted and multiplied out, has 313 nodes, depth 5 and 38 terms.
//! A chain of 8 definitions `e_i = sin(e_{i-1}) + cos(e_{i-1})` used as a spring's extension
//! gives a term of 323 585 nodes and is refused: seconds to derive, and every further link
//! doubles that.

use super::Expr;

/// Most nodes an expression may have (shared subtrees counted each time they occur).
pub(crate) const MAX_TREE_SIZE: u64 = 200_000;

/// Most levels an expression may nest (a number or an atom is one level).
pub(crate) const MAX_DEPTH: usize = 2_000;

/// Most terms a sum may have while it is multiplied out.
pub(crate) const MAX_EXPANSION_TERMS: usize = 20_000;

/// Most term-by-term products one expansion may compute. A product of terms with fractional
/// powers costs microseconds (the exponents are added exactly and the factors merged), so
/// this bounds an expansion to well under a second (10⁶ would allow seconds on
/// `(x - x^(1/50) - 1)^40200000000000`, a fuzzer's timeout).
pub(crate) const MAX_EXPANSION_WORK: u64 = 100_000;

/// Why an expression was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Overgrown {
    /// Too many nodes.
    #[error(
        "it grows to {size} nodes (with definitions substituted, a part used n times counted n \
         times); expected at most {MAX_TREE_SIZE}"
    )]
    Size {
        /// The tree size found.
        size: u64,
    },
    /// Nested too deeply.
    #[error(
        "it nests {depth} levels deep (with definitions substituted); expected at most {MAX_DEPTH}"
    )]
    Depth {
        /// The depth found.
        depth: usize,
    },
    /// Multiplying out gives too many terms.
    #[error(
        "multiplying it out gives more than {MAX_EXPANSION_TERMS} terms (a power or a product \
         of sums); expected a smaller power or fewer terms in the sums"
    )]
    Terms,
    /// Multiplying out takes too many term products.
    #[error(
        "multiplying it out takes more than {MAX_EXPANSION_WORK} term-by-term products (a power \
         or a product of sums); expected a smaller power or fewer terms in the sums"
    )]
    Work,
}

/// Checks the size and the depth of `e`, in O(1).
pub(crate) fn check(e: &Expr) -> Result<(), Overgrown> {
    if e.tree_size() > MAX_TREE_SIZE {
        return Err(Overgrown::Size {
            size: e.tree_size(),
        });
    }
    if e.depth() > MAX_DEPTH {
        return Err(Overgrown::Depth { depth: e.depth() });
    }
    Ok(())
}

/// What one expansion has spent so far.
#[derive(Debug, Default)]
pub(crate) struct ExpansionBudget {
    work: u64,
}

impl ExpansionBudget {
    /// The products booked so far.
    #[cfg(test)]
    pub(crate) fn spent(&self) -> u64 {
        self.work
    }

    /// Books the products of a `left × right` multiplication before it is done.
    pub(crate) fn spend(&mut self, left: usize, right: usize) -> Result<(), Overgrown> {
        self.work = self
            .work
            .saturating_add((left as u64).saturating_mul(right as u64));
        if self.work > MAX_EXPANSION_WORK {
            return Err(Overgrown::Work);
        }
        Ok(())
    }

    /// Refuses a sum with too many terms, or one too large in all.
    pub(crate) fn check_terms(terms: &[(super::Number, Expr)]) -> Result<(), Overgrown> {
        if terms.len() > MAX_EXPANSION_TERMS {
            return Err(Overgrown::Terms);
        }
        let size = terms.iter().fold(1u64, |n, (_, t)| {
            n.saturating_add(t.tree_size()).saturating_add(1)
        });
        if size > MAX_TREE_SIZE {
            return Err(Overgrown::Size { size });
        }
        Ok(())
    }
}

/// Upper bounds on what [`Expr::expand`] does with an expression (see [`expansion_bound`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ExpansionBound {
    /// Entries of the result's `terms()`.
    pub(crate) terms: u64,
    /// Tree size of each of the result's terms.
    pub(crate) term_size: u64,
    /// Depth of the result.
    pub(crate) depth: u64,
    /// Term-by-term products booked (what `ExpansionBudget::spend` counts).
    pub(crate) work: u64,
    /// Most terms of any sum that the expansion checks, here or below.
    pub(crate) most_terms: u64,
    /// Largest size of any sum that the expansion checks, here or below.
    pub(crate) largest_size: u64,
}

impl ExpansionBound {
    /// Tree size of a sum of `terms` terms of `term_size` nodes each (what
    /// `ExpansionBudget::check_terms` computes), and a bound on any result.
    fn sum_size(terms: u64, term_size: u64) -> u64 {
        terms
            .saturating_mul(term_size.saturating_add(1))
            .saturating_add(1)
    }

    /// Whether an expansion within these bounds passes every check of the budgets.
    pub(crate) fn within_budgets(&self) -> bool {
        self.most_terms <= MAX_EXPANSION_TERMS as u64
            && self.largest_size <= MAX_TREE_SIZE
            && self.work <= MAX_EXPANSION_WORK
            && self.depth <= MAX_DEPTH as u64
    }

    /// The bound of a leaf (a number or an atom), and of a single-term result in general.
    fn leaf() -> ExpansionBound {
        ExpansionBound {
            terms: 1,
            term_size: 1,
            depth: 1,
            work: 0,
            most_terms: 1,
            largest_size: 1,
        }
    }
}

/// Bounds on the expansion of `e` (definitions already substituted), computed by one walk of
/// the tree without multiplying anything out, or `None` for a shape the bounds do not cover.
///
/// Covered are products whose factors are atoms to numeric powers, functions to integer powers
/// and sums to positive integer powers, inside sums and function arguments to any depth: the
/// terms of such an expansion are products of atoms and functions, and multiplying two of
/// them merges powers of the same atom or function without ever giving a coefficient or a sum
/// back (which `multiply_out` would expand again, booking work a bound would have to foresee).
/// A sum, a number or a product as the base of any other power, or a symbolic exponent, is not
/// covered. For a covered expression:
///
/// * a sum has at most one term more (its constant) than the bounds of its terms together;
/// * a product has at most the product of its factors' term bounds (a sum to the power n: its
///   bound to the n), and every multiplication it books, one per factor and one per round of a
///   power, is of at most that many products;
/// * a term of a product is a product of at most the pieces its factors contribute, each piece
///   adding its size and an exponent;
/// * every check of a sum that the expansion makes is of at most the node's terms and size.
pub(crate) fn expansion_bound(e: &Expr) -> Option<ExpansionBound> {
    use super::node::Node;
    Some(match e.node() {
        Node::Num(_) | Node::Atom(_) => ExpansionBound::leaf(),
        Node::Func(_, arg) => {
            // The function of the expanded argument, or its negation (`sin(-x) = -sin(x)`):
            // one term, in a sum of one term at most.
            let inner = expansion_bound(arg)?;
            let size = ExpansionBound::sum_size(inner.terms, inner.term_size).saturating_add(1);
            ExpansionBound {
                terms: 1,
                term_size: size,
                depth: inner.depth.saturating_add(2),
                largest_size: inner.largest_size.max(ExpansionBound::sum_size(1, size)),
                ..inner
            }
        }
        Node::Add(terms, _) => {
            let mut bound = ExpansionBound {
                depth: 2,
                ..ExpansionBound::leaf()
            };
            for (term, _) in terms {
                let t = expansion_bound(term)?;
                bound.terms = bound.terms.saturating_add(t.terms);
                bound.term_size = bound.term_size.max(t.term_size);
                bound.depth = bound.depth.max(t.depth.saturating_add(1));
                bound.work = bound.work.saturating_add(t.work);
                bound.most_terms = bound.most_terms.max(t.most_terms);
                bound.largest_size = bound.largest_size.max(t.largest_size);
            }
            bound.most_terms = bound.most_terms.max(bound.terms);
            let size = ExpansionBound::sum_size(bound.terms, bound.term_size);
            bound.largest_size = bound.largest_size.max(size);
            bound
        }
        Node::Mul(factors) => {
            let mut terms = 1u64;
            let mut rounds = 0u64;
            // The product's terms: a Mul node and, per piece, its size and an exponent.
            let mut term_size = 1u64;
            let mut depth = 1u64;
            let mut work = 0u64;
            let mut most_terms = 1u64;
            let mut largest_size = 1u64;
            for (base, exponent) in factors {
                let power = exponent.as_number()?;
                let base_bound = expansion_bound(base)?;
                let (factor_terms, factor_rounds, piece_sizes) = match base.node() {
                    Node::Add(..) => {
                        let n = power.as_integer().filter(|n| *n > 0)?;
                        let n = u64::try_from(n).unwrap_or(u64::MAX);
                        let n32 = u32::try_from(n).unwrap_or(u32::MAX);
                        (
                            base_bound.terms.saturating_pow(n32),
                            n,
                            n.saturating_mul(base_bound.term_size.saturating_add(1)),
                        )
                    }
                    // atom^q: the atom and the exponent.
                    Node::Atom(_) => (1, 1, 2),
                    Node::Func(..) if power.as_integer().is_some() => {
                        (1, 1, base_bound.term_size.saturating_add(1))
                    }
                    _ => return None,
                };
                terms = terms.saturating_mul(factor_terms);
                rounds = rounds.saturating_add(factor_rounds);
                term_size = term_size.saturating_add(piece_sizes);
                depth = depth.max(base_bound.depth.saturating_add(2));
                work = work.saturating_add(base_bound.work);
                most_terms = most_terms.max(base_bound.most_terms);
                largest_size = largest_size.max(base_bound.largest_size);
            }
            ExpansionBound {
                terms,
                term_size,
                depth,
                work: work.saturating_add(rounds.saturating_mul(terms)),
                most_terms: most_terms.max(terms),
                largest_size: largest_size.max(ExpansionBound::sum_size(terms, term_size)),
            }
        }
    })
}
