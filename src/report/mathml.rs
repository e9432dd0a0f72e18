//! LaTeX → MathML for the subset that ridegen's LaTeX printer ([`Latex`](crate::expr::Latex))
//! emits, so the report shows equations with no script and no network (browsers render
//! MathML Core natively).
//!
//! The subset: letters (one `<mi>` each, italic), numbers, operators, groups `{…}`,
//! sub- and superscripts `_` `^`, `\frac{a}{b}`, `\sqrt{a}`, `\dot` `\ddot` `\dddot`,
//! `\left(` `\right)`, `\cdot`, `\mathrm{…}`, Greek letters (`\phi`, `\Gamma`, …), the
//! functions `\sin` `\cos` `\tan` `\exp` `\ln`, and the spaces `\,` `\;` `\quad`.

use crate::escape::html_text;

/// A LaTeX string outside the subset.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MathError {
    /// A command the converter does not know.
    #[error("unknown LaTeX command `\\{command}` at byte {at} of `{latex}`")]
    UnknownCommand {
        /// The command, without the backslash.
        command: String,
        /// Byte offset.
        at: usize,
        /// The whole input.
        latex: String,
    },
    /// Unbalanced braces or a missing argument.
    #[error("malformed LaTeX at byte {at} of `{latex}`: {message}")]
    Malformed {
        /// Byte offset.
        at: usize,
        /// What is wrong.
        message: String,
        /// The whole input.
        latex: String,
    },
}

const GREEK: [(&str, char); 40] = [
    ("alpha", 'α'),
    ("beta", 'β'),
    ("gamma", 'γ'),
    ("delta", 'δ'),
    ("epsilon", 'ϵ'),
    ("varepsilon", 'ε'),
    ("zeta", 'ζ'),
    ("eta", 'η'),
    ("theta", 'θ'),
    ("vartheta", 'ϑ'),
    ("iota", 'ι'),
    ("kappa", 'κ'),
    ("lambda", 'λ'),
    ("mu", 'μ'),
    ("nu", 'ν'),
    ("xi", 'ξ'),
    ("pi", 'π'),
    ("rho", 'ρ'),
    ("sigma", 'σ'),
    ("tau", 'τ'),
    ("upsilon", 'υ'),
    ("phi", 'ϕ'),
    ("varphi", 'φ'),
    ("chi", 'χ'),
    ("psi", 'ψ'),
    ("omega", 'ω'),
    ("Gamma", 'Γ'),
    ("Delta", 'Δ'),
    ("Theta", 'Θ'),
    ("Lambda", 'Λ'),
    ("Xi", 'Ξ'),
    ("Pi", 'Π'),
    ("Sigma", 'Σ'),
    ("Upsilon", 'Υ'),
    ("Phi", 'Φ'),
    ("Psi", 'Ψ'),
    ("Omega", 'Ω'),
    ("infty", '∞'),
    ("partial", '∂'),
    ("nabla", '∇'),
];

const FUNCTIONS: [&str; 8] = ["sin", "cos", "tan", "exp", "ln", "log", "sinh", "cosh"];

/// Converts LaTeX to a `<math>` element (display style if `display`).
pub fn latex_to_mathml(latex: &str, display: bool) -> Result<String, MathError> {
    let mut parser = LatexParser {
        text: latex,
        position: 0,
    };
    let body = parser.sequence(false)?;
    if parser.position < latex.len() {
        return Err(parser.malformed("unexpected `}`"));
    }
    let display = if display { " display=\"block\"" } else { "" };
    Ok(format!(
        "<math xmlns=\"http://www.w3.org/1998/Math/MathML\"{display}><mrow>{body}</mrow></math>"
    ))
}

struct LatexParser<'a> {
    text: &'a str,
    position: usize,
}

impl LatexParser<'_> {
    fn peek(&self) -> Option<char> {
        self.text[self.position..].chars().next()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.position += c.len_utf8();
        Some(c)
    }

    fn malformed(&self, message: &str) -> MathError {
        MathError::Malformed {
            at: self.position,
            message: message.into(),
            latex: self.text.into(),
        }
    }

    fn skip_spaces(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.bump();
        }
    }

    /// Items up to the end (or a closing brace, left unconsumed, if `in_group`).
    fn sequence(&mut self, in_group: bool) -> Result<String, MathError> {
        let mut out = String::new();
        loop {
            self.skip_spaces();
            match self.peek() {
                None => {
                    if in_group {
                        return Err(self.malformed("missing `}`"));
                    }
                    return Ok(out);
                }
                Some('}') => {
                    if in_group {
                        return Ok(out);
                    }
                    return Ok(out);
                }
                Some(_) => {
                    let item = self.scripted()?;
                    out.push_str(&item);
                }
            }
        }
    }

    /// An atom with its sub- and superscripts.
    fn scripted(&mut self) -> Result<String, MathError> {
        let base = self.atom()?;
        let (mut sub, mut sup) = (None, None);
        loop {
            self.skip_spaces();
            match self.peek() {
                Some('_') if sub.is_none() => {
                    self.bump();
                    sub = Some(self.argument()?);
                }
                Some('^') if sup.is_none() => {
                    self.bump();
                    sup = Some(self.argument()?);
                }
                _ => break,
            }
        }
        Ok(match (sub, sup) {
            (None, None) => base,
            (Some(s), None) => format!("<msub>{base}{s}</msub>"),
            (None, Some(p)) => format!("<msup>{base}{p}</msup>"),
            (Some(s), Some(p)) => format!("<msubsup>{base}{s}{p}</msubsup>"),
        })
    }

    /// A script or command argument: a group or a single atom.
    fn argument(&mut self) -> Result<String, MathError> {
        self.skip_spaces();
        match self.peek() {
            None => Err(self.malformed("missing argument")),
            Some('{') => self.group(),
            Some(c) if c.is_ascii_digit() => {
                // `x^23` means x²3 in LaTeX: one digit only.
                self.bump();
                Ok(format!("<mn>{c}</mn>"))
            }
            Some(_) => self.atom(),
        }
    }

    fn group(&mut self) -> Result<String, MathError> {
        if self.bump() != Some('{') {
            return Err(self.malformed("expected `{`"));
        }
        let inner = self.sequence(true)?;
        if self.bump() != Some('}') {
            return Err(self.malformed("missing `}`"));
        }
        Ok(format!("<mrow>{inner}</mrow>"))
    }

    fn atom(&mut self) -> Result<String, MathError> {
        self.skip_spaces();
        let start = self.position;
        let Some(c) = self.peek() else {
            return Err(self.malformed("unexpected end"));
        };
        if c == '{' {
            return self.group();
        }
        if c == '\\' {
            self.bump();
            return self.command(start);
        }
        if c.is_ascii_digit() || c == '.' {
            let mut number = String::new();
            while let Some(d) = self.peek() {
                if d.is_ascii_digit() || d == '.' {
                    number.push(d);
                    self.bump();
                } else {
                    break;
                }
            }
            return Ok(format!("<mn>{number}</mn>"));
        }
        self.bump();
        Ok(if c.is_alphabetic() {
            format!("<mi>{c}</mi>")
        } else {
            let op = match c {
                '-' => "−".to_string(),
                '*' => "·".to_string(),
                _ => html_text(&c.to_string()),
            };
            match c {
                '&' => String::new(),
                '(' | ')' | '[' | ']' | '|' => {
                    format!("<mo stretchy=\"false\">{op}</mo>")
                }
                _ => format!("<mo>{op}</mo>"),
            }
        })
    }

    fn command(&mut self, start: usize) -> Result<String, MathError> {
        let mut name = String::new();
        while let Some(c) = self.peek() {
            if c.is_ascii_alphabetic() {
                name.push(c);
                self.bump();
            } else {
                break;
            }
        }
        if name.is_empty() {
            // A one-character command: `\,`, `\;`, `\\`, `\{`.
            let c = self.bump().ok_or_else(|| self.malformed("lone `\\`"))?;
            return Ok(match c {
                ',' => "<mspace width=\"0.17em\"/>".into(),
                ';' | ':' => "<mspace width=\"0.28em\"/>".into(),
                '!' | '\\' => String::new(),
                '{' | '}' => format!("<mo>{c}</mo>"),
                _ => {
                    return Err(MathError::UnknownCommand {
                        command: c.to_string(),
                        at: start,
                        latex: self.text.into(),
                    });
                }
            });
        }
        if let Some((_, c)) = GREEK.iter().find(|(n, _)| *n == name) {
            let variant = if c.is_uppercase() {
                " mathvariant=\"normal\""
            } else {
                ""
            };
            return Ok(format!("<mi{variant}>{c}</mi>"));
        }
        if FUNCTIONS.contains(&name.as_str()) {
            return Ok(format!("<mi>{name}</mi><mo>&#x2061;</mo>"));
        }
        let accent = |this: &mut Self, mark: &str| -> Result<String, MathError> {
            let base = this.argument()?;
            Ok(format!(
                "<mover accent=\"true\">{base}<mo>{mark}</mo></mover>"
            ))
        };
        Ok(match name.as_str() {
            "frac" => {
                let numerator = self.argument()?;
                let denominator = self.argument()?;
                format!("<mfrac>{numerator}{denominator}</mfrac>")
            }
            "sqrt" => format!("<msqrt>{}</msqrt>", self.argument()?),
            "dot" => accent(self, "˙")?,
            "ddot" => accent(self, "¨")?,
            "dddot" => accent(self, "⃛")?,
            "left" | "right" => {
                self.skip_spaces();
                let c = self
                    .bump()
                    .ok_or_else(|| self.malformed("missing delimiter"))?;
                if c == '.' {
                    String::new()
                } else {
                    format!("<mo>{}</mo>", html_text(&c.to_string()))
                }
            }
            "cdot" => "<mo>·</mo>".into(),
            "times" => "<mo>×</mo>".into(),
            "quad" => "<mspace width=\"1em\"/>".into(),
            "qquad" => "<mspace width=\"2em\"/>".into(),
            "mathrm" | "text" | "operatorname" => {
                self.skip_spaces();
                if self.bump() != Some('{') {
                    return Err(self.malformed("expected `{`"));
                }
                let begin = self.position;
                while self.peek().is_some_and(|c| c != '}') {
                    self.bump();
                }
                let text = &self.text[begin..self.position];
                if self.bump() != Some('}') {
                    return Err(self.malformed("missing `}`"));
                }
                format!("<mi mathvariant=\"normal\">{}</mi>", html_text(text))
            }
            _ => {
                return Err(MathError::UnknownCommand {
                    command: name,
                    at: start,
                    latex: self.text.into(),
                });
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inner(latex: &str) -> String {
        let full = latex_to_mathml(latex, false).unwrap();
        let prefix = "<math xmlns=\"http://www.w3.org/1998/Math/MathML\"><mrow>";
        full[prefix.len()..full.len() - "</mrow></math>".len()].to_string()
    }

    #[test]
    fn identities_of_the_subset() {
        assert_eq!(inner("x"), "<mi>x</mi>");
        assert_eq!(inner("12.5"), "<mn>12.5</mn>");
        assert_eq!(inner("a - b"), "<mi>a</mi><mo>−</mo><mi>b</mi>");
        assert_eq!(
            inner("k_{s}"),
            "<msub><mi>k</mi><mrow><mi>s</mi></mrow></msub>"
        );
        assert_eq!(inner("x^2"), "<msup><mi>x</mi><mn>2</mn></msup>");
        assert_eq!(
            inner("\\frac{1}{2}"),
            "<mfrac><mrow><mn>1</mn></mrow><mrow><mn>2</mn></mrow></mfrac>"
        );
        assert_eq!(
            inner("\\ddot{z}_{s}"),
            "<msub><mover accent=\"true\"><mrow><mi>z</mi></mrow><mo>¨</mo></mover><mrow><mi>s</mi></mrow></msub>"
        );
        assert_eq!(inner("\\phi"), "<mi>ϕ</mi>");
        assert_eq!(
            inner("\\sin\\left(\\theta\\right)"),
            "<mi>sin</mi><mo>&#x2061;</mo><mo>(</mo><mi>θ</mi><mo>)</mo>"
        );
        assert_eq!(inner("{x}^{y}_{1}"), inner("{x}_{1}^{y}"));
    }

    #[test]
    fn errors_say_where() {
        assert!(matches!(
            latex_to_mathml("\\foo{x}", false),
            Err(MathError::UnknownCommand { at: 0, .. })
        ));
        assert!(matches!(
            latex_to_mathml("{x", false),
            Err(MathError::Malformed { .. })
        ));
        assert!(matches!(
            latex_to_mathml("x}", false),
            Err(MathError::Malformed { .. })
        ));
    }
}
