//! User expressions: `"cos(t) * (2 + sin(s))"`, parsed once and evaluated many times, with no
//! code execution (only arithmetic, the functions listed in [`FUNCTIONS`] and the named
//! variables).
//!
//! Two stages. A small recursive-descent front parser checks the text and gives every error
//! with the character position where it occurs, applying the usual conventions (`^` binds
//! tighter than unary minus and groups to the right, so `-x^2` is −(x²) and `2^3^2` is 2⁹;
//! scientific literals such as `1e-3`). It writes the expression back fully parenthesised, and
//! `exmex` (a maintained expression evaluator) compiles that text into a flat form that is cheap
//! to evaluate. The front parser exists because exmex reports errors without positions and
//! follows other conventions for the cases above.

use std::fmt;

/// Functions of one argument.
pub const FUNCTIONS: [&str; 27] = [
    "abs", "signum", "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "asinh", "acosh", "atanh",
    "floor", "round", "ceil", "trunc", "fract", "exp", "sqrt", "cbrt", "ln", "log", "log2", "log10", "sign",
];

/// Functions of two arguments, written `min(a, b)`.
pub const FUNCTIONS2: [&str; 4] = ["atan2", "min", "max", "pow"];

/// Named constants.
pub const CONSTANTS: [(&str, f64); 7] = [
    ("pi", std::f64::consts::PI),
    ("PI", std::f64::consts::PI),
    ("π", std::f64::consts::PI),
    ("tau", std::f64::consts::TAU),
    ("TAU", std::f64::consts::TAU),
    ("e", std::f64::consts::E),
    ("E", std::f64::consts::E),
];

/// A bad expression: what is wrong and where (0-based character index into the text).
#[derive(Debug, Clone, PartialEq)]
pub struct ExprError {
    pub expression: String,
    /// Character (not byte) index of the offending token.
    pub position: usize,
    /// Byte index of the offending token.
    pub byte: usize,
    pub message: String,
    pub hint: String,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "in expression \"{}\" at character {}: {} ({})",
            self.expression,
            self.position + 1,
            self.message,
            self.hint
        )
    }
}

impl std::error::Error for ExprError {}

/// A compiled expression in a fixed list of variables.
///
/// ```
/// use radiosity::modeling::expr::Expr;
/// let e = Expr::compile("-x^2 + 2*y", &["x", "y"]).unwrap();
/// assert_eq!(e.eval(&[3.0, 1.0]), -7.0);
/// let err = Expr::compile("sin(x) + q", &["x"]).unwrap_err();
/// assert_eq!(err.position, 9);
/// ```
#[derive(Clone)]
pub struct Expr {
    source: String,
    vars: Vec<String>,
    flat: exmex::FlatEx<f64>,
    /// For each variable of `flat` (exmex orders them alphabetically), its index in `vars`.
    map: Vec<usize>,
}

impl fmt::Debug for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Expr({:?} in {:?})", self.source, self.vars)
    }
}

impl PartialEq for Expr {
    fn eq(&self, other: &Self) -> bool {
        self.source == other.source && self.vars == other.vars
    }
}

impl Expr {
    /// Parses `text` as an expression in the variables `vars` (in the order [`Expr::eval`] takes
    /// their values).
    pub fn compile(text: &str, vars: &[&str]) -> Result<Expr, ExprError> {
        use exmex::Express;
        let tokens = lex(text, vars)?;
        let mut p = Parser {
            text,
            tokens: &tokens,
            at: 0,
            vars,
            out: String::new(),
            depth: 0,
        };
        if tokens.is_empty() {
            return Err(p.error_at_end("the expression is empty", "write a formula, e.g. \"sin(t)\""));
        }
        p.expr()?;
        if let Some(t) = tokens.get(p.at) {
            let (msg, hint) = match t.kind {
                Tok::Close => ("this `)` has no matching `(`", "remove it or add a `(` before it"),
                _ => (
                    "expected an operator (+ − * / ^) before this",
                    "write multiplication explicitly, e.g. `2*x` rather than `2x`",
                ),
            };
            return Err(p.error(t, msg, hint));
        }
        let canonical = p.out;
        let flat = exmex::parse::<f64>(&canonical).map_err(|e| ExprError {
            expression: text.to_string(),
            position: 0,
            byte: 0,
            message: format!("the evaluator rejected it: {}", e.msg()),
            hint: format!("it was read as `{canonical}`"),
        })?;
        let map = flat
            .var_names()
            .iter()
            .map(|n| {
                let n = n.trim_start_matches('{').trim_end_matches('}');
                vars.iter()
                    .position(|v| *v == n)
                    .expect("the front parser admits only known variables")
            })
            .collect();
        Ok(Expr {
            source: text.to_string(),
            vars: vars.iter().map(|v| v.to_string()).collect(),
            flat,
            map,
        })
    }

    /// The expression as written.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The value at `values` (one per variable, in the order given to [`Expr::compile`]).
    /// Domain errors give NaN (`sqrt(-1)`), as in IEEE arithmetic.
    pub fn eval(&self, values: &[f64]) -> f64 {
        use exmex::Express;
        let mut buf = [0.0f64; 8];
        let n = self.map.len();
        if n <= buf.len() {
            for (slot, &k) in buf.iter_mut().zip(&self.map) {
                *slot = values[k];
            }
            self.flat.eval(&buf[..n]).unwrap_or(f64::NAN)
        } else {
            let v: Vec<f64> = self.map.iter().map(|&k| values[k]).collect();
            self.flat.eval(&v).unwrap_or(f64::NAN)
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
    Open,
    Close,
    Comma,
}

#[derive(Debug, Clone)]
struct Token {
    kind: Tok,
    /// Character index and byte index of the first character.
    pos: usize,
    byte: usize,
}

fn is_ident_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

fn lex(text: &str, vars: &[&str]) -> Result<Vec<Token>, ExprError> {
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let mut out = Vec::new();
    let mut i = 0;
    let err = |i: usize, message: String, hint: &str| ExprError {
        expression: text.to_string(),
        position: i,
        byte: chars.get(i).map_or(text.len(), |c| c.0),
        message,
        hint: hint.to_string(),
    };
    while i < chars.len() {
        let (byte, c) = chars[i];
        let start = i;
        let kind = if c.is_whitespace() {
            i += 1;
            continue;
        } else if c.is_ascii_digit() || c == '.' {
            let mut j = i;
            while j < chars.len() && (chars[j].1.is_ascii_digit() || chars[j].1 == '.') {
                j += 1;
            }
            // exponent: e or E, optional sign, digits
            if j < chars.len() && (chars[j].1 == 'e' || chars[j].1 == 'E') {
                let mut k = j + 1;
                if k < chars.len() && (chars[k].1 == '+' || chars[k].1 == '-') {
                    k += 1;
                }
                if k < chars.len() && chars[k].1.is_ascii_digit() {
                    while k < chars.len() && chars[k].1.is_ascii_digit() {
                        k += 1;
                    }
                    j = k;
                }
            }
            let s: String = chars[i..j].iter().map(|c| c.1).collect();
            let v: f64 = s.parse().map_err(|_| {
                err(
                    i,
                    format!("`{s}` is not a number"),
                    "write numbers as 2, 0.5, .5 or 1e-3",
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    i,
                    format!("`{s}` is too large for a number"),
                    "numbers go up to about 1.8e308",
                ));
            }
            i = j;
            Tok::Num(v)
        } else if is_ident_start(c) {
            let mut j = i;
            while j < chars.len() && (chars[j].1.is_alphanumeric() || chars[j].1 == '_') {
                j += 1;
            }
            let s: String = chars[i..j].iter().map(|c| c.1).collect();
            let known = vars.contains(&s.as_str())
                || FUNCTIONS.contains(&s.as_str())
                || FUNCTIONS2.contains(&s.as_str())
                || CONSTANTS.iter().any(|(n, _)| *n == s);
            if !known {
                let mut names: Vec<&str> = vars.to_vec();
                names.extend(FUNCTIONS);
                names.extend(FUNCTIONS2);
                names.extend(["pi", "tau", "e"]);
                let close = names
                    .iter()
                    .copied()
                    .filter(|n| strsim::damerau_levenshtein(n, &s) <= (n.len() / 3).max(1))
                    .min_by_key(|n| strsim::damerau_levenshtein(n, &s));
                let vlist = vars.iter().map(|v| format!("`{v}`")).collect::<Vec<_>>().join(", ");
                let hint = match close {
                    Some(c) => format!("did you mean `{c}`? The variables here are {vlist}"),
                    None => format!(
                        "the variables here are {vlist}; the functions are {}, {}; the constants pi, tau, e",
                        FUNCTIONS.join(", "),
                        FUNCTIONS2.join(", ")
                    ),
                };
                return Err(err(i, format!("unknown name `{s}`"), &hint));
            }
            i = j;
            Tok::Ident(s)
        } else {
            i += 1;
            match c {
                '+' | '-' | '*' | '/' | '^' => Tok::Op(c),
                '−' => Tok::Op('-'),
                '×' => Tok::Op('*'),
                '(' => Tok::Open,
                ')' => Tok::Close,
                ',' => Tok::Comma,
                _ => {
                    return Err(err(
                        start,
                        format!("unexpected character `{c}`"),
                        "expressions use numbers, names, + - * / ^, parentheses and commas",
                    ))
                }
            }
        };
        out.push(Token { kind, pos: start, byte });
    }
    Ok(out)
}

struct Parser<'a> {
    text: &'a str,
    tokens: &'a [Token],
    at: usize,
    vars: &'a [&'a str],
    out: String,
    /// Levels of nesting entered so far (see [`MAX_DEPTH`]).
    depth: usize,
}

/// The deepest nesting of parentheses, function calls, signs and powers an expression may have.
/// The parser is recursive: the limit keeps it (and the evaluator's parser) far from the end of
/// the stack, and no real formula comes near it.
pub const MAX_DEPTH: usize = 200;

/// Appends a literal in a form the evaluator reads back as the same value: plain decimal
/// digits, because exmex's numbers have no exponent (`1e-5` would be read as `1`, `e`, `-5`).
/// Rust's `Display` writes the shortest digits that round-trip, without an exponent.
fn push_literal(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    let _ = write!(out, "{v}");
}

impl Parser<'_> {
    fn error(&self, t: &Token, message: &str, hint: &str) -> ExprError {
        ExprError {
            expression: self.text.to_string(),
            position: t.pos,
            byte: t.byte,
            message: message.to_string(),
            hint: hint.to_string(),
        }
    }

    fn error_at_end(&self, message: &str, hint: &str) -> ExprError {
        ExprError {
            expression: self.text.to_string(),
            position: self.text.chars().count(),
            byte: self.text.len(),
            message: message.to_string(),
            hint: hint.to_string(),
        }
    }

    fn peek(&self) -> Option<&Tok> {
        self.tokens.get(self.at).map(|t| &t.kind)
    }

    fn expect_operand(&self) -> Result<&Token, ExprError> {
        self.tokens.get(self.at).ok_or_else(|| {
            self.error_at_end(
                "the expression ends where a value was expected",
                "complete it, e.g. `x + 1` rather than `x +`",
            )
        })
    }

    // additive := multiplicative (('+' | '-') multiplicative)*
    fn expr(&mut self) -> Result<(), ExprError> {
        self.out.push('(');
        self.term()?;
        while let Some(Tok::Op(c @ ('+' | '-'))) = self.peek() {
            let c = *c;
            self.at += 1;
            self.out.push_str(&format!(" {c} "));
            self.term()?;
        }
        self.out.push(')');
        Ok(())
    }

    // multiplicative := unary (('*' | '/') unary)*
    fn term(&mut self) -> Result<(), ExprError> {
        self.out.push('(');
        self.unary()?;
        while let Some(Tok::Op(c @ ('*' | '/'))) = self.peek() {
            let c = *c;
            self.at += 1;
            self.out.push_str(&format!(" {c} "));
            self.unary()?;
        }
        self.out.push(')');
        Ok(())
    }

    // unary := ('-' | '+') unary | power
    //
    // Every level of recursion (a parenthesis, a function's argument, a sign, an exponent)
    // passes through here, so this is where the depth is counted.
    fn unary(&mut self) -> Result<(), ExprError> {
        if self.depth >= MAX_DEPTH {
            let t = self.expect_operand()?.clone();
            return Err(self.error(
                &t,
                &format!("the expression nests more than {MAX_DEPTH} levels deep here (parentheses, function calls, signs or powers)"),
                "write it with fewer nested levels, e.g. as a sum of simpler terms",
            ));
        }
        self.depth += 1;
        let r = self.unary_level();
        self.depth -= 1;
        r
    }

    fn unary_level(&mut self) -> Result<(), ExprError> {
        match self.peek() {
            Some(Tok::Op('-')) => {
                self.at += 1;
                self.out.push_str("(0 - ");
                self.unary()?;
                self.out.push(')');
                Ok(())
            }
            Some(Tok::Op('+')) => {
                self.at += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }

    // power := primary ('^' unary)?   (right-associative, as in mathematics)
    fn power(&mut self) -> Result<(), ExprError> {
        self.out.push('(');
        self.primary()?;
        if let Some(Tok::Op('^')) = self.peek() {
            self.at += 1;
            self.out.push_str(" ^ ");
            self.unary()?;
        }
        self.out.push(')');
        Ok(())
    }

    fn primary(&mut self) -> Result<(), ExprError> {
        let t = self.expect_operand()?.clone();
        self.at += 1;
        match &t.kind {
            Tok::Num(v) => {
                push_literal(&mut self.out, *v);
                Ok(())
            }
            Tok::Open => {
                self.expr()?;
                match self.peek() {
                    Some(Tok::Close) => {
                        self.at += 1;
                        Ok(())
                    }
                    _ => Err(self.error(&t, "this `(` is never closed", "add the missing `)`")),
                }
            }
            Tok::Ident(name) => {
                if let Some((_, v)) = CONSTANTS.iter().find(|(n, _)| n == name) {
                    push_literal(&mut self.out, *v);
                    return Ok(());
                }
                if self.vars.contains(&name.as_str()) {
                    self.out.push_str(&format!("{{{name}}}"));
                    return Ok(());
                }
                let arity = if FUNCTIONS2.contains(&name.as_str()) { 2 } else { 1 };
                if self.peek() != Some(&Tok::Open) {
                    return Err(self.error(
                        &t,
                        &format!("the function `{name}` needs its argument in parentheses"),
                        &format!("write `{name}(…)`"),
                    ));
                }
                let open = self.tokens[self.at].clone();
                self.at += 1;
                let func = match name.as_str() {
                    "sign" => "signum",
                    "pow" => "",
                    n => n,
                };
                let mut args = Vec::new();
                for k in 0..arity {
                    let saved = std::mem::take(&mut self.out);
                    if self.peek() == Some(&Tok::Close) {
                        let c = self.tokens[self.at].clone();
                        return Err(self.error(
                            &c,
                            &format!("`{name}` takes {arity} argument{}", if arity == 1 { "" } else { "s" }),
                            &format!("write `{name}({})`", if arity == 1 { "x" } else { "a, b" }),
                        ));
                    }
                    self.expr()?;
                    args.push(std::mem::replace(&mut self.out, saved));
                    if k + 1 < arity {
                        match self.tokens.get(self.at) {
                            Some(Token { kind: Tok::Comma, .. }) => self.at += 1,
                            Some(other) => {
                                return Err(self.error(
                                    other,
                                    &format!("`{name}` takes two arguments separated by a comma"),
                                    &format!("write `{name}(a, b)`"),
                                ))
                            }
                            None => return Err(self.error(&open, "this `(` is never closed", "add the missing `)`")),
                        }
                    }
                }
                match self.tokens.get(self.at) {
                    Some(Token { kind: Tok::Close, .. }) => self.at += 1,
                    Some(other @ Token { kind: Tok::Comma, .. }) => {
                        return Err(self.error(
                            other,
                            &format!("`{name}` takes {arity} argument{}", if arity == 1 { "" } else { "s" }),
                            "remove the extra argument",
                        ))
                    }
                    Some(other) => return Err(self.error(other, "expected `)` here", "close the function call")),
                    None => return Err(self.error(&open, "this `(` is never closed", "add the missing `)`")),
                }
                if func.is_empty() {
                    self.out.push_str(&format!("(({}) ^ ({}))", args[0], args[1]));
                } else if arity == 2 {
                    self.out.push_str(&format!("{func}({}, {})", args[0], args[1]));
                } else {
                    self.out.push_str(&format!("{func}({})", args[0]));
                }
                Ok(())
            }
            Tok::Close => Err(self.error(
                &t,
                "expected a value before this `)`",
                "an empty pair of parentheses or an operator before `)` is incomplete",
            )),
            Tok::Comma => Err(self.error(
                &t,
                "unexpected `,`",
                "commas separate the two arguments of atan2, min, max and pow only",
            )),
            Tok::Op(c) => Err(self.error(
                &t,
                &format!("expected a value, found the operator `{c}`"),
                "two operators in a row: remove one, or put a value between them",
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(s: &str, x: f64) -> f64 {
        Expr::compile(s, &["x"]).unwrap().eval(&[x])
    }

    #[test]
    fn conventions() {
        assert_eq!(ev("-x^2", 3.0), -9.0);
        assert_eq!(ev("2^3^2", 0.0), 512.0);
        assert_eq!(ev("2^-1", 0.0), 0.5);
        assert_eq!(ev("1e-3*x", 2.0), 0.002);
        assert_eq!(ev("2.5E2", 0.0), 250.0);
        assert_eq!(ev("x - 2 - 3", 10.0), 5.0);
        assert_eq!(ev("x / 2 / 5", 10.0), 1.0);
        assert_eq!(ev("8 / 2 * 2", 0.0), 8.0);
        assert_eq!(ev("min(x, 2) + max(1, x) * 2", 3.0), 8.0);
        assert_eq!(ev("pow(x, 2)", 3.0), 9.0);
        assert!((ev("atan2(1, x)", 1.0) - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        assert!((ev("sin(pi/2) + cos(0) + e", 0.0) - (2.0 + std::f64::consts::E)).abs() < 1e-15);
        assert_eq!(ev("sign(-x)", 2.0), -1.0);
        assert!(ev("sqrt(x)", -1.0).is_nan());
    }

    #[test]
    fn literals_of_every_size_evaluate() {
        assert_eq!(ev("1e-5*x", 2.0), 2e-5);
        assert_eq!(ev("0.00001*x", 2.0), 2e-5);
        assert_eq!(ev("1e16*x", 2.0), 2e16);
        assert_eq!(ev("1.7976931348623157e308", 0.0), f64::MAX);
        assert_eq!(ev("5e-324", 0.0), 5e-324);
        assert_eq!(ev("4.", 0.0), 4.0);
        let e = Expr::compile("x + 1e400", &["x"]).unwrap_err();
        assert_eq!(e.position, 4, "{e}");
        assert!(e.message.contains("too large"), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn literals_round_trip(bits in proptest::num::u64::ANY) {
            let v = f64::from_bits(bits).abs();
            proptest::prop_assume!(v.is_finite());
            for text in [format!("{v:?}"), format!("{v:e}"), format!("{v:E}"), format!("{v}")] {
                let e = Expr::compile(&format!("{text} * x"), &["x"]).unwrap();
                proptest::prop_assert_eq!(e.eval(&[1.0]).to_bits(), v.to_bits(), "{}", text);
            }
        }
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let n = 100_000;
        let text = format!("{}x{}", "(".repeat(n), ")".repeat(n));
        let e = Expr::compile(&text, &["x"]).unwrap_err();
        assert_eq!(e.position, MAX_DEPTH, "{e}");
        assert!(e.message.contains("levels deep"), "{e}");
        for text in [
            format!("{}x", "-".repeat(n)),
            format!("{}x{}", "sin(".repeat(n), ")".repeat(n)),
            format!("x{}", "^x".repeat(n)),
        ] {
            let e = Expr::compile(&text, &["x"]).unwrap_err();
            assert!(e.message.contains("levels deep"), "{e}");
        }
        // the limit itself is fine, for the front parser and the evaluator
        let d = MAX_DEPTH - 1;
        let text = format!("{}x{}", "(".repeat(d), ")".repeat(d));
        assert_eq!(Expr::compile(&text, &["x"]).unwrap().eval(&[2.0]), 2.0);
        let text = format!("{}x{}", "sin(".repeat(d / 2), ")".repeat(d / 2));
        assert!(Expr::compile(&text, &["x"]).unwrap().eval(&[2.0]).is_finite());
    }

    #[test]
    fn variables_in_any_order() {
        let e = Expr::compile("t - 10*s", &["t", "s"]).unwrap();
        assert_eq!(e.eval(&[1.0, 2.0]), -19.0);
        let e = Expr::compile("3", &["s", "t"]).unwrap();
        assert_eq!(e.eval(&[1.0, 2.0]), 3.0);
    }

    #[test]
    fn errors_have_positions() {
        let cases: [(&str, usize, &str); 10] = [
            ("sin(x) + q", 9, "unknown name"),
            ("sinn(x)", 0, "did you mean `sin`"),
            ("(x + 1", 0, "never closed"),
            ("x + 1)", 5, "no matching"),
            ("x +", 3, "ends where a value"),
            ("2x", 1, "expected an operator"),
            ("x * * 2", 4, "operator `*`"),
            ("sin()", 4, "takes 1 argument"),
            ("min(x)", 5, "two arguments"),
            ("x # 2", 2, "unexpected character"),
        ];
        for (text, pos, what) in cases {
            let e = Expr::compile(text, &["x"]).unwrap_err();
            assert_eq!(e.position, pos, "{text}: {e}");
            assert!(
                e.message.contains(what) || e.hint.contains(what),
                "{text}: {e} should mention {what}"
            );
        }
        assert_eq!(Expr::compile("", &["x"]).unwrap_err().position, 0);
        // positions count characters, bytes are kept for file locations
        let e = Expr::compile("π + y", &["x"]).unwrap_err();
        assert_eq!((e.position, e.byte), (4, 5));
    }
}
