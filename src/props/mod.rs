//! PRISM/Storm property files (`Pmax=? [ φ ]`, `Pmin=? [ φ ]`), translated to
//! LTL over the model's labels.
//!
//! **Where it fits.** Between the model readers and the LTL parser: a
//! property names PRISM labels (`"goal"`) and PRISM expressions over the
//! model's variables, constants and formulas (`correct=1`,
//! `sched=0 & t=T-1 & k=K-1`); [`parse_property`] and [`queries::queries_with`]
//! turn it into Spot-syntax LTL *text* whose atoms are quoted label names,
//! plus the extra state labels the expressions (and the built-in `"init"` and
//! `"deadlock"`) need, computed from the state valuations. The rest of the
//! pipeline sees only an LTL string and labels.
//!
//! **Syntax** (PRISM's, as Storm reads it): a file is a sequence of
//! `const …;`, `formula …;`, `label "name" = …;` and properties
//! `["name":] Pmax=? [ φ ]` (or `Pmin=?`), each optionally ended by `;`;
//! `//` and `/* */` comments. In φ: labels, PRISM expressions (functions,
//! `? :`, arithmetic, comparisons), `!`, `&`, `|`, `=>`, `<=>`, `X`, `F`,
//! `G`, `U`, `W`, `R`. **Precedence is PRISM's and Storm's**: the temporal
//! operators bind looser than every connective, so `F a & b` is
//! `F (a & b)`, `!"bad" U "goal"` is `(!"bad") U "goal"`, and a prefix
//! operator may stand as an operand (`"a" & X "b"`); parenthesise to be
//! explicit. Every maximal subformula without labels or temporal operators
//! becomes one label, named by its text (`"sched=0&t=T-1&k=K-1"`).
//!
//! **Pmin.** Over observation-based strategies `Pmin(φ) = 1 − Pmax(¬φ)`,
//! so `Pmin=? [ φ ]` is checked as `Pmax=? [ !(φ) ]`, with
//! [`Property::negated`] set; a front end reports `1 − Pmax(¬φ)` and turns the
//! bounds `[L, U]` on `Pmax(¬φ)` into `[1 − U, 1 − L]` with [`flip_bounds`].
//!
//! **Refused** (a [`PropsErrorKind::NotSupported`] at the position, the rest
//! of the file is still read): reward properties (`R{"r"}min=?`, `Rmax=?`;
//! the model's rewards blocks are read but Pomcheck computes probabilities),
//! bounds (`Pmax>=0.5`), `P=?` without a direction, steady-state and
//! long-run properties, bounded temporal operators, filters, nested
//! operators.
//!
//! **Disabled actions.** When the model has the sink that disabled actions
//! lead to (label [`DISABLED_LABEL`]), the formula becomes
//! `(φ) & G !"__disabled"` (for `Pmin`, `(!(φ)) & G !"__disabled"`), so
//! entering the sink never satisfies it (see
//! [`crate::model::prism::explicit`]); [`avoid_disabled`] does the same for
//! formulas given directly in LTL.
//!
//! **Cost.** Linear in the file; each expression label costs one pass over
//! the states.

pub mod queries;

use std::collections::BTreeMap;

use thiserror::Error;

pub use queries::{formula_query, queries, queries_with, Query, QueryOptions, QuerySet, Variables};

use crate::model::prism::elaborate::{self, Ctx, Resolver};
use crate::model::prism::expr::Ty;
use crate::model::prism::lexer::{self, Tok};
use crate::model::prism::syntax::{self, BinOp, Kind, Mode, Node, Parser, Temporal};
use crate::model::prism::{PrismError, PrismErrorKind, PrismModel, Scope, DISABLED_LABEL};
use crate::model::Pomdp;

/// A property ready for the pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct Property {
    /// The `"name":` prefix, if any.
    pub name: Option<String>,
    /// The path formula in Spot syntax, atoms double-quoted: `φ` for `Pmax`,
    /// `!(φ)` for `Pmin` (see [`Property::negated`]).
    pub ltl: String,
    /// Labels the formula uses that the model does not have yet (expression
    /// labels such as `"s=3"`, the built-ins `"init"` and `"deadlock"`,
    /// property-file labels): name and sorted states. Add them to the
    /// model's state labels before building the product.
    pub extra_labels: Vec<(String, Vec<u32>)>,
    /// `true` for `Pmin=? [ φ ]`: [`Property::ltl`] is `¬φ`, the value asked
    /// for is `1 − Pmax(¬φ)` (bounds through [`flip_bounds`]).
    pub negated: bool,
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

/// Bounds `[lower, upper]` on `Pmax(¬φ)` turned into bounds on
/// `Pmin(φ) = 1 − Pmax(¬φ)`: `[1 − upper, 1 − lower]`, each rounded outward
/// (down for the new lower bound, up for the new upper one) when the
/// subtraction is not exact, and kept in `[0, 1]`. A pure function for the
/// front ends.
pub fn flip_bounds(lower: f64, upper: f64) -> (f64, f64) {
    (
        one_minus(upper, false).clamp(0.0, 1.0),
        one_minus(lower, true).clamp(0.0, 1.0),
    )
}

/// `1 − x` rounded up (`up`) or down, exactly when it is representable.
fn one_minus(x: f64, up: bool) -> f64 {
    if !x.is_finite() {
        return 1.0 - x;
    }
    let d = 1.0 - x;
    // Knuth's TwoSum: d + x = s + e exactly.
    let s = d + x;
    let bp = s - d;
    let e = (d - (s - bp)) + (x - bp);
    // The sign of (d + x) − 1 = (s − 1) + e tells on which side of the
    // exact 1 − x the computed d lies (s − 1 is exact near 1).
    let excess = (s - 1.0) + e;
    if excess == 0.0 {
        d
    } else if (excess > 0.0) == up {
        // d is above 1 − x and we round up, or below and we round down.
        d
    } else if up {
        next_toward(d, f64::INFINITY)
    } else {
        next_toward(d, f64::NEG_INFINITY)
    }
}

/// The next representable `f64` after `x` toward `to` (`x` finite).
fn next_toward(x: f64, to: f64) -> f64 {
    if x == 0.0 {
        let tiny = f64::from_bits(1);
        return if to > 0.0 { tiny } else { -tiny };
    }
    let bits = x.to_bits();
    let away_from_zero = (to > x) == (x > 0.0);
    f64::from_bits(if away_from_zero { bits + 1 } else { bits - 1 })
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

/// What a property may refer to: labels, variables and their values, and
/// (for PRISM programs) constants and formulas.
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
    /// The program's variable types, constants and formulas (`None`: every
    /// variable an integer, no constants, no formulas).
    pub scope: Option<&'a Scope>,
}

impl<'a> ModelView<'a> {
    /// A view of a model read from a PRISM or DRN file.
    pub fn of_prism(m: &'a PrismModel) -> ModelView<'a> {
        ModelView {
            pomdp: &m.pomdp,
            variables: &m.variables,
            valuations: &m.valuations,
            deadlocks: &m.deadlocks,
            scope: Some(&m.scope),
        }
    }

    /// A view of a POMDP without variables (labels only).
    pub fn of_pomdp(p: &'a Pomdp) -> ModelView<'a> {
        ModelView {
            pomdp: p,
            variables: &[],
            valuations: &[],
            deadlocks: &[],
            scope: None,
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
    /// A name that is no variable, constant or formula of the model or the
    /// property file.
    #[error("unknown variable `{0}`")]
    UnknownVariable(String),
    /// An expression error: a type error, an undefined constant (naming
    /// `--const`), a name declared twice, a cycle.
    #[error("{0}")]
    Expression(String),
    /// Nothing to check: an empty file, or no property of the name asked for.
    #[error("{0}")]
    NoProperty(String),
}

impl PropsError {
    fn at(line: usize, column: usize, kind: PropsErrorKind) -> PropsError {
        PropsError { line, column, kind }
    }

    /// The error of the PRISM expression layer, with `line0` added to its line.
    fn from_prism(e: PrismError, line0: usize) -> PropsError {
        let kind = match e.kind {
            PrismErrorKind::NotSupported(s) => PropsErrorKind::NotSupported(s),
            PrismErrorKind::Expected { expected, found } => {
                PropsErrorKind::Expected { expected, found }
            }
            PrismErrorKind::UnknownIdentifier(s) => PropsErrorKind::UnknownVariable(s),
            PrismErrorKind::UnexpectedChar(_)
            | PrismErrorKind::UnterminatedString
            | PrismErrorKind::UnterminatedComment
            | PrismErrorKind::BadNumber(_) => PropsErrorKind::Lexical(e.kind.to_string()),
            k => PropsErrorKind::Expression(k.to_string()),
        };
        PropsError::at(e.line + line0, e.column, kind)
    }
}

/// The optimisation direction of a property.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Direction {
    Max,
    Min,
}

/// A property as parsed.
#[derive(Clone, Debug)]
struct PropDecl {
    name: Option<String>,
    direction: Direction,
    path: Node,
    line: usize,
    /// The property's text without its name.
    text: String,
}

/// One item of a property file.
#[derive(Clone, Debug)]
enum Item {
    Const(syntax::ConstDecl),
    Formula(syntax::FormulaDecl),
    Label(syntax::NamedExpr),
    /// A property, or why it is refused (with its name and line).
    Property(Result<PropDecl, (Option<String>, usize, PropsError)>),
}

/// Parses a property file's items; `line0` is added to line numbers (for
/// one property quoted from a longer text). Syntax errors stop the parse;
/// refused property forms are items of their own.
fn parse_items(text: &str, line0: usize) -> Result<Vec<Item>, PropsError> {
    let toks = lexer::tokenize(text).map_err(|e| PropsError::from_prism(e, line0))?;
    let mut p = Parser::new(toks);
    let mut items = Vec::new();
    let lift = |e: PrismError| PropsError::from_prism(e, line0);
    loop {
        match &p.peek().tok {
            Tok::Eof => break,
            Tok::Sym(";") => {
                p.bump();
            }
            Tok::Ident("const") => items.push(Item::Const(p.constant().map_err(lift)?)),
            Tok::Ident("formula") => items.push(Item::Formula(p.formula().map_err(lift)?)),
            Tok::Ident("label") => {
                p.bump();
                let l = p
                    .named_expr_in("a quoted label name", Mode::Path)
                    .map_err(lift)?;
                items.push(Item::Label(l));
            }
            _ => items.push(Item::Property(property(&mut p, text, line0)?)),
        }
    }
    Ok(items)
}

/// `["name":] OPERATOR [ path ]`, leaving the parser after it.
#[allow(clippy::type_complexity)]
fn property(
    p: &mut Parser<'_>,
    text: &str,
    line0: usize,
) -> Result<Result<PropDecl, (Option<String>, usize, PropsError)>, PropsError> {
    let lift = |e: PrismError| PropsError::from_prism(e, line0);
    let first = p.peek().clone();
    let mut name = None;
    if let Tok::Str(s) = &first.tok {
        if matches!(p.peek_at(1), Tok::Sym(":")) {
            name = Some(s.to_string());
            p.bump();
            p.bump();
        }
    }
    let start = p.peek().clone();
    let line = start.line + line0;
    let refuse = |p: &mut Parser<'_>, what: &str| {
        let t = p.peek().clone();
        let e = PropsError::at(
            t.line + line0,
            t.col,
            PropsErrorKind::NotSupported(what.to_string()),
        );
        skip_property(p);
        Ok(Err((name.clone(), line, e)))
    };
    let Tok::Ident(op) = start.tok else {
        return Err(lift(
            p.expected("a property such as `Pmax=? [ F \"goal\" ]`"),
        ));
    };
    let direction = match op {
        "Pmax" => Direction::Max,
        "Pmin" => Direction::Min,
        "P" => {
            return refuse(
                p,
                "P without max or min (write Pmax=? or Pmin=?; POMDPs need an optimisation direction)",
            )
        }
        "R" | "Rmax" | "Rmin" => {
            return refuse(
                p,
                "reward properties (the model's rewards blocks are read, but Pomcheck computes probabilities only)",
            )
        }
        "S" | "LRA" => return refuse(p, "steady-state and long-run properties"),
        "E" | "A" => return refuse(p, "CTL path quantifiers"),
        "filter" => return refuse(p, "filters"),
        "multi" => return refuse(p, "multi-objective properties"),
        "T" | "Tmin" | "Tmax" => return refuse(p, "time properties"),
        _ => {
            return Err(lift(
                p.expected("`Pmax=?` or `Pmin=?` (or a `const`, `formula` or `label`)"),
            ))
        }
    };
    p.bump();
    if p.is_sym("=") {
        p.bump();
        if !p.is_sym("?") {
            return refuse(p, "P with a value (only Pmax=? and Pmin=?)");
        }
        p.bump();
    } else if ["<", "<=", ">", ">="].iter().any(|s| p.is_sym(s)) {
        return refuse(
            p,
            "probability bounds such as Pmax>=0.5 (only Pmax=? and Pmin=?)",
        );
    } else {
        return Err(lift(p.expected("`=?`")));
    }
    p.sym("[").map_err(lift)?;
    let path = p.expr(Mode::Path).map_err(lift)?;
    let close = p.peek().clone();
    p.sym("]").map_err(lift)?;
    let text = text
        .get(start.start..close.end)
        .unwrap_or_default()
        .to_string();
    Ok(Ok(PropDecl {
        name,
        direction,
        path,
        line,
        text,
    }))
}

/// Skips a refused property: to the bracket or parenthesis that closes its
/// formula (`R{"r"}min=? [ … ]`, `filter( … )`), or to the next `;`, and a
/// `;` after it.
fn skip_property(p: &mut Parser<'_>) {
    let mut depth = 0usize;
    loop {
        match &p.peek().tok {
            Tok::Eof => return,
            Tok::Sym(";") if depth == 0 => {
                p.bump();
                return;
            }
            Tok::Sym("[" | "(" | "{") => depth += 1,
            Tok::Sym(close @ ("]" | ")" | "}")) => {
                let brace = *close == "}";
                depth = depth.saturating_sub(1);
                if depth == 0 && !brace {
                    p.bump();
                    if p.is_sym(";") {
                        p.bump();
                    }
                    return;
                }
            }
            _ => {}
        }
        p.bump();
    }
}

/// Parses `Pmax=? [ φ ]` or `Pmin=? [ φ ]` (optionally `"name": …`) against
/// a PRISM or DRN model.
pub fn parse_property(text: &str, model: &PrismModel) -> Result<Property, PropsError> {
    parse_property_in(text, &ModelView::of_prism(model))
}

/// Parses one property against any model view (no property-file
/// declarations, no given constants).
pub fn parse_property_in(text: &str, view: &ModelView<'_>) -> Result<Property, PropsError> {
    let items = parse_items(text, 0)?;
    let mut props = items.into_iter().filter_map(|i| match i {
        Item::Property(p) => Some(p),
        _ => None,
    });
    let decl = match props.next() {
        Some(Ok(d)) => d,
        Some(Err((_, _, e))) => return Err(e),
        None => {
            return Err(PropsError::at(
                1,
                1,
                PropsErrorKind::NoProperty("no property".into()),
            ))
        }
    };
    if props.next().is_some() {
        return Err(PropsError::at(
            1,
            1,
            PropsErrorKind::Expected {
                expected: "the end of the property".into(),
                found: "another property".into(),
            },
        ));
    }
    let mut ctx = Context::new(view, &[]);
    ctx.property(&decl)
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

/// Splits a `.props` file into properties, each checked for syntax;
/// `const`, `formula` and `label` declarations are checked and skipped; a
/// refused property form is an error ([`queries_with`] reads past them).
pub fn parse_props_file(text: &str) -> Result<Vec<PropertyEntry>, PropsError> {
    let items = parse_items(text, 0)?;
    let mut out = Vec::new();
    for item in items {
        if let Item::Property(p) = item {
            let d = p.map_err(|(_, _, e)| e)?;
            out.push(PropertyEntry {
                name: d.name,
                text: d.text,
                line: d.line,
            });
        }
    }
    Ok(out)
}

/// Every property of a file, checked or refused, as `(name, line)`: its
/// `"name"`, else its 1-based index (the names [`queries_with`] gives).
pub fn property_names(text: &str) -> Result<Vec<(String, usize)>, PropsError> {
    let items = parse_items(text, 0)?;
    let mut out = Vec::new();
    for item in items {
        if let Item::Property(p) = item {
            let (name, line) = match p {
                Ok(d) => (d.name, d.line),
                Err((n, l, _)) => (n, l),
            };
            let index = out.len() + 1;
            out.push((name.unwrap_or_else(|| index.to_string()), line));
        }
    }
    Ok(out)
}

/// The constants a property file declares without a value, in order (what
/// a front end asks for, with the model's: see
/// [`crate::model::prism::undefined_constants`]).
pub fn undefined_constants(
    text: &str,
) -> Result<Vec<crate::model::prism::UndefinedConstant>, PropsError> {
    let items = parse_items(text, 0)?;
    let decls: Vec<syntax::ConstDecl> = items
        .into_iter()
        .filter_map(|i| match i {
            Item::Const(c) => Some(c),
            _ => None,
        })
        .collect();
    Ok(crate::model::prism::undefined_of(&decls))
}

/// What resolving a property file's items needs: the model, the names in
/// scope, and the labels added so far.
struct Context<'v, 'a> {
    view: &'v ModelView<'a>,
    resolver: Resolver,
    /// Labels added by this file (expression labels, built-ins, `label`s).
    extra: BTreeMap<String, Vec<u32>>,
    /// Their order of creation, for [`Property::extra_labels`].
    order: Vec<String>,
}

impl<'v, 'a> Context<'v, 'a> {
    fn new(view: &'v ModelView<'a>, given: &[(String, String)]) -> Context<'v, 'a> {
        let resolver = match view.scope {
            Some(scope) => elaborate::scope_resolver(
                &scope.variables,
                &scope.constants,
                &scope.formulas,
                given,
            ),
            None => {
                let vars: Vec<(String, bool)> =
                    view.variables.iter().map(|v| (v.clone(), false)).collect();
                elaborate::scope_resolver(&vars, &[], &[], given)
            }
        };
        Context {
            view,
            resolver,
            extra: BTreeMap::new(),
            order: Vec::new(),
        }
    }

    fn lift(e: PrismError) -> PropsError {
        PropsError::from_prism(e, 0)
    }

    fn has_label(&self, name: &str) -> bool {
        self.view.pomdp.labels.contains(name) || self.extra.contains_key(name)
    }

    fn label_states(&self, name: &str) -> Option<Vec<u32>> {
        if let Some(s) = self.extra.get(name) {
            return Some(s.clone());
        }
        self.view.pomdp.labels.state.get(name).cloned()
    }

    /// Makes sure `"name"` is a label (built-ins are added on first use).
    fn label(&mut self, name: &str, line: usize, column: usize) -> Result<(), PropsError> {
        if self.has_label(name) {
            return Ok(());
        }
        let states: Vec<u32> = match name {
            "init" => {
                let mut v: Vec<u32> = self.view.pomdp.initial.iter().map(|&(s, _)| s).collect();
                v.sort_unstable();
                v
            }
            "deadlock" => self.view.deadlocks.to_vec(),
            _ => {
                return Err(PropsError::at(
                    line,
                    column,
                    PropsErrorKind::UnknownLabel(name.to_string()),
                ))
            }
        };
        self.add(name.to_string(), states);
        Ok(())
    }

    fn add(&mut self, name: String, states: Vec<u32>) {
        self.order.push(name.clone());
        self.extra.insert(name, states);
    }

    fn declare(&mut self, item: &Item) -> Result<(), PropsError> {
        match item {
            Item::Const(c) => self.resolver.declare_constant(c).map_err(Self::lift),
            Item::Formula(f) => self
                .resolver
                .declare_formula(&f.name, &f.body)
                .map_err(Self::lift),
            Item::Label(l) => {
                let states = self.state_set(&l.expr)?;
                // The same label read again (a second look at one file) is
                // the same label; any other clash is an error.
                let clash = match self.label_states(&l.name) {
                    Some(existing) => existing != states,
                    None => {
                        self.view.pomdp.labels.contains(&l.name)
                            || ["init", "deadlock"].contains(&l.name.as_str())
                    }
                };
                if clash {
                    return Err(PropsError::at(
                        l.line,
                        l.col,
                        PropsErrorKind::Expression(format!("`{}` is declared twice", l.name)),
                    ));
                }
                if !self.extra.contains_key(&l.name) {
                    self.add(l.name.clone(), states);
                }
                Ok(())
            }
            Item::Property(_) => Ok(()),
        }
    }

    /// The states where a state formula (labels and expressions, no
    /// temporal operators) holds.
    fn state_set(&mut self, n: &Node) -> Result<Vec<u32>, PropsError> {
        let bits = self.state_bits(n)?;
        Ok((0..bits.len() as u32)
            .filter(|&s| bits[s as usize])
            .collect())
    }

    fn state_bits(&mut self, n: &Node) -> Result<Vec<bool>, PropsError> {
        let n_states = self.view.pomdp.n_states();
        if is_pure(n) {
            return self.expression_bits(n);
        }
        let type_err = |what: &str| type_error(n, what);
        Ok(match &n.kind {
            Kind::Label(l) => {
                self.label(l, n.line, n.col)?;
                let mut bits = vec![false; n_states];
                for s in self.label_states(l).unwrap_or_default() {
                    if let Some(b) = bits.get_mut(s as usize) {
                        *b = true;
                    }
                }
                bits
            }
            Kind::Not(a) => self.state_bits(a)?.into_iter().map(|b| !b).collect(),
            Kind::Bin(op, a, b) => {
                let (x, y) = (self.state_bits(a)?, self.state_bits(b)?);
                let f: fn(bool, bool) -> bool = match op {
                    BinOp::And => |p, q| p && q,
                    BinOp::Or => |p, q| p || q,
                    BinOp::Implies => |p, q| !p || q,
                    BinOp::Iff | BinOp::Eq => |p, q| p == q,
                    BinOp::Ne => |p, q| p != q,
                    _ => return Err(type_err("arithmetic on a label")),
                };
                x.into_iter().zip(y).map(|(p, q)| f(p, q)).collect()
            }
            Kind::Ite(c, a, b) => {
                let (c, x, y) = (
                    self.state_bits(c)?,
                    self.state_bits(a)?,
                    self.state_bits(b)?,
                );
                c.into_iter()
                    .zip(x.into_iter().zip(y))
                    .map(|(c, (x, y))| if c { x } else { y })
                    .collect()
            }
            Kind::Temporal(..) => {
                return Err(type_err("temporal operators inside a label definition"))
            }
            _ => return Err(type_err("a label inside an arithmetic expression")),
        })
    }

    /// Where a Boolean expression over the variables holds (false on states
    /// without values, as the sink).
    fn expression_bits(&mut self, n: &Node) -> Result<Vec<bool>, PropsError> {
        let ctx = Ctx {
            allow_vars: true,
            ..Ctx::default()
        };
        let e = self
            .resolver
            .typed(n, Ty::Bool, "a property's atomic proposition", ctx)
            .map_err(Self::lift)?;
        let n_states = self.view.pomdp.n_states();
        let mut bits = vec![false; n_states];
        for (s, vals) in self.view.valuations.iter().enumerate().take(n_states) {
            if vals.is_empty() && !self.view.variables.is_empty() {
                continue;
            }
            bits[s] = e.eval_bool(vals).map_err(|x| {
                PropsError::at(
                    n.line,
                    n.col,
                    PropsErrorKind::Expression(format!(
                        "{x} in state {}",
                        self.view.pomdp.states[s]
                    )),
                )
            })?;
        }
        Ok(bits)
    }

    /// The label for a pure subformula: named by its text, made fresh when
    /// that name means something else already.
    fn expression_label(&mut self, n: &Node) -> Result<String, PropsError> {
        let bits = self.expression_bits(n)?;
        let states: Vec<u32> = (0..bits.len() as u32)
            .filter(|&s| bits[s as usize])
            .collect();
        let base = syntax::print(n);
        let mut name = base.clone();
        let mut k = 1;
        loop {
            match self.label_states(&name) {
                Some(existing) if existing == states => return Ok(name),
                None if !self.view.pomdp.labels.contains(&name) => {
                    self.add(name.clone(), states);
                    return Ok(name);
                }
                _ => {
                    k += 1;
                    name = format!("{base}#{k}");
                }
            }
        }
    }

    /// Spot-syntax text of a path formula.
    fn ltl(&mut self, n: &Node) -> Result<String, PropsError> {
        if is_pure(n) {
            if let Kind::Bool(b) = n.kind {
                return Ok(if b { "true" } else { "false" }.to_string());
            }
            return Ok(quote(&self.expression_label(n)?));
        }
        let type_err = |what: &str| type_error(n, what);
        Ok(match &n.kind {
            Kind::Label(l) => {
                self.label(l, n.line, n.col)?;
                quote(l)
            }
            Kind::Not(a) => format!("!({})", self.ltl(a)?),
            Kind::Bin(op, a, b) => {
                let spot = match op {
                    BinOp::And => "&",
                    BinOp::Or => "|",
                    BinOp::Implies => "->",
                    BinOp::Iff | BinOp::Eq => "<->",
                    BinOp::Ne => "xor",
                    _ => return Err(type_err("arithmetic on a path formula")),
                };
                format!("({}) {spot} ({})", self.ltl(a)?, self.ltl(b)?)
            }
            Kind::Ite(c, a, b) => {
                let (c, a, b) = (self.ltl(c)?, self.ltl(a)?, self.ltl(b)?);
                format!("(({c}) & ({a})) | ((!({c})) & ({b}))")
            }
            Kind::Temporal(op, args) => match (op, args.as_slice()) {
                (Temporal::Next, [a]) => format!("X({})", self.ltl(a)?),
                (Temporal::Finally, [a]) => format!("F({})", self.ltl(a)?),
                (Temporal::Globally, [a]) => format!("G({})", self.ltl(a)?),
                (Temporal::Until, [a, b]) => format!("({}) U ({})", self.ltl(a)?, self.ltl(b)?),
                (Temporal::WeakUntil, [a, b]) => {
                    format!("({}) W ({})", self.ltl(a)?, self.ltl(b)?)
                }
                (Temporal::Release, [a, b]) => {
                    format!("({}) R ({})", self.ltl(a)?, self.ltl(b)?)
                }
                _ => return Err(type_err("a malformed temporal operator")),
            },
            _ => {
                return Err(type_err(
                    "a label or path formula inside an arithmetic expression",
                ))
            }
        })
    }

    fn property(&mut self, d: &PropDecl) -> Result<Property, PropsError> {
        let before = self.order.len();
        let mut ltl = self.ltl(&d.path)?;
        let negated = d.direction == Direction::Min;
        if negated {
            ltl = format!("!({ltl})");
        }
        if self.view.pomdp.labels.state.contains_key(DISABLED_LABEL) {
            ltl = format!("({ltl}) & G !\"{DISABLED_LABEL}\"");
        }
        // The labels this property uses that the model lacks: those it added
        // and those earlier items of the file added that it names.
        let mut extra: Vec<(String, Vec<u32>)> = Vec::new();
        for name in &self.order[before..] {
            extra.push((name.clone(), self.extra[name].clone()));
        }
        for name in &self.order[..before] {
            if ltl.contains(&quote(name)) && !extra.iter().any(|(n, _)| n == name) {
                extra.push((name.clone(), self.extra[name].clone()));
            }
        }
        Ok(Property {
            name: d.name.clone(),
            ltl,
            extra_labels: extra,
            negated,
        })
    }
}

/// A type error at `n` (a Boolean where a number is needed, or the reverse).
fn type_error(n: &Node, what: &str) -> PropsError {
    PropsError::at(
        n.line,
        n.col,
        PropsErrorKind::Expression(format!("type error: {what}")),
    )
}

/// Whether a subformula has no labels and no temporal operators (a PRISM
/// expression over the variables: one label).
fn is_pure(n: &Node) -> bool {
    match &n.kind {
        Kind::Label(_) | Kind::Temporal(..) => false,
        Kind::Int(_) | Kind::Double(_) | Kind::Bool(_) | Kind::Ident(_) => true,
        Kind::Not(a) | Kind::Neg(a) => is_pure(a),
        Kind::Bin(_, a, b) => is_pure(a) && is_pure(b),
        Kind::Ite(c, a, b) => is_pure(c) && is_pure(a) && is_pure(b),
        Kind::Call(_, args) => args.iter().all(is_pure),
    }
}

fn quote(name: &str) -> String {
    format!("\"{name}\"")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flipped_bounds_are_exact_when_they_can_be_and_outward_otherwise() {
        assert_eq!(flip_bounds(0.25, 0.5), (0.5, 0.75));
        assert_eq!(flip_bounds(0.0, 1.0), (0.0, 1.0));
        let third = 1.0 / 3.0;
        let (lo, hi) = flip_bounds(third, third);
        // 1 − 1/3 is not representable: the interval brackets it.
        assert!(lo < hi, "{lo} {hi}");
        assert!(lo <= 2.0 / 3.0 && 2.0 / 3.0 <= hi + f64::EPSILON);
        for x in [1e-17, 0.1, 0.3, 0.49, 1e-300] {
            let (lo, hi) = flip_bounds(x, x);
            // Exact check in rationals: lo ≤ 1 − x ≤ hi, i.e. lo + x ≤ 1 ≤ hi + x,
            // decided by the TwoSum residuals.
            let below = |a: f64| {
                let s = a + x;
                let bp = s - a;
                let e = (a - (s - bp)) + (x - bp);
                (s - 1.0) + e <= 0.0
            };
            let above = |a: f64| {
                let s = a + x;
                let bp = s - a;
                let e = (a - (s - bp)) + (x - bp);
                (s - 1.0) + e >= 0.0
            };
            assert!(below(lo) && above(hi), "{x}: [{lo}, {hi}]");
        }
    }
}
