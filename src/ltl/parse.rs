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
    shunting_yard(&tokens)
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

/// A parsed subformula and the height of its syntax tree.
type Sub = (Formula, usize);

fn too_deep(offset: usize) -> ParseError {
    ParseError::new(
        offset,
        format!("formula too deep (more than {MAX_DEPTH} nested operators)"),
    )
}

/// Binding strength of a binary operator (1 loosest) and whether it
/// associates to the right.
fn binary_level(tok: &Tok) -> Option<(u8, bool)> {
    Some(match tok {
        Tok::Implies | Tok::Equiv => (1, true),
        Tok::Or => (2, false),
        Tok::Xor => (3, false),
        Tok::And => (4, false),
        Tok::Until | Tok::Release | Tok::WeakUntil | Tok::StrongRelease => (5, true),
        _ => return None,
    })
}

enum Pending<'t> {
    Prefix(&'t Token),
    Binary(&'t Token, u8),
    Open(&'t Token),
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
        _ => Formula::StrongRelease(a, b),
    }
}

/// Applies the operator on top of `ops` to the operands on top of `out`.
fn reduce(ops: &mut Vec<Pending>, out: &mut Vec<Sub>) -> Result<(), ParseError> {
    let (tok, node) = match ops.pop() {
        Some(Pending::Prefix(t)) => {
            let (f, d) = out.pop().expect("a prefix operator has an operand");
            let b = Box::new(f);
            let node = match t.tok {
                Tok::Not => Formula::Not(b),
                Tok::Next => Formula::Next(b),
                Tok::Finally => Formula::Finally(b),
                _ => Formula::Globally(b),
            };
            (t, (node, d + 1))
        }
        Some(Pending::Binary(t, _)) => {
            let (g, dg) = out.pop().expect("a binary operator has a right operand");
            let (f, df) = out.pop().expect("a binary operator has a left operand");
            (t, (combine(&t.tok, f, g), df.max(dg) + 1))
        }
        _ => unreachable!("only operators are reduced"),
    };
    if node.1 > MAX_DEPTH {
        return Err(too_deep(tok.offset));
    }
    out.push(node);
    Ok(())
}

/// Dijkstra's shunting-yard algorithm: no recursion, so no nesting can
/// overflow the stack; depth is checked as nodes are built.
fn shunting_yard(tokens: &[Token]) -> Result<Formula, ParseError> {
    let mut out: Vec<Sub> = Vec::new();
    let mut ops: Vec<Pending> = Vec::new();
    let mut open = 0usize;
    let mut expect_operand = true;
    for (i, t) in tokens.iter().enumerate() {
        if expect_operand {
            match &t.tok {
                Tok::Not | Tok::Next | Tok::Finally | Tok::Globally => ops.push(Pending::Prefix(t)),
                Tok::LParen => {
                    open += 1;
                    if open > MAX_DEPTH {
                        return Err(too_deep(t.offset));
                    }
                    ops.push(Pending::Open(t));
                }
                Tok::True | Tok::False | Tok::Atom(_) => {
                    out.push((
                        match &t.tok {
                            Tok::True => Formula::True,
                            Tok::False => Formula::False,
                            Tok::Atom(name) => Formula::Atom(name.clone()),
                            _ => unreachable!("constants and atoms"),
                        },
                        1,
                    ));
                    expect_operand = false;
                }
                _ if i == 0 && t.tok == Tok::End => {
                    return Err(ParseError::new(0, "empty formula"))
                }
                _ => {
                    let what = if i == 0 {
                        "expected a formula".to_string()
                    } else {
                        format!("expected a formula after '{}'", tokens[i - 1].text)
                    };
                    let found = match t.tok {
                        Tok::End => String::new(),
                        _ => format!(", found '{}'", t.text),
                    };
                    return Err(ParseError::new(t.offset, format!("{what}{found}")));
                }
            }
            continue;
        }
        if let Some((level, right)) = binary_level(&t.tok) {
            loop {
                let tighter = match ops.last() {
                    Some(Pending::Prefix(_)) => true,
                    Some(Pending::Binary(_, l)) => *l > level || (*l == level && !right),
                    _ => false,
                };
                if !tighter {
                    break;
                }
                reduce(&mut ops, &mut out)?;
            }
            ops.push(Pending::Binary(t, level));
            expect_operand = true;
            continue;
        }
        match t.tok {
            Tok::RParen | Tok::End => {
                while matches!(ops.last(), Some(Pending::Prefix(_) | Pending::Binary(..))) {
                    reduce(&mut ops, &mut out)?;
                }
                match (ops.pop(), &t.tok) {
                    (Some(Pending::Open(_)), Tok::RParen) => open -= 1,
                    (None, Tok::RParen) => return Err(ParseError::new(t.offset, "unbalanced ')'")),
                    (Some(Pending::Open(o)), _) => {
                        return Err(ParseError::new(
                            t.offset,
                            format!("expected ')' to close the '(' at column {}", o.offset + 1),
                        ))
                    }
                    _ => {
                        return Ok(out.pop().expect("a complete formula").0);
                    }
                }
            }
            _ => {
                return Err(ParseError::new(
                    t.offset,
                    format!("expected an operator before '{}'", t.text),
                ))
            }
        }
    }
    unreachable!("the token list ends with End")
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
