//! The recursive-descent parser of the explicit PRISM POMDP subset.
//!
//! It produces a [`Syntax`]: variables with their ranges, the observables,
//! the commands with type-checked guards, probabilities and assignments, and
//! the labels. Constants are folded in as they are declared, so later stages
//! see only literals and variable indices. Every construct outside the subset
//! stops the parse with [`PrismErrorKind::NotSupported`] at its position.

use std::collections::HashMap;

use super::expr::{BinOp, Expr, Ty, Value};
use super::lexer::{Tok, Token};
use super::{PrismError, PrismErrorKind};

/// A bounded integer variable `name : [lo..hi] init v;`.
#[derive(Clone, Debug)]
pub(crate) struct VarDecl {
    pub name: String,
    pub lo: i64,
    pub hi: i64,
    pub init: i64,
}

/// One probabilistic branch `p : (x'=e) & …`.
#[derive(Clone, Debug)]
pub(crate) struct Update {
    /// `None`: the only branch, probability one.
    pub prob: Option<Expr>,
    pub assigns: Vec<(usize, Expr)>,
}

/// A guarded command `[act] guard -> updates;`.
#[derive(Clone, Debug)]
pub(crate) struct Command {
    /// Index into [`Syntax::actions`].
    pub action: usize,
    pub guard: Expr,
    pub updates: Vec<Update>,
    pub line: usize,
    pub col: usize,
}

/// `label "name" = expr;`.
#[derive(Clone, Debug)]
pub(crate) struct LabelDef {
    pub name: String,
    pub expr: Expr,
    pub line: usize,
    pub col: usize,
}

/// A parsed model of the subset.
#[derive(Clone, Debug, Default)]
pub(crate) struct Syntax {
    pub variables: Vec<VarDecl>,
    /// Indices of the observable variables, in declaration order.
    pub observables: Vec<usize>,
    /// Where `observables` starts (for errors about observations).
    pub observables_pos: (usize, usize),
    /// Action names in order of first appearance; `""` is the unlabelled action.
    pub actions: Vec<String>,
    pub commands: Vec<Command>,
    pub labels: Vec<LabelDef>,
}

/// Keywords that start constructs outside the subset.
const UNSUPPORTED_ITEMS: &[(&str, &str)] = &[
    ("formula", "formula definitions"),
    ("rewards", "rewards blocks"),
    ("global", "global variables"),
    ("init", "init…endinit blocks"),
    ("system", "system…endsystem blocks"),
    (
        "observable",
        "observable expressions (list variables in observables…endobservables)",
    ),
    ("player", "players"),
    ("invariant", "invariants"),
];

const MODEL_TYPES: &[&str] = &[
    "dtmc",
    "ctmc",
    "mdp",
    "pta",
    "smg",
    "csg",
    "popta",
    "probabilistic",
    "nondeterministic",
    "stochastic",
];

/// Parses tokens into a [`Syntax`].
pub(crate) fn parse(toks: Vec<Token<'_>>) -> Result<Syntax, PrismError> {
    let mut p = Parser {
        toks,
        pos: 0,
        consts: HashMap::new(),
        vars: HashMap::new(),
        syntax: Syntax::default(),
        depth: 0,
    };
    p.model()?;
    Ok(p.syntax)
}

struct Parser<'a> {
    toks: Vec<Token<'a>>,
    pos: usize,
    consts: HashMap<String, Value>,
    vars: HashMap<String, usize>,
    syntax: Syntax,
    /// Nested `expr` calls in progress, bounded by [`MAX_NESTING`].
    depth: usize,
}

/// The deepest expression nesting accepted (counted in precedence levels:
/// each parenthesis costs about a dozen), so that adversarial input is an
/// error, not a stack overflow.
const MAX_NESTING: usize = 1000;

impl<'a> Parser<'a> {
    fn peek(&self) -> &Token<'a> {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn peek_at(&self, k: usize) -> &Tok<'a> {
        &self.toks[(self.pos + k).min(self.toks.len() - 1)].tok
    }

    fn bump(&mut self) -> Token<'a> {
        let t = self.peek().clone();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }

    fn err_here(&self, kind: PrismErrorKind) -> PrismError {
        let t = self.peek();
        PrismError::at(t.line, t.col, kind)
    }

    fn expected(&self, what: &str) -> PrismError {
        self.err_here(PrismErrorKind::Expected {
            expected: what.to_string(),
            found: describe(&self.peek().tok),
        })
    }

    fn is_sym(&self, s: &str) -> bool {
        matches!(&self.peek().tok, Tok::Sym(x) if *x == s)
    }

    fn is_kw(&self, s: &str) -> bool {
        matches!(&self.peek().tok, Tok::Ident(x) if *x == s)
    }

    fn eat_sym(&mut self, s: &str) -> bool {
        if self.is_sym(s) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn sym(&mut self, s: &str) -> Result<(), PrismError> {
        if self.eat_sym(s) {
            Ok(())
        } else {
            Err(self.expected(&format!("`{s}`")))
        }
    }

    fn kw(&mut self, s: &str) -> Result<(), PrismError> {
        if self.is_kw(s) {
            self.bump();
            Ok(())
        } else {
            Err(self.expected(&format!("`{s}`")))
        }
    }

    fn ident(&mut self, what: &str) -> Result<(String, usize, usize), PrismError> {
        match &self.peek().tok {
            Tok::Ident(s) => {
                let s = s.to_string();
                let t = self.bump();
                Ok((s, t.line, t.col))
            }
            _ => Err(self.expected(what)),
        }
    }

    fn model(&mut self) -> Result<(), PrismError> {
        match &self.peek().tok {
            Tok::Ident(k) if *k == "pomdp" => {
                self.bump();
            }
            Tok::Ident(k) if MODEL_TYPES.contains(k) => {
                return Err(self.err_here(PrismErrorKind::NotSupported(format!(
                    "model type `{k}` (only `pomdp`)"
                ))))
            }
            _ => return Err(self.expected("the model type `pomdp`")),
        }
        let mut observables: Option<Vec<(String, usize, usize)>> = None;
        let mut seen_module = false;
        loop {
            let t = self.peek().clone();
            let Tok::Ident(k) = t.tok else {
                if t.tok == Tok::Eof {
                    break;
                }
                return Err(self.expected("a declaration"));
            };
            match k {
                "observables" => {
                    if observables.is_some() {
                        return Err(self.err_here(PrismErrorKind::NotSupported(
                            "several observables blocks".into(),
                        )));
                    }
                    self.syntax.observables_pos = (t.line, t.col);
                    self.bump();
                    observables = Some(self.observables()?);
                }
                "const" => self.constant()?,
                "module" => {
                    if seen_module {
                        return Err(self.err_here(PrismErrorKind::NotSupported(
                            "several modules (flatten the model to one module)".into(),
                        )));
                    }
                    seen_module = true;
                    self.module()?;
                }
                "label" => self.label()?,
                other => {
                    if let Some((_, what)) = UNSUPPORTED_ITEMS.iter().find(|(w, _)| *w == other) {
                        return Err(self.err_here(PrismErrorKind::NotSupported((*what).into())));
                    }
                    if MODEL_TYPES.contains(&other) || other == "pomdp" {
                        return Err(self.err_here(PrismErrorKind::NotSupported(
                            "a second model type declaration".into(),
                        )));
                    }
                    return Err(self.expected("`const`, `observables`, `module` or `label`"));
                }
            }
        }
        if !seen_module {
            return Err(self.err_here(PrismErrorKind::NoModule));
        }
        let Some(obs) = observables else {
            return Err(self.err_here(PrismErrorKind::NoObservables));
        };
        for (name, line, col) in obs {
            match self.vars.get(&name) {
                Some(&v) => {
                    if self.syntax.observables.contains(&v) {
                        return Err(PrismError::at(
                            line,
                            col,
                            PrismErrorKind::DuplicateName(name),
                        ));
                    }
                    self.syntax.observables.push(v)
                }
                None => {
                    return Err(PrismError::at(
                        line,
                        col,
                        PrismErrorKind::UndeclaredObservable(name),
                    ))
                }
            }
        }
        Ok(())
    }

    fn observables(&mut self) -> Result<Vec<(String, usize, usize)>, PrismError> {
        let mut out = Vec::new();
        if self.is_kw("endobservables") {
            self.bump();
            return Ok(out);
        }
        loop {
            if matches!(self.peek().tok, Tok::Str(_)) {
                return Err(self.err_here(PrismErrorKind::NotSupported(
                    "labels as observables (list variables)".into(),
                )));
            }
            out.push(self.ident("an observable variable name")?);
            if !self.eat_sym(",") {
                break;
            }
        }
        self.kw("endobservables")?;
        Ok(out)
    }

    fn constant(&mut self) -> Result<(), PrismError> {
        self.kw("const")?;
        let ty = if self.is_kw("int") {
            self.bump();
            Ty::Int
        } else if self.is_kw("double") {
            self.bump();
            Ty::Double
        } else if self.is_kw("bool") {
            self.bump();
            Ty::Bool
        } else {
            Ty::Int
        };
        let (name, line, col) = self.ident("a constant name")?;
        self.check_fresh(&name, line, col)?;
        if self.is_sym(";") {
            return Err(PrismError::at(
                line,
                col,
                PrismErrorKind::NotSupported(format!("constant `{name}` without a value")),
            ));
        }
        self.sym("=")?;
        let (e, el, ec) = self.expr_at()?;
        let et = e
            .ty()
            .map_err(|m| PrismError::at(el, ec, PrismErrorKind::Type(m)))?;
        let v = e.eval(&[]).map_err(|_| {
            PrismError::at(
                el,
                ec,
                PrismErrorKind::Type("cannot evaluate constant".into()),
            )
        })?;
        let v = match (ty, et, v) {
            (Ty::Int, Ty::Int, v) | (Ty::Bool, Ty::Bool, v) | (Ty::Double, Ty::Double, v) => v,
            (Ty::Double, Ty::Int, Value::Int(i)) => Value::Double(i as f64),
            _ => {
                return Err(PrismError::at(
                    el,
                    ec,
                    PrismErrorKind::Type(format!(
                        "constant `{name}` is declared {} but its value is a {}",
                        ty.name(),
                        et.name()
                    )),
                ))
            }
        };
        self.sym(";")?;
        self.consts.insert(name, v);
        Ok(())
    }

    fn check_fresh(&self, name: &str, line: usize, col: usize) -> Result<(), PrismError> {
        if self.consts.contains_key(name) || self.vars.contains_key(name) {
            return Err(PrismError::at(
                line,
                col,
                PrismErrorKind::DuplicateName(name.into()),
            ));
        }
        Ok(())
    }

    fn module(&mut self) -> Result<(), PrismError> {
        self.kw("module")?;
        let _name = self.ident("a module name")?;
        if self.is_sym("=") {
            return Err(self.err_here(PrismErrorKind::NotSupported("module renaming".into())));
        }
        loop {
            if self.is_kw("endmodule") {
                self.bump();
                return Ok(());
            }
            match &self.peek().tok {
                Tok::Sym("[") => self.command()?,
                Tok::Ident(_) => self.variable()?,
                _ => return Err(self.expected("a variable declaration, a command or `endmodule`")),
            }
        }
    }

    fn variable(&mut self) -> Result<(), PrismError> {
        let (name, line, col) = self.ident("a variable name")?;
        self.check_fresh(&name, line, col)?;
        self.sym(":")?;
        if self.is_kw("bool") {
            return Err(self.err_here(PrismErrorKind::NotSupported(
                "bool variables (use a [0..1] integer)".into(),
            )));
        }
        if self.is_kw("clock") || self.is_kw("int") || self.is_kw("double") {
            return Err(self.err_here(PrismErrorKind::NotSupported(
                "unbounded or non-integer variables".into(),
            )));
        }
        self.sym("[")?;
        let lo = self.const_int()?;
        self.sym("..")?;
        let hi = self.const_int()?;
        self.sym("]")?;
        if lo > hi {
            return Err(PrismError::at(
                line,
                col,
                PrismErrorKind::EmptyRange { var: name, lo, hi },
            ));
        }
        let init = if self.is_kw("init") {
            self.bump();
            let t = self.peek().clone();
            let v = self.const_int()?;
            if v < lo || v > hi {
                return Err(PrismError::at(
                    t.line,
                    t.col,
                    PrismErrorKind::InitOutOfRange {
                        var: name,
                        value: v,
                        lo,
                        hi,
                    },
                ));
            }
            v
        } else {
            lo
        };
        self.sym(";")?;
        self.vars.insert(name.clone(), self.syntax.variables.len());
        self.syntax.variables.push(VarDecl { name, lo, hi, init });
        Ok(())
    }

    /// An integer expression over constants only.
    fn const_int(&mut self) -> Result<i64, PrismError> {
        let (e, l, c) = self.expr_at_level(Level::Sum)?;
        match (e.ty(), e.eval(&[])) {
            (Ok(Ty::Int), Ok(Value::Int(i))) => Ok(i),
            _ => Err(PrismError::at(
                l,
                c,
                PrismErrorKind::Type("expected a constant integer".into()),
            )),
        }
    }

    fn command(&mut self) -> Result<(), PrismError> {
        let start = self.bump(); // `[`
        let action = match &self.peek().tok {
            Tok::Ident(a) => {
                let a = a.to_string();
                self.bump();
                a
            }
            _ => String::new(),
        };
        self.sym("]")?;
        let action = match self.syntax.actions.iter().position(|a| *a == action) {
            Some(i) => i,
            None => {
                self.syntax.actions.push(action);
                self.syntax.actions.len() - 1
            }
        };
        let guard = self.typed_expr(Ty::Bool, "a guard")?;
        self.sym("->")?;
        let mut updates = Vec::new();
        loop {
            let t = self.peek().clone();
            let u = self.update()?;
            if u.prob.is_none() && (!updates.is_empty() || self.is_sym("+")) {
                return Err(PrismError::at(
                    t.line,
                    t.col,
                    PrismErrorKind::MissingProbability,
                ));
            }
            updates.push(u);
            if !self.eat_sym("+") {
                break;
            }
        }
        self.sym(";")?;
        self.syntax.commands.push(Command {
            action,
            guard,
            updates,
            line: start.line,
            col: start.col,
        });
        Ok(())
    }

    fn update(&mut self) -> Result<Update, PrismError> {
        let starts_assignments = (self.is_sym("(")
            && matches!(self.peek_at(1), Tok::Ident(_))
            && matches!(self.peek_at(2), Tok::Sym("'")))
            || (self.is_kw("true") && matches!(self.peek_at(1), Tok::Sym(";") | Tok::Sym("+")));
        let prob = if starts_assignments {
            None
        } else {
            let (e, l, c) = self.expr_at()?;
            match e.ty() {
                Ok(Ty::Int) | Ok(Ty::Double) => {}
                Ok(t) => {
                    return Err(PrismError::at(
                        l,
                        c,
                        PrismErrorKind::Type(format!(
                            "a probability must be a number, found a {}",
                            t.name()
                        )),
                    ))
                }
                Err(m) => return Err(PrismError::at(l, c, PrismErrorKind::Type(m))),
            }
            self.sym(":")?;
            Some(e)
        };
        let mut assigns: Vec<(usize, Expr)> = Vec::new();
        if self.is_kw("true") {
            self.bump();
            return Ok(Update { prob, assigns });
        }
        loop {
            self.sym("(")?;
            let (name, line, col) = self.ident("a variable name")?;
            let Some(&v) = self.vars.get(&name) else {
                return Err(PrismError::at(
                    line,
                    col,
                    PrismErrorKind::UnknownIdentifier(name),
                ));
            };
            if assigns.iter().any(|(w, _)| *w == v) {
                return Err(PrismError::at(
                    line,
                    col,
                    PrismErrorKind::DuplicateAssignment(name),
                ));
            }
            self.sym("'")?;
            self.sym("=")?;
            let e = self.typed_expr(Ty::Int, "an assignment")?;
            self.sym(")")?;
            assigns.push((v, e));
            if !self.eat_sym("&") {
                break;
            }
        }
        Ok(Update { prob, assigns })
    }

    fn label(&mut self) -> Result<(), PrismError> {
        self.kw("label")?;
        let t = self.peek().clone();
        let Tok::Str(name) = t.tok else {
            return Err(self.expected("a quoted label name"));
        };
        let name = name.to_string();
        self.bump();
        if self.syntax.labels.iter().any(|l| l.name == name) {
            return Err(PrismError::at(
                t.line,
                t.col,
                PrismErrorKind::DuplicateName(name),
            ));
        }
        self.sym("=")?;
        let expr = self.typed_expr(Ty::Bool, "a label")?;
        self.sym(";")?;
        self.syntax.labels.push(LabelDef {
            name,
            expr,
            line: t.line,
            col: t.col,
        });
        Ok(())
    }

    fn typed_expr(&mut self, want: Ty, what: &str) -> Result<Expr, PrismError> {
        let (e, l, c) = self.expr_at()?;
        match e.ty() {
            Ok(t) if t == want => Ok(e),
            Ok(t) => Err(PrismError::at(
                l,
                c,
                PrismErrorKind::Type(format!(
                    "{what} must be a {}, found a {}",
                    want.name(),
                    t.name()
                )),
            )),
            Err(m) => Err(PrismError::at(l, c, PrismErrorKind::Type(m))),
        }
    }

    fn expr_at(&mut self) -> Result<(Expr, usize, usize), PrismError> {
        self.expr_at_level(Level::Implies)
    }

    fn expr_at_level(&mut self, level: Level) -> Result<(Expr, usize, usize), PrismError> {
        let t = self.peek().clone();
        let e = self.expr(level)?;
        if self.is_sym("?") {
            return Err(self.err_here(PrismErrorKind::NotSupported("the `? :` conditional".into())));
        }
        Ok((e, t.line, t.col))
    }

    /// Precedence climbing, lowest first: `=>` (right), `<=>`, `|`, `&`,
    /// `!`, `= !=`, `< <= > >=`, `+ -`, `* /`, unary `-`.
    fn expr(&mut self, level: Level) -> Result<Expr, PrismError> {
        if self.depth >= MAX_NESTING {
            return Err(self.err_here(PrismErrorKind::NotSupported(
                "expressions nested this deeply".into(),
            )));
        }
        self.depth += 1;
        let e = self.expr_level(level);
        self.depth -= 1;
        e
    }

    fn expr_level(&mut self, level: Level) -> Result<Expr, PrismError> {
        match level {
            Level::Implies => {
                let a = self.expr(Level::Iff)?;
                if self.eat_sym("=>") {
                    let b = self.expr(Level::Implies)?;
                    return Ok(bin(BinOp::Implies, a, b));
                }
                Ok(a)
            }
            Level::Iff => self.left(Level::Or, &[("<=>", BinOp::Iff)]),
            Level::Or => self.left(Level::And, &[("|", BinOp::Or)]),
            Level::And => self.left(Level::Not, &[("&", BinOp::And)]),
            Level::Not => {
                if self.eat_sym("!") {
                    Ok(Expr::Not(Box::new(self.expr(Level::Not)?)))
                } else {
                    self.expr(Level::Eq)
                }
            }
            Level::Eq => self.left(Level::Rel, &[("=", BinOp::Eq), ("!=", BinOp::Ne)]),
            Level::Rel => self.left(
                Level::Sum,
                &[
                    ("<=", BinOp::Le),
                    (">=", BinOp::Ge),
                    ("<", BinOp::Lt),
                    (">", BinOp::Gt),
                ],
            ),
            Level::Sum => self.left(Level::Product, &[("+", BinOp::Add), ("-", BinOp::Sub)]),
            Level::Product => self.left(Level::Unary, &[("*", BinOp::Mul), ("/", BinOp::Div)]),
            Level::Unary => {
                if self.eat_sym("-") {
                    let e = self.expr(Level::Unary)?;
                    Ok(match e {
                        Expr::Int(i) => Expr::Int(-i),
                        Expr::Double(d) => Expr::Double(-d),
                        e => Expr::Neg(Box::new(e)),
                    })
                } else {
                    self.atom()
                }
            }
        }
    }

    fn left(&mut self, next: Level, ops: &[(&str, BinOp)]) -> Result<Expr, PrismError> {
        let mut a = self.expr(next)?;
        'outer: loop {
            for (s, op) in ops {
                if self.is_sym(s) {
                    self.bump();
                    let b = self.expr(next)?;
                    a = bin(*op, a, b);
                    continue 'outer;
                }
            }
            return Ok(a);
        }
    }

    fn atom(&mut self) -> Result<Expr, PrismError> {
        let t = self.peek().clone();
        match t.tok {
            Tok::Int(i) => {
                self.bump();
                Ok(Expr::Int(i))
            }
            Tok::Double(d) => {
                self.bump();
                Ok(Expr::Double(d))
            }
            Tok::Sym("(") => {
                self.bump();
                let e = self.expr(Level::Implies)?;
                if self.is_sym("?") {
                    return Err(
                        self.err_here(PrismErrorKind::NotSupported("the `? :` conditional".into()))
                    );
                }
                self.sym(")")?;
                Ok(e)
            }
            Tok::Ident(name) => {
                self.bump();
                match name {
                    "true" => return Ok(Expr::Bool(true)),
                    "false" => return Ok(Expr::Bool(false)),
                    _ => {}
                }
                if self.is_sym("(") {
                    return Err(PrismError::at(
                        t.line,
                        t.col,
                        PrismErrorKind::NotSupported(format!("function calls (`{name}(…)`)")),
                    ));
                }
                if let Some(&v) = self.vars.get(name) {
                    return Ok(Expr::Var(v));
                }
                if let Some(&c) = self.consts.get(name) {
                    return Ok(c.into_expr());
                }
                Err(PrismError::at(
                    t.line,
                    t.col,
                    PrismErrorKind::UnknownIdentifier(name.to_string()),
                ))
            }
            Tok::Str(s) => Err(PrismError::at(
                t.line,
                t.col,
                PrismErrorKind::NotSupported(format!(
                    "label references (`\"{s}\"`) inside expressions"
                )),
            )),
            _ => Err(self.expected("an expression")),
        }
    }
}

#[derive(Clone, Copy)]
enum Level {
    Implies,
    Iff,
    Or,
    And,
    Not,
    Eq,
    Rel,
    Sum,
    Product,
    Unary,
}

fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
    Expr::Bin(op, Box::new(a), Box::new(b))
}

/// How a token reads in an error message.
pub(crate) fn describe(t: &Tok) -> String {
    match t {
        Tok::Ident(s) => format!("`{s}`"),
        Tok::Int(i) => format!("`{i}`"),
        Tok::Double(d) => format!("`{d}`"),
        Tok::Str(s) => format!("`\"{s}\"`"),
        Tok::Sym(s) => format!("`{s}`"),
        Tok::Eof => "the end of the input".into(),
    }
}
