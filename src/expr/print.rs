//! Printers: one precedence-aware walk over the canonical form, specialised by a [`Dialect`].
//!
//! The walk decides structure — signs of terms, which factors go over a fraction bar, where
//! parentheses are needed — and the dialect decides spelling: names, numbers, powers, functions.
//! [`Text`] prints the spec's own expression language (and parses back to the same expression),
//! [`Latex`] prints for reading, and [`C`], [`Rust`] and [`Matlab`] print code (rationals as
//! doubles, small integer powers as products) for code generation.

use super::Expr;
use super::node::{Func, Node};
use super::number::{Number, Rational};
use super::symbols::{Atom, SymbolTable};

/// Binding strength of a printed piece; a child that binds less than its context needs
/// parentheses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Precedence {
    /// `a + b`, `a - b`.
    Sum,
    /// `a*b`, `a/b`, and a leading minus.
    Product,
    /// `a^b`.
    Power,
    /// Names, numbers, calls, anything already enclosed.
    Atomic,
}

/// How a target language spells expressions.
pub trait Dialect {
    /// The name of an atom (a symbol or a time derivative of one).
    fn atom(&self, atom: Atom, table: &SymbolTable) -> String;
    /// A non-negative number.
    fn number(&self, n: Number) -> String;
    /// Whether non-integer rational coefficients are written as a fraction (`m*v^2/2`) rather
    /// than as a decimal factor (`0.5*m*v*v`).
    fn fraction_coefficients(&self) -> bool {
        true
    }
    /// The product of already printed factors.
    fn product(&self, factors: &[String]) -> String {
        factors.join("*")
    }
    /// `numerator / denominator`; `denominator_is_product` tells whether it needs grouping.
    fn quotient(&self, numerator: &str, denominator: &str, denominator_is_product: bool) -> String {
        if denominator_is_product {
            format!("{numerator}/({denominator})")
        } else {
            format!("{numerator}/{denominator}")
        }
    }
    /// `base ^ n` for an integer `n ≥ 2`; `base` is printed with parentheses if needed.
    fn integer_power(&self, base: &str, n: i128) -> String {
        format!("{base}^{n}")
    }
    /// `base ^ exponent` for any other exponent (already printed, parenthesised if needed).
    fn general_power(&self, base: &str, exponent: &str) -> String {
        format!("{base}^{exponent}")
    }
    /// Whether a general power's exponent is printed in a context of its own (LaTeX braces,
    /// a function argument), so that it needs no parentheses.
    fn exponent_is_enclosed(&self) -> bool {
        false
    }
    /// The square root of an already printed argument.
    fn sqrt(&self, arg: &str) -> String {
        format!("sqrt({arg})")
    }
    /// A function of an already printed argument.
    fn function(&self, f: Func, arg: &str) -> String {
        format!("{}({arg})", f.name())
    }
    /// Parentheses around a piece.
    fn group(&self, inner: &str) -> String {
        format!("({inner})")
    }
}

/// Prints `e` in the given dialect.
pub fn print(e: &Expr, table: &SymbolTable, dialect: &dyn Dialect) -> String {
    Printer { table, dialect }.expr(e).0
}

/// Prints the sum of `coefficient·term` pieces in the order given (for display orders other
/// than the canonical one, e.g. an equation of motion with its acceleration term first).
pub fn print_terms(
    pieces: &[(Number, Expr)],
    table: &SymbolTable,
    dialect: &dyn Dialect,
) -> String {
    Printer { table, dialect }.signed_terms(pieces).0
}

struct Printer<'a> {
    table: &'a SymbolTable,
    dialect: &'a dyn Dialect,
}

impl Printer<'_> {
    fn expr(&self, e: &Expr) -> (String, Precedence) {
        match e.node() {
            Node::Num(n) if n.is_negative() => (
                format!("-{}", self.positive_number(n.neg())),
                Precedence::Product,
            ),
            Node::Num(n) => {
                let text = self.positive_number(*n);
                let precedence = if text.contains('/') {
                    Precedence::Product
                } else {
                    Precedence::Atomic
                };
                (text, precedence)
            }
            Node::Atom(a) => (self.dialect.atom(*a, self.table), Precedence::Atomic),
            Node::Func(f, arg) => (
                self.dialect.function(*f, &self.expr(arg).0),
                Precedence::Atomic,
            ),
            Node::Mul(_) => self.term(Number::one(), e),
            Node::Add(terms, constant) => {
                let mut pieces: Vec<(Number, Expr)> =
                    terms.iter().map(|(t, c)| (*c, t.clone())).collect();
                if !constant.is_zero() {
                    pieces.push((*constant, Expr::one()));
                }
                self.signed_terms(&pieces)
            }
        }
    }

    /// `c₁·t₁ ± c₂·t₂ ± …` in the given order.
    fn signed_terms(&self, pieces: &[(Number, Expr)]) -> (String, Precedence) {
        match pieces {
            [] => return (self.dialect.number(Number::zero()), Precedence::Atomic),
            [(c, t)] => return self.term(*c, t),
            _ => {}
        }
        let mut out = String::new();
        for (i, (c, t)) in pieces.iter().enumerate() {
            let (body, _) = self.term(if c.is_negative() { c.neg() } else { *c }, t);
            match (i, c.is_negative()) {
                (0, false) => {}
                (0, true) => out.push('-'),
                (_, false) => out.push_str(" + "),
                (_, true) => out.push_str(" - "),
            }
            out.push_str(&body);
        }
        (out, Precedence::Sum)
    }

    fn positive_number(&self, n: Number) -> String {
        self.dialect.number(n)
    }

    /// `coefficient · term`, where `term` is not a sum with a constant.
    fn term(&self, coefficient: Number, term: &Expr) -> (String, Precedence) {
        if coefficient.is_negative() {
            let (body, _) = self.term(coefficient.neg(), term);
            return (format!("-{body}"), Precedence::Product);
        }
        let factors: Vec<(Expr, Expr)> = match term.node() {
            Node::Mul(factors) => factors.clone(),
            Node::Num(n) => return self.expr(&Expr::num(coefficient.mul(*n))),
            _ => vec![(term.clone(), Expr::one())],
        };
        let mut numerator: Vec<String> = Vec::new();
        let mut denominator: Vec<String> = Vec::new();
        // A denominator that is a single sum must not share the bar with the coefficient's
        // denominator: `2*(k^2 + 1)` reads back distributed, as `2*k^2 + 2`, so `1/(2*(k^2 + 1))`
        // would not parse back to `(1/2)·(k^2 + 1)^-1`. The coefficient is then written whole,
        // as a leading fraction: `1/2/(k^2 + 1)`.
        let negative_powers: Vec<&(Expr, Expr)> = factors
            .iter()
            .filter(|(_, e)| e.as_number().is_some_and(|n| n.is_negative()))
            .collect();
        let lone_sum_denominator = matches!(
            negative_powers.as_slice(),
            [(base, e)] if matches!(base.node(), Node::Add(..)) && *e == Expr::int(-1)
        );
        match coefficient.as_rational() {
            Some(r)
                if self.dialect.fraction_coefficients()
                    && lone_sum_denominator
                    && !r.is_integer() =>
            {
                numerator.push(self.dialect.number(coefficient));
            }
            Some(r) if self.dialect.fraction_coefficients() => {
                if *r.numer() != 1 {
                    numerator.push(self.dialect.number(Number::int(*r.numer())));
                }
                if *r.denom() != 1 {
                    denominator.push(self.dialect.number(Number::int(*r.denom())));
                }
            }
            _ if coefficient.is_one() => {}
            _ => numerator.push(self.dialect.number(coefficient)),
        }
        // Constant factors first (`m_s*der(z_s, 2)`, `k_s*w1*z1`), as equations are written.
        let mut factors = factors;
        factors.sort_by_key(|(base, _)| self.varies_in_time(base));
        for (base, exponent) in &factors {
            match exponent.as_number().and_then(|n| n.as_rational()) {
                Some(r) if r < Rational::from_integer(0) => {
                    denominator.push(self.power(base, &Expr::num(Number::Rational(-r))))
                }
                _ => numerator.push(self.power(base, exponent)),
            }
        }
        let single_factor = numerator.len() + denominator.len() == 1 && factors.len() == 1;
        let precedence = if single_factor && factors[0].1.is_one() {
            return self.expr(&factors[0].0);
        } else if single_factor && denominator.is_empty() {
            Precedence::Power
        } else {
            Precedence::Product
        };
        let top = if numerator.is_empty() {
            self.dialect.number(Number::one())
        } else {
            self.dialect.product(&numerator)
        };
        if denominator.is_empty() {
            return (top, precedence);
        }
        let bottom = self.dialect.product(&denominator);
        (
            self.dialect.quotient(&top, &bottom, denominator.len() > 1),
            Precedence::Product,
        )
    }

    /// Whether a factor changes with time (through definitions too).
    fn varies_in_time(&self, e: &Expr) -> bool {
        self.table
            .expand_definitions(e)
            .atoms()
            .iter()
            .any(|a| self.table.kind(a.symbol).varies_in_time())
    }

    /// `base ^ exponent` with a non-negative exponent.
    fn power(&self, base: &Expr, exponent: &Expr) -> String {
        let (base_text, base_precedence) = self.expr(base);
        let grouped = if base_precedence < Precedence::Atomic {
            self.dialect.group(&base_text)
        } else {
            base_text.clone()
        };
        match exponent.as_number().and_then(|n| n.as_rational()) {
            Some(r) if r == Rational::from_integer(1) => {
                if base_precedence < Precedence::Product {
                    grouped
                } else {
                    base_text
                }
            }
            Some(r) if r == Rational::new(1, 2) => self.dialect.sqrt(&base_text),
            Some(r) if r.is_integer() => self.dialect.integer_power(&grouped, *r.numer()),
            _ => {
                let (exponent_text, exponent_precedence) = self.expr(exponent);
                let exponent_text = if exponent_precedence < Precedence::Atomic
                    && !self.dialect.exponent_is_enclosed()
                {
                    self.dialect.group(&exponent_text)
                } else {
                    exponent_text
                };
                self.dialect.general_power(&grouped, &exponent_text)
            }
        }
    }
}

/// The spec's expression language: `m*der(z, 2) + k*z/2`. Parses back to the same expression.
pub struct Text;

impl Dialect for Text {
    fn atom(&self, atom: Atom, table: &SymbolTable) -> String {
        let name = table.name(atom.symbol);
        match atom.order {
            0 => name.to_string(),
            1 => format!("der({name})"),
            n => format!("der({name}, {n})"),
        }
    }
    fn number(&self, n: Number) -> String {
        n.to_string()
    }
}

/// LaTeX for reading: `m_{s} \ddot{z}_{s} + \frac{1}{2} k z^{2}`.
pub struct Latex;

impl Dialect for Latex {
    fn atom(&self, atom: Atom, table: &SymbolTable) -> String {
        let (head, subscript) = latex_name_parts(table.name(atom.symbol));
        let head = match atom.order {
            0 => head,
            1 => format!("\\dot{{{head}}}"),
            2 => format!("\\ddot{{{head}}}"),
            3 => format!("\\dddot{{{head}}}"),
            n => format!("{head}^{{({n})}}"),
        };
        match subscript {
            Some(s) => format!("{head}_{{{s}}}"),
            None => head,
        }
    }
    fn number(&self, n: Number) -> String {
        match n.as_rational() {
            Some(r) if !r.is_integer() => format!("\\frac{{{}}}{{{}}}", r.numer(), r.denom()),
            _ => n.to_string(),
        }
    }
    fn product(&self, factors: &[String]) -> String {
        // A number followed by a number needs a visible sign; otherwise juxtaposition.
        let mut out = String::new();
        for (i, f) in factors.iter().enumerate() {
            if i > 0 {
                let digit_next = f.starts_with(|c: char| c.is_ascii_digit());
                out.push_str(if digit_next { " \\cdot " } else { " " });
            }
            out.push_str(f);
        }
        out
    }
    fn quotient(&self, numerator: &str, denominator: &str, _: bool) -> String {
        format!("\\frac{{{numerator}}}{{{denominator}}}")
    }
    fn integer_power(&self, base: &str, n: i128) -> String {
        format!("{{{base}}}^{{{n}}}")
    }
    fn general_power(&self, base: &str, exponent: &str) -> String {
        format!("{{{base}}}^{{{exponent}}}")
    }
    fn exponent_is_enclosed(&self) -> bool {
        true
    }
    fn sqrt(&self, arg: &str) -> String {
        format!("\\sqrt{{{arg}}}")
    }
    fn function(&self, f: Func, arg: &str) -> String {
        format!("\\{}\\left({arg}\\right)", f.name())
    }
    fn group(&self, inner: &str) -> String {
        format!("\\left({inner}\\right)")
    }
}

/// Splits `z_u_RL` into the LaTeX head `z` and subscript `u,RL`; `w1` into `w` and `1`;
/// Greek names become their LaTeX commands (`phi` → `\phi`).
pub(crate) fn latex_name_parts(name: &str) -> (String, Option<String>) {
    const GREEK: [&str; 24] = [
        "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
        "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
        "omega", "varphi",
    ];
    let greek = |s: &str| {
        if GREEK.contains(&s) {
            format!("\\{s}")
        } else {
            s.replace('_', "\\_")
        }
    };
    if let Some((head, rest)) = name.split_once('_')
        && !head.is_empty()
        && !rest.is_empty()
    {
        let subscript = rest.split('_').map(greek).collect::<Vec<_>>().join(",");
        return (greek(head), Some(subscript));
    }
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    if digits > 0 && digits < name.len() {
        let (head, tail) = name.split_at(name.len() - digits);
        return (greek(head), Some(tail.to_string()));
    }
    (greek(name), None)
}

/// A double literal that C, Rust and MATLAB all read: `2.0`, `0.5`, `1.9e5`.
pub fn double_literal(value: f64) -> String {
    let text = format!("{value:?}");
    if text.contains(['.', 'e', 'E', 'i', 'N']) {
        text
    } else {
        format!("{text}.0")
    }
}

/// The name of an atom in generated code: `z_s`, `z_s_dot`, `z_s_ddot`, `z_s_d3`.
pub(crate) fn code_name(atom: Atom, table: &SymbolTable) -> String {
    let name = table.name(atom.symbol);
    match atom.order {
        0 => name.to_string(),
        1 => format!("{name}_dot"),
        2 => format!("{name}_ddot"),
        n => format!("{name}_d{n}"),
    }
}

/// C99: `0.5*m*v*v`, `pow(x, 2.5)`, `sqrt(x)`, `log(x)`.
pub struct C;

impl Dialect for C {
    fn atom(&self, atom: Atom, table: &SymbolTable) -> String {
        code_name(atom, table)
    }
    fn number(&self, n: Number) -> String {
        double_literal(n.to_f64())
    }
    fn fraction_coefficients(&self) -> bool {
        false
    }
    fn integer_power(&self, base: &str, n: i128) -> String {
        if n <= 3 {
            vec![base; n as usize].join("*")
        } else {
            format!("pow({base}, {n}.0)")
        }
    }
    fn general_power(&self, base: &str, exponent: &str) -> String {
        format!("pow({base}, {exponent})")
    }
    fn exponent_is_enclosed(&self) -> bool {
        true
    }
    fn function(&self, f: Func, arg: &str) -> String {
        let name = if f == Func::Ln { "log" } else { f.name() };
        format!("{name}({arg})")
    }
}

/// Rust (`f64` methods and associated functions): `x.powi(4)`, `f64::sin(x)`.
pub struct Rust;

impl Dialect for Rust {
    fn atom(&self, atom: Atom, table: &SymbolTable) -> String {
        code_name(atom, table)
    }
    fn number(&self, n: Number) -> String {
        double_literal(n.to_f64())
    }
    fn fraction_coefficients(&self) -> bool {
        false
    }
    fn integer_power(&self, base: &str, n: i128) -> String {
        if n <= 3 {
            vec![base; n as usize].join("*")
        } else {
            format!("{base}.powi({n})")
        }
    }
    // As associated functions, not methods: `(0.0125).cos()` does not compile (a float
    // literal's type is ambiguous to method calls), and the operating point of a nonlinear
    // model puts such literals into its entries.
    fn general_power(&self, base: &str, exponent: &str) -> String {
        format!("f64::powf({base}, {exponent})")
    }
    fn exponent_is_enclosed(&self) -> bool {
        true
    }
    fn sqrt(&self, arg: &str) -> String {
        format!("f64::sqrt({arg})")
    }
    fn function(&self, f: Func, arg: &str) -> String {
        format!("f64::{}({arg})", f.name())
    }
}

/// MATLAB / GNU Octave (scalar arithmetic): `0.5*m*v^2`, `log(x)`.
pub struct Matlab;

impl Dialect for Matlab {
    fn atom(&self, atom: Atom, table: &SymbolTable) -> String {
        code_name(atom, table)
    }
    fn number(&self, n: Number) -> String {
        double_literal(n.to_f64())
    }
    fn fraction_coefficients(&self) -> bool {
        false
    }
    fn function(&self, f: Func, arg: &str) -> String {
        let name = if f == Func::Ln { "log" } else { f.name() };
        format!("{name}({arg})")
    }
}
