//! Parser of the expression language used in spec strings.
//!
//! ```text
//! sum     := "-"? product (("+" | "-") product)*   -a*b is -(a*b)
//! product := unary (("*" | "/") unary)*
//! unary   := ("-" | "+") unary | power
//! power   := primary ("^" unary)?          right-associative; -x^2 is -(x^2)
//! primary := number | name | name "(" args ")" | "(" sum ")"
//! ```
//!
//! Numbers are decimal (`2`, `1.44`, `.5`, `1.9e5`) and exact. Functions: `sin cos tan exp ln
//! sqrt`, and `der(e)` / `der(e, n)` for the first / n-th time derivative. Every name must be in
//! the symbol table; errors carry the character position so a spec error can point at it.

use super::Expr;
use super::calculus::nth_time_derivative;
use super::node::Func;
use super::number::Number;
use super::symbols::SymbolTable;

/// Deepest nesting of parentheses and operators the parser accepts.
pub(crate) const MAX_DEPTH: usize = 200;

/// A parse error at a character position of the input.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message} (at character {})", position + 1)]
pub struct ParseError {
    /// Index of the offending character (0-based, in characters).
    pub position: usize,
    /// What is wrong and what was expected.
    pub message: String,
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Number(Number),
    Name(String),
    Op(char),
    End,
}

struct Lexer {
    tokens: Vec<(Token, usize)>,
}

fn lex(text: &str) -> Result<Lexer, ParseError> {
    let chars: Vec<char> = text.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit()))
        {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    i = j;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let literal: String = chars[start..i].iter().collect();
            let number = Number::parse_decimal(&literal).ok_or_else(|| ParseError {
                position: start,
                message: format!("malformed number `{literal}`"),
            })?;
            if !number.to_f64().is_finite() {
                return Err(ParseError {
                    position: start,
                    message: format!(
                        "the number `{literal}` is out of range; expected a finite value"
                    ),
                });
            }
            tokens.push((Token::Number(number), start));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            tokens.push((Token::Name(chars[start..i].iter().collect()), start));
        } else if "+-*/^(),".contains(c) {
            tokens.push((Token::Op(c), i));
            i += 1;
        } else {
            return Err(ParseError {
                position: i,
                message: format!(
                    "unexpected character `{c}`; expected a number, a name, an operator (+ - * / ^) or parentheses"
                ),
            });
        }
    }
    tokens.push((Token::End, chars.len()));
    Ok(Lexer { tokens })
}

struct Parser<'a> {
    tokens: Vec<(Token, usize)>,
    at: usize,
    depth: usize,
    table: &'a SymbolTable,
}

/// Parses `text` into a canonical expression over the symbols of `table`.
pub fn parse(text: &str, table: &SymbolTable) -> Result<Expr, ParseError> {
    let lexer = lex(text)?;
    let mut parser = Parser {
        tokens: lexer.tokens,
        at: 0,
        depth: 0,
        table,
    };
    if parser.peek() == &Token::End {
        return Err(ParseError {
            position: 0,
            message: "empty expression; expected an expression".into(),
        });
    }
    let e = parser.sum()?;
    match parser.peek() {
        Token::End if has_non_finite_number(&e) => Err(ParseError {
            position: 0,
            message: "a constant in the expression overflows (its value is not a finite double); \
                      expected numbers of a physical size"
                .into(),
        }),
        Token::End => Ok(e),
        Token::Op(')') => Err(parser.error("unmatched `)`")),
        _ => Err(parser.error("expected an operator (+ - * / ^) or the end of the expression")),
    }
}

impl Parser<'_> {
    fn peek(&self) -> &Token {
        &self.tokens[self.at].0
    }

    fn position(&self) -> usize {
        self.tokens[self.at].1
    }

    fn advance(&mut self) -> Token {
        let token = self.tokens[self.at].0.clone();
        if self.at + 1 < self.tokens.len() {
            self.at += 1;
        }
        token
    }

    fn error(&self, message: &str) -> ParseError {
        let found = match self.peek() {
            Token::Number(n) => format!("number `{n}`"),
            Token::Name(n) => format!("`{n}`"),
            Token::Op(c) => format!("`{c}`"),
            Token::End => "the end of the expression".into(),
        };
        ParseError {
            position: self.position(),
            message: format!("{message}, found {found}"),
        }
    }

    fn expect(&mut self, op: char, what: &str) -> Result<(), ParseError> {
        if self.peek() == &Token::Op(op) {
            self.advance();
            Ok(())
        } else {
            Err(self.error(&format!("expected `{op}` {what}")))
        }
    }

    fn nested<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, ParseError>,
    ) -> Result<T, ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ParseError {
                position: self.position(),
                message: format!("expression nested deeper than {MAX_DEPTH} levels"),
            });
        }
        let result = f(self);
        self.depth -= 1;
        result
    }

    fn sum(&mut self) -> Result<Expr, ParseError> {
        self.nested(|p| {
            // A leading minus negates the whole first product, like a binary minus does:
            // `-a*b` is `-(a*b)`. (Read as `(-a)*b`, a sum `a` would take the sign inside:
            // `-(k - 1)*y` would become `(1 - k)*y`, not the canonical `-((k - 1)*y)` that
            // the printer wrote.)
            let first = if p.peek() == &Token::Op('-') {
                p.advance();
                -p.product()?
            } else {
                p.product()?
            };
            let mut terms = vec![first];
            loop {
                match p.peek() {
                    Token::Op('+') => {
                        p.advance();
                        terms.push(p.product()?);
                    }
                    Token::Op('-') => {
                        p.advance();
                        terms.push(-p.product()?);
                    }
                    _ => return Ok(Expr::sum(terms)),
                }
            }
        })
    }

    fn product(&mut self) -> Result<Expr, ParseError> {
        let mut factors = vec![self.unary()?];
        loop {
            match self.peek() {
                Token::Op('*') => {
                    self.advance();
                    factors.push(self.unary()?);
                }
                Token::Op('/') => {
                    self.advance();
                    let position = self.position();
                    let divisor = self.unary()?;
                    if divisor.is_zero() {
                        return Err(ParseError {
                            position,
                            message: "division by zero".into(),
                        });
                    }
                    factors.push(divisor.powi(-1));
                }
                _ => return Ok(Expr::product(factors)),
            }
        }
    }

    fn unary(&mut self) -> Result<Expr, ParseError> {
        self.nested(|p| match p.peek() {
            Token::Op('-') => {
                p.advance();
                Ok(-p.unary()?)
            }
            Token::Op('+') => {
                p.advance();
                p.unary()
            }
            _ => p.power(),
        })
    }

    fn power(&mut self) -> Result<Expr, ParseError> {
        let base = self.primary()?;
        if self.peek() != &Token::Op('^') {
            return Ok(base);
        }
        self.advance();
        let position = self.position();
        let exponent = self.unary()?;
        if base.is_zero() && exponent.as_number().is_some_and(|n| n.is_negative()) {
            return Err(ParseError {
                position,
                message: "zero raised to a negative power".into(),
            });
        }
        Ok(base.pow(&exponent))
    }

    fn primary(&mut self) -> Result<Expr, ParseError> {
        let position = self.position();
        let before = self.at;
        match self.advance() {
            Token::Number(n) => Ok(Expr::num(n)),
            Token::Op('(') => {
                let inner = self.sum()?;
                self.expect(')', "to close `(`")?;
                Ok(inner)
            }
            Token::Name(name) => {
                if self.peek() == &Token::Op('(') {
                    self.advance();
                    self.call(&name, position)
                } else {
                    self.name(&name, position)
                }
            }
            _ => {
                self.at = before;
                Err(self.error("expected a number, a name or `(`"))
            }
        }
    }

    fn name(&self, name: &str, position: usize) -> Result<Expr, ParseError> {
        if let Some(symbol) = self.table.lookup(name) {
            return Ok(Expr::symbol(symbol));
        }
        let mut message = if is_function_name(name) {
            format!("`{name}` is a function; expected `{name}(...)`")
        } else {
            format!("unknown symbol `{name}`")
        };
        if let Some(suggestion) = self.table.closest_name(name) {
            message.push_str(&format!("; did you mean `{suggestion}`?"));
        }
        Err(ParseError { position, message })
    }

    fn call(&mut self, name: &str, position: usize) -> Result<Expr, ParseError> {
        let argument = self.sum()?;
        if name == "der" {
            let mut order = 1u8;
            if self.peek() == &Token::Op(',') {
                self.advance();
                let order_position = self.position();
                order = match self.advance() {
                    Token::Number(n) => n
                        .as_integer()
                        .and_then(|k| u8::try_from(k).ok())
                        .filter(|k| (1..=8).contains(k)),
                    _ => None,
                }
                .ok_or(ParseError {
                    position: order_position,
                    message: "the order of `der` must be an integer from 1 to 8".into(),
                })?;
            }
            self.expect(')', "to close `der(`")?;
            return Ok(nth_time_derivative(&argument, order, self.table));
        }
        self.expect(')', &format!("to close `{name}(`"))?;
        if name == "sqrt" {
            return Ok(argument.sqrt());
        }
        match Func::from_name(name) {
            Some(f) => Ok(argument.apply(f)),
            None => Err(ParseError {
                position,
                message: format!(
                    "unknown function `{name}`; expected one of sin, cos, tan, exp, ln, sqrt, der"
                ),
            }),
        }
    }
}

/// Whether a number in `e` is infinite or NaN (constant folding can overflow: `7^276^2777`).
fn has_non_finite_number(e: &Expr) -> bool {
    use super::node::Node;
    match e.node() {
        Node::Num(n) => !n.to_f64().is_finite(),
        Node::Atom(_) => false,
        Node::Mul(factors) => factors
            .iter()
            .any(|(b, x)| has_non_finite_number(b) || has_non_finite_number(x)),
        Node::Func(_, arg) => has_non_finite_number(arg),
        Node::Add(terms, c) => {
            !c.to_f64().is_finite()
                || terms
                    .iter()
                    .any(|(t, k)| !k.to_f64().is_finite() || has_non_finite_number(t))
        }
    }
}

/// Whether `name` is a function of the expression language (and so cannot name a symbol).
pub(crate) fn is_function_name(name: &str) -> bool {
    matches!(name, "sin" | "cos" | "tan" | "exp" | "ln" | "sqrt" | "der")
}
