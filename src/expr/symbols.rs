//! Symbols and the table that names them.
//!
//! An expression refers to symbols by a small id ([`Symbol`]); the [`SymbolTable`] owns their
//! names, what kind of quantity each one is, and the bodies of named definitions. An [`Atom`]
//! is a symbol together with a time-derivative order: `z_s` is order 0, `der(z_s)` order 1,
//! `der(z_s, 2)` order 2. Parameters are constant in time; coordinates, inputs and definitions
//! are functions of time.

use super::Expr;
use super::node::symbol_bit;
use std::cell::RefCell;
use std::collections::HashMap;

/// Id of a symbol in its [`SymbolTable`]; ids are given in declaration order, which is also the
/// order in which products print their factors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Symbol(pub u32);

/// A symbol and a time-derivative order: `der(x, order)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Atom {
    /// The symbol.
    pub symbol: Symbol,
    /// Order of the time derivative (0 for the symbol itself).
    pub order: u8,
}

impl Atom {
    /// The symbol itself (order 0).
    pub fn of(symbol: Symbol) -> Atom {
        Atom { symbol, order: 0 }
    }

    /// `der(self)`.
    pub fn differentiated(self) -> Atom {
        Atom {
            symbol: self.symbol,
            order: self.order.saturating_add(1),
        }
    }
}

/// What kind of quantity a symbol stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SymbolKind {
    /// A constant of the model (mass, stiffness, length, ...).
    Parameter,
    /// A generalized coordinate q_i(t).
    Coordinate,
    /// A control input u_j(t).
    Control,
    /// A disturbance input d_k(t).
    Disturbance,
    /// A named intermediate expression of time, e.g. the paper's z1..z9.
    Definition,
    /// A free variable with no meaning to the mechanics (tests, scratch work); varies in time.
    Variable,
}

impl SymbolKind {
    /// Whether the quantity varies in time (has non-zero time derivatives).
    pub fn varies_in_time(self) -> bool {
        !matches!(self, SymbolKind::Parameter)
    }

    /// Lower-case noun for messages: "parameter", "coordinate", ...
    pub fn noun(self) -> &'static str {
        match self {
            SymbolKind::Parameter => "parameter",
            SymbolKind::Coordinate => "coordinate",
            SymbolKind::Control => "control input",
            SymbolKind::Disturbance => "disturbance input",
            SymbolKind::Definition => "definition",
            SymbolKind::Variable => "variable",
        }
    }
}

#[derive(Clone, Debug)]
struct SymbolInfo {
    name: String,
    kind: SymbolKind,
    body: Option<Expr>,
}

/// Errors of the symbol table.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SymbolError {
    /// A name declared twice.
    #[error("`{0}` is declared twice")]
    Duplicate(String),
    /// Definitions that refer to each other in a cycle.
    #[error("circular definitions: {}", .0.join(" -> "))]
    Circular(Vec<String>),
}

/// Owns the symbols of one model.
#[derive(Clone, Debug, Default)]
pub struct SymbolTable {
    symbols: Vec<SymbolInfo>,
    by_name: HashMap<String, Symbol>,
    /// Union of the dependency-mask bits of all definitions.
    definition_mask: u64,
    /// `der(body, n)` of definitions, computed once (see [`SymbolTable::definition_value`]).
    pub(crate) definition_values: RefCell<HashMap<Atom, Expr>>,
    /// The same with every definition inside substituted too (see
    /// [`SymbolTable::expand_definitions`]): computed once per atom, so a definition used many
    /// times is expanded once and shared, not once per use.
    pub(crate) expanded_definitions: RefCell<HashMap<Atom, Expr>>,
}

impl SymbolTable {
    /// An empty table.
    pub fn new() -> SymbolTable {
        SymbolTable::default()
    }

    /// Declares a new symbol; names must be unique.
    pub fn declare(&mut self, name: &str, kind: SymbolKind) -> Result<Symbol, SymbolError> {
        if self.by_name.contains_key(name) {
            return Err(SymbolError::Duplicate(name.to_string()));
        }
        let id = Symbol(self.symbols.len() as u32);
        self.symbols.push(SymbolInfo {
            name: name.to_string(),
            kind,
            body: None,
        });
        self.by_name.insert(name.to_string(), id);
        if kind == SymbolKind::Definition {
            self.definition_mask |= symbol_bit(id);
        }
        Ok(id)
    }

    /// Sets the body of a definition. Fails, leaving the table unchanged, when the body would
    /// make definitions refer to themselves.
    pub fn define(&mut self, symbol: Symbol, body: Expr) -> Result<(), SymbolError> {
        self.definition_values.borrow_mut().clear();
        self.expanded_definitions.borrow_mut().clear();
        let previous = self.symbols[symbol.0 as usize].body.replace(body);
        if let Some(cycle) = self.find_cycle(symbol) {
            self.symbols[symbol.0 as usize].body = previous;
            return Err(SymbolError::Circular(cycle));
        }
        Ok(())
    }

    /// The path `symbol -> ... -> symbol` through definition bodies, if there is one.
    fn find_cycle(&self, start: Symbol) -> Option<Vec<String>> {
        fn visit(
            table: &SymbolTable,
            at: Symbol,
            start: Symbol,
            path: &mut Vec<Symbol>,
            seen: &mut Vec<bool>,
        ) -> bool {
            let Some(body) = table.body(at) else {
                return false;
            };
            for atom in body.atoms() {
                let next = atom.symbol;
                if next == start {
                    path.push(next);
                    return true;
                }
                if !seen[next.0 as usize] {
                    seen[next.0 as usize] = true;
                    path.push(next);
                    if visit(table, next, start, path, seen) {
                        return true;
                    }
                    path.pop();
                }
            }
            false
        }
        let mut path = vec![start];
        let mut seen = vec![false; self.symbols.len()];
        visit(self, start, start, &mut path, &mut seen)
            .then(|| path.iter().map(|s| self.name(*s).to_string()).collect())
    }

    /// Union of the mask bits of all definitions (see [`Expr::mask`]).
    pub fn definition_mask(&self) -> u64 {
        self.definition_mask
    }

    /// Looks a name up.
    pub fn lookup(&self, name: &str) -> Option<Symbol> {
        self.by_name.get(name).copied()
    }

    /// The name of a symbol.
    pub fn name(&self, symbol: Symbol) -> &str {
        &self.symbols[symbol.0 as usize].name
    }

    /// The kind of a symbol.
    pub fn kind(&self, symbol: Symbol) -> SymbolKind {
        self.symbols[symbol.0 as usize].kind
    }

    /// The body of a definition (`None` for other kinds, or before [`define`](Self::define)).
    pub fn body(&self, symbol: Symbol) -> Option<&Expr> {
        self.symbols[symbol.0 as usize].body.as_ref()
    }

    /// Number of symbols.
    pub fn len(&self) -> usize {
        self.symbols.len()
    }

    /// True when no symbol is declared.
    pub fn is_empty(&self) -> bool {
        self.symbols.is_empty()
    }

    /// All symbols of a kind, in declaration order.
    pub fn of_kind(&self, kind: SymbolKind) -> Vec<Symbol> {
        (0..self.symbols.len() as u32)
            .map(Symbol)
            .filter(|s| self.kind(*s) == kind)
            .collect()
    }

    /// All names, for "did you mean" suggestions.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.symbols.iter().map(|s| s.name.as_str())
    }

    /// The known name closest to `name` (edit distance at most 2, or a case-only difference).
    pub fn closest_name(&self, name: &str) -> Option<&str> {
        let mut best: Option<(usize, &str)> = None;
        for candidate in self.names() {
            let distance = if candidate.eq_ignore_ascii_case(name) {
                0
            } else {
                edit_distance(name, candidate)
            };
            let limit = if name.chars().count() <= 3 { 1 } else { 2 };
            if distance <= limit && best.is_none_or(|(d, _)| distance < d) {
                best = Some((distance, candidate));
            }
        }
        best.map(|(_, n)| n)
    }
}

/// Levenshtein distance between two strings (by characters).
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != *cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distances() {
        assert_eq!(edit_distance("k_s", "k_s"), 0);
        assert_eq!(edit_distance("k_s", "k_t"), 1);
        assert_eq!(edit_distance("stifness", "stiffness"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn duplicate_names_are_rejected() {
        let mut table = SymbolTable::new();
        table.declare("x", SymbolKind::Coordinate).unwrap();
        assert_eq!(
            table.declare("x", SymbolKind::Parameter),
            Err(SymbolError::Duplicate("x".into()))
        );
    }

    #[test]
    fn suggestions() {
        let mut table = SymbolTable::new();
        table.declare("k_seat", SymbolKind::Parameter).unwrap();
        table.declare("m_s", SymbolKind::Parameter).unwrap();
        assert_eq!(table.closest_name("k_set"), Some("k_seat"));
        assert_eq!(table.closest_name("M_s"), Some("m_s"));
        assert_eq!(table.closest_name("zzz"), None);
    }
}
