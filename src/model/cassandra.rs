//! Cassandra's `.pomdp` text format: parser and writer.
//!
//! The format (Cassandra, *pomdp-solve* file format, 1999) is the lingua
//! franca of POMDP solvers; every classic benchmark in
//! `../shared/benchmarks/` uses it. The parser reads the whole format: the
//! preamble (`discount:`, `values: reward|cost`, `states/actions/observations:`
//! as a count or a list of names, `start:` as a vector, `uniform`, a state,
//! `start include:` / `start exclude:`), then `T:`, `O:` and `R:` entries with
//! `*` wildcards in every position, in the single-entry, row and matrix
//! forms, plus `identity` and `uniform`. A number's sign may stand as its own
//! token (`- 2`, `+ 0.5`), as Cassandra's grammar has it. Later entries override earlier ones,
//! zeros included. `R: a : s : s' : o` entries are reduced to the expected
//! immediate reward `R(s, a) = Σ_{s', o} T(s'|s,a) O(o|s',a) r(s,a,s',o)`,
//! which is all that [`Pomdp`] stores.
//!
//! Where it fits: a loader behind [`crate::model::load::load_model`]; the
//! result still goes through [`crate::model::validate`](fn@crate::model::validate).
//!
//! Cost: one pass over the text with a hand-written lexer (no allocation per
//! token), O(text + nnz). Rows are kept sorted while parsing so an override
//! is a binary search. The alternative rejected, a parser generator grammar,
//! would need a dependency and makes line/column errors harder to control.
//!
//! The writer follows the conventions that other tools read (see
//! `reference/sarsop.md`): `0.5`-style numbers (never `.5`), `start:` as a
//! full vector, `values: reward`, at least one `R:` line, and shortest
//! round-trip float formatting so that write → parse gives the same model.
//! Labels and terminal states have no place in the format and are not
//! written.

use std::collections::HashMap;
use std::fmt::{self, Write as _};

use thiserror::Error;

use super::memory::{estimate_bytes, MemoryError, MemoryLimit, ModelShape};
use super::pomdp::{Distribution, Pomdp};
use super::sparse::SparseMatrix;

/// A parse error with the 1-based line and column where it was found.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("line {line}, column {column}: {kind}")]
pub struct ParseError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in bytes).
    pub column: usize,
    /// What went wrong.
    pub kind: ParseErrorKind,
}

/// What went wrong in a `.pomdp` file.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ParseErrorKind {
    /// A token other than the one the grammar needs.
    #[error("expected {expected}, found {found}")]
    Expected {
        /// What the grammar needs here.
        expected: String,
        /// What was found (quoted token or `end of input`).
        found: String,
    },
    /// A state, action or observation name that was not declared.
    #[error("unknown {kind} `{name}`")]
    UnknownName {
        /// `state`, `action` or `observation`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// An index not below the declared count.
    #[error("{kind} index {index} is out of range (there are {count})")]
    Index {
        /// `state`, `action` or `observation`.
        kind: &'static str,
        /// The index.
        index: u64,
        /// The declared count.
        count: usize,
    },
    /// A preamble item declared twice, or too late.
    #[error("{0}")]
    Preamble(String),
    /// The model would exceed the memory limit.
    #[error(transparent)]
    Memory(#[from] MemoryError),
}

/// Parser options.
#[derive(Clone, Copy, Debug, Default)]
pub struct ParseConfig {
    /// Refuse models whose estimated size exceeds this limit.
    pub memory_limit: MemoryLimit,
}

/// Parses a `.pomdp` text with the default memory limit.
pub fn parse(text: &str) -> Result<Pomdp, ParseError> {
    parse_with(text, &ParseConfig::default())
}

/// Parses a `.pomdp` text.
pub fn parse_with(text: &str, config: &ParseConfig) -> Result<Pomdp, ParseError> {
    let mut p = Parser {
        lex: Lexer::new(text),
        limit: config.memory_limit,
        discount: None,
        cost: false,
        states: None,
        actions: None,
        observations: None,
        start: None,
        tables: None,
        rewards: Vec::new(),
    };
    p.run()?;
    p.finish()
}

// ---------------------------------------------------------------- lexer

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Colon,
    Word,
    Eof,
}

#[derive(Clone, Copy, Debug)]
struct Tok<'a> {
    kind: Kind,
    /// The word; for a number with a detached sign (`- 2`), the number
    /// without its sign.
    text: &'a str,
    line: u32,
    col: u32,
    /// A sign written as its own token before a number (`-` in `- 2`), which
    /// Cassandra's grammar reads as part of the number; `None` otherwise.
    sign: Option<u8>,
}

impl Tok<'_> {
    fn describe(&self) -> String {
        match (self.kind, self.sign) {
            (Kind::Eof, _) => "end of input".to_string(),
            (_, Some(sign)) => format!("`{} {}`", sign as char, self.text),
            _ => format!("`{}`", self.text),
        }
    }

    fn is_word(&self, w: &str) -> bool {
        self.kind == Kind::Word && self.text == w
    }

    fn number(&self) -> Option<f64> {
        if self.kind != Kind::Word {
            return None;
        }
        let first = *self.text.as_bytes().first()?;
        if !(first.is_ascii_digit() || matches!(first, b'.' | b'+' | b'-')) {
            return None;
        }
        let v = self.text.parse::<f64>().ok().filter(|v| v.is_finite())?;
        Some(if self.sign == Some(b'-') { -v } else { v })
    }

    /// An index: digits only, no sign (Cassandra's grammar has no signed
    /// indices).
    fn integer(&self) -> Option<u64> {
        if self.kind == Kind::Word
            && self.sign.is_none()
            && self.text.bytes().all(|b| b.is_ascii_digit())
        {
            // An all-digit token too long for u64 is still an index (out of
            // range), not a name.
            Some(self.text.parse::<u64>().unwrap_or(u64::MAX))
        } else {
            None
        }
    }
}

struct Lexer<'a> {
    text: &'a str,
    pos: usize,
    line: u32,
    line_start: usize,
    buf: [Option<Tok<'a>>; 2],
}

impl<'a> Lexer<'a> {
    fn new(text: &'a str) -> Lexer<'a> {
        Lexer {
            text,
            pos: 0,
            line: 1,
            line_start: 0,
            buf: [None, None],
        }
    }

    /// The next token. A lone `+` or `-` followed (after blanks, line
    /// breaks or comments) by an unsigned number is one number token, as in
    /// pomdp-solve's scanner and grammar (`number: optional_sign INTTOK |
    /// optional_sign FLOATTOK`), so `- 2` and `-2` read alike wherever a
    /// number may stand.
    fn scan(&mut self) -> Tok<'a> {
        let t = self.scan_one();
        if !(t.kind == Kind::Word && matches!(t.text, "+" | "-")) {
            return t;
        }
        let saved = (self.pos, self.line, self.line_start);
        let next = self.scan_one();
        let unsigned = next.kind == Kind::Word
            && next
                .text
                .as_bytes()
                .first()
                .is_some_and(|b| b.is_ascii_digit() || *b == b'.');
        if unsigned && next.number().is_some() {
            return Tok {
                sign: Some(t.text.as_bytes()[0]),
                line: t.line,
                col: t.col,
                ..next
            };
        }
        (self.pos, self.line, self.line_start) = saved;
        t
    }

    fn scan_one(&mut self) -> Tok<'a> {
        let bytes = self.text.as_bytes();
        loop {
            match bytes.get(self.pos) {
                Some(b'\n') => {
                    self.pos += 1;
                    self.line += 1;
                    self.line_start = self.pos;
                }
                Some(b) if b.is_ascii_whitespace() => self.pos += 1,
                Some(b'#') => {
                    while self.pos < bytes.len() && bytes[self.pos] != b'\n' {
                        self.pos += 1;
                    }
                }
                _ => break,
            }
        }
        let start = self.pos;
        let col = (start - self.line_start + 1) as u32;
        let line = self.line;
        match bytes.get(start) {
            None => Tok {
                kind: Kind::Eof,
                text: "",
                line,
                col,
                sign: None,
            },
            Some(b':') => {
                self.pos += 1;
                Tok {
                    kind: Kind::Colon,
                    text: &self.text[start..start + 1],
                    line,
                    col,
                    sign: None,
                }
            }
            Some(_) => {
                while let Some(&b) = bytes.get(self.pos) {
                    if b.is_ascii_whitespace() || b == b':' || b == b'#' {
                        break;
                    }
                    self.pos += 1;
                }
                // Stop at a char boundary: the loop only stops on ASCII bytes
                // or the end, both boundaries.
                Tok {
                    kind: Kind::Word,
                    text: &self.text[start..self.pos],
                    line,
                    col,
                    sign: None,
                }
            }
        }
    }

    fn peek(&mut self) -> Tok<'a> {
        if self.buf[0].is_none() {
            self.buf[0] = Some(self.scan());
        }
        self.buf[0].expect("filled above")
    }

    fn peek2(&mut self) -> Tok<'a> {
        self.peek();
        if self.buf[1].is_none() {
            self.buf[1] = Some(self.scan());
        }
        self.buf[1].expect("filled above")
    }

    fn next(&mut self) -> Tok<'a> {
        let t = self.peek();
        self.buf[0] = self.buf[1].take();
        t
    }
}

// ---------------------------------------------------------------- parser

struct Names {
    names: Vec<String>,
    /// Name → index; empty when the section was declared by a count.
    index: HashMap<String, u32>,
}

impl Names {
    fn len(&self) -> usize {
        self.names.len()
    }
}

/// A sorted, zero-free row under construction.
type RowBuf = Vec<(u32, f64)>;

struct Tables {
    /// `[a][s]`.
    trans: Vec<Vec<RowBuf>>,
    /// `[a][s']`.
    obs: Vec<Vec<RowBuf>>,
    /// Stored entries, for the memory limit.
    stored: u64,
}

/// Which table a `T:` or `O:` entry writes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Table {
    /// Rows `s → s'`.
    Transition,
    /// Rows `s' → o`.
    Observation,
}

/// `None` is the `*` wildcard.
type Ref = Option<u32>;

enum RBody {
    Value { next: Ref, obs: Ref, value: f64 },
    Row { next: Ref, values: Vec<f64> },
    Matrix { values: Vec<f64> },
}

struct RStmt {
    action: Ref,
    state: Ref,
    body: RBody,
}

struct Parser<'a> {
    lex: Lexer<'a>,
    limit: MemoryLimit,
    discount: Option<f64>,
    cost: bool,
    states: Option<Names>,
    actions: Option<Names>,
    observations: Option<Names>,
    start: Option<Distribution>,
    tables: Option<Tables>,
    rewards: Vec<RStmt>,
}

const KEYWORDS: [&str; 9] = [
    "discount",
    "values",
    "states",
    "actions",
    "observations",
    "start",
    "T",
    "O",
    "R",
];

fn err_at(t: &Tok<'_>, kind: ParseErrorKind) -> ParseError {
    ParseError {
        line: t.line as usize,
        column: t.col as usize,
        kind,
    }
}

fn expected(t: &Tok<'_>, what: &str) -> ParseError {
    err_at(
        t,
        ParseErrorKind::Expected {
            expected: what.to_string(),
            found: t.describe(),
        },
    )
}

#[derive(Clone, Copy)]
enum Sec {
    State,
    Action,
    Observation,
}

impl Sec {
    fn kind(self) -> &'static str {
        match self {
            Sec::State => "state",
            Sec::Action => "action",
            Sec::Observation => "observation",
        }
    }
}

/// Sets `row[col] = p` (removing the entry when `p` is zero); returns the
/// change in stored entries.
fn set_entry(row: &mut RowBuf, col: u32, p: f64) -> i64 {
    match row.binary_search_by_key(&col, |&(c, _)| c) {
        Ok(i) if p == 0.0 => {
            row.remove(i);
            -1
        }
        Ok(i) => {
            row[i].1 = p;
            0
        }
        Err(_) if p == 0.0 => 0,
        Err(i) => {
            row.insert(i, (col, p));
            1
        }
    }
}

/// Replaces `row` by the dense `values`; returns the change in stored entries.
fn set_dense(row: &mut RowBuf, values: impl Iterator<Item = f64>) -> i64 {
    let before = row.len() as i64;
    row.clear();
    row.extend(
        values
            .enumerate()
            .filter(|&(_, v)| v != 0.0)
            .map(|(c, v)| (c as u32, v)),
    );
    row.len() as i64 - before
}

fn expand(r: Ref, n: usize) -> std::ops::Range<u32> {
    match r {
        Some(i) => i..i + 1,
        None => 0..n as u32,
    }
}

impl<'a> Parser<'a> {
    fn run(&mut self) -> Result<(), ParseError> {
        loop {
            let t = self.lex.next();
            match t.kind {
                Kind::Eof => return Ok(()),
                Kind::Colon => return Err(expected(&t, "a keyword")),
                Kind::Word => {}
            }
            if t.text == "start" {
                let n = self.lex.peek();
                if n.is_word("include") || n.is_word("exclude") {
                    self.lex.next();
                    self.colon()?;
                    self.start_list(&t, n.text == "include")?;
                    continue;
                }
            }
            if !KEYWORDS.contains(&t.text) {
                return Err(expected(
                    &t,
                    "a keyword (discount, values, states, actions, observations, start, T, O, R)",
                ));
            }
            self.colon()?;
            match t.text {
                "discount" => {
                    let v = self.number("a discount factor")?;
                    self.discount = Some(v);
                }
                "values" => {
                    let v = self.lex.next();
                    self.cost = match v.text {
                        "reward" if v.kind == Kind::Word => false,
                        "cost" if v.kind == Kind::Word => true,
                        _ => return Err(expected(&v, "`reward` or `cost`")),
                    };
                }
                "states" => self.declare(&t, Sec::State)?,
                "actions" => self.declare(&t, Sec::Action)?,
                "observations" => self.declare(&t, Sec::Observation)?,
                "start" => self.start(&t)?,
                "T" => self.transition(&t)?,
                "O" => self.observation(&t)?,
                _ => self.reward(&t)?,
            }
        }
    }

    fn colon(&mut self) -> Result<(), ParseError> {
        let c = self.lex.next();
        if c.kind == Kind::Colon {
            Ok(())
        } else {
            Err(expected(&c, "`:`"))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, ParseError> {
        let t = self.lex.next();
        t.number().ok_or_else(|| expected(&t, what))
    }

    fn names(&self, sec: Sec) -> Option<&Names> {
        match sec {
            Sec::State => self.states.as_ref(),
            Sec::Action => self.actions.as_ref(),
            Sec::Observation => self.observations.as_ref(),
        }
    }

    fn declare(&mut self, kw: &Tok<'a>, sec: Sec) -> Result<(), ParseError> {
        if self.names(sec).is_some() || self.tables.is_some() {
            return Err(err_at(
                kw,
                ParseErrorKind::Preamble(format!(
                    "`{}:` declared twice or after the tables",
                    kw.text
                )),
            ));
        }
        let first = self.lex.peek();
        let names = if let Some(n) = first.integer() {
            self.lex.next();
            let others = [Sec::State, Sec::Action, Sec::Observation]
                .iter()
                .map(|&s| self.names(s).map_or(1, |x| x.len() as u64))
                .product::<u64>();
            let shape = ModelShape {
                states: n,
                actions: others,
                observations: 1,
                ..ModelShape::default()
            };
            self.limit
                .check(&shape)
                .map_err(|e| err_at(&first, e.into()))?;
            Names {
                names: (0..n).map(|i| i.to_string()).collect(),
                index: HashMap::new(),
            }
        } else {
            let mut names = Vec::new();
            let mut index = HashMap::new();
            loop {
                let t = self.lex.peek();
                if t.kind != Kind::Word {
                    break;
                }
                let after = self.lex.peek2();
                if after.kind == Kind::Colon
                    || (t.text == "start" && (after.is_word("include") || after.is_word("exclude")))
                {
                    break;
                }
                self.lex.next();
                if !is_identifier(t.text) {
                    return Err(expected(
                        &t,
                        &format!("a {} name ([a-zA-Z][a-zA-Z0-9_-]*)", sec.kind()),
                    ));
                }
                if index
                    .insert(t.text.to_string(), names.len() as u32)
                    .is_some()
                {
                    return Err(err_at(
                        &t,
                        ParseErrorKind::Preamble(format!(
                            "duplicate {} name `{}`",
                            sec.kind(),
                            t.text
                        )),
                    ));
                }
                names.push(t.text.to_string());
            }
            if names.is_empty() {
                return Err(expected(&first, "a count or a list of names"));
            }
            Names { names, index }
        };
        match sec {
            Sec::State => self.states = Some(names),
            Sec::Action => self.actions = Some(names),
            Sec::Observation => self.observations = Some(names),
        }
        Ok(())
    }

    fn n(&self, sec: Sec) -> usize {
        self.names(sec).map_or(0, Names::len)
    }

    fn require(&self, kw: &Tok<'a>, secs: &[Sec]) -> Result<(), ParseError> {
        for &s in secs {
            if self.names(s).is_none() {
                return Err(err_at(
                    kw,
                    ParseErrorKind::Preamble(format!(
                        "`{}:` comes before `{}s:` is declared",
                        kw.text,
                        s.kind()
                    )),
                ));
            }
        }
        Ok(())
    }

    /// Resolves a name or an index (no wildcard).
    fn resolve(&self, t: &Tok<'a>, sec: Sec) -> Result<u32, ParseError> {
        let names = self.names(sec).expect("required before");
        if let Some(i) = t.integer() {
            if i < names.len() as u64 {
                return Ok(i as u32);
            }
            return Err(err_at(
                t,
                ParseErrorKind::Index {
                    kind: sec.kind(),
                    index: i,
                    count: names.len(),
                },
            ));
        }
        if t.kind != Kind::Word {
            return Err(expected(t, &format!("a {} name or index", sec.kind())));
        }
        names.index.get(t.text).copied().ok_or_else(|| {
            err_at(
                t,
                ParseErrorKind::UnknownName {
                    kind: sec.kind(),
                    name: t.text.to_string(),
                },
            )
        })
    }

    /// A name, an index or `*`.
    fn reference(&mut self, sec: Sec) -> Result<Ref, ParseError> {
        let t = self.lex.next();
        if t.is_word("*") {
            Ok(None)
        } else {
            self.resolve(&t, sec).map(Some)
        }
    }

    fn start(&mut self, kw: &Tok<'a>) -> Result<(), ParseError> {
        self.require(kw, &[Sec::State])?;
        let ns = self.n(Sec::State);
        let t = self.lex.peek();
        if t.is_word("uniform") {
            self.lex.next();
            self.start = Some(uniform(ns));
            return Ok(());
        }
        if t.number().is_none() {
            self.lex.next();
            let s = self.resolve(&t, Sec::State)?;
            self.start = Some(vec![(s, 1.0)]);
            return Ok(());
        }
        if let Some(i) = t.integer() {
            // A single integer is a state index unless it is the whole vector
            // of a one-state model.
            let lone = self.lex.peek2().number().is_none();
            if lone && (ns > 1 || i == 0) {
                self.lex.next();
                let s = self.resolve(&t, Sec::State)?;
                self.start = Some(vec![(s, 1.0)]);
                return Ok(());
            }
        }
        let mut dist = Vec::new();
        for s in 0..ns {
            let v = self.number("a start probability")?;
            if v != 0.0 {
                dist.push((s as u32, v));
            }
        }
        self.start = Some(dist);
        Ok(())
    }

    fn start_list(&mut self, kw: &Tok<'a>, include: bool) -> Result<(), ParseError> {
        self.require(kw, &[Sec::State])?;
        let ns = self.n(Sec::State);
        let mut member = vec![!include; ns];
        let mut any = false;
        loop {
            let t = self.lex.peek();
            if t.kind != Kind::Word || self.lex.peek2().kind == Kind::Colon {
                break;
            }
            self.lex.next();
            let s = self.resolve(&t, Sec::State)?;
            member[s as usize] = include;
            any = true;
        }
        if !any {
            return Err(expected(&self.lex.peek(), "a list of states"));
        }
        let k = member.iter().filter(|&&m| m).count();
        if k == 0 {
            return Err(err_at(
                kw,
                ParseErrorKind::Preamble("`start exclude:` excludes every state".to_string()),
            ));
        }
        let p = 1.0 / k as f64;
        self.start = Some(
            member
                .iter()
                .enumerate()
                .filter(|&(_, &m)| m)
                .map(|(s, _)| (s as u32, p))
                .collect(),
        );
        Ok(())
    }

    fn tables(&mut self, kw: &Tok<'a>) -> Result<&mut Tables, ParseError> {
        self.require(kw, &[Sec::State, Sec::Action, Sec::Observation])?;
        if self.tables.is_none() {
            let (ns, na) = (self.n(Sec::State), self.n(Sec::Action));
            let shape = self.shape(0);
            // Row buffers: two Vec headers per (action, state).
            let bytes = estimate_bytes(&shape).saturating_add((ns as u64) * (na as u64) * 48);
            self.limit
                .check_bytes(bytes)
                .map_err(|e| err_at(kw, e.into()))?;
            self.tables = Some(Tables {
                trans: (0..na).map(|_| vec![Vec::new(); ns]).collect(),
                obs: (0..na).map(|_| vec![Vec::new(); ns]).collect(),
                stored: 0,
            });
        }
        Ok(self.tables.as_mut().expect("created above"))
    }

    fn shape(&self, extra: u64) -> ModelShape {
        ModelShape {
            states: self.n(Sec::State) as u64,
            actions: self.n(Sec::Action) as u64,
            observations: self.n(Sec::Observation) as u64,
            transition_nonzeros: self.tables.as_ref().map_or(0, |t| t.stored) + extra,
            observation_nonzeros: 0,
        }
    }

    /// Refuses to add `extra` stored entries beyond the limit.
    fn grow(&self, at: &Tok<'a>, extra: u64) -> Result<(), ParseError> {
        let ns = self.n(Sec::State) as u64;
        let na = self.n(Sec::Action) as u64;
        let bytes = estimate_bytes(&self.shape(extra)).saturating_add(ns * na * 48);
        self.limit
            .check_bytes(bytes)
            .map_err(|e| err_at(at, e.into()))
    }

    fn transition(&mut self, kw: &Tok<'a>) -> Result<(), ParseError> {
        self.entry(kw, Table::Transition)
    }

    fn observation(&mut self, kw: &Tok<'a>) -> Result<(), ParseError> {
        self.entry(kw, Table::Observation)
    }

    /// `T:` or `O:` entries: rows `s → s'` or `s' → o`.
    fn entry(&mut self, kw: &Tok<'a>, table: Table) -> Result<(), ParseError> {
        self.tables(kw)?;
        let ns = self.n(Sec::State);
        let (col_sec, n_cols) = if table == Table::Observation {
            (Sec::Observation, self.n(Sec::Observation))
        } else {
            (Sec::State, ns)
        };
        let a = self.reference(Sec::Action)?;
        if self.lex.peek().kind != Kind::Colon {
            // Matrix, `identity` or `uniform`.
            let t = self.lex.peek();
            if t.is_word("identity") || t.is_word("uniform") {
                self.lex.next();
                let identity = t.text == "identity";
                if identity && n_cols != ns {
                    return Err(err_at(
                        &t,
                        ParseErrorKind::Preamble(format!(
                            "`identity` needs as many observations as states ({n_cols} ≠ {ns})"
                        )),
                    ));
                }
                let per_row = if identity { 1 } else { n_cols as u64 };
                let rows = expand(a, self.n(Sec::Action)).len() as u64 * ns as u64;
                self.grow(&t, per_row.saturating_mul(rows))?;
                for ai in expand(a, self.n(Sec::Action)) {
                    for s in 0..ns {
                        let d = if identity {
                            set_dense_identity(self.row(table, ai, s as u32), s as u32)
                        } else {
                            let p = 1.0 / n_cols as f64;
                            set_dense(self.row(table, ai, s as u32), (0..n_cols).map(|_| p))
                        };
                        self.add_stored(d);
                    }
                }
                return Ok(());
            }
            for s in 0..ns {
                self.row_values(a, s as u32, n_cols, table)?;
            }
            return Ok(());
        }
        self.lex.next();
        let s = self.reference(Sec::State)?;
        if self.lex.peek().kind != Kind::Colon {
            let t = self.lex.peek();
            if t.is_word("uniform") {
                self.lex.next();
                let rows = expand(a, self.n(Sec::Action)).len() as u64 * expand(s, ns).len() as u64;
                self.grow(&t, (n_cols as u64).saturating_mul(rows))?;
                let p = 1.0 / n_cols as f64;
                for ai in expand(a, self.n(Sec::Action)) {
                    for si in expand(s, ns) {
                        let d = set_dense(self.row(table, ai, si), (0..n_cols).map(|_| p));
                        self.add_stored(d);
                    }
                }
                return Ok(());
            }
            return match s {
                Some(si) => self.row_values(a, si, n_cols, table),
                None => {
                    let values = self.read_values(n_cols)?;
                    for si in 0..ns as u32 {
                        self.set_rows(a, si, &values, table)?;
                    }
                    Ok(())
                }
            };
        }
        self.lex.next();
        let c = self.reference(col_sec)?;
        let pt = self.lex.peek();
        let p = self.number("a probability")?;
        let n_actions = self.n(Sec::Action);
        if c.is_none() && p != 0.0 {
            let rows = expand(a, n_actions).len() as u64 * expand(s, ns).len() as u64;
            self.grow(&pt, (n_cols as u64).saturating_mul(rows))?;
        } else if c.is_some() {
            self.grow(&pt, 1)?;
        }
        for ai in expand(a, n_actions) {
            for si in expand(s, ns) {
                let row = self.row(table, ai, si);
                let d = match c {
                    Some(ci) => set_entry(row, ci, p),
                    None => set_dense(row, (0..n_cols).map(|_| p)),
                };
                self.add_stored(d);
            }
        }
        Ok(())
    }

    fn row(&mut self, table: Table, a: u32, s: u32) -> &mut RowBuf {
        let t = self.tables.as_mut().expect("tables exist");
        if table == Table::Observation {
            &mut t.obs[a as usize][s as usize]
        } else {
            &mut t.trans[a as usize][s as usize]
        }
    }

    fn add_stored(&mut self, d: i64) {
        let t = self.tables.as_mut().expect("tables exist");
        t.stored = (t.stored as i64 + d).max(0) as u64;
    }

    fn read_values(&mut self, n: usize) -> Result<Vec<f64>, ParseError> {
        let mut v = Vec::new();
        for _ in 0..n {
            v.push(self.number("a probability")?);
        }
        Ok(v)
    }

    /// Reads one row of `n_cols` values and sets row `s` of every action `a`
    /// matches.
    fn row_values(
        &mut self,
        a: Ref,
        s: u32,
        n_cols: usize,
        table: Table,
    ) -> Result<(), ParseError> {
        let values = self.read_values(n_cols)?;
        self.set_rows(a, s, &values, table)
    }

    fn set_rows(&mut self, a: Ref, s: u32, values: &[f64], table: Table) -> Result<(), ParseError> {
        let at = self.lex.peek();
        let nnz = values.iter().filter(|&&v| v != 0.0).count() as u64;
        let n_actions = self.n(Sec::Action);
        self.grow(&at, nnz * expand(a, n_actions).len() as u64)?;
        for ai in expand(a, n_actions) {
            let d = set_dense(self.row(table, ai, s), values.iter().copied());
            self.add_stored(d);
        }
        Ok(())
    }

    fn reward(&mut self, kw: &Tok<'a>) -> Result<(), ParseError> {
        self.tables(kw)?;
        let (ns, no) = (self.n(Sec::State), self.n(Sec::Observation));
        let action = self.reference(Sec::Action)?;
        self.colon()?;
        let state = self.reference(Sec::State)?;
        let body = if self.lex.peek().kind != Kind::Colon {
            RBody::Matrix {
                values: self.read_values(ns.saturating_mul(no))?,
            }
        } else {
            self.lex.next();
            let next = self.reference(Sec::State)?;
            if self.lex.peek().kind != Kind::Colon {
                RBody::Row {
                    next,
                    values: self.read_values(no)?,
                }
            } else {
                self.lex.next();
                let obs = self.reference(Sec::Observation)?;
                let value = self.number("a reward")?;
                RBody::Value { next, obs, value }
            }
        };
        self.rewards.push(RStmt {
            action,
            state,
            body,
        });
        Ok(())
    }

    fn finish(mut self) -> Result<Pomdp, ParseError> {
        let end = self.lex.peek();
        let missing = |what: &str| {
            err_at(
                &end,
                ParseErrorKind::Preamble(format!("the file declares no `{what}:`")),
            )
        };
        let states = self.states.take().ok_or_else(|| missing("states"))?;
        let actions = self.actions.take().ok_or_else(|| missing("actions"))?;
        let observations = self
            .observations
            .take()
            .ok_or_else(|| missing("observations"))?;
        let (ns, na, no) = (states.len(), actions.len(), observations.len());
        if self.tables.is_none() {
            self.states = Some(states);
            self.actions = Some(actions);
            self.observations = Some(observations);
            self.tables(&end)?;
            return Parser::finish(self);
        }
        let tables = self.tables.take().expect("checked above");
        let to_matrix = |rows: Vec<Vec<RowBuf>>, n_cols: usize| -> Vec<SparseMatrix> {
            rows.into_iter()
                .map(|rs| {
                    let mut m = SparseMatrix::with_cols(n_cols);
                    for mut r in rs {
                        m.push_row(&mut r);
                    }
                    m
                })
                .collect()
        };
        let transitions = to_matrix(tables.trans, ns);
        let observation_probs = to_matrix(tables.obs, no);
        let mut rewards =
            expected_rewards(&self.rewards, &transitions, &observation_probs, na, ns, no);
        if self.cost {
            for r in rewards.iter_mut().flatten() {
                *r = -*r;
            }
        }
        Ok(Pomdp {
            states: states.names,
            actions: actions.names,
            observations: observations.names,
            discount: self.discount.unwrap_or(1.0),
            transitions,
            observation_probs,
            rewards,
            initial: self.start.take().unwrap_or_else(|| uniform(ns)),
            labels: Default::default(),
            terminal: Vec::new(),
        })
    }
}

fn set_dense_identity(row: &mut RowBuf, s: u32) -> i64 {
    let before = row.len() as i64;
    row.clear();
    row.push((s, 1.0));
    1 - before
}

fn uniform(n: usize) -> Distribution {
    let p = 1.0 / n as f64;
    (0..n as u32).map(|s| (s, p)).collect()
}

fn matches(r: Ref, i: u32) -> bool {
    r.is_none_or(|x| x == i)
}

impl RStmt {
    /// `r(s, a, s', o)` if this statement covers `(s', o)`.
    fn value(&self, next: u32, obs: u32, no: usize) -> Option<f64> {
        match &self.body {
            RBody::Value {
                next: n,
                obs: o,
                value,
            } => (matches(*n, next) && matches(*o, obs)).then_some(*value),
            RBody::Row { next: n, values } => matches(*n, next).then(|| values[obs as usize]),
            RBody::Matrix { values } => Some(values[next as usize * no + obs as usize]),
        }
    }

    /// The value if this statement sets every `o` of `s'` to one number.
    fn flat_for(&self, next: u32) -> Option<f64> {
        match &self.body {
            RBody::Value {
                next: n,
                obs: None,
                value,
            } if matches(*n, next) => Some(*value),
            _ => None,
        }
    }

    fn covers_next(&self, next: u32) -> bool {
        match &self.body {
            RBody::Value { next: n, .. } | RBody::Row { next: n, .. } => matches(*n, next),
            RBody::Matrix { .. } => true,
        }
    }
}

/// Reduces `R:` statements to `R(s, a)`, the last matching statement winning
/// for each `(a, s, s', o)`.
fn expected_rewards(
    stmts: &[RStmt],
    trans: &[SparseMatrix],
    obs: &[SparseMatrix],
    na: usize,
    ns: usize,
    no: usize,
) -> Vec<Vec<f64>> {
    let mut rewards = vec![vec![0.0; ns]; na];
    if stmts.is_empty() {
        return rewards;
    }
    let mut specific: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    let mut wild: Vec<usize> = Vec::new();
    for (i, st) in stmts.iter().enumerate() {
        match (st.action, st.state) {
            (Some(a), Some(s)) => specific.entry((a, s)).or_default().push(i),
            _ => wild.push(i),
        }
    }
    let mut cands: Vec<usize> = Vec::new();
    for a in 0..na as u32 {
        for s in 0..ns as u32 {
            cands.clear();
            let spec = specific.get(&(a, s)).map_or(&[][..], Vec::as_slice);
            let w = wild
                .iter()
                .copied()
                .filter(|&i| matches(stmts[i].action, a) && matches(stmts[i].state, s));
            // Merge two increasing index lists.
            let mut spec_it = spec.iter().copied().peekable();
            for wi in w {
                while let Some(&si) = spec_it.peek() {
                    if si < wi {
                        cands.push(si);
                        spec_it.next();
                    } else {
                        break;
                    }
                }
                cands.push(wi);
            }
            cands.extend(spec_it);
            let Some(&last) = cands.last() else { continue };
            if let RBody::Value {
                next: None,
                obs: None,
                value,
            } = stmts[last].body
            {
                rewards[a as usize][s as usize] = value;
                continue;
            }
            let mut total = 0.0;
            for (next, pt) in trans[a as usize].row(s as usize).iter() {
                let Some(&top) = cands.iter().rev().find(|&&i| stmts[i].covers_next(next)) else {
                    continue;
                };
                if let Some(v) = stmts[top].flat_for(next) {
                    total += pt * v;
                    continue;
                }
                for (o, po) in obs[a as usize].row(next as usize).iter() {
                    let r = cands
                        .iter()
                        .rev()
                        .find_map(|&i| stmts[i].value(next, o, no))
                        .unwrap_or(0.0);
                    total += pt * po * r;
                }
            }
            rewards[a as usize][s as usize] = total;
        }
    }
    rewards
}

// ---------------------------------------------------------------- writer

/// Whether `name` is a Cassandra identifier (`[a-zA-Z][a-zA-Z0-9_-]*`, and
/// not `uniform`, `identity` or `reset`, which the grammar reads as forms).
pub fn is_identifier(name: &str) -> bool {
    let mut b = name.bytes();
    let ok_first = b.next().is_some_and(|c| c.is_ascii_alphabetic());
    ok_first
        && b.all(|c| c.is_ascii_alphanumeric() || c == b'_' || c == b'-')
        && !matches!(name, "uniform" | "identity" | "reset")
}

/// How a section is declared and referred to.
struct Decl<'m> {
    names: &'m [String],
    by_name: bool,
}

impl<'m> Decl<'m> {
    fn new(names: &'m [String]) -> Decl<'m> {
        let unique = {
            let mut seen = std::collections::HashSet::new();
            names.iter().all(|n| seen.insert(n.as_str()))
        };
        let is_default = names.iter().enumerate().all(|(i, n)| *n == i.to_string());
        Decl {
            names,
            by_name: !is_default && unique && names.iter().all(|n| is_identifier(n)),
        }
    }

    fn header(&self, out: &mut String, key: &str) {
        if self.by_name {
            let _ = writeln!(out, "{key}: {}", self.names.join(" "));
        } else {
            let _ = writeln!(out, "{key}: {}", self.names.len());
        }
    }

    fn name(&self, i: u32) -> Name<'_> {
        Name(self, i)
    }
}

struct Name<'d>(&'d Decl<'d>, u32);

impl fmt::Display for Name<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.by_name {
            f.write_str(&self.0.names[self.1 as usize])
        } else {
            write!(f, "{}", self.1)
        }
    }
}

/// Formats a float in the shortest form that parses back to the same value,
/// with a leading digit (`0.5`, never `.5`).
fn num(v: f64) -> String {
    let s = format!("{v}");
    if v == 0.0 {
        "0".to_string()
    } else {
        s
    }
}

/// Writes `m` as a `.pomdp` text (labels and terminal states are not part of
/// the format and are dropped).
pub fn write(m: &Pomdp) -> String {
    let mut out = String::new();
    let states = Decl::new(&m.states);
    let actions = Decl::new(&m.actions);
    let observations = Decl::new(&m.observations);
    out.push_str("# written by pomcheck\n");
    for (kind, d) in [
        ("state", &states),
        ("action", &actions),
        ("observation", &observations),
    ] {
        if !d.by_name && d.names.iter().enumerate().any(|(i, n)| *n != i.to_string()) {
            let _ = writeln!(out, "# {kind} names (not Cassandra identifiers):");
            for (i, n) in d.names.iter().enumerate() {
                let _ = writeln!(out, "#   {i}: {}", n.replace('\n', " "));
            }
        }
    }
    let _ = writeln!(out, "discount: {}", num(m.discount));
    out.push_str("values: reward\n");
    states.header(&mut out, "states");
    actions.header(&mut out, "actions");
    observations.header(&mut out, "observations");
    out.push_str("start:");
    let mut dense = vec![0.0; m.n_states()];
    for &(s, p) in &m.initial {
        if let Some(d) = dense.get_mut(s as usize) {
            *d = p;
        }
    }
    for p in dense {
        out.push(' ');
        out.push_str(&num(p));
    }
    out.push('\n');
    for (a, t) in m.transitions.iter().enumerate() {
        let an = actions.name(a as u32);
        for (s, row) in t.rows().enumerate() {
            let sn = states.name(s as u32);
            for (c, p) in row.iter() {
                let _ = writeln!(out, "T: {an} : {sn} : {} {}", states.name(c), num(p));
            }
        }
    }
    for (a, o) in m.observation_probs.iter().enumerate() {
        let an = actions.name(a as u32);
        for (s, row) in o.rows().enumerate() {
            let sn = states.name(s as u32);
            for (c, p) in row.iter() {
                let _ = writeln!(out, "O: {an} : {sn} : {} {}", observations.name(c), num(p));
            }
        }
    }
    let mut any = false;
    for (a, rs) in m.rewards.iter().enumerate() {
        for (s, &r) in rs.iter().enumerate() {
            if r != 0.0 {
                any = true;
                let _ = writeln!(
                    out,
                    "R: {} : {} : * : * {}",
                    actions.name(a as u32),
                    states.name(s as u32),
                    num(r)
                );
            }
        }
    }
    if !any {
        out.push_str("R: * : * : * : * 0.0\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lexer_splits_colons_skips_comments_and_tracks_positions() {
        let mut lx = Lexer::new("T:a # c\n  : 0.5");
        let t: Vec<(Kind, &str, u32, u32)> = std::iter::from_fn(|| {
            let t = lx.next();
            (t.kind != Kind::Eof).then_some((t.kind, t.text, t.line, t.col))
        })
        .collect();
        assert_eq!(
            t,
            [
                (Kind::Word, "T", 1, 1),
                (Kind::Colon, ":", 1, 2),
                (Kind::Word, "a", 1, 3),
                (Kind::Colon, ":", 2, 3),
                (Kind::Word, "0.5", 2, 5),
            ]
        );
    }

    #[test]
    fn a_detached_sign_joins_the_number_after_it() {
        let mut lx = Lexer::new("- 2 +\n# c\n .5 - x -");
        let a = lx.next();
        assert_eq!((a.number(), a.line, a.col), (Some(-2.0), 1, 1));
        let b = lx.next();
        assert_eq!((b.number(), b.line, b.col), (Some(0.5), 1, 5));
        assert_eq!(b.describe(), "`+ .5`");
        assert_eq!(
            (lx.next().text, lx.next().text, lx.next().text),
            ("-", "x", "-")
        );
        assert_eq!(lx.next().kind, Kind::Eof);
    }

    #[test]
    fn numbers_reject_names_and_non_finite_values() {
        let tok = |text| Tok {
            kind: Kind::Word,
            text,
            line: 1,
            col: 1,
            sign: None,
        };
        assert_eq!(tok(".5").number(), Some(0.5));
        assert_eq!(tok("5.").number(), Some(5.0));
        assert_eq!(tok("+1").number(), Some(1.0));
        assert_eq!(tok("inf").number(), None);
        assert_eq!(tok("+inf").number(), None);
        assert_eq!(tok("-nan").number(), None);
        assert_eq!(tok("12").integer(), Some(12));
        assert_eq!(tok("1.0").integer(), None);
    }

    #[test]
    fn overrides_keep_rows_sorted_and_zero_free() {
        let mut row = Vec::new();
        assert_eq!(set_entry(&mut row, 3, 0.5), 1);
        assert_eq!(set_entry(&mut row, 1, 0.5), 1);
        assert_eq!(set_entry(&mut row, 3, 0.0), -1);
        assert_eq!(row, [(1, 0.5)]);
        assert_eq!(set_dense(&mut row, [0.0, 0.25, 0.75].into_iter()), 1);
        assert_eq!(row, [(1, 0.25), (2, 0.75)]);
    }
}
