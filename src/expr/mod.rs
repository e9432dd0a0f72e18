//! The symbolic engine: canonical expressions over the symbols of a model.
//!
//! * `node.rs` — the expression tree and its canonical form (exact rational coefficients,
//!   collected like terms, a deterministic order);
//! * `symbols.rs` — symbols, their kinds (parameter, coordinate, input, definition), and
//!   time-derivative atoms `der(x, n)`;
//! * `parse.rs` — the expression language of spec strings;
//! * `calculus.rs` — partial and total time derivatives, linear coefficient extraction;
//! * `transform.rs` — expansion, substitution, definitions, numeric evaluation;
//! * `print.rs` — plain-text, LaTeX and code printers sharing one precedence-aware walk;
//! * `lower.rs` — common-subexpression elimination: expressions to one ordered list of
//!   temporaries, evaluated by [`Program::evaluate`] and printed by the code generators.
//!
//! ```
//! use ridegen::expr::{parse, partial, print, SymbolKind, SymbolTable, Text, Atom};
//! let mut table = SymbolTable::new();
//! let k = table.declare("k", SymbolKind::Parameter).unwrap();
//! let x = table.declare("x", SymbolKind::Coordinate).unwrap();
//! let energy = parse("k*x^2/2", &table).unwrap();
//! let force = partial(&energy, Atom::of(x), &table);
//! assert_eq!(print(&force, &table, &Text), "k*x");
//! # let _ = k;
//! ```

pub(crate) mod budget;
pub(crate) mod calculus;
pub(crate) mod lower;
pub(crate) mod node;
pub(crate) mod number;
pub(crate) mod parse;
pub(crate) mod print;
pub(crate) mod symbols;
pub(crate) mod transform;

pub use budget::Overgrown;
pub use calculus::{LinearForm, NotLinear, linear_coefficients, partial, time_derivative};
pub use lower::{Program, lower};
pub use node::{Expr, Func, Node};
pub use number::Number;
pub use parse::{ParseError, parse};
pub use print::double_literal;
pub use print::{C, Dialect, Latex, Matlab, Rust, Text, print, print_terms};
pub use symbols::{Atom, Symbol, SymbolError, SymbolKind, SymbolTable};
