//! Unit tests of the expression engine through its public API: parser, canonical form,
//! differentiation, expansion and the printers. Each test reads as an identity.

use ridegen::expr::*;

struct Fixture {
    table: SymbolTable,
}

impl Fixture {
    fn new() -> Fixture {
        let mut table = SymbolTable::new();
        for p in ["k", "m", "c", "a", "b", "w1", "L1"] {
            table.declare(p, SymbolKind::Parameter).unwrap();
        }
        for q in ["x", "y", "phi", "theta", "z_u_RL"] {
            table.declare(q, SymbolKind::Coordinate).unwrap();
        }
        table.declare("u", SymbolKind::Control).unwrap();
        table.declare("d", SymbolKind::Disturbance).unwrap();
        let z1 = table.declare("z1", SymbolKind::Definition).unwrap();
        let body = parse("x - z_u_RL + w1*phi - L1*theta", &table).unwrap();
        table.define(z1, body).unwrap();
        Fixture { table }
    }
    fn e(&self, text: &str) -> Expr {
        parse(text, &self.table).unwrap_or_else(|err| panic!("{text}: {err}"))
    }
    fn text(&self, text: &str) -> String {
        print(&self.e(text), &self.table, &Text)
    }
    fn atom(&self, name: &str, order: u8) -> Atom {
        Atom {
            symbol: self.table.lookup(name).unwrap(),
            order,
        }
    }
    fn d(&self, text: &str, by: &str) -> Expr {
        partial(&self.e(text), self.atom(by, 0), &self.table)
    }
}

#[test]
fn parser_reads_numbers_exactly() {
    let f = Fixture::new();
    assert_eq!(f.e("1.44"), Expr::rational(36, 25));
    assert_eq!(f.e("1.9e5"), Expr::int(190000));
    assert_eq!(f.e("2E-3"), Expr::rational(1, 500));
    assert_eq!(f.e("1/2"), Expr::rational(1, 2));
    assert_eq!(f.e("0.1 + 0.2"), Expr::rational(3, 10));
}

#[test]
fn parser_precedence() {
    let f = Fixture::new();
    assert_eq!(f.e("-x^2"), -(f.e("x").powi(2)));
    assert_eq!(f.e("2^3^2"), Expr::int(512));
    assert_eq!(f.e("a - b - x"), f.e("a + (-b) + (-x)"));
    assert_eq!(f.e("a/b/x"), f.e("a/(b*x)"));
    assert_eq!(f.e("x^-1"), f.e("1/x"));
    assert_eq!(f.e("--x"), f.e("x"));
    assert_eq!(f.e("sqrt(x)"), f.e("x^(1/2)"));
}

#[test]
fn parser_derivatives() {
    let f = Fixture::new();
    assert_eq!(f.e("der(x)"), Expr::atom(f.atom("x", 1)));
    assert_eq!(f.e("der(x, 2)"), Expr::atom(f.atom("x", 2)));
    assert_eq!(f.e("der(der(x))"), f.e("der(x, 2)"));
    assert_eq!(f.e("der(k*x)"), f.e("k*der(x)"));
    assert_eq!(f.e("der(k)"), Expr::zero());
    assert_eq!(f.e("der(sin(x))"), f.e("cos(x)*der(x)"));
    assert_eq!(f.e("der(z1)"), Expr::atom(f.atom("z1", 1)));
}

#[test]
fn parser_errors_point_at_the_character() {
    let f = Fixture::new();
    let err = |t: &str| parse(t, &f.table).unwrap_err();
    assert_eq!(err("x + kk").position, 4);
    assert!(
        err("x + kk").message.contains("did you mean `k`"),
        "{}",
        err("x + kk").message
    );
    assert_eq!(err("x + ").position, 4);
    assert_eq!(err("(x").position, 2);
    assert_eq!(err("x)").position, 1);
    assert_eq!(err("x $ y").position, 2);
    assert_eq!(err("foo(x)").position, 0);
    assert!(err("foo(x)").message.contains("unknown function"));
    assert!(err("der(x, 0)").message.contains("order"));
    assert!(err("x / 0").message.contains("division by zero"));
    assert!(err("").message.contains("empty"));
    assert!(err("sin").message.contains("function"));
    let deep = "(".repeat(500) + "x" + &")".repeat(500);
    assert!(err(&deep).message.contains("nested deeper"));
}

#[test]
fn canonical_form_is_order_independent() {
    let f = Fixture::new();
    assert_eq!(f.e("x*k + a"), f.e("a + k*x"));
    assert_eq!(f.e("x*y*x"), f.e("y*x^2"));
    assert_eq!(f.e("(x+y) - (y+x)"), Expr::zero());
    assert_eq!(f.e("2*(x + y)"), f.e("2*x + 2*y"));
    assert_eq!(f.text("x*k + a"), f.text("a + k*x"));
}

#[test]
fn text_printer() {
    let f = Fixture::new();
    assert_eq!(f.text("1/2*m*der(x)^2"), "m*der(x)^2/2");
    assert_eq!(f.text("k*x - c*der(x, 2)"), "k*x - c*der(x, 2)");
    assert_eq!(f.text("-x"), "-x");
    assert_eq!(f.text("a/(b*x)"), "a/(b*x)");
    assert_eq!(f.text("(x + y)^2"), "(x + y)^2");
    assert_eq!(f.text("sqrt(x + 1)"), "sqrt(x + 1)");
    assert_eq!(f.text("x^(1/3)"), "x^(1/3)");
    assert_eq!(f.text("x^y"), "x^y");
    assert_eq!(f.text("3/2"), "3/2");
    assert_eq!(f.text("sin(x)^2"), "sin(x)^2");
    assert_eq!(f.text("2 - x"), "-x + 2");
}

#[test]
fn latex_printer() {
    let f = Fixture::new();
    let latex = |t: &str| print(&f.e(t), &f.table, &Latex);
    assert_eq!(latex("1/2*m*der(x)^2"), "\\frac{m {\\dot{x}}^{2}}{2}");
    assert_eq!(latex("der(z_u_RL, 2)"), "\\ddot{z}_{u,RL}");
    assert_eq!(latex("w1*phi"), "w_{1} \\phi");
    assert_eq!(latex("sqrt(x)"), "\\sqrt{x}");
    assert_eq!(latex("sin(theta)"), "\\sin\\left(\\theta\\right)");
}

#[test]
fn code_printers() {
    let f = Fixture::new();
    let c = |t: &str| print(&f.e(t), &f.table, &C);
    assert_eq!(c("1/2*m*der(x)^2"), "0.5*m*x_dot*x_dot");
    assert_eq!(c("x^5 + ln(x)"), "pow(x, 5.0) + log(x)");
    assert_eq!(c("a/(b*x)"), "a/(b*x)");
    let rust = |t: &str| print(&f.e(t), &f.table, &Rust);
    assert_eq!(rust("x^5 + sin(x)"), "x.powi(5) + f64::sin(x)");
    // A function of a number: a method call on a float literal would not compile.
    assert_eq!(rust("cos(1/8)*x"), "f64::cos(0.125)*x");
    assert_eq!(rust("2*x"), "2.0*x");
    let matlab = |t: &str| print(&f.e(t), &f.table, &Matlab);
    assert_eq!(matlab("x^5/4"), "0.25*x^5");
}

#[test]
fn derivative_rules() {
    let f = Fixture::new();
    assert_eq!(f.d("k*x^2/2", "x"), f.e("k*x"));
    assert_eq!(f.d("x*y", "x"), f.e("y"));
    assert_eq!(f.d("sin(x)", "x"), f.e("cos(x)"));
    assert_eq!(f.d("cos(x)", "x"), f.e("-sin(x)"));
    assert_eq!(f.d("tan(x)", "x"), f.e("cos(x)^-2"));
    assert_eq!(f.d("exp(a*x)", "x"), f.e("a*exp(a*x)"));
    assert_eq!(f.d("ln(x)", "x"), f.e("1/x"));
    assert_eq!(f.d("sqrt(x)", "x"), f.e("1/(2*sqrt(x))"));
    assert_eq!(f.d("x^y", "y"), f.e("x^y*ln(x)"));
    assert_eq!(f.d("k*x", "y"), Expr::zero());
    assert_eq!(f.d("m*der(x)^2/2", "x"), Expr::zero());
    let by_velocity = partial(&f.e("m*der(x)^2/2"), f.atom("x", 1), &f.table);
    assert_eq!(by_velocity, f.e("m*der(x)"));
}

#[test]
fn definitions_stay_folded_through_the_chain_rule() {
    let f = Fixture::new();
    assert_eq!(f.d("k*z1^2/2", "phi"), f.e("k*w1*z1"));
    assert_eq!(f.d("k*z1^2/2", "theta"), f.e("-k*L1*z1"));
    let damper = partial(&f.e("c*der(z1)^2/2"), f.atom("phi", 1), &f.table);
    assert_eq!(damper, f.e("c*w1*der(z1)"));
    assert_eq!(
        f.table.expand_definitions(&f.e("der(z1)")),
        f.e("der(x) - der(z_u_RL) + w1*der(phi) - L1*der(theta)")
    );
}

#[test]
fn expansion() {
    let f = Fixture::new();
    assert_eq!(f.e("(x + y)^2").expand().unwrap(), f.e("x^2 + 2*x*y + y^2"));
    assert_eq!(f.e("(x + 1)*(x - 1)").expand().unwrap(), f.e("x^2 - 1"));
    assert_eq!(f.e("a*(x + y) - a*x").expand().unwrap(), f.e("a*y"));
    assert_eq!(
        f.e("sin((x + 1)^2)").expand().unwrap(),
        f.e("sin(x^2 + 2*x + 1)")
    );
}

#[test]
fn linear_coefficient_extraction() {
    let f = Fixture::new();
    let atoms = [
        f.atom("x", 2),
        f.atom("x", 1),
        f.atom("x", 0),
        f.atom("u", 0),
    ];
    let form = linear_coefficients(
        &f.e("m*der(x,2) + c*der(x) + k*(x - d) - u + a"),
        &atoms,
        &f.table,
    )
    .unwrap();
    assert_eq!(
        form.coefficients,
        vec![f.e("m"), f.e("c"), f.e("k"), f.e("-1")]
    );
    assert_eq!(form.remainder, f.e("a - k*d"));
    assert!(linear_coefficients(&f.e("x*der(x)"), &atoms, &f.table).is_err());
    assert!(linear_coefficients(&f.e("sin(x)"), &atoms, &f.table).is_err());
    assert!(linear_coefficients(&f.e("x^2"), &atoms, &f.table).is_err());
}

#[test]
fn evaluation() {
    let f = Fixture::new();
    let value = |a: Atom| (a.symbol.0 + 1) as f64 * 0.5 + a.order as f64;
    let e = f.e("k*x^2/2 + sin(a)*sqrt(b) - 1/m");
    let (k, x, a, b, m): (f64, f64, f64, f64, f64) = (0.5, value(f.atom("x", 0)), 2.0, 2.5, 1.0);
    let expected = k * x * x / 2.0 + f64::sin(a) * b.sqrt() - 1.0 / m;
    assert!((e.eval(&value) - expected).abs() < 1e-12);
}

#[test]
fn circular_definitions_are_rejected() {
    let mut table = SymbolTable::new();
    let x = table.declare("x", SymbolKind::Coordinate).unwrap();
    let p = table.declare("p", SymbolKind::Definition).unwrap();
    let q = table.declare("q", SymbolKind::Definition).unwrap();
    table.define(p, Expr::symbol(q) + Expr::symbol(x)).unwrap();
    let err = table.define(q, Expr::int(2) * Expr::symbol(p)).unwrap_err();
    assert_eq!(
        err,
        SymbolError::Circular(vec!["q".into(), "p".into(), "q".into()])
    );
    assert!(table.body(q).is_none());
}

#[test]
fn out_of_range_numbers_are_rejected() {
    let f = Fixture::new();
    let err = parse("x + 1e400", &f.table).unwrap_err();
    assert_eq!(err.position, 4);
    assert!(err.message.contains("out of range"), "{}", err.message);
}

#[test]
fn overflowing_constants_are_rejected() {
    // Found by fuzzing: 7^(276^2777) folds to an infinite double.
    let f = Fixture::new();
    let err = parse("k*7^276 ^2777", &f.table).unwrap_err();
    assert!(err.message.contains("overflows"), "{}", err.message);
    assert!(parse("1e300*1e300", &f.table).is_err());
}

// Minimal cases of engine bugs found by the property tests in `tests/it/expr_properties.rs`.

#[test]
fn coefficient_over_a_lone_sum_prints_back_to_itself() {
    // `(1/2)·(k^2 + 1)^-1` printed as `1/(2*(k^2 + 1))`, which reads back distributed, as
    // `(2*k^2 + 2)^-1`: a different canonical form.
    let f = Fixture::new();
    let sum = f.e("k^2 + 1");
    let e = sum.powi(-1).scale(Number::ratio(1, 2));
    assert_eq!(print(&e, &f.table, &Text), "1/2/(k^2 + 1)");
    assert_eq!(f.e(&print(&e, &f.table, &Text)), e);
    let e = f.e("x").scale(Number::ratio(-3, 2)) / &sum;
    assert_eq!(f.e(&print(&e, &f.table, &Text)), e);
    // Other quotients keep their form.
    assert_eq!(f.text("x/(2*k)"), "x/(2*k)");
    assert_eq!(f.text("x/(k^2 + 1)"), "x/(k^2 + 1)");
}

#[test]
fn leading_minus_negates_the_whole_product() {
    // `-((k - 1)·(k^2 + 1)^-1)` printed as `-(k - 1)/(k^2 + 1)`, which was read as
    // `(-(k - 1))/(k^2 + 1)` = `(1 - k)/(k^2 + 1)`: a different canonical form.
    let f = Fixture::new();
    let e = -(f.e("k - 1") / f.e("k^2 + 1"));
    assert_eq!(print(&e, &f.table, &Text), "-(k - 1)/(k^2 + 1)");
    assert_eq!(f.e("-(k - 1)/(k^2 + 1)"), e);
    assert_eq!(f.e("-(x + 1)*y"), -(f.e("(x + 1)*y")));
    assert_eq!(f.e("-x*y"), -(f.e("x*y")));
    assert_eq!(f.e("-x^2"), -(f.e("x^2")));
    assert_eq!(f.e("x*-y"), -(f.e("x*y")));
}

#[test]
fn a_float_times_exact_zero_is_exact_zero() {
    // The time derivative of a constant term with a float coefficient (after an exact
    // overflow, e.g. 6^64) was the float `0.0`, not the canonical zero.
    let f = Fixture::new();
    assert_eq!(Number::Float(2.5).mul(Number::zero()), Number::zero());
    assert_eq!(Number::zero().mul(Number::Float(2.5)), Number::zero());
    let big = Expr::int(6).powi(64);
    assert!(matches!(big.as_number(), Some(Number::Float(_))));
    let e = &big * Expr::int(2).sqrt();
    assert_eq!(time_derivative(&e, &f.table), Expr::zero());
    let e = &e + f.e("x");
    assert_eq!(time_derivative(&e, &f.table), f.e("der(x)"));
}

#[test]
fn expansion_multiplies_out_sums_that_merged_powers_bring_back() {
    // `√s·√s = s` inside the multiplication of two terms left the sum `s = x + 1` as a factor:
    // `(k*sqrt(x + 1) + 1)^2` expanded to `k^2*(x + 1) + ...`.
    let f = Fixture::new();
    let expanded = f.e("(k*sqrt(x + 1) + 1)^2").expand().unwrap();
    assert_eq!(expanded, f.e("k^2*x + k^2 + 2*k*sqrt(x + 1) + 1"));
    assert_eq!(expanded.expand().unwrap(), expanded);
}

#[test]
fn expansion_multiplies_out_a_product_that_merges_into_a_scaled_sum_power() {
    // Found by property 4b in a soak run: `s^(3/2)·s^(3/2)` with s = k² + 4/3 is s³, whose
    // canonical form pulls the content out, (3k² + 4)³/27: a scaled term, not a product, and
    // expansion left it as it was.
    let f = Fixture::new();
    let expanded = f.e("((k^2 + 4/3)^(3/2) - 1)^2").expand().unwrap();
    assert_eq!(
        expanded,
        f.e("k^6 + 4*k^4 + 16/3*k^2 + 64/27 - 2*(k^2 + 4/3)^(3/2) + 1")
    );
    assert_eq!(expanded.expand().unwrap(), expanded);
    let under_a_symbolic_power = f.e("(((k^2 + 4/3)^(3/2) - 1)^2 + 1)^k").expand().unwrap();
    assert_eq!(
        under_a_symbolic_power.expand().unwrap(),
        under_a_symbolic_power
    );
}

/// Found by the fuzzer (`parse_expression`, a timeout): a sum with fractional powers raised to
/// 4.02·10¹³. Expansion stops at its work budget, and quickly.
#[test]
fn a_huge_power_of_a_sum_with_fractional_powers_stops_at_the_work_budget() {
    let f = Fixture::new();
    let e = f.e("-00-(x-00-(x)^.0200000000000-00-(x)^.00)^40200000000000-00-(x)^.0004");
    let started = std::time::Instant::now();
    assert_eq!(e.expand(), Err(Overgrown::Work));
    // The budget is about half a second of products; 10 s is libFuzzer's timeout.
    assert!(started.elapsed().as_secs() < 10, "{:?}", started.elapsed());
}
