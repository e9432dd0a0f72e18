//! Numbers of the expression engine: exact rationals, with a floating-point fallback.
//!
//! Everything a spec can write (`2`, `1.44`, `1.9e5`, `1/2`) is an exact rational, so `1/2`
//! stays `1/2` and `0.1 + 0.2` is exactly `3/10`. Arithmetic is checked: a result that does not
//! fit in an `i128` numerator/denominator becomes an `f64` (the only way a float enters besides
//! a literal beyond that range, `1e300`), computed from the operands' values, so the engine
//! never panics or wraps on overflow.
//!
//! Every rational is built by [`exact_ratio`], which reduces in `u128` magnitudes and refuses
//! a part equal to `i128::MIN`: that value has no negation in `i128`, and `num-rational`'s own
//! constructor and operators negate and divide without checks (`Ratio::new(1, i128::MIN)`
//! wraps to a negative denominator in a release build and panics in a debug one). With no
//! `i128::MIN` stored, negating, comparing and printing a rational cannot overflow either.

use num_rational::Ratio;
use num_traits::{One, Signed, ToPrimitive, Zero};
use std::cmp::Ordering;
use std::fmt;

/// Exact rational with `i128` numerator and denominator (in lowest terms, the denominator
/// positive, neither part `i128::MIN`: build one with `exact_ratio`).
pub(crate) type Rational = Ratio<i128>;

/// `numerator/denominator` in lowest terms with a positive denominator, or `None` when the
/// denominator is zero or a reduced part does not fit an `i128` together with its negation.
pub(crate) fn exact_ratio(numerator: i128, denominator: i128) -> Option<Rational> {
    if denominator == 0 {
        return None;
    }
    let negative = (numerator < 0) != (denominator < 0);
    let (n, d) = (numerator.unsigned_abs(), denominator.unsigned_abs());
    let common = gcd(n, d);
    // `try_from` refuses 2^127, the magnitude of i128::MIN.
    let n = i128::try_from(n / common).ok()?;
    let d = i128::try_from(d / common).ok()?;
    Some(Ratio::new_raw(if negative { -n } else { n }, d))
}

/// Greatest common divisor; `gcd(0, 0) = 1` so that dividing by it is always defined.
pub(crate) fn gcd(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    if a == 0 { 1 } else { a }
}

/// `a/b + c/d` over the least common denominator, checked.
fn checked_sum(x: &Rational, y: &Rational) -> Option<Rational> {
    let (a, b, c, d) = (*x.numer(), *x.denom(), *y.numer(), *y.denom());
    let common = i128::try_from(gcd(b.unsigned_abs(), d.unsigned_abs())).ok()?;
    let lcm = (b / common).checked_mul(d)?;
    let left = a.checked_mul(lcm / b)?;
    let right = c.checked_mul(lcm / d)?;
    exact_ratio(left.checked_add(right)?, lcm)
}

/// `(a/b)·(c/d)` with the cross cancellations first, checked.
fn checked_product(x: &Rational, y: &Rational) -> Option<Rational> {
    let (a, b, c, d) = (*x.numer(), *x.denom(), *y.numer(), *y.denom());
    let ad = i128::try_from(gcd(a.unsigned_abs(), d.unsigned_abs())).ok()?;
    let cb = i128::try_from(gcd(c.unsigned_abs(), b.unsigned_abs())).ok()?;
    exact_ratio((a / ad).checked_mul(c / cb)?, (b / cb).checked_mul(d / ad)?)
}

/// `1/x`, `None` for zero.
fn checked_reciprocal(x: &Rational) -> Option<Rational> {
    exact_ratio(*x.denom(), *x.numer())
}

/// A number in an expression.
#[derive(Clone, Copy, Debug)]
pub enum Number {
    /// Exact rational (the normal case).
    Rational(Rational),
    /// Inexact value, only after an overflow of exact arithmetic or from an explicit float.
    Float(f64),
}

// `add`, `mul`, `div` and `neg` are deliberately inherent methods, not operator traits:
// `div` is partial (`None` for a zero divisor) and all of them may fall back to a float.
#[allow(clippy::should_implement_trait)]
impl Number {
    /// The integer `n` (a float for `i128::MIN`, which has no exact negation).
    pub fn int(n: i128) -> Number {
        // n/1 is in lowest terms already: `ratio` would reduce it by a gcd of u128 divisions.
        if n == i128::MIN {
            return Number::Float(n as f64);
        }
        Number::Rational(Rational::from_integer(n))
    }

    /// The rational `num/den`, or its float value when a part does not fit (see
    /// `exact_ratio`); a zero `den` gives the float `num/0` (infinite or NaN), which the
    /// callers' finiteness checks report.
    pub fn ratio(num: i128, den: i128) -> Number {
        match exact_ratio(num, den) {
            Some(r) => Number::Rational(r),
            None => Number::Float(num as f64 / den as f64),
        }
    }

    /// Zero.
    pub fn zero() -> Number {
        Number::int(0)
    }

    /// One.
    pub fn one() -> Number {
        Number::int(1)
    }

    /// Parses a decimal literal (`12`, `1.44`, `1.9e5`, `2E-3`) exactly.
    pub fn parse_decimal(text: &str) -> Option<Number> {
        let (mantissa, exponent) = match text.find(['e', 'E']) {
            Some(i) => (&text[..i], text[i + 1..].parse::<i64>().ok()?),
            None => (text, 0),
        };
        let (int_part, frac_part) = match mantissa.find('.') {
            Some(i) => (&mantissa[..i], &mantissa[i + 1..]),
            None => (mantissa, ""),
        };
        if int_part.is_empty() && frac_part.is_empty() {
            return None;
        }
        if !int_part
            .chars()
            .chain(frac_part.chars())
            .all(|c| c.is_ascii_digit())
        {
            return None;
        }
        let exact = || -> Option<Rational> {
            let digits = format!("{int_part}{frac_part}");
            let digits = digits.trim_start_matches('0');
            let numerator: i128 = if digits.is_empty() {
                0
            } else {
                digits.parse().ok()?
            };
            let scale = exponent.checked_sub(frac_part.len() as i64)?;
            let power = 10i128.checked_pow(u32::try_from(scale.unsigned_abs()).ok()?)?;
            if scale >= 0 {
                exact_ratio(numerator.checked_mul(power)?, 1)
            } else {
                exact_ratio(numerator, power)
            }
        };
        match exact() {
            Some(r) => Some(Number::Rational(r)),
            None => text.parse::<f64>().ok().map(Number::Float),
        }
    }

    /// The value as `f64`.
    pub fn to_f64(&self) -> f64 {
        match self {
            Number::Rational(r) => {
                // Divide in f64 after a reduction so large parts keep their precision.
                r.numer().to_f64().unwrap_or(f64::NAN) / r.denom().to_f64().unwrap_or(f64::NAN)
            }
            Number::Float(f) => *f,
        }
    }

    /// True for exact zero (or a float equal to zero).
    pub fn is_zero(&self) -> bool {
        match self {
            Number::Rational(r) => r.is_zero(),
            Number::Float(f) => *f == 0.0,
        }
    }

    /// True unless an infinite or NaN float (a rational's value is always finite: an `i128`
    /// part is below `f64::MAX`, the denominator at least 1).
    fn is_finite(&self) -> bool {
        match self {
            Number::Rational(_) => true,
            Number::Float(f) => f.is_finite(),
        }
    }

    /// True for exact one.
    pub fn is_one(&self) -> bool {
        matches!(self, Number::Rational(r) if r.is_one())
    }

    /// True when negative.
    pub fn is_negative(&self) -> bool {
        match self {
            Number::Rational(r) => r.is_negative(),
            Number::Float(f) => *f < 0.0,
        }
    }

    /// The exact integer value, if this is an integer rational.
    pub fn as_integer(&self) -> Option<i128> {
        match self {
            Number::Rational(r) if r.is_integer() => Some(*r.numer()),
            _ => None,
        }
    }

    /// The exact rational, if exact.
    pub fn as_rational(&self) -> Option<Rational> {
        match self {
            Number::Rational(r) => Some(*r),
            Number::Float(_) => None,
        }
    }

    fn combine(
        self,
        other: Number,
        exact: impl Fn(&Rational, &Rational) -> Option<Rational>,
        float: impl Fn(f64, f64) -> f64,
    ) -> Number {
        if let (Number::Rational(a), Number::Rational(b)) = (self, other)
            && let Some(r) = exact(&a, &b)
        {
            return Number::Rational(r);
        }
        Number::Float(float(self.to_f64(), other.to_f64()))
    }

    /// Sum.
    #[allow(clippy::should_implement_trait)] // by value, exact where possible
    pub fn add(self, other: Number) -> Number {
        // Fast paths: most coefficients are small integers, and i128 gcds are slow.
        if let (Number::Rational(a), Number::Rational(b)) = (self, other) {
            if a.is_integer() && b.is_integer() {
                if let Some(sum) = a.numer().checked_add(*b.numer()) {
                    return Number::int(sum);
                }
            } else if b.is_zero() {
                return self;
            } else if a.is_zero() {
                return other;
            }
        }
        self.combine(other, checked_sum, |a, b| a + b)
    }

    /// Product. An exact zero times a finite float is the exact zero, so that zero stays
    /// canonical (`0·x = 0`) when a float coefficient meets a vanishing term, e.g. in a
    /// derivative.
    #[allow(clippy::should_implement_trait)] // by value, exact where possible
    pub fn mul(self, other: Number) -> Number {
        let exact_zero = |n: &Number| matches!(n, Number::Rational(r) if r.is_zero());
        if (exact_zero(&self) && other.is_finite()) || (exact_zero(&other) && self.is_finite()) {
            return Number::zero();
        }
        // Fast paths: most coefficients are small integers, and i128 gcds are slow.
        if let (Number::Rational(a), Number::Rational(b)) = (self, other) {
            if a.is_integer() && b.is_integer() {
                if let Some(product) = a.numer().checked_mul(*b.numer()) {
                    return Number::int(product);
                }
            } else if b.is_one() {
                return self;
            } else if a.is_one() {
                return other;
            }
        }
        self.combine(other, checked_product, |a, b| a * b)
    }

    /// Quotient; `None` when dividing by zero.
    #[allow(clippy::should_implement_trait)] // by value, exact where possible
    pub fn div(self, other: Number) -> Option<Number> {
        if other.is_zero() {
            return None;
        }
        Some(self.combine(
            other,
            |a, b| checked_product(a, &checked_reciprocal(b)?),
            |a, b| a / b,
        ))
    }

    /// Negation.
    #[allow(clippy::should_implement_trait)] // by value, exact where possible
    pub fn neg(self) -> Number {
        self.mul(Number::int(-1))
    }

    /// Integer power; `None` for `0^negative`.
    pub fn powi(self, exponent: i128) -> Option<Number> {
        if self.is_zero() && exponent < 0 {
            return None;
        }
        if let Number::Rational(r) = self {
            let exact = || -> Option<Rational> {
                let e = u32::try_from(exponent.unsigned_abs()).ok()?;
                let num = r.numer().checked_pow(e)?;
                let den = r.denom().checked_pow(e)?;
                if exponent >= 0 {
                    exact_ratio(num, den)
                } else {
                    exact_ratio(den, num)
                }
            };
            if let Some(p) = exact() {
                return Some(Number::Rational(p));
            }
        }
        Some(Number::Float(self.to_f64().powf(exponent as f64)))
    }

    /// `self^(p/q)` when the result is an exact rational (e.g. `4^(1/2) = 2`).
    pub fn exact_root_power(self, exponent: Rational) -> Option<Number> {
        let base = self.as_rational()?;
        if base.is_negative() {
            return None;
        }
        let q = u32::try_from(*exponent.denom()).ok()?;
        let root = |n: i128| -> Option<i128> {
            let guess = (n as f64).powf(1.0 / q as f64).round() as i128;
            (guess.max(0)..=guess.saturating_add(1))
                .find(|g| g.checked_pow(q) == Some(n))
                .or_else(|| (guess - 1..guess).find(|g| *g >= 0 && g.checked_pow(q) == Some(n)))
        };
        let r = exact_ratio(root(*base.numer())?, root(*base.denom())?)?;
        match Number::Rational(r).powi(*exponent.numer())? {
            exact @ Number::Rational(_) => Some(exact),
            Number::Float(_) => None,
        }
    }

    fn rank(&self) -> u8 {
        match self {
            Number::Rational(_) => 0,
            Number::Float(_) => 1,
        }
    }
}

impl PartialEq for Number {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Number {}

impl PartialOrd for Number {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A total order (rationals before floats, then by value) used for canonical sorting.
impl Ord for Number {
    fn cmp(&self, other: &Self) -> Ordering {
        match (self, other) {
            (Number::Rational(a), Number::Rational(b)) => a.cmp(b),
            (Number::Float(a), Number::Float(b)) => a.total_cmp(b),
            _ => self.rank().cmp(&other.rank()),
        }
    }
}

impl std::hash::Hash for Number {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        match self {
            Number::Rational(r) => {
                0u8.hash(state);
                r.hash(state)
            }
            Number::Float(f) => {
                1u8.hash(state);
                f.to_bits().hash(state)
            }
        }
    }
}

/// Plain text: `3`, `-1/2`, or a float in shortest round-trip form.
impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Number::Rational(r) if r.is_integer() => write!(f, "{}", r.numer()),
            Number::Rational(r) => write!(f, "{}/{}", r.numer(), r.denom()),
            Number::Float(x) => write!(f, "{x:?}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_exact() {
        assert_eq!(Number::parse_decimal("1.44"), Some(Number::ratio(36, 25)));
        assert_eq!(Number::parse_decimal("1.9e5"), Some(Number::int(190_000)));
        assert_eq!(Number::parse_decimal("2E-3"), Some(Number::ratio(1, 500)));
        assert_eq!(Number::parse_decimal(".5"), Some(Number::ratio(1, 2)));
        assert_eq!(Number::parse_decimal("007"), Some(Number::int(7)));
        assert_eq!(Number::parse_decimal("0.000"), Some(Number::int(0)));
        assert_eq!(Number::parse_decimal("."), None);
        assert_eq!(Number::parse_decimal("1x"), None);
    }

    #[test]
    fn huge_literals_fall_back_to_float() {
        assert_eq!(Number::parse_decimal("1e300"), Some(Number::Float(1e300)));
        assert_eq!(Number::parse_decimal("1e-300"), Some(Number::Float(1e-300)));
    }

    #[test]
    fn overflow_becomes_float_not_panic() {
        let big = Number::int(i128::MAX / 2);
        assert!(matches!(big.mul(Number::int(4)), Number::Float(_)));
        assert!(matches!(Number::int(10).powi(100), Some(Number::Float(_))));
    }

    #[test]
    fn i128_min_is_never_stored() {
        // (-2)^-127 = 1/(-2^127): the denominator's magnitude has no positive i128.
        assert_eq!(exact_ratio(1, i128::MIN), None);
        assert_eq!(
            exact_ratio(i128::MIN, 2),
            Some(Rational::new(-(1 << 126), 1))
        );
        let tiny = Number::int(-2).powi(-127).unwrap();
        assert_eq!(tiny, Number::Float(-(2f64.powi(-127))));
        // 1e38·(−2)^−127 = −0.5877…, so 1 + that is 0.4123… (a wrapped sign gives 1.5877).
        let sum = Number::one().add(Number::int(10i128.pow(38)).mul(tiny));
        assert!((sum.to_f64() - (1.0 - 1e38 / 2f64.powi(127))).abs() < 1e-15);
        assert!(matches!(Number::int(i128::MIN), Number::Float(_)));
        // Sums and products whose exact result is -2^127 fall back instead of storing it.
        let half_min = Number::int(-(1 << 126));
        assert!(matches!(half_min.add(half_min), Number::Float(_)));
        assert!(matches!(half_min.mul(Number::int(2)), Number::Float(_)));
        let third = Number::ratio(-(1 << 126), 3);
        assert!(matches!(third.add(third), Number::Float(_)));
        assert!(matches!(third.mul(Number::ratio(6, 1)), Number::Float(_)));
        assert_eq!(
            Number::one().div(Number::ratio(1, i128::MAX)),
            Some(Number::int(i128::MAX))
        );
        assert!(Number::ratio(1, 0).to_f64().is_infinite());
    }

    #[test]
    fn exact_roots() {
        let half = Rational::new(1, 2);
        assert_eq!(Number::int(4).exact_root_power(half), Some(Number::int(2)));
        assert_eq!(
            Number::ratio(9, 4).exact_root_power(half),
            Some(Number::ratio(3, 2))
        );
        assert_eq!(Number::int(2).exact_root_power(half), None);
        assert_eq!(
            Number::int(8).exact_root_power(Rational::new(-2, 3)),
            Some(Number::ratio(1, 4))
        );
    }

    #[test]
    fn display() {
        assert_eq!(Number::ratio(-1, 2).to_string(), "-1/2");
        assert_eq!(Number::int(7).to_string(), "7");
    }
}
