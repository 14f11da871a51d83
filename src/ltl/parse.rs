//! The parser of Spot's LTL syntax: a hand-written lexer and a precedence
//! climbing parser, both without recursion except through parentheses (whose
//! nesting is bounded by [`MAX_DEPTH`]).
//!
//! Precedence and associativity follow Spot's grammar
//! (`spot/parsetl/parsetl.yy`, the `%right`/`%left` declarations), from the
//! loosest to the tightest binding:
//!
//! | operators                     | associativity |
//! |-------------------------------|---------------|
//! | `->` `=>` `<->` `<=>`         | right         |
//! | `\|` `\|\|` `\/`              | left          |
//! | `xor` `^`                     | left          |
//! | `&` `&&` `/\`                 | left          |
//! | `U` `R` `W` `M`               | right         |
//! | prefix `F` `<>` `G` `[]` `X` `!` `~` | (prefix) |
//!
//! So `a U b U c` is `a U (b U c)`, `a -> b <-> c` is `a -> (b <-> c)`,
//! `!a U b` is `(!a) U b` and `F a U b` is `(F a) U b`.
//!
//! Atomic propositions are `[A-Za-z_][A-Za-z0-9_.]*` words other than the
//! keywords `true false xor X F G U R W M`, or any double-quoted text
//! (`\"` and `\\` escape a quote and a backslash). As in Spot, a word that
//! starts with `F`, `G` or `X` and continues is read as that operator
//! followed by the rest: `GFa` is `G F a` (write `"Foo"` for an atom
//! named `Foo`).
//!
//! Cost: linear in the input. Errors carry the 1-based byte column.

use super::{Formula, MAX_DEPTH};
use std::fmt;

/// A syntax error: where (1-based byte column) and what was expected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    column: usize,
    message: String,
}

impl ParseError {
    fn new(offset: usize, message: impl Into<String>) -> ParseError {
        ParseError {
            column: offset + 1,
            message: message.into(),
        }
    }

    /// The 1-based byte column of the error.
    pub fn column(&self) -> usize {
        self.column
    }

    /// The message without the column, e.g. `expected a formula after 'U'`.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// The message, then the formula and a caret under the error:
    ///
    /// ```text
    /// column 4: expected a formula after 'U'
    ///   a U
    ///      ^
    /// ```
    pub fn render(&self, source: &str) -> String {
        let offset = (self.column - 1).min(source.len());
        // Show the line that holds the error, with tabs and newlines kept
        // out of the way of the caret.
        let line_start = source[..offset].rfind('\n').map_or(0, |i| i + 1);
        let line_end = source[offset..]
            .find('\n')
            .map_or(source.len(), |i| offset + i);
        let line: String = source[line_start..line_end]
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        let pad = source[line_start..offset].chars().count();
        format!("{self}\n  {line}\n  {}^", " ".repeat(pad))
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "column {}: {}", self.column, self.message)
    }
}

impl std::error::Error for ParseError {}

/// Parses a formula in Spot's syntax.
pub fn parse(text: &str) -> Result<Formula, ParseError> {
    let tokens = lex(text)?;
    Parser {
        tokens,
        pos: 0,
        parens: 0,
    }
    .formula_to_end()
}

/// Parses a formula given as bytes: non-UTF-8 input is an error at the
/// first invalid byte.
pub fn parse_bytes(bytes: &[u8]) -> Result<Formula, ParseError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse(text),
        Err(e) => Err(ParseError::new(e.valid_up_to(), "invalid utf-8")),
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Tok {
    LParen,
    RParen,
    Not,
    And,
    Or,
    Xor,
    Implies,
    Equiv,
    Next,
    Finally,
    Globally,
    Until,
    Release,
    WeakUntil,
    StrongRelease,
    True,
    False,
    Atom(String),
    End,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    offset: usize,
    text: String,
}

fn is_ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_ident_continue(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_' || c == b'.'
}

/// The keyword a word stands for, if any.
fn keyword(word: &str) -> Option<Tok> {
    Some(match word {
        "true" => Tok::True,
        "false" => Tok::False,
        "xor" => Tok::Xor,
        "X" => Tok::Next,
        "F" => Tok::Finally,
        "G" => Tok::Globally,
        "U" => Tok::Until,
        "R" => Tok::Release,
        "W" => Tok::WeakUntil,
        "M" => Tok::StrongRelease,
        _ => return None,
    })
}

/// Whether `name` prints as a bare word that lexes back to the same atom.
pub(super) fn is_bare_atom(name: &str) -> bool {
    let b = name.as_bytes();
    !b.is_empty()
        && is_ident_start(b[0])
        && b.iter().all(|&c| is_ident_continue(c))
        && keyword(name).is_none()
        && !(b.len() > 1 && matches!(b[0], b'F' | b'G' | b'X'))
}

fn lex(text: &str) -> Result<Vec<Token>, ParseError> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let push = |out: &mut Vec<Token>, tok: Tok, offset: usize, len: usize| {
        out.push(Token {
            tok,
            offset,
            text: text[offset..offset + len].to_string(),
        })
    };
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        let two = |s: &[u8]| rest.starts_with(s);
        let (tok, len) = if two(b"<->") || two(b"<=>") {
            (Tok::Equiv, 3)
        } else if two(b"->") || two(b"=>") {
            (Tok::Implies, 2)
        } else if two(b"<>") {
            (Tok::Finally, 2)
        } else if two(b"[]") {
            (Tok::Globally, 2)
        } else if two(b"&&") || two(b"/\\") {
            (Tok::And, 2)
        } else if two(b"||") || two(b"\\/") {
            (Tok::Or, 2)
        } else {
            match c {
                b'(' => (Tok::LParen, 1),
                b')' => (Tok::RParen, 1),
                b'!' | b'~' => (Tok::Not, 1),
                b'&' => (Tok::And, 1),
                b'|' => (Tok::Or, 1),
                b'^' => (Tok::Xor, 1),
                b'"' => {
                    let (name, len) = lex_quoted(text, i)?;
                    out.push(Token {
                        tok: Tok::Atom(name),
                        offset: i,
                        text: text[i..i + len].to_string(),
                    });
                    i += len;
                    continue;
                }
                b'0'..=b'9' => {
                    let len = rest.iter().take_while(|c| is_ident_continue(**c)).count();
                    match &text[i..i + len] {
                        "1" => (Tok::True, 1),
                        "0" => (Tok::False, 1),
                        other => {
                            return Err(ParseError::new(
                                i,
                                format!("unexpected '{other}' (an atomic proposition cannot start with a digit)"),
                            ))
                        }
                    }
                }
                c if is_ident_start(c) => {
                    let len = rest.iter().take_while(|c| is_ident_continue(**c)).count();
                    let word = &text[i..i + len];
                    if let Some(k) = keyword(word) {
                        (k, len)
                    } else if len > 1 && matches!(c, b'F' | b'G' | b'X') {
                        // Spot reads `GFa` as `G F a`.
                        (keyword(&word[..1]).expect("F, G and X are keywords"), 1)
                    } else {
                        (Tok::Atom(word.to_string()), len)
                    }
                }
                _ => {
                    let ch = text[i..].chars().next().expect("inside the text");
                    return Err(ParseError::new(i, format!("unexpected character '{ch}'")));
                }
            }
        };
        push(&mut out, tok, i, len);
        i += len;
    }
    out.push(Token {
        tok: Tok::End,
        offset: text.len(),
        text: String::new(),
    });
    Ok(out)
}

/// Lexes a double-quoted atom starting at byte `start`; returns the name and
/// the length of the token.
fn lex_quoted(text: &str, start: usize) -> Result<(String, usize), ParseError> {
    let mut name = String::new();
    let mut chars = text[start + 1..].char_indices();
    while let Some((j, c)) = chars.next() {
        match c {
            '"' => return Ok((name, j + 2)),
            '\\' => match chars.next() {
                Some((_, e @ ('"' | '\\'))) => name.push(e),
                Some((k, e)) => {
                    return Err(ParseError::new(
                        start + 1 + k,
                        format!("unknown escape '\\{e}' in a quoted atomic proposition"),
                    ))
                }
                None => break,
            },
            c => name.push(c),
        }
    }
    Err(ParseError::new(
        start,
        "unterminated quoted atomic proposition",
    ))
}

struct Parser {
    tokens: Vec<Token>,
    pos: usize,
    parens: usize,
}

/// A parsed subformula and the height of its syntax tree.
type Sub = (Formula, usize);

fn too_deep(offset: usize) -> ParseError {
    ParseError::new(
        offset,
        format!("formula too deep (more than {MAX_DEPTH} nested operators)"),
    )
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Level {
    Implies,
    Or,
    Xor,
    And,
    Until,
}

impl Parser {
    fn peek(&self) -> &Token {
        &self.tokens[self.pos]
    }

    fn formula_to_end(mut self) -> Result<Formula, ParseError> {
        if self.peek().tok == Tok::End {
            return Err(ParseError::new(0, "empty formula"));
        }
        let (f, _) = self.binary(Level::Implies)?;
        let t = self.peek();
        match t.tok {
            Tok::End => Ok(f),
            Tok::RParen => Err(ParseError::new(t.offset, "unbalanced ')'")),
            _ => Err(ParseError::new(
                t.offset,
                format!("expected an operator before '{}'", t.text),
            )),
        }
    }

    fn combine(tok: &Tok, a: Formula, b: Formula) -> Formula {
        let (a, b) = (Box::new(a), Box::new(b));
        match tok {
            Tok::And => Formula::And(a, b),
            Tok::Or => Formula::Or(a, b),
            Tok::Xor => Formula::Xor(a, b),
            Tok::Implies => Formula::Implies(a, b),
            Tok::Equiv => Formula::Equiv(a, b),
            Tok::Until => Formula::Until(a, b),
            Tok::Release => Formula::Release(a, b),
            Tok::WeakUntil => Formula::WeakUntil(a, b),
            Tok::StrongRelease => Formula::StrongRelease(a, b),
            _ => unreachable!("only binary operators are combined"),
        }
    }

    fn ops(level: Level) -> &'static [Tok] {
        match level {
            Level::Implies => &[Tok::Implies, Tok::Equiv],
            Level::Or => &[Tok::Or],
            Level::Xor => &[Tok::Xor],
            Level::And => &[Tok::And],
            Level::Until => &[Tok::Until, Tok::Release, Tok::WeakUntil, Tok::StrongRelease],
        }
    }

    fn tighter(level: Level) -> Option<Level> {
        match level {
            Level::Implies => Some(Level::Or),
            Level::Or => Some(Level::Xor),
            Level::Xor => Some(Level::And),
            Level::And => Some(Level::Until),
            Level::Until => None,
        }
    }

    fn operand(&mut self, level: Level) -> Result<Sub, ParseError> {
        match Self::tighter(level) {
            Some(l) => self.binary(l),
            None => self.unary(),
        }
    }

    /// One binary level: operands of the tighter level separated by this
    /// level's operators, folded left or right without recursion.
    fn binary(&mut self, level: Level) -> Result<Sub, ParseError> {
        let first = self.operand(level)?;
        let mut operands = vec![first];
        let mut operators: Vec<Token> = Vec::new();
        while Self::ops(level).contains(&self.peek().tok) {
            operators.push(self.peek().clone());
            self.pos += 1;
            operands.push(self.operand(level)?);
        }
        let right_assoc = matches!(level, Level::Implies | Level::Until);
        if right_assoc {
            let (mut acc, mut depth) = operands.pop().expect("one operand at least");
            while let Some((f, d)) = operands.pop() {
                let op = operators.pop().expect("one operator between operands");
                depth = depth.max(d) + 1;
                if depth > MAX_DEPTH {
                    return Err(too_deep(op.offset));
                }
                acc = Self::combine(&op.tok, f, acc);
            }
            Ok((acc, depth))
        } else {
            let mut it = operands.into_iter();
            let (mut acc, mut depth) = it.next().expect("one operand at least");
            for ((f, d), op) in it.zip(operators) {
                depth = depth.max(d) + 1;
                if depth > MAX_DEPTH {
                    return Err(too_deep(op.offset));
                }
                acc = Self::combine(&op.tok, acc, f);
            }
            Ok((acc, depth))
        }
    }

    /// Prefix operators (collected in a loop), then a primary formula.
    fn unary(&mut self) -> Result<Sub, ParseError> {
        let mut prefix: Vec<Token> = Vec::new();
        while matches!(
            self.peek().tok,
            Tok::Not | Tok::Next | Tok::Finally | Tok::Globally
        ) {
            prefix.push(self.peek().clone());
            self.pos += 1;
        }
        let (mut f, mut depth) = self.primary()?;
        while let Some(op) = prefix.pop() {
            depth += 1;
            if depth > MAX_DEPTH {
                return Err(too_deep(op.offset));
            }
            let b = Box::new(f);
            f = match op.tok {
                Tok::Not => Formula::Not(b),
                Tok::Next => Formula::Next(b),
                Tok::Finally => Formula::Finally(b),
                _ => Formula::Globally(b),
            };
        }
        Ok((f, depth))
    }

    fn primary(&mut self) -> Result<Sub, ParseError> {
        let t = self.peek().clone();
        match t.tok {
            Tok::True => {
                self.pos += 1;
                Ok((Formula::True, 1))
            }
            Tok::False => {
                self.pos += 1;
                Ok((Formula::False, 1))
            }
            Tok::Atom(name) => {
                self.pos += 1;
                Ok((Formula::Atom(name), 1))
            }
            Tok::LParen => {
                self.parens += 1;
                if self.parens > MAX_DEPTH {
                    return Err(too_deep(t.offset));
                }
                self.pos += 1;
                let inner = self.binary(Level::Implies)?;
                let close = self.peek();
                if close.tok != Tok::RParen {
                    return Err(ParseError::new(
                        close.offset,
                        format!("expected ')' to close the '(' at column {}", t.offset + 1),
                    ));
                }
                self.pos += 1;
                self.parens -= 1;
                Ok(inner)
            }
            _ => {
                let what = if self.pos == 0 {
                    "expected a formula".to_string()
                } else {
                    format!(
                        "expected a formula after '{}'",
                        self.tokens[self.pos - 1].text
                    )
                };
                let found = match t.tok {
                    Tok::End => String::new(),
                    _ => format!(", found '{}'", t.text),
                };
                Err(ParseError::new(t.offset, format!("{what}{found}")))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_of_missing_operand() {
        let e = parse("a U").unwrap_err();
        assert_eq!(e.column(), 4);
        assert_eq!(e.to_string(), "column 4: expected a formula after 'U'");
        assert_eq!(
            e.render("a U"),
            "column 4: expected a formula after 'U'\n  a U\n     ^"
        );
    }

    #[test]
    fn operator_words_split_like_spot() {
        assert_eq!(parse("GFa").unwrap(), parse("G F a").unwrap());
        assert_eq!(parse("Xb").unwrap(), parse("X b").unwrap());
    }
}
