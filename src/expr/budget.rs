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
//!   level, and the command line's worker thread has a stack for this many;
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
