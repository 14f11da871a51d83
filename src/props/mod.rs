//! PRISM/Storm property syntax (`Pmax=? [ φ ]`), translated to LTL over the
//! model's labels.
//!
//! **Where it fits.** Between the model readers and the LTL parser: a
//! property names PRISM labels (`"goal"`) and compares model variables
//! (`s=3`, `o>=2`); [`parse_property`] turns it into Spot-syntax LTL *text*
//! whose atoms are quoted label names, plus the extra state labels that the
//! comparisons (and the built-in `"init"` and `"deadlock"`) need, computed
//! from the state valuations. The rest of the pipeline sees only an LTL
//! string and labels; the property syntax tree stays private.
//!
//! **Supported.** `Pmax=? [ φ ]` with an optional `"name":` prefix; in φ:
//! `"label"`, `true`, `false`, comparisons `var op int` / `int op var` /
//! `var op var` with `= != < <= > >=`, `!`, `&`, `|`, `=>`, `<=>`, `X`, `F`,
//! `G`, `U`, `W`, `R` and parentheses. Precedence, loosest first: `<=>`,
//! `=>` (right-associative), `|`, `&`, the binary temporal operators
//! (right-associative), then the prefix operators — Spot's order, so the
//! text means the same to both tools. `Pmin`, bounds (`P>=0.5`), reward and
//! steady-state properties, bounded temporal operators and filters are
//! refused with [`PropsErrorKind::NotSupported`].
//!
//! **Disabled actions.** When the model has the sink that disabled actions
//! lead to (label [`DISABLED_LABEL`]), the formula becomes
//! `(φ) & G !"__disabled"`, so entering the sink never satisfies it (see
//! [`crate::model::prism::explicit`]); [`avoid_disabled`] does the same for
//! formulas given directly in LTL.
//!
//! **Cost.** Linear in the property; each comparison label costs one pass
//! over the states.

pub mod queries;

use thiserror::Error;

pub use queries::{formula_query, queries, Query, Variables};

use crate::model::prism::lexer::{self, Tok, Token};
use crate::model::prism::{PrismModel, DISABLED_LABEL};
use crate::model::Pomdp;

/// A property ready for the pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct Property {
    /// The `"name":` prefix, if any.
    pub name: Option<String>,
    /// The path formula in Spot syntax, atoms double-quoted.
    pub ltl: String,
    /// Labels the formula uses that the model does not have yet (variable
    /// comparisons such as `"s=3"`, the built-ins `"init"` and
    /// `"deadlock"`): name and sorted states. Add them to the model's state
    /// labels before building the product.
    pub extra_labels: Vec<(String, Vec<u32>)>,
}

impl Property {
    /// Adds [`Property::extra_labels`] to the POMDP's state labels (labels
    /// it already has are left alone).
    pub fn apply_labels(&self, pomdp: &mut Pomdp) {
        for (name, states) in &self.extra_labels {
            pomdp
                .labels
                .state
                .entry(name.clone())
                .or_insert_with(|| states.clone());
        }
    }
}

/// One property of a `.props` file, checked for syntax only.
#[derive(Clone, Debug, PartialEq)]
pub struct PropertyEntry {
    /// The `"name":` prefix, if any.
    pub name: Option<String>,
    /// The property text without the name, for [`parse_property`].
    pub text: String,
    /// Its line in the file, from 1.
    pub line: usize,
}

/// What a property may refer to: labels, variables and their values.
#[derive(Clone, Copy, Debug)]
pub struct ModelView<'a> {
    /// The POMDP (its state labels and initial belief).
    pub pomdp: &'a Pomdp,
    /// Variable names.
    pub variables: &'a [String],
    /// Per state, the variables' values (empty: no variable holds a value
    /// there, as in the sink).
    pub valuations: &'a [Vec<i64>],
    /// States without enabled actions, for the built-in `"deadlock"`.
    pub deadlocks: &'a [u32],
}

impl<'a> ModelView<'a> {
    /// A view of a model read from a PRISM or DRN file.
    pub fn of_prism(m: &'a PrismModel) -> ModelView<'a> {
        ModelView {
            pomdp: &m.pomdp,
            variables: &m.variables,
            valuations: &m.valuations,
            deadlocks: &m.deadlocks,
        }
    }

    /// A view of a POMDP without variables (labels only).
    pub fn of_pomdp(p: &'a Pomdp) -> ModelView<'a> {
        ModelView {
            pomdp: p,
            variables: &[],
            valuations: &[],
            deadlocks: &[],
        }
    }
}

/// An error in a property, at a 1-based line and column.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("line {line}, column {column}: {kind}")]
pub struct PropsError {
    /// The line (1 for a single property).
    pub line: usize,
    /// The column, from 1.
    pub column: usize,
    /// What went wrong.
    pub kind: PropsErrorKind,
}

/// What went wrong in a property.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PropsErrorKind {
    /// A property form Pomcheck does not compute.
    #[error("not supported: {0}")]
    NotSupported(String),
    /// A syntax error.
    #[error("expected {expected}, found {found}")]
    Expected {
        /// What is allowed here.
        expected: String,
        /// What the text has.
        found: String,
    },
    /// A character that starts no token.
    #[error("{0}")]
    Lexical(String),
    /// A label the model does not have.
    #[error("unknown label \"{0}\"")]
    UnknownLabel(String),
    /// A variable the model does not have.
    #[error("unknown variable `{0}`")]
    UnknownVariable(String),
    /// Nothing to check: an empty file, or no property of the name asked for.
    #[error("{0}")]
    NoProperty(String),
}

/// Parses `Pmax=? [ φ ]` (optionally `"name": …`) against a PRISM or DRN
/// model.
pub fn parse_property(text: &str, model: &PrismModel) -> Result<Property, PropsError> {
    parse_property_in(text, &ModelView::of_prism(model))
}

/// Parses a property against any model view.
pub fn parse_property_in(text: &str, view: &ModelView<'_>) -> Result<Property, PropsError> {
    let (name, path) = parse_syntax(text, 0)?;
    let mut out = Resolver {
        view,
        extra: Vec::new(),
    };
    let mut ltl = out.text(&path)?;
    if view.pomdp.labels.state.contains_key(DISABLED_LABEL) {
        ltl = format!("({ltl}) & G !\"{DISABLED_LABEL}\"");
    }
    Ok(Property {
        name,
        ltl,
        extra_labels: out.extra,
    })
}

/// Conjoins `G !"__disabled"` to a Spot-syntax formula when the POMDP has
/// the sink for disabled actions; returns the formula unchanged otherwise,
/// and when it already names the sink (so applying it twice, or to a
/// property's formula, changes nothing).
pub fn avoid_disabled(ltl: &str, pomdp: &Pomdp) -> String {
    if pomdp.labels.state.contains_key(DISABLED_LABEL) && !ltl.contains(DISABLED_LABEL) {
        format!("({ltl}) & G !\"{DISABLED_LABEL}\"")
    } else {
        ltl.to_string()
    }
}

/// Splits a `.props` file into properties: one a line, `//` comments and
/// blank lines skipped, each checked for syntax.
pub fn parse_props_file(text: &str) -> Result<Vec<PropertyEntry>, PropsError> {
    let mut out = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = match raw.find("//") {
            Some(c) => &raw[..c],
            None => raw,
        };
        if line.trim().is_empty() {
            continue;
        }
        let first = line.split_whitespace().next().unwrap_or("");
        if matches!(first, "const" | "label" | "formula") {
            return Err(PropsError {
                line: k + 1,
                column: line.len() - line.trim_start().len() + 1,
                kind: PropsErrorKind::NotSupported(format!(
                    "`{first}` declarations in property files"
                )),
            });
        }
        let (name, _) = parse_syntax(line, k)?;
        let text = match &name {
            None => line.trim().to_string(),
            Some(_) => {
                // Drop `"name":` from the text.
                let after = line.trim_start().strip_prefix('"').unwrap_or("");
                let close = after.find('"').map(|c| c + 1).unwrap_or(0);
                let rest = after[close..].trim_start();
                rest.strip_prefix(':').unwrap_or(rest).trim().to_string()
            }
        };
        out.push(PropertyEntry {
            name,
            text,
            line: k + 1,
        });
    }
    Ok(out)
}

/// The private syntax of path formulas.
#[derive(Clone, Debug, PartialEq)]
enum Path {
    Const(bool),
    Label(String, usize, usize),
    Cmp(Operand, &'static str, Operand),
    Not(Box<Path>),
    Next(Box<Path>),
    Finally(Box<Path>),
    Globally(Box<Path>),
    Bin(&'static str, Box<Path>, Box<Path>),
}

#[derive(Clone, Debug, PartialEq)]
enum Operand {
    Var(String, usize, usize),
    Int(i64),
}

/// Parses a property's syntax; `line0` is added to line numbers.
fn parse_syntax(text: &str, line0: usize) -> Result<(Option<String>, Path), PropsError> {
    let toks = lexer::tokenize(text).map_err(|e| PropsError {
        line: e.line + line0,
        column: e.column,
        kind: PropsErrorKind::Lexical(e.kind.to_string()),
    })?;
    let mut p = Parser {
        toks,
        pos: 0,
        line0,
        depth: 0,
    };
    let name = p.name()?;
    p.operator()?;
    p.sym("[")?;
    let path = p.path(Level::Iff)?;
    p.sym("]")?;
    if p.peek().tok != Tok::Eof {
        return Err(p.expected("the end of the property"));
    }
    Ok((name, path))
}

struct Parser<'a> {
    toks: Vec<Token<'a>>,
    pos: usize,
    line0: usize,
    /// Nested `path`/`prefix` calls in progress, bounded by [`MAX_NESTING`].
    depth: usize,
}

/// The deepest nesting accepted (in precedence levels and prefix operators),
/// so that adversarial input is an error, not a stack overflow.
const MAX_NESTING: usize = 1000;

#[derive(Clone, Copy)]
enum Level {
    Iff,
    Implies,
    Or,
    And,
    Temporal,
    Prefix,
}

impl<'a> Parser<'a> {
    fn peek(&self) -> &Token<'a> {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn bump(&mut self) -> Token<'a> {
        let t = self.peek().clone();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }

    fn error_at(&self, t: &Token, kind: PropsErrorKind) -> PropsError {
        PropsError {
            line: t.line + self.line0,
            column: t.col,
            kind,
        }
    }

    fn expected(&self, what: &str) -> PropsError {
        let t = self.peek();
        self.error_at(
            t,
            PropsErrorKind::Expected {
                expected: what.into(),
                found: describe(&t.tok),
            },
        )
    }

    fn not_supported(&self, what: &str) -> PropsError {
        self.error_at(self.peek(), PropsErrorKind::NotSupported(what.into()))
    }

    fn is_sym(&self, s: &str) -> bool {
        matches!(&self.peek().tok, Tok::Sym(x) if *x == s)
    }

    fn sym(&mut self, s: &str) -> Result<(), PropsError> {
        if self.is_sym(s) {
            self.bump();
            Ok(())
        } else {
            Err(self.expected(&format!("`{s}`")))
        }
    }

    fn name(&mut self) -> Result<Option<String>, PropsError> {
        if let Tok::Str(s) = &self.peek().tok {
            if matches!(
                self.toks.get(self.pos + 1).map(|t| &t.tok),
                Some(Tok::Sym(":"))
            ) {
                let s = s.to_string();
                self.bump();
                self.bump();
                return Ok(Some(s));
            }
        }
        Ok(None)
    }

    /// `Pmax=?`, refusing every other operator.
    fn operator(&mut self) -> Result<(), PropsError> {
        let t = self.peek().clone();
        let Tok::Ident(op) = &t.tok else {
            return Err(self.expected("`Pmax=?`"));
        };
        match *op {
            "Pmax" => {}
            "Pmin" => return Err(self.not_supported("Pmin (only Pmax=? is computed)")),
            "P" => {
                return Err(self.not_supported(
                    "P without max (write Pmax=?; POMDPs need an optimisation direction)",
                ))
            }
            "R" | "Rmax" | "Rmin" => return Err(self.not_supported("reward properties")),
            "S" | "LRA" => return Err(self.not_supported("steady-state properties")),
            "E" | "A" => return Err(self.not_supported("CTL path quantifiers")),
            "filter" => return Err(self.not_supported("filters")),
            "multi" => return Err(self.not_supported("multi-objective properties")),
            _ => return Err(self.expected("`Pmax=?`")),
        }
        self.bump();
        if self.is_sym("=") {
            self.bump();
            if self.is_sym("?") {
                self.bump();
                return Ok(());
            }
            return Err(self.not_supported("Pmax with a value (only Pmax=?)"));
        }
        if self.is_sym("<") || self.is_sym("<=") || self.is_sym(">") || self.is_sym(">=") {
            return Err(self.not_supported("probability bounds such as Pmax>=0.5 (only Pmax=?)"));
        }
        Err(self.expected("`=?` after Pmax"))
    }

    fn path(&mut self, level: Level) -> Result<Path, PropsError> {
        if self.depth >= MAX_NESTING {
            return Err(self.not_supported("formulas nested this deeply"));
        }
        self.depth += 1;
        let p = self.path_level(level);
        self.depth -= 1;
        p
    }

    fn path_level(&mut self, level: Level) -> Result<Path, PropsError> {
        match level {
            Level::Iff => self.left(Level::Implies, "<=>", "<->"),
            Level::Implies => {
                let a = self.path(Level::Or)?;
                if self.is_sym("=>") {
                    self.bump();
                    let b = self.path(Level::Implies)?;
                    return Ok(Path::Bin("->", Box::new(a), Box::new(b)));
                }
                Ok(a)
            }
            Level::Or => self.left(Level::And, "|", "|"),
            Level::And => self.left(Level::Temporal, "&", "&"),
            Level::Temporal => {
                let a = self.path(Level::Prefix)?;
                if let Tok::Ident(k) = &self.peek().tok {
                    let op = match *k {
                        "U" => "U",
                        "W" => "W",
                        "R" => "R",
                        _ => return Ok(a),
                    };
                    self.bump();
                    self.refuse_bound()?;
                    let b = self.path(Level::Temporal)?;
                    return Ok(Path::Bin(op, Box::new(a), Box::new(b)));
                }
                Ok(a)
            }
            Level::Prefix => self.prefix(),
        }
    }

    fn left(&mut self, next: Level, sym: &str, spot: &'static str) -> Result<Path, PropsError> {
        let mut a = self.path(next)?;
        while self.is_sym(sym) {
            self.bump();
            let b = self.path(next)?;
            a = Path::Bin(spot, Box::new(a), Box::new(b));
        }
        Ok(a)
    }

    fn refuse_bound(&self) -> Result<(), PropsError> {
        if self.is_sym("<")
            || self.is_sym("<=")
            || self.is_sym(">")
            || self.is_sym(">=")
            || self.is_sym("[")
        {
            return Err(self.not_supported("bounded temporal operators"));
        }
        Ok(())
    }

    fn prefix(&mut self) -> Result<Path, PropsError> {
        if self.depth >= MAX_NESTING {
            return Err(self.not_supported("formulas nested this deeply"));
        }
        self.depth += 1;
        let p = self.prefix_op();
        self.depth -= 1;
        p
    }

    fn prefix_op(&mut self) -> Result<Path, PropsError> {
        let t = self.peek().clone();
        if self.is_sym("!") {
            self.bump();
            return Ok(Path::Not(Box::new(self.prefix()?)));
        }
        if let Tok::Ident(k) = &t.tok {
            let wrap: Option<fn(Box<Path>) -> Path> = match *k {
                "X" => Some(Path::Next),
                "F" => Some(Path::Finally),
                "G" => Some(Path::Globally),
                _ => None,
            };
            if let Some(wrap) = wrap {
                self.bump();
                self.refuse_bound()?;
                return Ok(wrap(Box::new(self.prefix()?)));
            }
        }
        self.primary()
    }

    fn primary(&mut self) -> Result<Path, PropsError> {
        let t = self.peek().clone();
        match &t.tok {
            Tok::Sym("(") => {
                self.bump();
                let p = self.path(Level::Iff)?;
                self.sym(")")?;
                Ok(p)
            }
            Tok::Str(s) => {
                self.bump();
                Ok(Path::Label(s.to_string(), t.line + self.line0, t.col))
            }
            Tok::Ident(k) if *k == "true" || *k == "false" => {
                self.bump();
                Ok(Path::Const(*k == "true"))
            }
            Tok::Ident(k) if matches!(*k, "P" | "Pmax" | "Pmin" | "R" | "S") => {
                Err(self.not_supported("nested probability or reward operators"))
            }
            Tok::Ident(_) | Tok::Int(_) | Tok::Sym("-") => {
                let a = self.operand()?;
                let op = match &self.peek().tok {
                    Tok::Sym(s @ ("=" | "!=" | "<" | "<=" | ">" | ">=")) => *s,
                    _ => {
                        return Err(self
                            .expected("a comparison operator (`=`, `!=`, `<`, `<=`, `>`, `>=`)"))
                    }
                };
                self.bump();
                let b = self.operand()?;
                if matches!((&a, &b), (Operand::Int(_), Operand::Int(_))) {
                    return Err(self.error_at(
                        &t,
                        PropsErrorKind::Expected {
                            expected: "a comparison with a variable".into(),
                            found: "two numbers".into(),
                        },
                    ));
                }
                Ok(Path::Cmp(a, op, b))
            }
            Tok::Double(_) => Err(self.not_supported("comparisons with non-integers")),
            _ => Err(self.expected("a label, a comparison, `(`, `!`, `X`, `F` or `G`")),
        }
    }

    fn operand(&mut self) -> Result<Operand, PropsError> {
        let t = self.bump();
        match t.tok.clone() {
            Tok::Ident(v) => Ok(Operand::Var(v.to_string(), t.line + self.line0, t.col)),
            Tok::Int(i) => Ok(Operand::Int(i)),
            Tok::Sym("-") => match self.bump().tok {
                Tok::Int(i) => Ok(Operand::Int(-i)),
                _ => Err(self.error_at(
                    &t,
                    PropsErrorKind::Expected {
                        expected: "a number after `-`".into(),
                        found: "something else".into(),
                    },
                )),
            },
            other => Err(self.error_at(
                &t,
                PropsErrorKind::Expected {
                    expected: "a variable or an integer".into(),
                    found: describe(&other),
                },
            )),
        }
    }
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Ident(s) => format!("`{s}`"),
        Tok::Int(i) => format!("`{i}`"),
        Tok::Double(d) => format!("`{d}`"),
        Tok::Str(s) => format!("`\"{s}\"`"),
        Tok::Sym(s) => format!("`{s}`"),
        Tok::Eof => "the end of the property".into(),
    }
}

/// Prints a [`Path`] as Spot text and collects the labels it needs.
struct Resolver<'v, 'a> {
    view: &'v ModelView<'a>,
    extra: Vec<(String, Vec<u32>)>,
}

impl Resolver<'_, '_> {
    fn text(&mut self, p: &Path) -> Result<String, PropsError> {
        Ok(match p {
            Path::Const(b) => (if *b { "true" } else { "false" }).to_string(),
            Path::Label(l, line, column) => {
                self.label(l, *line, *column)?;
                quote(l)
            }
            Path::Cmp(a, op, b) => {
                let name = self.comparison(a, op, b)?;
                quote(&name)
            }
            Path::Not(x) => format!("!({})", self.text(x)?),
            Path::Next(x) => format!("X({})", self.text(x)?),
            Path::Finally(x) => format!("F({})", self.text(x)?),
            Path::Globally(x) => format!("G({})", self.text(x)?),
            Path::Bin(op, a, b) => format!("({}) {op} ({})", self.text(a)?, self.text(b)?),
        })
    }

    fn label(&mut self, l: &str, line: usize, column: usize) -> Result<(), PropsError> {
        if self.view.pomdp.labels.contains(l) || self.extra.iter().any(|(n, _)| n == l) {
            return Ok(());
        }
        let states: Vec<u32> = match l {
            "init" => {
                let mut v: Vec<u32> = self.view.pomdp.initial.iter().map(|&(s, _)| s).collect();
                v.sort_unstable();
                v
            }
            "deadlock" => self.view.deadlocks.to_vec(),
            _ => {
                return Err(PropsError {
                    line,
                    column,
                    kind: PropsErrorKind::UnknownLabel(l.to_string()),
                })
            }
        };
        self.extra.push((l.to_string(), states));
        Ok(())
    }

    fn comparison(&mut self, a: &Operand, op: &str, b: &Operand) -> Result<String, PropsError> {
        let (ia, sa) = self.operand(a)?;
        let (ib, sb) = self.operand(b)?;
        let name = format!("{sa}{op}{sb}");
        if self.view.pomdp.labels.contains(&name) || self.extra.iter().any(|(n, _)| *n == name) {
            return Ok(name);
        }
        let value = |vals: &[i64], x: &Result<usize, i64>| -> Option<i64> {
            match x {
                Ok(v) => vals.get(*v).copied(),
                Err(c) => Some(*c),
            }
        };
        let mut states = Vec::new();
        for (s, vals) in self.view.valuations.iter().enumerate() {
            let (Some(x), Some(y)) = (value(vals, &ia), value(vals, &ib)) else {
                continue;
            };
            let holds = match op {
                "=" => x == y,
                "!=" => x != y,
                "<" => x < y,
                "<=" => x <= y,
                ">" => x > y,
                _ => x >= y,
            };
            if holds {
                states.push(s as u32);
            }
        }
        self.extra.push((name.clone(), states));
        Ok(name)
    }

    /// A variable's index (`Ok`) or a constant (`Err`), and its text.
    fn operand(&self, o: &Operand) -> Result<(Result<usize, i64>, String), PropsError> {
        match o {
            Operand::Int(i) => Ok((Err(*i), i.to_string())),
            Operand::Var(v, line, col) => match self.view.variables.iter().position(|x| x == v) {
                Some(k) => Ok((Ok(k), v.clone())),
                None => Err(PropsError {
                    line: *line,
                    column: *col,
                    kind: PropsErrorKind::UnknownVariable(v.clone()),
                }),
            },
        }
    }
}

fn quote(name: &str) -> String {
    format!("\"{name}\"")
}
