//! Expressions in canonical form.
//!
//! An [`Expr`] is an immutable, reference-counted tree. Every constructor returns the canonical
//! form, so two expressions that are equal after the rules below compare equal with `==` and
//! print identically:
//!
//! * a **sum** is `c0 + Σ cᵢ·tᵢ` with exact coefficients; like terms are collected, zero terms
//!   dropped, nested sums flattened, and the terms sorted by a fixed total order;
//! * a **product** is `Π bᵢ^eᵢ` with distinct bases sorted by the same order, nested products
//!   flattened and equal bases merged (`x·x = x^2`); a numeric factor is not part of a product
//!   but its coefficient in a sum (`3·x·y` is the sum with the single term `x·y`, coefficient 3),
//!   and a number times a sum is distributed (`2·(x + y) = 2·x + 2·y`);
//! * numbers are exact rationals (see [`Number`]); integer powers of numbers are evaluated,
//!   `sqrt(4) = 2` but `sqrt(2)` stays `2^(1/2)`;
//! * functions fold their trivial values (`sin(0) = 0`, `exp(0) = 1`, `ln(1) = 0`) and pull out
//!   signs (`sin(-x) = -sin(x)`, `cos(-x) = cos(x)`).
//!
//! Products of sums are not multiplied out automatically; [`Expr::expand`] does that.

use super::number::{Number, Rational, gcd};
use super::symbols::{Atom, Symbol};
use std::cmp::Ordering;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::rc::Rc;

/// Elementary functions of the expression language.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Exponential.
    Exp,
    /// Natural logarithm.
    Ln,
}

impl Func {
    /// Name in the expression language.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
        }
    }

    /// Looks a function up by name (`sqrt` is not here: it is the power 1/2).
    pub fn from_name(name: &str) -> Option<Func> {
        Some(match name {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "exp" => Func::Exp,
            "ln" => Func::Ln,
            _ => return None,
        })
    }

    /// Numeric value.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
        }
    }
}

/// The node of an expression; see the module documentation for the invariants.
///
/// The derived order (variant order first, then contents) is the canonical order of terms and
/// factors.
#[derive(Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Node {
    /// A number.
    Num(Number),
    /// A symbol or a time derivative of one.
    Atom(Atom),
    /// A product of powers `Π base^exponent`, bases sorted and distinct.
    Mul(Vec<(Expr, Expr)>),
    /// A function applied to an argument.
    Func(Func, Expr),
    /// A sum `constant + Σ coefficient·term`, terms sorted and distinct.
    Add(Vec<(Expr, Number)>, Number),
}

struct Inner {
    node: Node,
    /// Bit `id % 64` is set for every symbol id in the expression: a quick "cannot contain" test.
    mask: u64,
    /// Nodes on the longest path from here to a leaf (a leaf has depth 1), so that the engine's
    /// budgets can refuse an expression too deep for its recursive walks in O(1).
    depth: u32,
    /// Nodes of the tree, shared subtrees counted each time they occur (what a walk that
    /// does not memoize visits), saturating at `u64::MAX`.
    tree_size: u64,
}

/// An expression in canonical form (cheap to clone).
#[derive(Clone)]
pub struct Expr(Rc<Inner>);

impl PartialEq for Expr {
    fn eq(&self, other: &Self) -> bool {
        Rc::ptr_eq(&self.0, &other.0)
            || (self.0.mask == other.0.mask && self.0.node == other.0.node)
    }
}

impl Eq for Expr {}

impl PartialOrd for Expr {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Expr {
    fn cmp(&self, other: &Self) -> Ordering {
        if Rc::ptr_eq(&self.0, &other.0) {
            return Ordering::Equal;
        }
        self.0.node.cmp(&other.0.node)
    }
}

impl Hash for Expr {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.0.node.hash(state)
    }
}

thread_local! {
    // The exact 0 and 1, one node each per thread: they are the commonest nodes (the exponent
    // of every plain factor, the derivative of every constant), and sharing them saves an
    // allocation and a free each time one is made.
    static ZERO: Expr = Expr::from_node(Node::Num(Number::zero()));
    static ONE: Expr = Expr::from_node(Node::Num(Number::one()));
}

/// Bit of a symbol in the dependency mask.
pub(crate) fn symbol_bit(symbol: Symbol) -> u64 {
    1u64 << (symbol.0 % 64)
}

impl Expr {
    fn from_node(node: Node) -> Expr {
        let mask = match &node {
            Node::Num(_) => 0,
            Node::Atom(a) => symbol_bit(a.symbol),
            Node::Mul(factors) => factors.iter().fold(0, |m, (b, e)| m | b.mask() | e.mask()),
            Node::Func(_, arg) => arg.mask(),
            Node::Add(terms, _) => terms.iter().fold(0, |m, (t, _)| m | t.mask()),
        };
        // Depth and size as `size()` counts them: a sum's coefficient is one node per term.
        let (depth, tree_size) = match &node {
            Node::Num(_) | Node::Atom(_) => (1, 1),
            Node::Mul(factors) => factors.iter().fold((1, 1u64), |(d, n), (b, e)| {
                (
                    d.max(1 + b.depth().max(e.depth())),
                    n.saturating_add(b.tree_size())
                        .saturating_add(e.tree_size()),
                )
            }),
            Node::Func(_, arg) => (1 + arg.depth(), arg.tree_size().saturating_add(1)),
            Node::Add(terms, _) => terms.iter().fold((1, 1u64), |(d, n), (t, _)| {
                (
                    d.max(1 + t.depth()),
                    n.saturating_add(t.tree_size()).saturating_add(1),
                )
            }),
        };
        Expr(Rc::new(Inner {
            node,
            mask,
            depth: depth.min(u32::MAX as usize) as u32,
            tree_size,
        }))
    }

    /// Nodes on the longest path from the root to a leaf (1 for a number or an atom).
    pub fn depth(&self) -> usize {
        self.0.depth as usize
    }

    /// Nodes of the tree with shared subtrees counted each time they occur, like [`size`]
    /// (saturating); O(1), kept in the node.
    ///
    /// [`size`]: Expr::size
    pub fn tree_size(&self) -> u64 {
        self.0.tree_size
    }

    /// The node, for matching on the structure.
    pub fn node(&self) -> &Node {
        &self.0.node
    }

    /// Dependency mask: if `mask() & symbol_bit(s) == 0` the expression does not contain `s`.
    pub fn mask(&self) -> u64 {
        self.0.mask
    }

    /// A number.
    pub fn num(n: Number) -> Expr {
        if n.is_zero() && n.as_rational().is_some() {
            return ZERO.with(Expr::clone);
        }
        if n.is_one() {
            return ONE.with(Expr::clone);
        }
        Expr::from_node(Node::Num(n))
    }

    /// An integer.
    pub fn int(n: i128) -> Expr {
        Expr::num(Number::int(n))
    }

    /// The rational `num/den` (`den` non-zero).
    pub fn rational(num: i128, den: i128) -> Expr {
        Expr::num(Number::ratio(num, den))
    }

    /// Zero.
    pub fn zero() -> Expr {
        Expr::int(0)
    }

    /// One.
    pub fn one() -> Expr {
        Expr::int(1)
    }

    /// An atom (symbol or time derivative of one).
    pub fn atom(atom: Atom) -> Expr {
        Expr::from_node(Node::Atom(atom))
    }

    /// A symbol (order 0).
    pub fn symbol(symbol: Symbol) -> Expr {
        Expr::atom(Atom::of(symbol))
    }

    /// The number, if this is one.
    pub fn as_number(&self) -> Option<Number> {
        match self.node() {
            Node::Num(n) => Some(*n),
            _ => None,
        }
    }

    /// The atom, if this is one.
    pub fn as_atom(&self) -> Option<Atom> {
        match self.node() {
            Node::Atom(a) => Some(*a),
            _ => None,
        }
    }

    /// True for the number zero.
    pub fn is_zero(&self) -> bool {
        self.as_number().is_some_and(|n| n.is_zero())
    }

    /// True for the number one.
    pub fn is_one(&self) -> bool {
        self.as_number().is_some_and(|n| n.is_one())
    }

    /// Every atom in the expression, sorted, each once.
    pub fn atoms(&self) -> Vec<Atom> {
        let mut out = Vec::with_capacity(8);
        self.collect_atoms(&mut out);
        out.sort_unstable();
        out.dedup();
        out
    }

    fn collect_atoms(&self, out: &mut Vec<Atom>) {
        match self.node() {
            Node::Num(_) => {}
            Node::Atom(a) => {
                if out.len() == out.capacity() {
                    // Repeats are dropped before the list grows, and it grows when it is
                    // still half full after that: however often the atoms occur, the list
                    // stays within twice their number, and each compaction follows at least
                    // half its length of pushes.
                    out.sort_unstable();
                    out.dedup();
                    if out.len() > out.capacity() / 2 {
                        out.reserve(out.len());
                    }
                }
                out.push(*a);
            }
            Node::Mul(factors) => factors.iter().for_each(|(b, e)| {
                b.collect_atoms(out);
                e.collect_atoms(out);
            }),
            Node::Func(_, arg) => arg.collect_atoms(out),
            Node::Add(terms, _) => terms.iter().for_each(|(t, _)| t.collect_atoms(out)),
        }
    }

    /// Number of nodes in the tree (shared subtrees counted each time they occur); the
    /// [`tree_size`](Expr::tree_size) as a `usize`, saturating.
    pub fn size(&self) -> usize {
        usize::try_from(self.tree_size()).unwrap_or(usize::MAX)
    }

    /// Splits off the numeric coefficient: `3·x·y` gives `(3, x·y)`, a number `n` gives `(n, 1)`.
    pub fn as_coefficient_and_term(&self) -> (Number, Expr) {
        match self.node() {
            Node::Num(n) => (*n, Expr::one()),
            Node::Add(terms, constant) if constant.is_zero() && terms.len() == 1 => {
                (terms[0].1, terms[0].0.clone())
            }
            _ => (Number::one(), self.clone()),
        }
    }

    /// The terms of a sum as `(coefficient, term)`, the constant included as `(c, 1)` first.
    pub fn terms(&self) -> Vec<(Number, Expr)> {
        match self.node() {
            Node::Add(terms, constant) => {
                let mut out = Vec::with_capacity(terms.len() + 1);
                if !constant.is_zero() {
                    out.push((*constant, Expr::one()));
                }
                out.extend(terms.iter().map(|(t, c)| (*c, t.clone())));
                out
            }
            Node::Num(n) if n.is_zero() => vec![],
            _ => vec![(Number::one(), self.clone())],
        }
    }

    /// The canonical sum of `coefficient·expression` pairs.
    pub fn linear_combination(items: impl IntoIterator<Item = (Number, Expr)>) -> Expr {
        let items = items.into_iter();
        let mut constant = Number::zero();
        let mut terms: Vec<(Expr, Number)> = Vec::with_capacity(items.size_hint().0);
        for (scale, item) in items {
            if scale.is_zero() {
                continue;
            }
            match item.node() {
                Node::Num(n) => constant = constant.add(scale.mul(*n)),
                Node::Add(inner, c) => {
                    constant = constant.add(scale.mul(*c));
                    terms.extend(inner.iter().map(|(t, k)| (t.clone(), k.mul(scale))));
                }
                _ => terms.push((item.clone(), scale)),
            }
        }
        terms.sort_by(|a, b| a.0.cmp(&b.0));
        // Like terms are adjacent now: each run is summed into its first entry, in place.
        terms.dedup_by(|next, kept| {
            let like = next.0 == kept.0;
            if like {
                kept.1 = kept.1.add(next.1);
            }
            like
        });
        terms.retain(|(_, c)| !c.is_zero());
        match terms.len() {
            0 => Expr::num(constant),
            1 if constant.is_zero() && terms[0].1.is_one() => {
                terms.pop().map(|(t, _)| t).unwrap_or_else(Expr::zero)
            }
            _ => Expr::from_node(Node::Add(terms, constant)),
        }
    }

    /// The canonical sum.
    pub fn sum(items: impl IntoIterator<Item = Expr>) -> Expr {
        Expr::linear_combination(items.into_iter().map(|e| (Number::one(), e)))
    }

    /// `scale · self`.
    pub fn scale(&self, scale: Number) -> Expr {
        Expr::linear_combination([(scale, self.clone())])
    }

    /// The canonical product.
    pub fn product(items: impl IntoIterator<Item = Expr>) -> Expr {
        let items = items.into_iter();
        let mut coefficient = Number::one();
        let mut factors: Vec<(Expr, Expr)> = Vec::with_capacity(items.size_hint().0);
        for item in items {
            push_factor(&item, &mut coefficient, &mut factors);
        }
        finish_product(coefficient, factors)
    }

    /// `self ^ exponent`.
    pub fn pow(&self, exponent: &Expr) -> Expr {
        power(self, exponent)
    }

    /// `self ^ n`.
    pub fn powi(&self, n: i128) -> Expr {
        power(self, &Expr::int(n))
    }

    /// `sqrt(self)`, i.e. `self ^ (1/2)`.
    pub fn sqrt(&self) -> Expr {
        power(self, &Expr::rational(1, 2))
    }

    /// `f(self)`.
    pub fn apply(&self, f: Func) -> Expr {
        function(f, self)
    }

    /// True when the expression reads as negative: a negative number, or a sum with no constant
    /// whose first term has a negative coefficient. Used to pull signs out of odd functions.
    pub fn reads_negative(&self) -> bool {
        match self.node() {
            Node::Num(n) => n.is_negative(),
            Node::Add(terms, constant) => constant.is_zero() && terms[0].1.is_negative(),
            _ => false,
        }
    }
}

/// Adds one factor of a product, flattening products and pulling numeric coefficients out.
fn push_factor(item: &Expr, coefficient: &mut Number, factors: &mut Vec<(Expr, Expr)>) {
    match item.node() {
        Node::Num(n) => *coefficient = coefficient.mul(*n),
        Node::Mul(inner) => factors.extend(inner.iter().cloned()),
        Node::Add(terms, constant) if constant.is_zero() && terms.len() == 1 => {
            *coefficient = coefficient.mul(terms[0].1);
            push_factor(&terms[0].0, coefficient, factors);
        }
        Node::Add(..) => {
            let (content, primitive) = primitive_part(item);
            *coefficient = coefficient.mul(content);
            factors.push((primitive, Expr::one()));
        }
        _ => factors.push((item.clone(), Expr::one())),
    }
}

/// Splits a sum into its content and primitive part, `2·x − 4 = 2·(x − 2)`, the content
/// carrying the sign of the first term, so that a sum standing as a factor is written one way
/// only: `k·(2·x − 2·y)/2` is `k·(x − y)`. Sums with float coefficients are left alone.
fn primitive_part(sum: &Expr) -> (Number, Expr) {
    let Node::Add(terms, constant) = sum.node() else {
        return (Number::one(), sum.clone());
    };
    let mut rationals = terms
        .iter()
        .map(|(_, c)| *c)
        .chain((!constant.is_zero()).then_some(*constant))
        .map(|c| c.as_rational());
    let Some(Some(first)) = rationals.next() else {
        return (Number::one(), sum.clone());
    };
    let mut numerator_gcd = first.numer().unsigned_abs();
    let mut denominator_lcm = first.denom().unsigned_abs();
    for r in rationals {
        let Some(r) = r else {
            return (Number::one(), sum.clone());
        };
        numerator_gcd = gcd(numerator_gcd, r.numer().unsigned_abs());
        let d = r.denom().unsigned_abs();
        let Some(lcm) = (denominator_lcm / gcd(denominator_lcm, d)).checked_mul(d) else {
            return (Number::one(), sum.clone());
        };
        denominator_lcm = lcm;
    }
    let (Ok(num), Ok(den)) = (
        i128::try_from(numerator_gcd),
        i128::try_from(denominator_lcm),
    ) else {
        return (Number::one(), sum.clone());
    };
    let sign = if terms[0].1.is_negative() { -1 } else { 1 };
    let content = Number::ratio(sign * num, den);
    if content.is_one() {
        return (content, sum.clone());
    }
    let inverse = Number::one().div(content).unwrap_or(Number::one());
    (content, sum.scale(inverse))
}

/// Sorts and merges factors, then applies the coefficient.
fn finish_product(mut coefficient: Number, mut factors: Vec<(Expr, Expr)>) -> Expr {
    if coefficient.is_zero() {
        return Expr::zero();
    }
    factors.sort_by(|a, b| a.0.cmp(&b.0));
    // Equal bases are adjacent now: each run's exponents are summed into its first entry.
    factors.dedup_by(|next, kept| {
        let equal = next.0 == kept.0;
        if equal {
            kept.1 = Expr::sum([kept.1.clone(), next.1.clone()]);
        }
        equal
    });
    let merged = factors;
    if merged
        .iter()
        .all(|(base, exponent)| !exponent.is_zero() && is_canonical_factor(base, exponent))
    {
        return with_coefficient(coefficient, merged);
    }
    // A merged factor may simplify (x^(1/2)·x^(1/2) = x, 2^(1/2)·2^(1/2) = 2, (2·x)^1 = 2·x);
    // such factors are reduced and the product is finished again.
    let mut reduced_any = false;
    let mut out: Vec<(Expr, Expr)> = Vec::with_capacity(merged.len());
    for (base, exponent) in merged {
        if exponent.is_zero() {
            continue;
        }
        if is_canonical_factor(&base, &exponent) {
            out.push((base, exponent));
            continue;
        }
        let reduced = power(&base, &exponent);
        // `power` returning the factor unchanged means it is as reduced as it gets; finishing
        // again would reduce it again, forever (e.g. `0^(-1/2)`, the derivative of √f at
        // f = 0, until the stack overflows).
        let unchanged = matches!(reduced.node(), Node::Mul(f)
            if f.len() == 1 && f[0].0 == base && f[0].1 == exponent);
        if unchanged {
            out.push((base, exponent));
        } else {
            reduced_any = true;
            push_factor(&reduced, &mut coefficient, &mut out);
        }
    }
    if reduced_any {
        return finish_product(coefficient, out);
    }
    with_coefficient(coefficient, out)
}

/// `coefficient · Π factors` for canonical, sorted, distinct factors.
fn with_coefficient(coefficient: Number, mut factors: Vec<(Expr, Expr)>) -> Expr {
    if coefficient.is_zero() {
        return Expr::zero();
    }
    let core = match factors.len() {
        0 => return Expr::num(coefficient),
        1 if factors[0].1.is_one() => factors.pop().map(|(b, _)| b).unwrap_or_else(Expr::one),
        _ => Expr::from_node(Node::Mul(factors)),
    };
    if coefficient.is_one() {
        // What `linear_combination` would give: a canonical factor is not a number, and a
        // sum standing alone is returned as it is.
        return core;
    }
    Expr::linear_combination([(coefficient, core)])
}

/// Whether `base^exponent` may stand as a factor of a canonical product as it is.
fn is_canonical_factor(base: &Expr, exponent: &Expr) -> bool {
    let scaled_term = matches!(base.node(), Node::Add(terms, c) if c.is_zero() && terms.len() == 1);
    if exponent.is_one() {
        let primitive = !matches!(base.node(), Node::Add(..)) || primitive_part(base).0.is_one();
        return !scaled_term && primitive && !matches!(base.node(), Node::Num(_) | Node::Mul(_));
    }
    is_irreducible_power(base, exponent)
}

/// A power that `power()` would return unchanged as a single factor.
fn is_irreducible_power(base: &Expr, exponent: &Expr) -> bool {
    let Some(e) = exponent.as_number() else {
        return true;
    };
    match base.node() {
        // 2^(1/2) stays; 4^(1/2), 2^2 and 2^(3/2) = 2·2^(1/2) reduce.
        Node::Num(b) => match (b.as_rational(), e.as_rational()) {
            (Some(_), Some(r)) => {
                !r.is_integer()
                    && r.trunc() == Rational::from_integer(0)
                    && !b.is_zero()
                    && !b.is_one()
                    && b.exact_root_power(r).is_none()
            }
            _ => false,
        },
        Node::Mul(_) => e.as_integer().is_none(),
        Node::Add(terms, c) if c.is_zero() && terms.len() == 1 => e.as_integer().is_none(),
        Node::Add(..) => e.as_integer().is_none() || primitive_part(base).0.is_one(),
        _ => true,
    }
}

/// A single-factor product node, without simplification (the caller guarantees canonical form).
fn raw_power(base: Expr, exponent: Expr) -> Expr {
    Expr::from_node(Node::Mul(vec![(base, exponent)]))
}

/// `base ^ exponent` in canonical form.
fn power(base: &Expr, exponent: &Expr) -> Expr {
    if exponent.is_zero() {
        return Expr::one();
    }
    if exponent.is_one() {
        return base.clone();
    }
    if base.is_one() {
        return Expr::one();
    }
    let Some(e) = exponent.as_number() else {
        return raw_power(base.clone(), exponent.clone());
    };
    match base.node() {
        Node::Num(b) => numeric_power(*b, e),
        Node::Mul(factors) if e.as_integer().is_some() => Expr::product(
            factors
                .iter()
                .map(|(b, x)| power(b, &Expr::product([x.clone(), exponent.clone()]))),
        ),
        Node::Add(terms, c) if c.is_zero() && terms.len() == 1 && e.as_integer().is_some() => {
            let n = e.as_integer().unwrap_or(1);
            let scale = terms[0].1.powi(n).unwrap_or(Number::Float(f64::INFINITY));
            Expr::linear_combination([(scale, power(&terms[0].0, exponent))])
        }
        Node::Add(..) if e.as_integer().is_some() && !primitive_part(base).0.is_one() => {
            let (content, primitive) = primitive_part(base);
            let n = e.as_integer().unwrap_or(1);
            let scale = content.powi(n).unwrap_or(Number::Float(f64::INFINITY));
            Expr::linear_combination([(scale, raw_power(primitive, exponent.clone()))])
        }
        _ => raw_power(base.clone(), exponent.clone()),
    }
}

/// A number raised to a numeric power: exact whenever the result is rational.
fn numeric_power(base: Number, exponent: Number) -> Expr {
    if let Some(n) = exponent.as_integer() {
        // 0^negative has no value; it becomes an infinite float that evaluation reports.
        return Expr::num(base.powi(n).unwrap_or(Number::Float(f64::INFINITY)));
    }
    if base.is_zero() {
        // 0^(p/q): zero for a positive exponent; for a negative one (the derivative of √x at
        // x = 0) no finite value, like 0^negative above.
        return Expr::num(if exponent.is_negative() {
            Number::Float(f64::INFINITY)
        } else {
            Number::zero()
        });
    }
    match (base, exponent) {
        (Number::Rational(_), Number::Rational(r)) => match base.exact_root_power(r) {
            Some(exact) => Expr::num(exact),
            None => {
                // Keep an integer part of the exponent out: 2^(3/2) = 2·2^(1/2).
                let whole = r.trunc();
                if whole == Rational::from_integer(0) {
                    raw_power(Expr::num(base), Expr::num(exponent))
                } else {
                    // |r − trunc(r)| < 1 with r's denominator: exact, cannot overflow.
                    let rest = exponent.add(Number::Rational(whole).neg());
                    let scale = base
                        .powi(*whole.numer())
                        .unwrap_or(Number::Float(f64::INFINITY));
                    Expr::linear_combination([(scale, raw_power(Expr::num(base), Expr::num(rest)))])
                }
            }
        },
        _ => Expr::num(Number::Float(base.to_f64().powf(exponent.to_f64()))),
    }
}

/// `f(arg)` in canonical form.
fn function(f: Func, arg: &Expr) -> Expr {
    if arg.is_zero() {
        match f {
            Func::Sin | Func::Tan => return Expr::zero(),
            Func::Cos | Func::Exp => return Expr::one(),
            Func::Ln => {}
        }
    }
    if f == Func::Ln && arg.is_one() {
        return Expr::zero();
    }
    if arg.reads_negative() {
        let negated = arg.scale(Number::int(-1));
        match f {
            Func::Sin | Func::Tan => return function(f, &negated).scale(Number::int(-1)),
            Func::Cos => return function(f, &negated),
            Func::Exp | Func::Ln => {}
        }
    }
    Expr::from_node(Node::Func(f, arg.clone()))
}

macro_rules! binary_operator {
    ($trait:ident, $method:ident, $body:expr) => {
        impl std::ops::$trait<&Expr> for &Expr {
            type Output = Expr;
            fn $method(self, rhs: &Expr) -> Expr {
                let f: fn(&Expr, &Expr) -> Expr = $body;
                f(self, rhs)
            }
        }
        impl std::ops::$trait<Expr> for Expr {
            type Output = Expr;
            fn $method(self, rhs: Expr) -> Expr {
                std::ops::$trait::$method(&self, &rhs)
            }
        }
        impl std::ops::$trait<&Expr> for Expr {
            type Output = Expr;
            fn $method(self, rhs: &Expr) -> Expr {
                std::ops::$trait::$method(&self, rhs)
            }
        }
        impl std::ops::$trait<Expr> for &Expr {
            type Output = Expr;
            fn $method(self, rhs: Expr) -> Expr {
                std::ops::$trait::$method(self, &rhs)
            }
        }
    };
}

binary_operator!(Add, add, |a, b| Expr::sum([a.clone(), b.clone()]));
binary_operator!(Sub, sub, |a, b| Expr::linear_combination([
    (Number::one(), a.clone()),
    (Number::int(-1), b.clone())
]));
binary_operator!(Mul, mul, |a, b| Expr::product([a.clone(), b.clone()]));
binary_operator!(Div, div, |a, b| Expr::product([a.clone(), b.powi(-1)]));

impl std::ops::Neg for &Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        self.scale(Number::int(-1))
    }
}

impl std::ops::Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        self.scale(Number::int(-1))
    }
}

/// Debug output shows the structure with symbol ids (printing names needs the symbol table).
impl fmt::Debug for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.node() {
            Node::Num(n) => write!(f, "{n}"),
            Node::Atom(a) if a.order == 0 => write!(f, "s{}", a.symbol.0),
            Node::Atom(a) => write!(f, "der(s{}, {})", a.symbol.0, a.order),
            Node::Mul(factors) => {
                write!(f, "Mul(")?;
                for (i, (b, e)) in factors.iter().enumerate() {
                    if i > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{b:?}^{e:?}")?;
                }
                write!(f, ")")
            }
            Node::Func(func, arg) => write!(f, "{}({arg:?})", func.name()),
            Node::Add(terms, c) => {
                write!(f, "Add({c}")?;
                for (t, k) in terms {
                    write!(f, ", {k}*{t:?}")?;
                }
                write!(f, ")")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x() -> Expr {
        Expr::symbol(Symbol(0))
    }
    fn y() -> Expr {
        Expr::symbol(Symbol(1))
    }

    #[test]
    fn sums_collect_like_terms() {
        assert_eq!(x() + x(), Expr::int(2) * x());
        assert_eq!(x() - x(), Expr::zero());
        assert_eq!(x() + y(), y() + x());
        assert_eq!((x() + Expr::int(1)) + (Expr::int(2) - x()), Expr::int(3));
    }

    #[test]
    fn rationals_stay_exact() {
        let half = Expr::rational(1, 2);
        assert_eq!(&half + &half, Expr::one());
        assert_eq!(Expr::one() / Expr::int(2), half);
    }

    #[test]
    fn products_merge_powers() {
        assert_eq!(x() * x(), x().powi(2));
        assert_eq!(x() * y() * x(), y() * x().powi(2));
        assert_eq!(x().powi(2) / x(), x());
        assert_eq!(x() / x(), Expr::one());
        assert_eq!(x().sqrt() * x().sqrt(), x());
        assert_eq!(x().powi(3).powi(2), x().powi(6));
        assert_eq!(Expr::zero() * x(), Expr::zero());
    }

    #[test]
    fn coefficients_live_in_sums() {
        let three_xy = Expr::int(3) * x() * y();
        assert_eq!(
            three_xy.as_coefficient_and_term(),
            (Number::int(3), x() * y())
        );
        assert_eq!(
            Expr::int(2) * (x() + y()),
            Expr::int(2) * x() + Expr::int(2) * y()
        );
        assert_eq!((Expr::int(3) * x()).powi(2), Expr::int(9) * x().powi(2));
    }

    #[test]
    fn numeric_powers() {
        assert_eq!(Expr::int(4).sqrt(), Expr::int(2));
        assert_eq!(Expr::int(2).sqrt() * Expr::int(2).sqrt(), Expr::int(2));
        assert_eq!(Expr::int(2).powi(-2), Expr::rational(1, 4));
        assert!(matches!(Expr::int(2).sqrt().node(), Node::Mul(_)));
    }

    #[test]
    fn fractional_powers_of_zero_terminate() {
        // The derivative of √x, x^(1/3) at x = 0: no finite value, and no endless reduction.
        let infinite = Expr::num(Number::Float(f64::INFINITY));
        assert_eq!(Expr::zero().pow(&Expr::rational(-1, 2)), infinite);
        assert_eq!(Expr::zero().pow(&Expr::rational(-2, 3)), infinite);
        assert_eq!(Expr::zero().pow(&Expr::rational(3, 2)), Expr::zero());
        let half_derivative =
            Expr::product([Expr::rational(1, 2), x().pow(&Expr::rational(-1, 2))]);
        let at_zero = half_derivative.substitute(&|_| Some(Expr::zero()));
        assert!(
            at_zero
                .as_number()
                .is_some_and(|n| n.to_f64().is_infinite())
        );
        // A raw factor that `power` leaves unchanged ends the product instead of looping.
        let raw = raw_power(Expr::int(-2), Expr::rational(1, 2));
        let product = Expr::product([raw.clone(), y()]);
        assert!(
            matches!(product.node(), Node::Mul(f) if f.len() == 2 && f.iter().any(|(b, _)| *b == Expr::int(-2)))
        );
    }

    #[test]
    fn depth_and_size_are_kept_in_the_node() {
        fn counted(e: &Expr) -> u64 {
            1 + match e.node() {
                Node::Num(_) | Node::Atom(_) => 0,
                Node::Mul(f) => f.iter().map(|(b, e)| counted(b) + counted(e)).sum(),
                Node::Func(_, arg) => counted(arg),
                Node::Add(terms, _) => terms.iter().map(|(t, _)| counted(t) + 1).sum(),
            }
        }
        let e = (x() + y()).apply(Func::Sin) * x();
        assert_eq!(e.tree_size(), counted(&e));
        assert_eq!(e.depth(), 4); // Mul → sin → Add → atom
        assert_eq!(x().depth(), 1);
    }

    #[test]
    fn functions_fold() {
        assert_eq!(Expr::zero().apply(Func::Sin), Expr::zero());
        assert_eq!(Expr::zero().apply(Func::Cos), Expr::one());
        assert_eq!(Expr::one().apply(Func::Ln), Expr::zero());
        assert_eq!((-x()).apply(Func::Sin), -(x().apply(Func::Sin)));
        assert_eq!((-x()).apply(Func::Cos), x().apply(Func::Cos));
    }
}
