//! Tokens of the PRISM language (models and property files), with their line
//! and column.
//!
//! A hand-written scanner over bytes: PRISM source is ASCII outside string
//! literals and comments, so columns count characters of ASCII lines; a
//! non-ASCII byte outside a string or a comment is reported as an unexpected
//! character. Comments are PRISM's `// …` and Storm's `/* … */`.

use super::{PrismError, PrismErrorKind};

/// What a token is.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Tok<'a> {
    /// An identifier or keyword.
    Ident(&'a str),
    /// An integer literal.
    Int(i64),
    /// A decimal literal (with a dot or an exponent).
    Double(f64),
    /// A double-quoted string (label names).
    Str(&'a str),
    /// Punctuation and operators, spelled as in the source.
    Sym(&'static str),
    /// The end of the input.
    Eof,
}

/// A token and where it starts (1-based line and column).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Token<'a> {
    pub tok: Tok<'a>,
    pub line: usize,
    pub col: usize,
    /// Byte offsets of the token in the text: `text[start..end]`.
    pub start: usize,
    pub end: usize,
}

/// The operator starting at `bytes[i]`, longest match first (`<=>` before
/// `<=` before `<`).
fn symbol(bytes: &[u8], i: usize) -> Option<&'static str> {
    let at = |k: usize| bytes.get(i + k).copied().unwrap_or(0);
    Some(match (at(0), at(1)) {
        (b'<', b'=') if at(2) == b'>' => "<=>",
        (b'<', b'=') => "<=",
        (b'-', b'>') => "->",
        (b'=', b'>') => "=>",
        (b'>', b'=') => ">=",
        (b'!', b'=') => "!=",
        (b'.', b'.') => "..",
        (b'[', _) => "[",
        (b']', _) => "]",
        (b'(', _) => "(",
        (b')', _) => ")",
        (b'{', _) => "{",
        (b'}', _) => "}",
        (b';', _) => ";",
        (b':', _) => ":",
        (b',', _) => ",",
        (b'\'', _) => "'",
        (b'=', _) => "=",
        (b'<', _) => "<",
        (b'>', _) => ">",
        (b'&', _) => "&",
        (b'|', _) => "|",
        (b'!', _) => "!",
        (b'+', _) => "+",
        (b'-', _) => "-",
        (b'*', _) => "*",
        (b'/', _) => "/",
        (b'?', _) => "?",
        (b'^', _) => "^",
        (b'%', _) => "%",
        _ => return None,
    })
}

/// Splits `text` into tokens, ending with [`Tok::Eof`].
pub(crate) fn tokenize(text: &str) -> Result<Vec<Token<'_>>, PrismError> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(text.len() / 3);
    let (mut i, mut line, mut line_start) = (0usize, 1usize, 0usize);
    while i < bytes.len() {
        let c = bytes[i];
        let col = i - line_start + 1;
        if c == b'\n' {
            i += 1;
            line += 1;
            line_start = i;
        } else if c.is_ascii_whitespace() {
            i += 1;
        } else if c == b'/' && bytes.get(i + 1) == Some(&b'/') {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && bytes.get(i + 1) == Some(&b'*') {
            let (l0, c0) = (line, col);
            i += 2;
            loop {
                match bytes.get(i) {
                    None => {
                        return Err(PrismError::at(l0, c0, PrismErrorKind::UnterminatedComment))
                    }
                    Some(b'*') if bytes.get(i + 1) == Some(&b'/') => {
                        i += 2;
                        break;
                    }
                    Some(b'\n') => {
                        i += 1;
                        line += 1;
                        line_start = i;
                    }
                    Some(_) => i += 1,
                }
            }
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            out.push(Token {
                tok: Tok::Ident(&text[start..i]),
                line,
                col,
                start,
                end: i,
            });
        } else if c.is_ascii_digit() || (c == b'.' && next_is_digit(bytes, i + 1)) {
            let (tok, end) = number(text, i).map_err(|kind| PrismError::at(line, col, kind))?;
            out.push(Token {
                tok,
                line,
                col,
                start: i,
                end,
            });
            i = end;
        } else if c == b'"' {
            let start = i + 1;
            i += 1;
            while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                i += 1;
            }
            if i >= bytes.len() || bytes[i] != b'"' {
                return Err(PrismError::at(
                    line,
                    col,
                    PrismErrorKind::UnterminatedString,
                ));
            }
            out.push(Token {
                tok: Tok::Str(&text[start..i]),
                line,
                col,
                start: start - 1,
                end: i + 1,
            });
            i += 1;
        } else if let Some(sym) = symbol(bytes, i) {
            out.push(Token {
                tok: Tok::Sym(sym),
                line,
                col,
                start: i,
                end: i + sym.len(),
            });
            i += sym.len();
        } else {
            let ch = text[i..].chars().next().unwrap_or('?');
            return Err(PrismError::at(
                line,
                col,
                PrismErrorKind::UnexpectedChar(ch),
            ));
        }
    }
    out.push(Token {
        tok: Tok::Eof,
        line,
        col: i - line_start + 1,
        start: i,
        end: i,
    });
    Ok(out)
}

fn next_is_digit(bytes: &[u8], i: usize) -> bool {
    bytes.get(i).is_some_and(u8::is_ascii_digit)
}

/// Scans a number starting at `start`: digits, then a fraction only when a
/// digit follows the dot (so `0..5` is `0`, `..`, `5`), then an exponent.
fn number(text: &str, start: usize) -> Result<(Tok<'static>, usize), PrismErrorKind> {
    let bytes = text.as_bytes();
    let mut i = start;
    let mut is_double = false;
    while i < bytes.len() && bytes[i].is_ascii_digit() {
        i += 1;
    }
    if i < bytes.len() && bytes[i] == b'.' && next_is_digit(bytes, i + 1) {
        is_double = true;
        i += 1;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
    }
    if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
        let mut j = i + 1;
        if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
            j += 1;
        }
        if next_is_digit(bytes, j) {
            is_double = true;
            i = j;
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
        }
    }
    let s = &text[start..i];
    let tok = if is_double {
        Tok::Double(
            s.parse::<f64>()
                .map_err(|_| PrismErrorKind::BadNumber(s.to_string()))?,
        )
    } else {
        Tok::Int(
            s.parse::<i64>()
                .map_err(|_| PrismErrorKind::BadNumber(s.to_string()))?,
        )
    };
    Ok((tok, i))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(s: &str) -> Vec<Tok<'_>> {
        tokenize(s).unwrap().into_iter().map(|t| t.tok).collect()
    }

    #[test]
    fn ranges_fractions_and_comments() {
        assert_eq!(
            toks("s:[0..10]; // x\n1/3 0.5 1e-2"),
            vec![
                Tok::Ident("s"),
                Tok::Sym(":"),
                Tok::Sym("["),
                Tok::Int(0),
                Tok::Sym(".."),
                Tok::Int(10),
                Tok::Sym("]"),
                Tok::Sym(";"),
                Tok::Int(1),
                Tok::Sym("/"),
                Tok::Int(3),
                Tok::Double(0.5),
                Tok::Double(0.01),
                Tok::Eof
            ]
        );
    }

    #[test]
    fn positions_are_one_based() {
        let t = tokenize("a\n  <=> \"x\"").unwrap();
        assert_eq!((t[1].line, t[1].col), (2, 3));
        assert_eq!(t[2].tok, Tok::Str("x"));
        let e = tokenize("a\n  #").unwrap_err();
        assert_eq!((e.line, e.column), (2, 3));
    }
}
