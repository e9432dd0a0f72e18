//! Lowering: a set of expressions to one ordered list of temporaries, with common
//! subexpressions computed once (after CasADi's instruction list and egg's `RecExpr`).
//!
//! The expressions are hash-consed into a DAG — two structurally equal subtrees are one node,
//! which canonical form makes frequent (`k_s/m_s`, `w1^2`, `1/I_x` recur across the entries
//! of a state matrix). Every node that is not a leaf and is referenced more than once, by
//! other nodes or by the outputs, becomes a temporary; the others stay inline in the
//! expression that uses them. Temporaries come in post-order of a walk over the outputs in
//! their order, so each one only refers to earlier ones and the list is deterministic.
//!
//! A temporary is a fresh symbol of the program's own [`SymbolTable`] (a copy of the model's
//! with the temporaries declared after it), so its value and the outputs are ordinary
//! canonical expressions: [`Program::evaluate`] runs the list, and the code printers of
//! [`print`](mod@super::print) print each entry with a dialect that names temporaries.
//!
//! ```
//! use ridegen::expr::{lower, parse, SymbolKind, SymbolTable};
//! let mut table = SymbolTable::new();
//! for name in ["k", "m", "c"] {
//!     table.declare(name, SymbolKind::Parameter).unwrap();
//! }
//! let outputs = [parse("-k/m", &table).unwrap(), parse("c + k/m", &table).unwrap()];
//! let program = lower(&outputs, &table);
//! assert_eq!(program.temporaries().len(), 1); // k/m, computed once
//! let values = program.evaluate(&|atom| match table.name(atom.symbol) {
//!     "k" => 6.0,
//!     "m" => 2.0,
//!     _ => 1.0,
//! });
//! assert_eq!(values, vec![-3.0, 4.0]);
//! ```

use super::Expr;
use super::node::Node;
use super::number::Number;
use super::symbols::{Atom, Symbol, SymbolKind, SymbolTable};
use std::collections::HashMap;

/// Expressions lowered to temporaries and outputs; see the module documentation.
#[derive(Clone, Debug)]
pub struct Program {
    table: SymbolTable,
    first_temporary: u32,
    temporaries: Vec<(Symbol, Expr)>,
    outputs: Vec<Expr>,
}

/// Lowers `outputs` (expressions over the symbols of `table`) to a [`Program`].
pub fn lower(outputs: &[Expr], table: &SymbolTable) -> Program {
    let mut uses: HashMap<Expr, usize> = HashMap::new();
    for output in outputs {
        count_uses(output, &mut uses);
    }
    let mut program = Program {
        table: table.clone(),
        first_temporary: table.len() as u32,
        temporaries: Vec::new(),
        outputs: Vec::with_capacity(outputs.len()),
    };
    let mut rebuilt: HashMap<Expr, Expr> = HashMap::new();
    for output in outputs {
        let lowered = program.rebuild(output, &uses, &mut rebuilt);
        program.outputs.push(lowered);
    }
    program
}

/// Whether an expression is a leaf, which is never worth a temporary.
fn is_leaf(e: &Expr) -> bool {
    matches!(e.node(), Node::Num(_) | Node::Atom(_))
}

/// Children of a node: the terms of a sum, the argument of a function, and for a product of
/// several factors each factor `base^exponent` as a node of its own (so that `1/m` is shared
/// between `k/m` and `c*w/m`); a single power has its base and exponent.
fn children(e: &Expr) -> Vec<Expr> {
    match e.node() {
        Node::Num(_) | Node::Atom(_) => Vec::new(),
        Node::Add(terms, _) => terms.iter().map(|(t, _)| t.clone()).collect(),
        Node::Mul(factors) if factors.len() == 1 => {
            vec![factors[0].0.clone(), factors[0].1.clone()]
        }
        Node::Mul(factors) => factors.iter().map(|(b, x)| factor(b, x)).collect(),
        Node::Func(_, arg) => vec![arg.clone()],
    }
}

/// One factor of a canonical product as an expression of its own.
fn factor(base: &Expr, exponent: &Expr) -> Expr {
    if exponent.is_one() {
        base.clone()
    } else {
        base.pow(exponent)
    }
}

/// Counts, for every non-leaf node, how many distinct places refer to it.
fn count_uses(e: &Expr, uses: &mut HashMap<Expr, usize>) {
    if is_leaf(e) {
        return;
    }
    let count = uses.entry(e.clone()).or_insert(0);
    *count += 1;
    if *count > 1 {
        return;
    }
    for child in children(e) {
        count_uses(&child, uses);
    }
}

impl Program {
    /// `e` with every shared subexpression replaced by its temporary, declaring temporaries
    /// (children first) as they are met.
    fn rebuild(
        &mut self,
        e: &Expr,
        uses: &HashMap<Expr, usize>,
        rebuilt: &mut HashMap<Expr, Expr>,
    ) -> Expr {
        if is_leaf(e) {
            return e.clone();
        }
        if let Some(done) = rebuilt.get(e) {
            return done.clone();
        }
        let mut child = |c: &Expr| self.rebuild(c, uses, rebuilt);
        let value = match e.node() {
            Node::Num(_) | Node::Atom(_) => e.clone(),
            Node::Add(terms, constant) => Expr::linear_combination(
                std::iter::once((*constant, Expr::one()))
                    .chain(terms.iter().map(|(t, c)| (*c, child(t)))),
            ),
            Node::Mul(factors) if factors.len() == 1 => {
                child(&factors[0].0).pow(&child(&factors[0].1))
            }
            Node::Mul(factors) => Expr::product(
                factors
                    .iter()
                    .map(|(b, x)| child(&factor(b, x)))
                    .collect::<Vec<_>>(),
            ),
            Node::Func(f, arg) => child(arg).apply(*f),
        };
        let result = if uses.get(e).copied().unwrap_or(0) > 1 {
            let index = self.temporaries.len();
            let symbol = self
                .table
                .declare(&format!("@t{index}"), SymbolKind::Variable)
                .unwrap_or_else(|_| unreachable!("temporary names start with `@`"));
            self.temporaries.push((symbol, value));
            Expr::symbol(symbol)
        } else {
            value
        };
        rebuilt.insert(e.clone(), result.clone());
        result
    }

    /// The temporaries in evaluation order: `(symbol, value)`, each value over the input
    /// symbols and earlier temporaries.
    pub fn temporaries(&self) -> &[(Symbol, Expr)] {
        &self.temporaries
    }

    /// The outputs, in the order given, over the inputs and the temporaries.
    pub fn outputs(&self) -> &[Expr] {
        &self.outputs
    }

    /// The symbol table of the program: the model's symbols, then the temporaries.
    pub fn table(&self) -> &SymbolTable {
        &self.table
    }

    /// The index of the temporary a symbol stands for, if it is one.
    pub fn temporary_index(&self, symbol: Symbol) -> Option<usize> {
        symbol
            .0
            .checked_sub(self.first_temporary)
            .map(|i| i as usize)
            .filter(|i| *i < self.temporaries.len())
    }

    /// Runs the program: the value of every output, given the value of every input atom.
    pub fn evaluate(&self, value: &dyn Fn(Atom) -> f64) -> Vec<f64> {
        let mut slots: Vec<f64> = Vec::with_capacity(self.temporaries.len());
        let lookup = |slots: &[f64], a: Atom| match self.temporary_index(a.symbol) {
            Some(i) if a.order == 0 => slots[i],
            Some(_) => 0.0,
            None => value(a),
        };
        for (_, e) in &self.temporaries {
            let v = e.eval(&|a| lookup(&slots, a));
            slots.push(v);
        }
        self.outputs
            .iter()
            .map(|e| e.eval(&|a| lookup(&slots, a)))
            .collect()
    }

    /// Number of arithmetic operations (additions, multiplications, powers, calls) in the
    /// temporaries and the outputs: what the generated code costs.
    pub fn operation_count(&self) -> usize {
        self.temporaries
            .iter()
            .map(|(_, e)| e)
            .chain(&self.outputs)
            .map(operations)
            .sum()
    }
}

/// Operations to evaluate `e` as a tree (temporaries are atoms, so they count once).
pub(crate) fn operations(e: &Expr) -> usize {
    match e.node() {
        Node::Num(_) | Node::Atom(_) => 0,
        Node::Add(terms, constant) => {
            let scaled = terms
                .iter()
                .filter(|(_, c)| !c.is_one() && *c != Number::int(-1))
                .count();
            let additions = terms.len() - 1 + usize::from(!constant.is_zero());
            scaled + additions + terms.iter().map(|(t, _)| operations(t)).sum::<usize>()
        }
        Node::Mul(factors) => {
            factors.len() - 1
                + factors
                    .iter()
                    .map(|(b, x)| operations(b) + usize::from(!x.is_one()) + operations(x))
                    .sum::<usize>()
        }
        Node::Func(_, arg) => 1 + operations(arg),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::parse;

    fn table() -> SymbolTable {
        let mut table = SymbolTable::new();
        for name in ["k", "m", "c", "w", "x"] {
            table.declare(name, SymbolKind::Parameter).unwrap();
        }
        table
    }

    fn exprs(texts: &[&str], table: &SymbolTable) -> Vec<Expr> {
        texts.iter().map(|t| parse(t, table).unwrap()).collect()
    }

    fn values(table: &SymbolTable) -> impl Fn(Atom) -> f64 + '_ {
        |a| match table.name(a.symbol) {
            "k" => 3.0,
            "m" => 7.0,
            "c" => 0.5,
            "w" => 1.25,
            _ => -2.0,
        }
    }

    #[test]
    fn nothing_shared_means_no_temporaries() {
        let t = table();
        let p = lower(&exprs(&["k*x + c", "m*w"], &t), &t);
        assert!(p.temporaries().is_empty());
        assert_eq!(p.outputs(), exprs(&["k*x + c", "m*w"], &t).as_slice());
    }

    #[test]
    fn a_shared_subexpression_is_one_temporary() {
        let t = table();
        let p = lower(&exprs(&["k*w^2/m", "c*w^2", "w^2"], &t), &t);
        let names: Vec<String> = p
            .temporaries()
            .iter()
            .map(|(_, e)| crate::expr::print(e, p.table(), &crate::expr::Text))
            .collect();
        assert_eq!(names, ["w^2"]);
        // The third output is the temporary itself.
        assert_eq!(p.outputs()[2], Expr::symbol(p.temporaries()[0].0));
    }

    #[test]
    fn temporaries_come_children_first() {
        let t = table();
        let p = lower(&exprs(&["sin(k/m) + k/m", "2*sin(k/m)"], &t), &t);
        assert_eq!(p.temporaries().len(), 2);
        let (first, second) = (&p.temporaries()[0], &p.temporaries()[1]);
        assert!(p.temporary_index(first.0) == Some(0));
        assert!(second.1.atoms().contains(&Atom::of(first.0)));
    }

    #[test]
    fn evaluation_matches_the_expressions() {
        let t = table();
        let outputs = exprs(
            &[
                "-4*k/m",
                "2*k*w/m - c/m",
                "(k + c)^2/m + sqrt(k + c)",
                "cos(w*x)*k/m",
                "0",
                "w*x",
            ],
            &t,
        );
        let p = lower(&outputs, &t);
        let direct: Vec<f64> = outputs.iter().map(|e| e.eval(&values(&t))).collect();
        let lowered = p.evaluate(&values(&t));
        for (a, b) in direct.iter().zip(&lowered) {
            assert!((a - b).abs() <= 1e-14 * a.abs().max(1.0), "{a} vs {b}");
        }
        assert!(p.operation_count() < outputs.iter().map(operations).sum::<usize>());
    }

    #[test]
    fn lowering_is_deterministic() {
        let t = table();
        let outputs = exprs(&["k/m + c/m", "k/m - c/m", "c/m*w"], &t);
        let print = |p: &Program| {
            p.temporaries()
                .iter()
                .map(|(_, e)| e)
                .chain(p.outputs())
                .map(|e| crate::expr::print(e, p.table(), &crate::expr::Text))
                .collect::<Vec<_>>()
        };
        assert_eq!(print(&lower(&outputs, &t)), print(&lower(&outputs, &t)));
    }
}
