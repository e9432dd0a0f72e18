//! Property-based tests of the expression engine (`ridegen::expr`).
//!
//! Random expressions are generated as a small syntax tree ([`Tree`]) over a fixed symbol
//! table: two parameters, three coordinates with some of their time derivatives, a control and
//! one definition. Each tree is
//!
//! * built into a canonical [`Expr`] through the public constructors (`Expr::sum`,
//!   `Expr::product`, `pow`, `apply`, the operators, ...),
//! * written out as fully parenthesised source text for the parser, and
//! * evaluated directly in `f64` by the test itself, independently of the engine,
//!
//! and, for derivatives, differentiated by the test itself (central differences, and forward
//! mode with dual numbers along time).
//!
//! Properties: text round trip (1) and parser/constructor agreement (1b); order independence
//! of the canonical form (2); simplification (3) and expansion (4) keep the value, expansion is
//! complete and idempotent (4b); partial derivatives match finite differences (5); the total
//! time derivative is the chain rule over the coordinates (6) and over every atom (6b) and
//! matches forward mode (6c); linear coefficients are recovered (6d); product rule, chain rule,
//! linearity (7a–c); substitution by a number (8) and by an expression (8b); the LaTeX and code
//! printers are balanced (9). 256 cases each; set `PROPTEST_CASES` for a longer run.
//!
//! Numeric comparisons carry a first-order rounding-error bound computed alongside each value
//! (see [`Val`]), so a tolerance is tight where the value is well conditioned and the point is
//! skipped where it is not (a tolerance larger than a small fraction of the value means the
//! comparison would say nothing). Domains are kept sensible by construction: `ln`, `sqrt`,
//! rational and symbolic powers and divisors only ever get arguments that are positive for
//! every point (a square plus a positive constant, an `exp`, a parameter, a positive number),
//! or, for divisors and negative integer powers, an atom whose value is kept away from zero.

use proptest::prelude::*;
use proptest::sample::select;
use ridegen::expr::*;

/// The expansion of `e`, or the case rejected when it outgrows the engine's budget (for a
/// user a located error; here the property has nothing left to compare).
macro_rules! expand_or_skip {
    ($e:expr) => {{
        let expanded = $e.expand();
        prop_assume!(expanded.is_ok(), "expansion over the engine's budget");
        expanded.unwrap()
    }};
}

// ---------------------------------------------------------------------------------------------
// The symbol table.

const K: u32 = 0;
const M: u32 = 1;
const X: u32 = 2;
const Y: u32 = 3;
const PHI: u32 = 4;
const U: u32 = 5;
const Z1: u32 = 6;

const SYMBOLS: [(&str, SymbolKind); 7] = [
    ("k", SymbolKind::Parameter),
    ("m", SymbolKind::Parameter),
    ("x", SymbolKind::Coordinate),
    ("y", SymbolKind::Coordinate),
    ("phi", SymbolKind::Coordinate),
    ("u", SymbolKind::Control),
    ("z1", SymbolKind::Definition),
];

/// Time-derivative orders a point gives values for (generated atoms have order ≤ 2, and a
/// time derivative adds one).
const ORDERS: usize = 5;

/// Largest degree of a generated expression (see [`tree`]).
const MAX_DEGREE: u64 = 24;

/// Atoms of the general generator: parameters, coordinates, velocities, an acceleration, the
/// control and the definition.
const POOL_ALL: &[(u32, u8)] = &[
    (K, 0),
    (M, 0),
    (X, 0),
    (Y, 0),
    (PHI, 0),
    (X, 1),
    (PHI, 1),
    (Y, 2),
    (U, 0),
    (Z1, 0),
];

/// Atoms of expressions "in coordinates only" (parameters are constants and may appear).
const POOL_COORDS: &[(u32, u8)] = &[(K, 0), (M, 0), (X, 0), (Y, 0), (PHI, 0)];

/// Atoms that are never zero at any point (definitions excluded: their value is computed).
const NONZERO_ATOMS: &[(u32, u8)] = &[(K, 0), (M, 0), (X, 0), (Y, 0), (PHI, 0), (X, 1), (U, 0)];

const PARAMETERS: &[(u32, u8)] = &[(K, 0), (M, 0)];

/// Atoms one may differentiate by or substitute for (every non-definition atom of the pool).
const VARIABLES: &[(u32, u8)] = &[
    (K, 0),
    (M, 0),
    (X, 0),
    (Y, 0),
    (PHI, 0),
    (X, 1),
    (PHI, 1),
    (Y, 2),
    (U, 0),
];

const COORDINATES: [u32; 3] = [X, Y, PHI];

/// Atoms whose coefficients `linear_coefficients` extracts, and a pool free of them (the
/// definition's body contains `x`, so it is left out too).
const LINEAR_ATOMS: &[(u32, u8)] = &[(X, 1), (X, 0), (U, 0)];
const POOL_WITHOUT_X_U: &[(u32, u8)] = &[(K, 0), (M, 0), (Y, 0), (PHI, 0), (PHI, 1), (Y, 2)];

fn atom(symbol: u32, order: u8) -> Atom {
    Atom {
        symbol: Symbol(symbol),
        order,
    }
}

/// The body of the definition `z1 = x*cos(phi) - y + k*phi^2/2`, as a tree.
fn z1_body() -> Tree {
    use Tree::*;
    Sum(vec![
        Product(vec![Atom(X, 0), Fun(Func::Cos, Box::new(Atom(PHI, 0)))]),
        Neg(Box::new(Atom(Y, 0))),
        Product(vec![
            Atom(K, 0),
            PowInt(Box::new(Atom(PHI, 0)), 2),
            Num(1, 2),
        ]),
    ])
}

struct Fixture {
    table: SymbolTable,
}

impl Fixture {
    fn new() -> Fixture {
        let mut table = SymbolTable::new();
        for (i, (name, kind)) in SYMBOLS.iter().enumerate() {
            let symbol = table.declare(name, *kind).unwrap();
            assert_eq!(symbol, Symbol(i as u32));
        }
        let body = z1_body().build();
        table.define(Symbol(Z1), body).unwrap();
        Fixture { table }
    }

    fn text(&self, e: &Expr) -> String {
        print(e, &self.table, &Text)
    }

    /// The value of an atom at a point; a definition is evaluated through its body.
    fn atom_value(&self, a: Atom, point: &Point) -> f64 {
        if self.table.kind(a.symbol) == SymbolKind::Definition {
            self.table
                .definition_value(a)
                .eval(&|b| self.atom_value(b, point))
        } else {
            point.get(a)
        }
    }

    /// The engine's value of `e` ([`Expr::eval`]) with a rounding-error bound from an
    /// independent walk over the canonical tree.
    fn value(&self, e: &Expr, point: &Point) -> Val {
        let v = e.eval(&|a| self.atom_value(a, point));
        let walked = self.walk(e, point);
        Val { v, err: walked.err }
    }

    fn walk(&self, e: &Expr, point: &Point) -> Val {
        match e.node() {
            Node::Num(n) => Val::inexact(n.to_f64()),
            Node::Atom(a) if self.table.kind(a.symbol) == SymbolKind::Definition => {
                self.walk(&self.table.definition_value(*a), point)
            }
            Node::Atom(a) => Val::exact(point.get(*a)),
            Node::Add(terms, constant) => terms
                .iter()
                .fold(Val::inexact(constant.to_f64()), |acc, (t, c)| {
                    acc.add(self.walk(t, point).mul(Val::inexact(c.to_f64())))
                }),
            Node::Mul(factors) => factors.iter().fold(Val::exact(1.0), |acc, (b, x)| {
                let base = self.walk(b, point);
                let power = match x.as_number().and_then(|n| n.as_integer()) {
                    Some(n) => base.powi(n as i32),
                    None => base.powf(self.walk(x, point)),
                };
                acc.mul(power)
            }),
            Node::Func(f, arg) => self.walk(arg, point).apply(*f),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Values with a rounding-error bound.

const EPS: f64 = f64::EPSILON;

/// A computed value and a first-order bound of its absolute rounding error.
#[derive(Clone, Copy, Debug)]
struct Val {
    v: f64,
    err: f64,
}

impl Val {
    fn exact(v: f64) -> Val {
        Val { v, err: 0.0 }
    }

    fn inexact(v: f64) -> Val {
        Val {
            v,
            err: EPS * v.abs(),
        }
    }

    fn add(self, o: Val) -> Val {
        let v = self.v + o.v;
        Val {
            v,
            err: self.err + o.err + EPS * v.abs(),
        }
    }

    fn neg(self) -> Val {
        Val {
            v: -self.v,
            err: self.err,
        }
    }

    fn mul(self, o: Val) -> Val {
        let v = self.v * o.v;
        Val {
            v,
            err: self.v.abs() * o.err + o.v.abs() * self.err + self.err * o.err + EPS * v.abs(),
        }
    }

    fn recip(self) -> Val {
        self.powi(-1)
    }

    fn powi(self, n: i32) -> Val {
        let v = self.v.powi(n);
        let slope = if n == 0 {
            0.0
        } else {
            (f64::from(n) * self.v.powi(n - 1)).abs()
        };
        Val {
            v,
            err: slope * self.err + (f64::from(n.unsigned_abs()) + 1.0) * EPS * v.abs(),
        }
    }

    fn powf(self, e: Val) -> Val {
        let v = self.v.powf(e.v);
        let slope = (e.v * self.v.powf(e.v - 1.0)).abs();
        let log_slope = (self.v.abs().ln() * v).abs();
        Val {
            v,
            err: slope * self.err + log_slope * e.err + 4.0 * EPS * v.abs(),
        }
    }

    fn sqrt(self) -> Val {
        self.powf(Val::inexact(0.5))
    }

    fn apply(self, f: Func) -> Val {
        let v = f.apply(self.v);
        let slope = match f {
            Func::Sin => self.v.cos().abs(),
            Func::Cos => self.v.sin().abs(),
            Func::Tan => 1.0 + v * v,
            Func::Exp => v.abs(),
            Func::Ln => 1.0 / self.v.abs(),
        };
        Val {
            v,
            err: slope * self.err + 2.0 * EPS * v.abs(),
        }
    }

    /// Finite, and small enough that a comparison is meaningful.
    fn usable(self) -> bool {
        self.v.is_finite() && self.err.is_finite() && self.v.abs() < 1e8
    }
}

/// `a` and `b` agree within their error bounds (with a safety factor), or the point is too
/// ill-conditioned for the comparison to mean anything (`None`).
fn agree(a: Val, b: Val) -> Option<bool> {
    if !a.usable() || !b.usable() {
        return None;
    }
    let scale = 1.0 + a.v.abs().max(b.v.abs());
    let bound = 64.0 * (a.err + b.err) + 1e-13 * scale;
    if bound > 1e-6 * scale {
        return None;
    }
    Some((a.v - b.v).abs() <= bound)
}

// ---------------------------------------------------------------------------------------------
// Points.

/// Values of every atom `der(s, n)` for `n < ORDERS`. Parameters are positive, every other
/// value has magnitude in [0.3, 2] and either sign (so `1/x` is well defined).
#[derive(Clone, Debug)]
struct Point(Vec<f64>);

impl Point {
    fn get(&self, a: Atom) -> f64 {
        self.0[a.symbol.0 as usize * ORDERS + a.order as usize]
    }

    fn with(&self, a: Atom, value: f64) -> Point {
        let mut p = self.clone();
        p.0[a.symbol.0 as usize * ORDERS + a.order as usize] = value;
        p
    }

    /// The point of a seed (a splitmix64 stream): cheaper to generate than one strategy per
    /// coordinate, and still reproducible from the persisted seed.
    fn from_seed(mut seed: u64) -> Point {
        let mut next = || {
            seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = seed;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Point(
            (0..SYMBOLS.len() * ORDERS)
                .map(|i| {
                    let bits = next();
                    let magnitude = 0.3 + 1.7 * (bits >> 11) as f64 / (1u64 << 53) as f64;
                    let negative = bits & 1 == 1 && SYMBOLS[i / ORDERS].1 != SymbolKind::Parameter;
                    if negative { -magnitude } else { magnitude }
                })
                .collect(),
        )
    }
}

fn point() -> impl Strategy<Value = Point> {
    any::<u64>().prop_map(Point::from_seed)
}

fn points() -> impl Strategy<Value = Vec<Point>> {
    prop::collection::vec(point(), 3)
}

// ---------------------------------------------------------------------------------------------
// Generated syntax trees.

/// An unsimplified expression: what the generator writes, before any canonicalisation.
#[derive(Clone, Debug)]
enum Tree {
    /// `p/q`.
    Num(i64, i64),
    Atom(u32, u8),
    Sum(Vec<Tree>),
    Sub(Box<Tree>, Box<Tree>),
    Product(Vec<Tree>),
    Neg(Box<Tree>),
    Div(Box<Tree>, Box<Tree>),
    PowInt(Box<Tree>, i32),
    /// `base^(p/q)`.
    PowRat(Box<Tree>, i64, i64),
    PowSym(Box<Tree>, Box<Tree>),
    Fun(Func, Box<Tree>),
    Sqrt(Box<Tree>),
}

impl Tree {
    /// The canonical expression, through the public constructors.
    fn build(&self) -> Expr {
        match self {
            Tree::Num(p, q) => Expr::rational(i128::from(*p), i128::from(*q)),
            Tree::Atom(s, o) => Expr::atom(atom(*s, *o)),
            Tree::Sum(items) => Expr::sum(items.iter().map(Tree::build)),
            Tree::Sub(a, b) => a.build() - b.build(),
            Tree::Product(items) => Expr::product(items.iter().map(Tree::build)),
            Tree::Neg(a) => -a.build(),
            Tree::Div(a, b) => a.build() / b.build(),
            Tree::PowInt(b, n) => b.build().powi(i128::from(*n)),
            Tree::PowRat(b, p, q) => b
                .build()
                .pow(&Expr::rational(i128::from(*p), i128::from(*q))),
            Tree::PowSym(b, e) => b.build().pow(&e.build()),
            Tree::Fun(f, a) => a.build().apply(*f),
            Tree::Sqrt(a) => a.build().sqrt(),
        }
    }

    /// Fully parenthesised source text of the expression language.
    fn source(&self) -> String {
        let join = |items: &[Tree], sep: &str| {
            let parts: Vec<String> = items.iter().map(Tree::source).collect();
            format!("({})", parts.join(sep))
        };
        match self {
            // Exact decimals too, as a spec would write them: 5/4 as 1.25, 3/2 as 15e-1.
            Tree::Num(p, 4) => format!(
                "({}{}.{:02})",
                if *p < 0 { "-" } else { "" },
                p.abs() / 4,
                p.abs() % 4 * 25
            ),
            Tree::Num(p, 2) => format!("({}e-1)", p * 5),
            Tree::Num(p, q) => format!("({p}/{q})"),
            Tree::Atom(s, 0) => SYMBOLS[*s as usize].0.to_string(),
            Tree::Atom(s, 1) => format!("der({})", SYMBOLS[*s as usize].0),
            Tree::Atom(s, n) => format!("der({}, {n})", SYMBOLS[*s as usize].0),
            Tree::Sum(items) => join(items, " + "),
            Tree::Sub(a, b) => format!("({} - {})", a.source(), b.source()),
            Tree::Product(items) => join(items, "*"),
            Tree::Neg(a) => format!("(-{})", a.source()),
            Tree::Div(a, b) => format!("({}/{})", a.source(), b.source()),
            Tree::PowInt(b, n) => format!("({})^({n})", b.source()),
            Tree::PowRat(b, p, q) => format!("({})^({p}/{q})", b.source()),
            Tree::PowSym(b, e) => format!("({})^({})", b.source(), e.source()),
            Tree::Fun(f, a) => format!("{}({})", f.name(), a.source()),
            Tree::Sqrt(a) => format!("sqrt({})", a.source()),
        }
    }

    fn has_atoms(&self) -> bool {
        match self {
            Tree::Num(..) => false,
            Tree::Atom(..) => true,
            Tree::Sum(items) | Tree::Product(items) => items.iter().any(Tree::has_atoms),
            Tree::Sub(a, b) | Tree::Div(a, b) | Tree::PowSym(a, b) => {
                a.has_atoms() || b.has_atoms()
            }
            Tree::Neg(a)
            | Tree::Fun(_, a)
            | Tree::Sqrt(a)
            | Tree::PowInt(a, _)
            | Tree::PowRat(a, ..) => a.has_atoms(),
        }
    }

    /// A bound of the degree of the expanded expression (function arguments and symbolic
    /// exponents count as they are).
    fn degree(&self) -> u64 {
        match self {
            Tree::Num(..) => 0,
            Tree::Atom(..) => 1,
            Tree::Sum(items) => items.iter().map(Tree::degree).max().unwrap_or(0),
            Tree::Product(items) => items.iter().map(Tree::degree).sum(),
            Tree::Sub(a, b) => a.degree().max(b.degree()),
            Tree::Div(a, b) => a.degree() + b.degree(),
            // A constant exponent multiplies out like an integer or rational one.
            Tree::PowSym(b, e) if !e.has_atoms() => {
                let exponent = e.eval(&Point(vec![0.0; SYMBOLS.len() * ORDERS])).v.abs();
                if exponent.is_finite() && exponent < 1e6 {
                    b.degree().max(1) * exponent.ceil() as u64
                } else {
                    u64::MAX
                }
            }
            Tree::PowSym(b, e) => b.degree() + e.degree(),
            Tree::Neg(a) | Tree::Fun(_, a) | Tree::Sqrt(a) => a.degree(),
            Tree::PowInt(b, n) => b.degree().max(1) * u64::from(n.unsigned_abs()),
            Tree::PowRat(b, p, q) => b.degree().max(1) * (p.unsigned_abs()).div_ceil(*q as u64),
        }
    }

    /// Forward-mode value and derivative (dual numbers) of the unsimplified tree along the
    /// direction `tangent` (the derivative of each atom), both with error bounds. With the
    /// tangent `a == by` it is `∂/∂by`; with `der(a)` for every time-varying atom it is `d/dt`.
    fn dual(&self, point: &Point, tangent: &dyn Fn(Atom) -> f64) -> (Val, Val) {
        let d = |t: &Tree| t.dual(point, tangent);
        let zero = Val::exact(0.0);
        let product =
            |(a, da): (Val, Val), (b, db): (Val, Val)| (a.mul(b), a.mul(db).add(b.mul(da)));
        let powi = |(b, db): (Val, Val), n: i32| {
            (
                b.powi(n),
                Val::exact(f64::from(n)).mul(b.powi(n - 1)).mul(db),
            )
        };
        let powf = |(b, db): (Val, Val), r: f64| {
            let r = Val::inexact(r);
            (b.powf(r), r.mul(b.powf(r.add(Val::exact(-1.0)))).mul(db))
        };
        match self {
            Tree::Num(p, q) => (Val::inexact(*p as f64 / *q as f64), zero),
            Tree::Atom(Z1, 0) => z1_body().dual(point, tangent),
            Tree::Atom(s, o) => {
                let a = atom(*s, *o);
                (Val::exact(point.get(a)), Val::exact(tangent(a)))
            }
            Tree::Sum(items) => items
                .iter()
                .map(d)
                .fold((zero, zero), |(a, da), (b, db)| (a.add(b), da.add(db))),
            Tree::Sub(a, b) => {
                let ((a, da), (b, db)) = (d(a), d(b));
                (a.add(b.neg()), da.add(db.neg()))
            }
            Tree::Product(items) => items.iter().map(d).fold((Val::exact(1.0), zero), product),
            Tree::Neg(a) => {
                let (a, da) = d(a);
                (a.neg(), da.neg())
            }
            Tree::Div(a, b) => product(d(a), powi(d(b), -1)),
            Tree::PowInt(b, n) => powi(d(b), *n),
            Tree::PowRat(b, p, q) => powf(d(b), *p as f64 / *q as f64),
            Tree::PowSym(b, e) => {
                let ((b, db), (e, de)) = (d(b), d(e));
                let v = b.powf(e);
                (
                    v,
                    v.mul(de.mul(b.apply(Func::Ln)).add(e.mul(db).mul(b.recip()))),
                )
            }
            Tree::Fun(f, a) => {
                let (a, da) = d(a);
                let slope = match f {
                    Func::Sin => a.apply(Func::Cos),
                    Func::Cos => a.apply(Func::Sin).neg(),
                    Func::Tan => a.apply(Func::Cos).powi(-2),
                    Func::Exp => a.apply(Func::Exp),
                    Func::Ln => a.recip(),
                };
                (a.apply(*f), slope.mul(da))
            }
            Tree::Sqrt(a) => powf(d(a), 0.5),
        }
    }

    /// Direct `f64` evaluation of the unsimplified tree, with an error bound; the definition
    /// `z1` is evaluated through its body.
    fn eval(&self, point: &Point) -> Val {
        match self {
            Tree::Num(p, q) => Val::inexact(*p as f64 / *q as f64),
            Tree::Atom(Z1, 0) => z1_body().eval(point),
            Tree::Atom(s, o) => Val::exact(point.get(atom(*s, *o))),
            Tree::Sum(items) => items
                .iter()
                .fold(Val::exact(0.0), |acc, t| acc.add(t.eval(point))),
            Tree::Sub(a, b) => a.eval(point).add(b.eval(point).neg()),
            Tree::Product(items) => items
                .iter()
                .fold(Val::exact(1.0), |acc, t| acc.mul(t.eval(point))),
            Tree::Neg(a) => a.eval(point).neg(),
            Tree::Div(a, b) => a.eval(point).mul(b.eval(point).recip()),
            Tree::PowInt(b, n) => b.eval(point).powi(*n),
            Tree::PowRat(b, p, q) => b.eval(point).powf(Val::inexact(*p as f64 / *q as f64)),
            Tree::PowSym(b, e) => b.eval(point).powf(e.eval(point)),
            Tree::Fun(f, a) => a.eval(point).apply(*f),
            Tree::Sqrt(a) => a.eval(point).sqrt(),
        }
    }
}

fn leaf(pool: &'static [(u32, u8)]) -> BoxedStrategy<Tree> {
    prop_oneof![
        1 => (-6i64..=6, 1i64..=4).prop_map(|(p, q)| Tree::Num(p, q)),
        3 => select(pool).prop_map(|(s, o)| Tree::Atom(s, o)),
    ]
    .boxed()
}

fn positive_number() -> BoxedStrategy<Tree> {
    (1i64..=6, 1i64..=4)
        .prop_map(|(p, q)| Tree::Num(p, q))
        .boxed()
}

/// Expressions that are positive at every point: `e^2 + c`, `exp(e)`, `p·(e^2 + c)`, a
/// parameter, a positive number.
fn positive(inner: BoxedStrategy<Tree>) -> BoxedStrategy<Tree> {
    let square_plus = (inner.clone(), positive_number())
        .prop_map(|(e, c)| Tree::Sum(vec![Tree::PowInt(Box::new(e), 2), c]));
    prop_oneof![
        3 => square_plus.clone(),
        2 => inner.prop_map(|e| Tree::Fun(Func::Exp, Box::new(e))),
        1 => (select(PARAMETERS), square_plus)
            .prop_map(|((s, o), q)| Tree::Product(vec![Tree::Atom(s, o), q])),
        2 => select(PARAMETERS).prop_map(|(s, o)| Tree::Atom(s, o)),
        1 => positive_number(),
    ]
    .boxed()
}

/// Atoms of `pool` that are never zero.
fn nonzero_atom(pool: &[(u32, u8)]) -> BoxedStrategy<Tree> {
    let atoms: Vec<(u32, u8)> = pool
        .iter()
        .filter(|a| NONZERO_ATOMS.contains(a))
        .copied()
        .collect();
    select(atoms).prop_map(|(s, o)| Tree::Atom(s, o)).boxed()
}

/// Random expressions over the atoms of `pool`, of depth at most 5 and polynomial degree at
/// most [`MAX_DEGREE`] (nested powers multiply their exponents; `((s^4)^4)^4` would make
/// `expand()` slow and exact numbers overflow for no gain in coverage).
fn tree(pool: &'static [(u32, u8)]) -> BoxedStrategy<Tree> {
    leaf(pool)
        .prop_recursive(5, 40, 3, move |inner| {
            let pos = positive(inner.clone());
            // A divisor or a base of a negative power: positive, or an atom away from zero.
            let nonzero = prop_oneof![
                2 => pos.clone(),
                1 => nonzero_atom(pool),
            ]
            .boxed();
            let b = Box::new;
            prop_oneof![
                3 => prop::collection::vec(inner.clone(), 2..=3).prop_map(Tree::Sum),
                1 => (inner.clone(), inner.clone()).prop_map(move |(x, y)| Tree::Sub(b(x), b(y))),
                3 => prop::collection::vec(inner.clone(), 2..=3).prop_map(Tree::Product),
                1 => inner.clone().prop_map(move |x| Tree::Neg(b(x))),
                2 => (inner.clone(), nonzero.clone()).prop_map(move |(x, y)| Tree::Div(b(x), b(y))),
                2 => (inner.clone(), 0i32..=4).prop_map(move |(x, n)| Tree::PowInt(b(x), n)),
                1 => (nonzero, -3i32..=-1).prop_map(move |(x, n)| Tree::PowInt(b(x), n)),
                2 => (pos.clone(), -5i64..=5, 2i64..=3)
                    .prop_map(move |(x, p, q)| Tree::PowRat(b(x), p, q)),
                1 => (pos.clone(), inner.clone()).prop_map(move |(x, e)| Tree::PowSym(b(x), b(e))),
                3 => (select(vec![Func::Sin, Func::Cos, Func::Tan, Func::Exp]), inner)
                    .prop_map(move |(f, x)| Tree::Fun(f, b(x))),
                1 => pos.clone().prop_map(move |x| Tree::Fun(Func::Ln, b(x))),
                1 => pos.prop_map(move |x| Tree::Sqrt(b(x))),
            ]
        })
        .prop_filter("modest degree", |t| t.degree() <= MAX_DEGREE)
        .boxed()
}

// ---------------------------------------------------------------------------------------------
// Helpers for the properties.

/// Richardson-extrapolated central difference of `f` at `x` with step `h`, and an estimate of
/// its error (the difference between two extrapolations), or `None` if a value is unusable.
fn richardson(f: &dyn Fn(f64) -> Val, x: f64, h: f64) -> Option<(f64, f64, f64)> {
    let central = |h: f64| -> Option<(f64, f64)> {
        let (a, b) = (f(x + h), f(x - h));
        (a.usable() && b.usable()).then(|| ((a.v - b.v) / (2.0 * h), (a.err + b.err) / (2.0 * h)))
    };
    let (d1, e1) = central(h)?;
    let (d2, e2) = central(h / 2.0)?;
    let (d4, e4) = central(h / 4.0)?;
    let r1 = (4.0 * d2 - d1) / 3.0;
    let r2 = (4.0 * d4 - d2) / 3.0;
    let rounding = 2.0 * (e1 + e2 + e4);
    Some((r2, (r2 - r1).abs(), rounding))
}

/// Whether the expression holds an inexact number anywhere.
fn has_float(e: &Expr) -> bool {
    match e.node() {
        Node::Num(n) => n.as_rational().is_none(),
        Node::Atom(_) => false,
        Node::Mul(factors) => factors.iter().any(|(b, x)| has_float(b) || has_float(x)),
        Node::Func(_, arg) => has_float(arg),
        Node::Add(terms, c) => {
            c.as_rational().is_none()
                || terms
                    .iter()
                    .any(|(t, k)| k.as_rational().is_none() || has_float(t))
        }
    }
}

/// Whether no sum is left as a factor under a positive integer power, at any depth.
fn fully_expanded(e: &Expr) -> bool {
    match e.node() {
        Node::Num(_) | Node::Atom(_) => true,
        Node::Func(_, arg) => fully_expanded(arg),
        Node::Add(terms, _) => terms.iter().all(|(t, _)| fully_expanded(t)),
        Node::Mul(factors) => factors.iter().all(|(b, x)| {
            let positive_integer = x
                .as_number()
                .and_then(|n| n.as_integer())
                .is_some_and(|n| n > 0);
            !(positive_integer && matches!(b.node(), Node::Add(..)))
                && fully_expanded(b)
                && fully_expanded(x)
        }),
    }
}

/// Whether a sum is the base of a power anywhere (only possible under a negative, fractional
/// or symbolic exponent in an expanded expression).
fn has_sum_base(e: &Expr) -> bool {
    match e.node() {
        Node::Num(_) | Node::Atom(_) => false,
        Node::Func(_, arg) => has_sum_base(arg),
        Node::Add(terms, _) => terms.iter().any(|(t, _)| has_sum_base(t)),
        Node::Mul(factors) => factors
            .iter()
            .any(|(b, x)| matches!(b.node(), Node::Add(..)) || has_sum_base(b) || has_sum_base(x)),
    }
}

/// Whether every parenthesis and brace is closed, in order.
fn balanced(text: &str) -> bool {
    let mut stack = Vec::new();
    for c in text.chars() {
        match c {
            '(' | '{' | '[' => stack.push(c),
            ')' | '}' | ']' => {
                let open = match c {
                    ')' => '(',
                    '}' => '{',
                    _ => '[',
                };
                if stack.pop() != Some(open) {
                    return false;
                }
            }
            _ => {}
        }
    }
    stack.is_empty()
}

/// Asserts agreement at every point usable on both sides. A case
/// in which no point is usable on both sides compares nothing, so it is rejected, not passed:
/// proptest then draws another case, and fails the property if too many are rejected (its
/// global limit), so a generator that stops producing comparable points cannot go unseen.
fn assert_values_agree(
    what: &str,
    points: &[Point],
    left: &dyn Fn(&Point) -> Val,
    right: &dyn Fn(&Point) -> Val,
    show: &dyn Fn() -> String,
) -> Result<(), TestCaseError> {
    let mut compared = 0;
    for p in points {
        let (a, b) = (left(p), right(p));
        if let Some(ok) = agree(a, b) {
            prop_assert!(
                ok,
                "{what}: {} vs {} (error bounds {:e}, {:e}) at {:?}\n{}",
                a.v,
                b.v,
                a.err,
                b.err,
                p,
                show()
            );
            compared += 1;
        }
    }
    if compared == 0 {
        return Err(TestCaseError::reject(format!(
            "{what}: no point where both sides are usable"
        )));
    }
    Ok(())
}

/// 256 cases per property; `PROPTEST_CASES` overrides (e.g. for a longer soak run).
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(256);
    ProptestConfig::with_cases(cases)
}

// ---------------------------------------------------------------------------------------------
// The properties.

proptest! {
    #![proptest_config(config())]

    /// 1. Round trip: the plain-text printer writes text that the parser reads back to the
    /// identical canonical expression — for the generated expression and for what the engine
    /// makes of it (its expansion, a partial derivative, its time derivative), whose shapes
    /// the generator alone would not produce.
    #[test]
    fn text_print_parse_round_trip(t in tree(POOL_ALL), by in select(VARIABLES)) {
        let f = Fixture::new();
        let e = t.build();
        let derived = [
            e.clone(),
            expand_or_skip!(e),
            partial(&e, atom(by.0, by.1), &f.table),
            time_derivative(&e, &f.table),
        ];
        for e in &derived {
            // Exact expressions only. A float is the engine's fallback after an overflow of
            // exact arithmetic (e.g. `6^64`); the text language has no float literals, and the
            // parser reads the decimal a float prints as (`3.946650907039399e23`) as the exact
            // rational it spells, which is not the float: identity cannot hold for floats.
            if has_float(e) {
                continue;
            }
            let text = f.text(e);
            let back = parse(&text, &f.table);
            prop_assert!(back.is_ok(), "{text:?} does not parse: {:?}", back);
            let back = back.unwrap();
            prop_assert_eq!(&back, e, "{:?} reads back as {:?}", text, f.text(&back));
        }
    }

    /// 1b. The parser and the constructors agree: parsing the generated source text gives the
    /// same canonical expression as building the tree with `Expr::sum`, `pow`, ... directly,
    /// and `der(source)` parses to its `time_derivative`.
    #[test]
    fn parser_agrees_with_constructors(t in tree(POOL_ALL)) {
        let f = Fixture::new();
        let source = t.source();
        let parsed = parse(&source, &f.table);
        prop_assert!(parsed.is_ok(), "{source:?} does not parse: {:?}", parsed);
        let parsed = parsed.unwrap();
        let built = t.build();
        prop_assert_eq!(&parsed, &built, "{}: parsed {} built {}", source, f.text(&parsed), f.text(&built));
        // `der(...)` in the language is the total time derivative.
        let parsed_dt = parse(&format!("der({source})"), &f.table).unwrap();
        prop_assert_eq!(parsed_dt, time_derivative(&built, &f.table));
    }

    /// 2. The canonical form is deterministic and independent of order: n-ary sums and products
    /// of the same parts in shuffled order are `==` and print identically, and a sum folded
    /// pairwise (in the shuffled order) equals the n-ary sum (nested sums are flattened).
    #[test]
    fn sums_and_products_are_order_independent(
        (parts_tree, shuffled) in prop::collection::vec(tree(POOL_ALL), 2..=5)
            .prop_flat_map(|v| (Just(v.clone()), Just(v).prop_shuffle()))
    ) {
        let f = Fixture::new();
        let parts: Vec<Expr> = parts_tree.iter().map(Tree::build).collect();
        let shuffled: Vec<Expr> = shuffled.iter().map(Tree::build).collect();
        // Building twice gives the same thing.
        let again: Vec<Expr> = parts_tree.iter().map(Tree::build).collect();
        prop_assert_eq!(&again, &parts);

        let sum = Expr::sum(parts.iter().cloned());
        let sum_shuffled = Expr::sum(shuffled.iter().cloned());
        prop_assert_eq!(&sum, &sum_shuffled);
        prop_assert_eq!(f.text(&sum), f.text(&sum_shuffled));
        let folded = shuffled.iter().fold(Expr::zero(), |acc, e| acc + e);
        prop_assert_eq!(&folded, &sum, "{} vs {}", f.text(&folded), f.text(&sum));

        let product = Expr::product(parts.iter().cloned());
        let product_shuffled = Expr::product(shuffled.iter().cloned());
        prop_assert_eq!(&product, &product_shuffled, "{} vs {}", f.text(&product), f.text(&product_shuffled));
        prop_assert_eq!(f.text(&product), f.text(&product_shuffled));
    }

    /// 3. Simplification keeps the value: the canonical expression, evaluated by the engine,
    /// equals the direct `f64` evaluation of the unsimplified tree at random points.
    #[test]
    fn canonical_form_keeps_the_value(t in tree(POOL_ALL), points in points()) {
        let f = Fixture::new();
        let e = t.build();
        assert_values_agree(
            "canonical vs direct", &points,
            &|p| f.value(&e, p), &|p| t.eval(p),
            &|| format!("{t:?}\n= {}", f.text(&e)),
        )?;
    }

    /// 4. `expand()` keeps the value at random points.
    #[test]
    fn expand_keeps_the_value(t in tree(POOL_ALL), points in points()) {
        let f = Fixture::new();
        let e = t.build();
        let expanded = expand_or_skip!(e);
        assert_values_agree(
            "expanded vs canonical", &points,
            &|p| f.value(&expanded, p), &|p| f.value(&e, p),
            &|| format!("{}\nexpands to {}", f.text(&e), f.text(&expanded)),
        )?;
    }

    /// 4b. `expand()` gives its documented form — no sum left as a factor under a positive
    /// integer power, at any depth — so expanding again changes nothing.
    #[test]
    fn expand_is_complete_and_idempotent(t in tree(POOL_ALL)) {
        let f = Fixture::new();
        let e = t.build();
        let expanded = expand_or_skip!(e);
        prop_assert!(fully_expanded(&expanded), "{}\nexpands to {}", f.text(&e), f.text(&expanded));
        let again = expand_or_skip!(expanded);
        prop_assert_eq!(&again, &expanded, "{}\nexpands to {}\nthen to {}", f.text(&e), f.text(&expanded), f.text(&again));
    }

    /// 5. Partial derivatives agree with Richardson-extrapolated central differences of the
    /// direct evaluation, for a random atom (also one the expression does not contain).
    #[test]
    fn partial_derivative_matches_finite_differences(
        t in tree(POOL_ALL),
        by in select(VARIABLES),
        points in points(),
    ) {
        let f = Fixture::new();
        let e = t.build();
        let by = atom(by.0, by.1);
        let d = partial(&e, by, &f.table);
        for p in &points {
            let x = p.get(by);
            let h = 1e-3 * x.abs().max(0.1);
            // The step must resolve the function: over one step it may change by at most a
            // small fraction of its size (judged by the test's own forward-mode derivative);
            // otherwise, e.g. for sin of a huge argument, the differences alias.
            let (value, slope) = t.dual(p, &|a| f64::from(a == by));
            let (value, slope) = (value.v, slope.v);
            let resolved = slope.is_finite() && slope.abs() * h <= 1e-2 * (1.0 + value.abs());
            if !resolved {
                continue;
            }
            let Some((estimate, truncation, rounding)) =
                richardson(&|v| t.eval(&p.with(by, v)), x, h) else { continue };
            let exact = f.value(&d, p);
            if !exact.usable() {
                continue;
            }
            let scale = 1.0 + exact.v.abs().max(estimate.abs());
            let tolerance = 10.0 * truncation + 10.0 * rounding + 64.0 * exact.err + 1e-8 * scale;
            if tolerance > 1e-3 * scale {
                continue; // too ill-conditioned for finite differences to say anything
            }
            prop_assert!(
                (exact.v - estimate).abs() <= tolerance,
                "d/d{:?} of {}\n= {}\nis {} but finite differences give {} (tolerance {:e}) at {:?}",
                by, f.text(&e), f.text(&d), exact.v, estimate, tolerance, p
            );
        }
    }

    /// 6. Total time derivative of an expression in coordinates (and constant parameters):
    /// `d/dt e = Σ ∂e/∂q_i · der(q_i)`, identical as canonical forms after `expand()`, and equal
    /// by value.
    #[test]
    fn time_derivative_is_the_chain_rule_over_coordinates(
        t in tree(POOL_COORDS),
        points in points(),
    ) {
        let f = Fixture::new();
        let e = t.build();
        let dt = time_derivative(&e, &f.table);
        let chain = Expr::sum(COORDINATES.iter().map(|q| {
            partial(&e, atom(*q, 0), &f.table) * Expr::atom(atom(*q, 1))
        }));
        assert_values_agree(
            "time derivative vs chain rule", &points,
            &|p| f.value(&dt, p), &|p| f.value(&chain, p),
            &|| format!("{}\nd/dt: {}\nchain: {}", f.text(&e), f.text(&dt), f.text(&chain)),
        )?;
        let (dt_x, chain_x) = (expand_or_skip!(dt), expand_or_skip!(chain));
        // The expanded form is unique only without sums under negative, fractional or symbolic
        // powers: `s·s^(-1/2)` is `s^(1/2)` but, with `s = k + k·x^2` multiplied out first,
        // also `k·s^(-1/2) + k·x^2·s^(-1/2)`, and both are fully expanded. So the canonical
        // forms are compared only where no such power is left (the values always are).
        if !has_sum_base(&dt_x) && !has_sum_base(&chain_x) {
            prop_assert_eq!(&dt_x, &chain_x, "{}\nd/dt: {}\nchain: {}", f.text(&e), f.text(&dt_x), f.text(&chain_x));
        }
    }

    /// 6b. The same through velocities, the control and the definition: `d/dt e` equals
    /// `Σ ∂e/∂a · der(a)` over every time-varying non-definition atom `a` that `e` depends on
    /// (definitions are differentiated through their bodies), by value and, with definitions
    /// replaced by their bodies, as canonical forms after `expand()`.
    #[test]
    fn time_derivative_is_the_chain_rule_over_all_atoms(t in tree(POOL_ALL), points in points()) {
        let f = Fixture::new();
        let e = t.build();
        let dt = time_derivative(&e, &f.table);
        let atoms = f.table.expand_definitions(&e).atoms();
        let chain = Expr::sum(
            atoms
                .iter()
                .filter(|a| f.table.kind(a.symbol).varies_in_time())
                .map(|a| partial(&e, *a, &f.table) * Expr::atom(a.differentiated())),
        );
        assert_values_agree(
            "time derivative vs chain rule", &points,
            &|p| f.value(&dt, p), &|p| f.value(&chain, p),
            &|| format!("{}\nd/dt: {}\nchain: {}", f.text(&e), f.text(&dt), f.text(&chain)),
        )?;
        let dt_x = expand_or_skip!(f.table.expand_definitions(&dt));
        let chain_x = expand_or_skip!(f.table.expand_definitions(&chain));
        // Compared where the expanded form is unique (see 6).
        if !has_sum_base(&dt_x) && !has_sum_base(&chain_x) {
            prop_assert_eq!(&dt_x, &chain_x, "{}\nd/dt: {}\nchain: {}", f.text(&e), f.text(&dt_x), f.text(&chain_x));
        }
    }

    /// 6c. The total time derivative has the value of the test's own forward-mode time
    /// derivative of the unsimplified tree (every time-varying atom `a` moving at `der(a)`,
    /// the definition through its body).
    #[test]
    fn time_derivative_matches_forward_mode(t in tree(POOL_ALL), points in points()) {
        let f = Fixture::new();
        let e = t.build();
        let dt = time_derivative(&e, &f.table);
        let forward = |p: &Point| {
            let moving = |a: Atom| {
                if f.table.kind(a.symbol).varies_in_time() { p.get(a.differentiated()) } else { 0.0 }
            };
            t.dual(p, &moving).1
        };
        assert_values_agree(
            "time derivative vs forward mode", &points,
            &|p| f.value(&dt, p), &forward,
            &|| format!("{}\nd/dt: {}", f.text(&e), f.text(&dt)),
        )?;
    }

    /// 6d. Linear coefficients: for `e = Σ cᵢ·aᵢ + r` with `cᵢ` and `r` free of the atoms `aᵢ`,
    /// `linear_coefficients` succeeds and gives back the values of `cᵢ` and `r`.
    #[test]
    fn linear_coefficients_are_recovered(
        coefficients in prop::collection::vec(tree(POOL_WITHOUT_X_U), LINEAR_ATOMS.len()),
        remainder in tree(POOL_WITHOUT_X_U),
        points in points(),
    ) {
        let f = Fixture::new();
        let atoms: Vec<Atom> = LINEAR_ATOMS.iter().map(|(s, o)| atom(*s, *o)).collect();
        let e = Expr::sum(
            coefficients.iter().zip(&atoms).map(|(c, a)| c.build() * Expr::atom(*a))
                .chain([remainder.build()]),
        );
        let form = linear_coefficients(&e, &atoms, &f.table);
        prop_assert!(form.is_ok(), "{} is linear in {:?}, but: {:?}", f.text(&e), atoms, form.as_ref().map(|_| ()).map_err(|why| match why {
            NotLinear::Term(t) => f.text(t),
            other => other.to_string(),
        }));
        let form = form.unwrap();
        for (c, found) in coefficients.iter().zip(&form.coefficients) {
            prop_assert!(atoms.iter().all(|a| !found.atoms().contains(a)));
            assert_values_agree(
                "coefficient", &points,
                &|p| f.value(found, p), &|p| c.eval(p),
                &|| format!("{}\ncoefficient {}", f.text(&e), f.text(found)),
            )?;
        }
        assert_values_agree(
            "remainder", &points,
            &|p| f.value(&form.remainder, p), &|p| remainder.eval(p),
            &|| format!("{}\nremainder {}", f.text(&e), f.text(&form.remainder)),
        )?;
    }

    /// 7a. Product rule: `∂(a·b) = a·∂b + b·∂a`, by value.
    #[test]
    fn product_rule(a in tree(POOL_ALL), b in tree(POOL_ALL), by in select(VARIABLES), points in points()) {
        let f = Fixture::new();
        let (a, b, by) = (a.build(), b.build(), atom(by.0, by.1));
        let lhs = partial(&(&a * &b), by, &f.table);
        let (da, db) = (partial(&a, by, &f.table), partial(&b, by, &f.table));
        assert_values_agree(
            "product rule", &points,
            &|p| f.value(&lhs, p),
            &|p| {
                let (a, b, da, db) = (f.value(&a, p), f.value(&b, p), f.value(&da, p), f.value(&db, p));
                a.mul(db).add(b.mul(da))
            },
            &|| format!("a = {}\nb = {}\n∂(ab) = {}", f.text(&a), f.text(&b), f.text(&lhs)),
        )?;
    }

    /// 7b. Chain rule: `∂f(a) = f'(a)·∂a` for f = sin, cos, tan, exp, with f' evaluated in the
    /// test, by value.
    #[test]
    fn chain_rule(
        a in tree(POOL_ALL),
        func in select(vec![Func::Sin, Func::Cos, Func::Tan, Func::Exp]),
        by in select(VARIABLES),
        points in points(),
    ) {
        let f = Fixture::new();
        let (a, by) = (a.build(), atom(by.0, by.1));
        let fa = a.apply(func);
        let lhs = partial(&fa, by, &f.table);
        let da = partial(&a, by, &f.table);
        assert_values_agree(
            "chain rule", &points,
            &|p| f.value(&lhs, p),
            &|p| {
                let x = f.value(&a, p);
                let outer = match func {
                    Func::Sin => x.apply(Func::Cos),
                    Func::Cos => x.apply(Func::Sin).neg(),
                    Func::Tan => x.apply(Func::Cos).powi(-2),
                    _ => x.apply(Func::Exp),
                };
                outer.mul(f.value(&da, p))
            },
            &|| format!("a = {}\n∂{}(a) = {}", f.text(&a), func.name(), f.text(&lhs)),
        )?;
    }

    /// 7c. Linearity: `∂(α·a + β·b) = α·∂a + β·∂b` for rational α, β, by value.
    #[test]
    fn derivative_is_linear(
        a in tree(POOL_ALL),
        b in tree(POOL_ALL),
        (alpha_p, alpha_q, beta_p, beta_q) in (-5i128..=5, 1i128..=4, -5i128..=5, 1i128..=4),
        by in select(VARIABLES),
        points in points(),
    ) {
        let f = Fixture::new();
        let (a, b, by) = (a.build(), b.build(), atom(by.0, by.1));
        let (alpha, beta) = (Expr::rational(alpha_p, alpha_q), Expr::rational(beta_p, beta_q));
        let lhs = partial(&(&alpha * &a + &beta * &b), by, &f.table);
        let (da, db) = (partial(&a, by, &f.table), partial(&b, by, &f.table));
        let (al, be) = (alpha_p as f64 / alpha_q as f64, beta_p as f64 / beta_q as f64);
        assert_values_agree(
            "linearity", &points,
            &|p| f.value(&lhs, p),
            &|p| f.value(&da, p).mul(Val::inexact(al)).add(f.value(&db, p).mul(Val::inexact(be))),
            &|| format!("a = {}\nb = {}\nlhs = {}", f.text(&a), f.text(&b), f.text(&lhs)),
        )?;
    }

    /// 8. Substitution: replacing an atom by a number (in the expression with its definitions
    /// expanded) and evaluating equals evaluating the unsimplified tree with the atom set to
    /// that number.
    #[test]
    fn substitution_by_a_number(
        t in tree(POOL_ALL),
        by in select(VARIABLES),
        (num, den, negative) in (1i128..=8, 1i128..=4, any::<bool>()),
        points in points(),
    ) {
        let f = Fixture::new();
        let by = atom(by.0, by.1);
        // Keep the value in the atom's domain: parameters are positive, nothing is zero.
        let num = if negative && f.table.kind(by.symbol) != SymbolKind::Parameter { -num } else { num };
        let value = Expr::rational(num, den);
        let e = f.table.expand_definitions(&t.build());
        let substituted = e.substitute(&|a| (a == by).then(|| value.clone()));
        prop_assert!(!substituted.atoms().contains(&by));
        let v = num as f64 / den as f64;
        assert_values_agree(
            "substituted vs direct", &points,
            &|p| f.value(&substituted, p), &|p| t.eval(&p.with(by, v)),
            &|| format!("{} with {:?} = {}\ngives {}", f.text(&e), by, f.text(&value), f.text(&substituted)),
        )?;
    }

    /// 8b. Substitution by an expression: replacing an atom by a (positive, so in every atom's
    /// domain) expression `g` and evaluating equals evaluating the unsimplified tree with the
    /// atom set to the value of `g`.
    #[test]
    fn substitution_by_an_expression(
        t in tree(POOL_ALL),
        by in select(VARIABLES),
        g in positive(tree(POOL_ALL)),
        points in points(),
    ) {
        let f = Fixture::new();
        let by = atom(by.0, by.1);
        let replacement = g.build();
        let e = f.table.expand_definitions(&t.build());
        let substituted = e.substitute(&|a| (a == by).then(|| replacement.clone()));
        assert_values_agree(
            "substituted vs direct", &points,
            &|p| f.value(&substituted, p), &|p| t.eval(&p.with(by, g.eval(p).v)),
            &|| format!("{} with {:?} = {}\ngives {}", f.text(&e), by, f.text(&replacement), f.text(&substituted)),
        )?;
    }

    /// 9. The LaTeX and code printers never panic and always produce balanced parentheses,
    /// brackets and braces, for generated expressions and their expansions and derivatives;
    /// C and Rust (which have no power operator) never print `^`.
    #[test]
    fn latex_and_code_printers_are_balanced(t in tree(POOL_ALL), by in select(VARIABLES)) {
        let f = Fixture::new();
        let e = t.build();
        let derived = [
            expand_or_skip!(e),
            partial(&e, atom(by.0, by.1), &f.table),
            time_derivative(&e, &f.table),
            e,
        ];
        for e in &derived {
            for (name, dialect) in [
                ("latex", &Latex as &dyn Dialect),
                ("c", &C),
                ("rust", &Rust),
                ("matlab", &Matlab),
            ] {
                let text = print(e, &f.table, dialect);
                prop_assert!(!text.is_empty());
                prop_assert!(balanced(&text), "{name}: unbalanced {text:?} for {}", f.text(e));
                if name == "c" || name == "rust" {
                    prop_assert!(!text.contains('^'), "{name}: {text:?}");
                }
            }
        }
    }
}
