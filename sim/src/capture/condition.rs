//! A capture's trigger condition: its grammar (see the parent module), parser and evaluation
//! on a tick.

use crate::sample::Sample;
use crate::signals::{SIGNALS, Signal};

/// Why a condition cannot be used: where in its text (a byte offset from 0) and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("capture condition {text:?}, at column {column}: {why}")]
pub struct ConditionError {
    /// The condition as given.
    pub text: String,
    /// Where (1 is the first character).
    pub column: usize,
    /// What is wrong there.
    pub why: String,
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Number(f64),
    Name(String),
    Op(&'static str),
    Open,
    Close,
}

fn tokens(text: &str) -> Result<Vec<(usize, Token)>, (usize, String)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        if c.is_ascii_digit() || (c == '.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            while i < b.len()
                && ((b[i] as char).is_ascii_alphanumeric()
                    || b[i] == b'.'
                    || ((b[i] == b'+' || b[i] == b'-') && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            let t = &text[start..i];
            let v = t
                .parse::<f64>()
                .map_err(|_| (start, format!("{t:?} is not a number")))?;
            out.push((start, Token::Number(v)));
        } else if c.is_ascii_alphabetic() || c == '_' {
            while i < b.len() && ((b[i] as char).is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((start, Token::Name(text[start..i].to_string())));
        } else if c == '(' {
            out.push((start, Token::Open));
            i += 1;
        } else if c == ')' {
            out.push((start, Token::Close));
            i += 1;
        } else {
            const OPS: [&str; 15] = [
                "<=", ">=", "==", "!=", "&&", "||", "<", ">", "+", "-", "*", "/", "!", "=", "&",
            ];
            let Some(op) = OPS.iter().find(|o| text[i..].starts_with(**o)) else {
                return Err((start, format!("{c:?} is not part of a condition")));
            };
            if matches!(*op, "=" | "&") {
                let want = if *op == "=" { "==" } else { "&&" };
                return Err((start, format!("{op:?}: write {want:?}")));
            }
            out.push((start, Token::Op(op)));
            i += op.len();
        }
    }
    Ok(out)
}

/// A parsed expression (numbers; comparisons and logic give 1 or 0).
#[derive(Clone, Debug)]
enum Expr {
    Number(f64),
    Signal(&'static Signal),
    Abs(Box<Expr>),
    Neg(Box<Expr>),
    Not(Box<Expr>),
    Binary(&'static str, Box<Expr>, Box<Expr>),
}

impl Expr {
    fn eval(&self, s: &Sample) -> f64 {
        let truth = |b: bool| if b { 1.0 } else { 0.0 };
        match self {
            Self::Number(v) => *v,
            Self::Signal(sig) => (sig.get)(s),
            Self::Abs(e) => e.eval(s).abs(),
            Self::Neg(e) => -e.eval(s),
            Self::Not(e) => truth(e.eval(s) == 0.0),
            Self::Binary(op, a, b) => {
                let (x, y) = (a.eval(s), b.eval(s));
                match *op {
                    "+" => x + y,
                    "-" => x - y,
                    "*" => x * y,
                    "/" => x / y,
                    "<" => truth(x < y),
                    "<=" => truth(x <= y),
                    ">" => truth(x > y),
                    ">=" => truth(x >= y),
                    "==" => truth(x == y),
                    "!=" => truth(x != y),
                    "and" => truth(x != 0.0 && y != 0.0),
                    _ => truth(x != 0.0 || y != 0.0),
                }
            }
        }
    }

    /// Whether the value is a truth (a comparison or logic), not a number.
    fn is_truth(&self) -> bool {
        match self {
            Self::Not(_) => true,
            Self::Binary(op, _, _) => !matches!(*op, "+" | "-" | "*" | "/"),
            _ => false,
        }
    }
}

struct Parser<'a> {
    toks: &'a [(usize, Token)],
    at: usize,
    end: usize,
}

type Parsed = Result<Expr, (usize, String)>;

impl Parser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.toks.get(self.at).map(|(_, t)| t)
    }

    fn pos(&self) -> usize {
        self.toks.get(self.at).map_or(self.end, |(p, _)| *p)
    }

    fn word(&self, w: &str) -> bool {
        matches!(self.peek(), Some(Token::Name(n)) if n == w)
    }

    fn op(&self, o: &str) -> bool {
        matches!(self.peek(), Some(Token::Op(x)) if *x == o)
    }

    fn or(&mut self) -> Parsed {
        let mut e = self.and()?;
        while self.word("or") || self.op("||") {
            self.at += 1;
            e = Expr::Binary("or", Box::new(e), Box::new(self.and()?));
        }
        Ok(e)
    }

    fn and(&mut self) -> Parsed {
        let mut e = self.not()?;
        while self.word("and") || self.op("&&") {
            self.at += 1;
            e = Expr::Binary("and", Box::new(e), Box::new(self.not()?));
        }
        Ok(e)
    }

    fn not(&mut self) -> Parsed {
        if self.word("not") || self.op("!") {
            self.at += 1;
            return Ok(Expr::Not(Box::new(self.not()?)));
        }
        self.compare()
    }

    fn compare(&mut self) -> Parsed {
        let a = self.sum()?;
        for op in ["<=", ">=", "==", "!=", "<", ">"] {
            if self.op(op) {
                self.at += 1;
                let b = self.sum()?;
                return Ok(Expr::Binary(op, Box::new(a), Box::new(b)));
            }
        }
        Ok(a)
    }

    fn sum(&mut self) -> Parsed {
        let mut e = self.product()?;
        loop {
            let op = if self.op("+") {
                "+"
            } else if self.op("-") {
                "-"
            } else {
                return Ok(e);
            };
            self.at += 1;
            e = Expr::Binary(op, Box::new(e), Box::new(self.product()?));
        }
    }

    fn product(&mut self) -> Parsed {
        let mut e = self.unary()?;
        loop {
            let op = if self.op("*") {
                "*"
            } else if self.op("/") {
                "/"
            } else {
                return Ok(e);
            };
            self.at += 1;
            e = Expr::Binary(op, Box::new(e), Box::new(self.unary()?));
        }
    }

    fn unary(&mut self) -> Parsed {
        if self.op("-") {
            self.at += 1;
            return Ok(Expr::Neg(Box::new(self.unary()?)));
        }
        self.atom()
    }

    fn close(&mut self) -> Result<(), (usize, String)> {
        if matches!(self.peek(), Some(Token::Close)) {
            self.at += 1;
            Ok(())
        } else {
            Err((self.pos(), "expected \")\"".into()))
        }
    }

    fn atom(&mut self) -> Parsed {
        let pos = self.pos();
        let Some(t) = self.peek().cloned() else {
            return Err((pos, "the condition ends where a value is expected".into()));
        };
        self.at += 1;
        match t {
            Token::Number(v) => Ok(Expr::Number(v)),
            Token::Open => {
                let e = self.or()?;
                self.close()?;
                Ok(e)
            }
            Token::Name(n) if n == "abs" => {
                if !matches!(self.peek(), Some(Token::Open)) {
                    return Err((self.pos(), "expected \"(\" after abs".into()));
                }
                self.at += 1;
                let e = self.or()?;
                self.close()?;
                Ok(Expr::Abs(Box::new(e)))
            }
            Token::Name(n) => name(&n).ok_or_else(|| {
                let names: Vec<&str> = SIGNALS.iter().map(|s| s.name).collect();
                (
                    pos,
                    format!(
                        "{n:?} is not a signal; the signals are {}; `phase` and the phase names \
                         ({}) may be used too",
                        names.join(", "),
                        PHASES.map(|(p, _)| p).join(", ")
                    ),
                )
            }),
            Token::Op(o) => Err((pos, format!("{o:?} where a value is expected"))),
            Token::Close => Err((pos, "\")\" where a value is expected".into())),
        }
    }
}

/// The phase names a condition may use, with their codes (`control::Phase::code`).
const PHASES: [(&str, f64); 7] = [
    ("idle", 0.0),
    ("bias_capture", 1.0),
    ("move_to_start", 2.0),
    ("settle", 3.0),
    ("approach", 4.0),
    ("tracking", 5.0),
    ("stopped", 6.0),
];

fn name(n: &str) -> Option<Expr> {
    let n = if n == "phase" { "phase_code" } else { n };
    if let Some(sig) = SIGNALS.iter().find(|s| s.name == n) {
        return Some(Expr::Signal(sig));
    }
    PHASES
        .iter()
        .find(|(p, _)| *p == n)
        .map(|(_, code)| Expr::Number(*code))
}

/// A parsed capture condition.
#[derive(Clone, Debug)]
pub struct Condition {
    text: String,
    expr: Expr,
}

impl PartialEq for Condition {
    /// Two conditions are the same when they were written the same.
    fn eq(&self, other: &Self) -> bool {
        self.text == other.text
    }
}

impl Condition {
    /// Parses a condition (see the module's doc); an error says where and why.
    pub fn parse(text: &str) -> Result<Self, ConditionError> {
        let fail = |(at, why): (usize, String)| ConditionError {
            text: text.to_string(),
            column: at + 1,
            why,
        };
        let toks = tokens(text).map_err(fail)?;
        if toks.is_empty() {
            return Err(fail((0, "empty: write e.g. force_normal_n < 1".into())));
        }
        let mut p = Parser {
            toks: &toks,
            at: 0,
            end: text.len(),
        };
        let expr = p.or().map_err(fail)?;
        if p.at < toks.len() {
            return Err(fail((
                p.pos(),
                "unexpected text after the condition".into(),
            )));
        }
        if !expr.is_truth() {
            return Err(fail((
                0,
                "a condition compares, e.g. force_normal_n < 1 (this is a number)".into(),
            )));
        }
        Ok(Self {
            text: text.to_string(),
            expr,
        })
    }

    /// Whether the condition holds at this tick.
    pub fn holds(&self, s: &Sample) -> bool {
        self.expr.eval(s) != 0.0
    }

    /// The condition as given.
    pub fn text(&self) -> &str {
        &self.text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::CONTROL_DT_SECS;

    fn sample(tick: u64, force_n: f64) -> Sample {
        let mut s = Sample {
            tick,
            ..Sample::default()
        };
        s.tel.time_s = tick as f64 * CONTROL_DT_SECS;
        s.tel.force_normal_n = force_n;
        s
    }

    #[test]
    fn conditions_parse_and_evaluate_as_they_read() {
        let c = |t: &str| Condition::parse(t).unwrap();
        let mut s = sample(5, 0.5);
        assert!(c("force_normal_n < 1").holds(&s));
        assert!(!c("force_normal_n >= 1").holds(&s));
        s.tel.velocity_error_m_s = -0.01;
        assert!(c("abs(velocity_error_m_s) > 0.005").holds(&s));
        assert!(c("force_normal_n < 1 and abs(velocity_error_m_s) > 0.005").holds(&s));
        assert!(c("force_normal_n > 1 || -velocity_error_m_s > 0.005").holds(&s));
        assert!(!c("not (force_normal_n < 1)").holds(&s));
        assert!(c("2 * force_normal_n + 1 == 2").holds(&s));
        s.tel.phase = control::Phase::Stopped;
        assert!(c("phase == stopped").holds(&s));
        assert!(c("phase_code != tracking").holds(&s));
        assert!(c("1e-3 < .5").holds(&s));
    }

    #[test]
    fn bad_conditions_say_where_and_why() {
        let e = |t: &str| Condition::parse(t).unwrap_err();
        let unknown = e("force_normal < 1");
        assert_eq!(unknown.column, 1);
        assert!(
            unknown
                .why
                .contains("\"force_normal\" is not a signal; the signals are time_s,")
        );
        assert!(unknown.why.contains("force_normal_n"));
        assert_eq!(e("force_normal_n <").column, 17);
        assert!(e("force_normal_n = 1").why.contains("write \"==\""));
        assert!(e("force_normal_n").why.contains("a condition compares"));
        assert_eq!(e("(force_normal_n < 1").why, "expected \")\"");
        assert_eq!(e("force_normal_n < 1 1").column, 20);
        assert!(
            e("force_normal_n < 1 # x")
                .why
                .contains("'#' is not part of a condition")
        );
        assert!(e("").why.contains("empty"));
        let shown = e("abs force_normal_n").to_string();
        assert!(
            shown.starts_with("capture condition \"abs force_normal_n\", at column 5:"),
            "{shown}"
        );
    }
}
