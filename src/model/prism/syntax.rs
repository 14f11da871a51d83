//! The PRISM language as written: a recursive-descent parser from tokens to
//! an unresolved syntax tree ([`Program`], expressions as [`Node`]s).
//!
//! **Where it fits.** The first of three stages: this module knows only the
//! grammar; [`super::elaborate`] gives names their meaning (constants,
//! formulas, renamed modules, variables) and types; [`super::explore`] builds
//! the state space. Nothing here evaluates anything, so the page can list a
//! program's undefined constants (see [`super::undefined_constants`]) without
//! their values. The same expression grammar, with temporal operators and
//! quoted labels allowed ([`Mode::Path`]), parses the path formulas of
//! property files in [`crate::props`].
//!
//! **Grammar** (PRISM's, as in `PrismParser.jj`, with Storm's additions `%`
//! and `/* */`): precedence, loosest first: `? :` (right), `=>` (right),
//! `<=>`, `|`, `&`, `!`, `= !=`, `< <= > >=`, `+ -`, `* / %`, `^` (right),
//! unary `-`; functions `min max floor ceil round pow mod log`. In path
//! formulas the temporal operators bind looser than all of these, as in
//! PRISM and Storm: `F a & b` is `F (a & b)` and `!a U b` is `(!a) U b`;
//! a prefix operator may also stand as an operand (`a & X b`, Storm's rule).
//!
//! **Cost.** Linear in the input; nesting is capped at [`MAX_NESTING`] so
//! that adversarial input is an error, not a stack overflow. Rejected
//! alternative: folding constants while parsing (the previous reader did),
//! which cannot handle constants defined after their use, constants given on
//! the command line, or module renaming.

use super::lexer::{Tok, Token};
use super::{PrismError, PrismErrorKind};

/// A binary operator, with PRISM's meaning.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BinOp {
    And,
    Or,
    Implies,
    Iff,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Mod,
}

impl BinOp {
    /// The operator as written.
    pub(crate) fn symbol(self) -> &'static str {
        match self {
            BinOp::And => "&",
            BinOp::Or => "|",
            BinOp::Implies => "=>",
            BinOp::Iff => "<=>",
            BinOp::Eq => "=",
            BinOp::Ne => "!=",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Pow => "^",
            BinOp::Mod => "%",
        }
    }
}

/// A built-in function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Func {
    Min,
    Max,
    Floor,
    Ceil,
    Round,
    Pow,
    Mod,
    Log,
}

impl Func {
    fn of(name: &str) -> Option<Func> {
        Some(match name {
            "min" => Func::Min,
            "max" => Func::Max,
            "floor" => Func::Floor,
            "ceil" => Func::Ceil,
            "round" => Func::Round,
            "pow" => Func::Pow,
            "mod" => Func::Mod,
            "log" => Func::Log,
            _ => return None,
        })
    }

    /// The function's name.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Func::Min => "min",
            Func::Max => "max",
            Func::Floor => "floor",
            Func::Ceil => "ceil",
            Func::Round => "round",
            Func::Pow => "pow",
            Func::Mod => "mod",
            Func::Log => "log",
        }
    }

    /// `(fewest, most)` arguments.
    fn arity(self) -> (usize, usize) {
        match self {
            Func::Min | Func::Max => (2, usize::MAX),
            Func::Floor | Func::Ceil | Func::Round => (1, 1),
            Func::Pow | Func::Mod | Func::Log => (2, 2),
        }
    }
}

/// A temporal operator of a path formula.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Temporal {
    Next,
    Finally,
    Globally,
    Until,
    WeakUntil,
    Release,
}

/// What an expression node is.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Kind {
    Int(i64),
    Double(f64),
    Bool(bool),
    /// A variable, constant or formula name, resolved later.
    Ident(String),
    /// `"name"`: a label (path formulas only).
    Label(String),
    Not(Box<Node>),
    Neg(Box<Node>),
    Bin(BinOp, Box<Node>, Box<Node>),
    Ite(Box<Node>, Box<Node>, Box<Node>),
    Call(Func, Vec<Node>),
    /// `X a`, `F a`, `G a` (one operand) or `a U b`, `a W b`, `a R b`.
    Temporal(Temporal, Vec<Node>),
}

/// An expression with the position of its first token.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Node {
    pub kind: Kind,
    pub line: usize,
    pub col: usize,
}

impl Node {
    fn new(kind: Kind, line: usize, col: usize) -> Node {
        Node { kind, line, col }
    }

    fn boxed(self) -> Box<Node> {
        Box::new(self)
    }
}

/// The declared type of a constant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum DeclType {
    Int,
    Double,
    Bool,
}

/// `const [int|double|bool] NAME [= expr];` (untyped constants are ints).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ConstDecl {
    pub name: String,
    pub ty: DeclType,
    pub value: Option<Node>,
    pub line: usize,
    pub col: usize,
}

/// `formula NAME = expr;`
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FormulaDecl {
    pub name: String,
    pub body: Node,
    pub line: usize,
    pub col: usize,
}

/// The type part of a variable declaration.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum VarType {
    /// `[lo..hi]`.
    Range(Node, Node),
    /// `bool`.
    Bool,
    /// `int`, unbounded (Storm gives such variables 32 bits).
    Int,
}

/// `NAME : type [init e];` (in a module, or after `global`).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct VarDecl {
    pub name: String,
    pub ty: VarType,
    pub init: Option<Node>,
    pub line: usize,
    pub col: usize,
}

/// One assignment `(x'=e)`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Assign {
    pub var: String,
    pub line: usize,
    pub col: usize,
    pub value: Node,
}

/// One probabilistic branch `p : (x'=e) & …`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct UpdateDecl {
    /// `None`: the only branch, probability one.
    pub prob: Option<Node>,
    pub assigns: Vec<Assign>,
    pub line: usize,
    pub col: usize,
}

/// A guarded command `[act] guard -> updates;`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CommandDecl {
    /// `None` for `[]`.
    pub action: Option<String>,
    pub guard: Node,
    pub updates: Vec<UpdateDecl>,
    pub line: usize,
    pub col: usize,
}

/// A module, written out or made by renaming another one.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ModuleBody {
    Plain {
        vars: Vec<VarDecl>,
        commands: Vec<CommandDecl>,
    },
    /// `module NAME = SOURCE [ a=b, … ] endmodule`.
    Renamed {
        source: String,
        source_line: usize,
        source_col: usize,
        /// `(from, to, line, column of from)`.
        pairs: Vec<(String, String, usize, usize)>,
    },
}

/// `module NAME … endmodule`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ModuleDecl {
    pub name: String,
    pub body: ModuleBody,
    pub line: usize,
    pub col: usize,
}

/// `label "name" = expr;` or `observable "name" = expr;`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct NamedExpr {
    pub name: String,
    pub expr: Node,
    pub line: usize,
    pub col: usize,
}

/// One item of a rewards block.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RewardItem {
    /// `None`: a state reward; `Some(None)`: `[]`; `Some(Some(a))`: `[a]`.
    pub action: Option<Option<String>>,
    pub guard: Node,
    pub value: Node,
    pub line: usize,
    pub col: usize,
}

/// `rewards ["name"] … endrewards`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RewardsDecl {
    pub name: Option<String>,
    pub items: Vec<RewardItem>,
    pub line: usize,
    pub col: usize,
}

/// A parsed program: its declarations in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Program {
    pub constants: Vec<ConstDecl>,
    pub formulas: Vec<FormulaDecl>,
    pub globals: Vec<VarDecl>,
    pub modules: Vec<ModuleDecl>,
    pub labels: Vec<NamedExpr>,
    /// Variables listed in `observables … endobservables` blocks.
    pub observables: Vec<(String, usize, usize)>,
    /// Where the first `observables` block (or `observable`) starts.
    pub observables_pos: Option<(usize, usize)>,
    pub observable_exprs: Vec<NamedExpr>,
    pub rewards: Vec<RewardsDecl>,
    /// `init … endinit`, with the position of `init`.
    pub init: Option<(Node, usize, usize)>,
    /// Where the input ends (for errors about what is missing).
    pub end: (usize, usize),
}

/// Which expressions the parser accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Mode {
    /// Model expressions: no labels, no temporal operators.
    Model,
    /// Path formulas of properties: labels and temporal operators too.
    Path,
}

/// Keywords that start constructs Pomcheck does not read.
const UNSUPPORTED_ITEMS: &[(&str, &str)] = &[
    ("system", "system…endsystem blocks"),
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
    "ma",
    "lts",
];

/// The deepest expression nesting accepted (counted in precedence levels:
/// each parenthesis costs about a dozen), so that adversarial input is an
/// error, not a stack overflow.
pub(crate) const MAX_NESTING: usize = 1000;

/// Parses a model's tokens into a [`Program`].
pub(crate) fn parse(toks: Vec<Token<'_>>) -> Result<Program, PrismError> {
    let mut p = Parser::new(toks);
    p.program()?;
    Ok(p.program)
}

/// A cursor over tokens with the expression grammar; [`crate::props`] drives
/// one too.
pub(crate) struct Parser<'a> {
    toks: Vec<Token<'a>>,
    pos: usize,
    /// Nested `expr` calls in progress, bounded by [`MAX_NESTING`].
    depth: usize,
    program: Program,
}

#[derive(Clone, Copy)]
enum Level {
    Ite,
    Implies,
    Iff,
    Or,
    And,
    Not,
    Eq,
    Rel,
    Sum,
    Product,
    Power,
    Unary,
}

impl<'a> Parser<'a> {
    /// A parser at the first token.
    pub(crate) fn new(toks: Vec<Token<'a>>) -> Parser<'a> {
        Parser {
            toks,
            pos: 0,
            depth: 0,
            program: Program::default(),
        }
    }

    /// The current token.
    pub(crate) fn peek(&self) -> &Token<'a> {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }

    /// The token `k` places ahead.
    pub(crate) fn peek_at(&self, k: usize) -> &Tok<'a> {
        &self.toks[(self.pos + k).min(self.toks.len() - 1)].tok
    }

    /// Moves past the current token (never past the end).
    pub(crate) fn bump(&mut self) -> Token<'a> {
        let t = self.peek().clone();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }

    /// An error at the current token.
    pub(crate) fn err_here(&self, kind: PrismErrorKind) -> PrismError {
        let t = self.peek();
        PrismError::at(t.line, t.col, kind)
    }

    /// "expected `what`, found …" at the current token.
    pub(crate) fn expected(&self, what: &str) -> PrismError {
        self.err_here(PrismErrorKind::Expected {
            expected: what.to_string(),
            found: describe(&self.peek().tok),
        })
    }

    /// Whether the current token is the symbol `s`.
    pub(crate) fn is_sym(&self, s: &str) -> bool {
        matches!(&self.peek().tok, Tok::Sym(x) if *x == s)
    }

    /// Whether the current token is the word `s`.
    pub(crate) fn is_kw(&self, s: &str) -> bool {
        matches!(&self.peek().tok, Tok::Ident(x) if *x == s)
    }

    /// Consumes the symbol `s` if it is next.
    pub(crate) fn eat_sym(&mut self, s: &str) -> bool {
        if self.is_sym(s) {
            self.bump();
            true
        } else {
            false
        }
    }

    /// Consumes the symbol `s` or fails.
    pub(crate) fn sym(&mut self, s: &str) -> Result<(), PrismError> {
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

    /// An identifier, with its position.
    pub(crate) fn ident(&mut self, what: &str) -> Result<(String, usize, usize), PrismError> {
        match &self.peek().tok {
            Tok::Ident(s) => {
                let s = s.to_string();
                let t = self.bump();
                Ok((s, t.line, t.col))
            }
            _ => Err(self.expected(what)),
        }
    }

    /// A name written `"name"` or `name` (labels and observables).
    fn quoted_or_ident(&mut self, what: &str) -> Result<(String, usize, usize), PrismError> {
        match &self.peek().tok {
            Tok::Str(s) | Tok::Ident(s) => {
                let s = s.to_string();
                let t = self.bump();
                Ok((s, t.line, t.col))
            }
            _ => Err(self.expected(what)),
        }
    }

    fn program(&mut self) -> Result<(), PrismError> {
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
                    self.program.observables_pos.get_or_insert((t.line, t.col));
                    self.bump();
                    self.observables()?;
                }
                "observable" => {
                    self.program.observables_pos.get_or_insert((t.line, t.col));
                    self.bump();
                    let e = self.named_expr("an observable name")?;
                    self.program.observable_exprs.push(e);
                }
                "const" => {
                    let c = self.constant()?;
                    self.program.constants.push(c);
                }
                "formula" => {
                    let f = self.formula()?;
                    self.program.formulas.push(f);
                }
                "global" => {
                    self.bump();
                    let v = self.variable()?;
                    self.program.globals.push(v);
                }
                "module" => self.module()?,
                "label" => {
                    self.bump();
                    let e = self.named_expr("a quoted label name")?;
                    self.program.labels.push(e);
                }
                "rewards" => self.rewards()?,
                "init" => {
                    if self.program.init.is_some() {
                        return Err(
                            self.err_here(PrismErrorKind::DuplicateName("init…endinit".into()))
                        );
                    }
                    self.bump();
                    let e = self.expr(Mode::Model)?;
                    self.kw("endinit")?;
                    self.program.init = Some((e, t.line, t.col));
                }
                other => {
                    if let Some((_, what)) = UNSUPPORTED_ITEMS.iter().find(|(w, _)| *w == other) {
                        return Err(self.err_here(PrismErrorKind::NotSupported((*what).into())));
                    }
                    if MODEL_TYPES.contains(&other) || other == "pomdp" {
                        return Err(self.err_here(PrismErrorKind::NotSupported(
                            "a second model type declaration".into(),
                        )));
                    }
                    return Err(self.expected(
                        "`const`, `formula`, `global`, `module`, `label`, `observables`, `observable`, `rewards` or `init`",
                    ));
                }
            }
        }
        let end = self.peek();
        self.program.end = (end.line, end.col);
        Ok(())
    }

    fn observables(&mut self) -> Result<(), PrismError> {
        if self.is_kw("endobservables") {
            self.bump();
            return Ok(());
        }
        loop {
            if matches!(self.peek().tok, Tok::Str(_)) {
                return Err(self.err_here(PrismErrorKind::NotSupported(
                    "labels as observables (list variables, or write `observable \"name\" = expr;`)"
                        .into(),
                )));
            }
            let v = self.ident("an observable variable name")?;
            self.program.observables.push(v);
            if !self.eat_sym(",") {
                break;
            }
        }
        self.kw("endobservables")
    }

    /// `"name" = expr;` after `label` or `observable`.
    fn named_expr(&mut self, what: &str) -> Result<NamedExpr, PrismError> {
        self.named_expr_in(what, Mode::Model)
    }

    /// `"name" = expr;` with labels allowed in `expr` when `mode` is
    /// [`Mode::Path`] (property files' labels).
    pub(crate) fn named_expr_in(
        &mut self,
        what: &str,
        mode: Mode,
    ) -> Result<NamedExpr, PrismError> {
        let (name, line, col) = self.quoted_or_ident(what)?;
        self.sym("=")?;
        let expr = self.expr(mode)?;
        self.sym(";")?;
        Ok(NamedExpr {
            name,
            expr,
            line,
            col,
        })
    }

    /// `const [type] NAME [= expr];`
    pub(crate) fn constant(&mut self) -> Result<ConstDecl, PrismError> {
        self.kw("const")?;
        let ty = if self.is_kw("int") {
            self.bump();
            DeclType::Int
        } else if self.is_kw("double") {
            self.bump();
            DeclType::Double
        } else if self.is_kw("bool") {
            self.bump();
            DeclType::Bool
        } else {
            DeclType::Int
        };
        let (name, line, col) = self.ident("a constant name")?;
        let value = if self.eat_sym("=") {
            Some(self.expr(Mode::Model)?)
        } else {
            None
        };
        self.sym(";")?;
        Ok(ConstDecl {
            name,
            ty,
            value,
            line,
            col,
        })
    }

    /// `formula NAME = expr;`
    pub(crate) fn formula(&mut self) -> Result<FormulaDecl, PrismError> {
        self.kw("formula")?;
        let (name, line, col) = self.ident("a formula name")?;
        self.sym("=")?;
        let body = self.expr(Mode::Model)?;
        self.sym(";")?;
        Ok(FormulaDecl {
            name,
            body,
            line,
            col,
        })
    }

    fn module(&mut self) -> Result<(), PrismError> {
        self.kw("module")?;
        let (name, line, col) = self.ident("a module name")?;
        if self.eat_sym("=") {
            let (source, source_line, source_col) = self.ident("the name of the module to copy")?;
            self.sym("[")?;
            let mut pairs = Vec::new();
            loop {
                let (from, fl, fc) = self.ident("a name to rename")?;
                self.sym("=")?;
                let (to, _, _) = self.ident("its new name")?;
                pairs.push((from, to, fl, fc));
                if !self.eat_sym(",") {
                    break;
                }
            }
            self.sym("]")?;
            self.kw("endmodule")?;
            self.program.modules.push(ModuleDecl {
                name,
                body: ModuleBody::Renamed {
                    source,
                    source_line,
                    source_col,
                    pairs,
                },
                line,
                col,
            });
            return Ok(());
        }
        let mut vars = Vec::new();
        let mut commands = Vec::new();
        loop {
            if self.is_kw("endmodule") {
                self.bump();
                break;
            }
            match &self.peek().tok {
                Tok::Sym("[") => commands.push(self.command()?),
                Tok::Ident(_) => vars.push(self.variable()?),
                _ => return Err(self.expected("a variable declaration, a command or `endmodule`")),
            }
        }
        self.program.modules.push(ModuleDecl {
            name,
            body: ModuleBody::Plain { vars, commands },
            line,
            col,
        });
        Ok(())
    }

    fn variable(&mut self) -> Result<VarDecl, PrismError> {
        let (name, line, col) = self.ident("a variable name")?;
        self.sym(":")?;
        let ty = if self.is_kw("bool") {
            self.bump();
            VarType::Bool
        } else if self.is_kw("int") {
            self.bump();
            VarType::Int
        } else if self.is_kw("clock") || self.is_kw("double") {
            return Err(self.err_here(PrismErrorKind::NotSupported(
                "clock and double variables".into(),
            )));
        } else {
            self.sym("[")?;
            let lo = self.expr(Mode::Model)?;
            self.sym("..")?;
            let hi = self.expr(Mode::Model)?;
            self.sym("]")?;
            VarType::Range(lo, hi)
        };
        let init = if self.is_kw("init") {
            self.bump();
            Some(self.expr(Mode::Model)?)
        } else {
            None
        };
        self.sym(";")?;
        Ok(VarDecl {
            name,
            ty,
            init,
            line,
            col,
        })
    }

    /// `[act]` or `[]`, with the position of `[`.
    fn action_label(&mut self) -> Result<(Option<String>, usize, usize), PrismError> {
        let start = self.bump(); // `[`
        let action = match &self.peek().tok {
            Tok::Ident(a) => {
                let a = a.to_string();
                self.bump();
                Some(a)
            }
            _ => None,
        };
        self.sym("]")?;
        Ok((action, start.line, start.col))
    }

    fn command(&mut self) -> Result<CommandDecl, PrismError> {
        let (action, line, col) = self.action_label()?;
        let guard = self.expr(Mode::Model)?;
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
        Ok(CommandDecl {
            action,
            guard,
            updates,
            line,
            col,
        })
    }

    fn update(&mut self) -> Result<UpdateDecl, PrismError> {
        let start = self.peek().clone();
        let starts_assignments = (self.is_sym("(")
            && matches!(self.peek_at(1), Tok::Ident(_))
            && matches!(self.peek_at(2), Tok::Sym("'")))
            || (self.is_kw("true") && matches!(self.peek_at(1), Tok::Sym(";") | Tok::Sym("+")));
        let prob = if starts_assignments {
            None
        } else {
            let e = self.expr(Mode::Model)?;
            self.sym(":")?;
            Some(e)
        };
        let mut assigns = Vec::new();
        if self.is_kw("true") {
            self.bump();
        } else {
            loop {
                self.sym("(")?;
                let (var, line, col) = self.ident("a variable name")?;
                self.sym("'")?;
                self.sym("=")?;
                let value = self.expr(Mode::Model)?;
                self.sym(")")?;
                assigns.push(Assign {
                    var,
                    line,
                    col,
                    value,
                });
                if !self.eat_sym("&") {
                    break;
                }
            }
        }
        Ok(UpdateDecl {
            prob,
            assigns,
            line: start.line,
            col: start.col,
        })
    }

    fn rewards(&mut self) -> Result<(), PrismError> {
        let start = self.bump(); // `rewards`
        let name = match &self.peek().tok {
            Tok::Str(s) => {
                let s = s.to_string();
                self.bump();
                Some(s)
            }
            _ => None,
        };
        let mut items = Vec::new();
        loop {
            if self.is_kw("endrewards") {
                self.bump();
                break;
            }
            let t = self.peek().clone();
            let action = if self.is_sym("[") {
                Some(self.action_label()?.0)
            } else {
                None
            };
            let guard = self.expr(Mode::Model)?;
            if self.is_sym("->") {
                return Err(self.err_here(PrismErrorKind::NotSupported(
                    "transition rewards (`[a] g -> g' : r`)".into(),
                )));
            }
            self.sym(":")?;
            let value = self.expr(Mode::Model)?;
            self.sym(";")?;
            items.push(RewardItem {
                action,
                guard,
                value,
                line: t.line,
                col: t.col,
            });
        }
        self.program.rewards.push(RewardsDecl {
            name,
            items,
            line: start.line,
            col: start.col,
        });
        Ok(())
    }

    /// An expression ([`Mode::Model`]) or a path formula ([`Mode::Path`]).
    pub(crate) fn expr(&mut self, mode: Mode) -> Result<Node, PrismError> {
        match mode {
            Mode::Model => self.level(Level::Ite, mode),
            Mode::Path => self.path(),
        }
    }

    fn enter(&mut self) -> Result<(), PrismError> {
        if self.depth >= MAX_NESTING {
            return Err(self.err_here(PrismErrorKind::NotSupported(
                "expressions nested this deeply".into(),
            )));
        }
        self.depth += 1;
        Ok(())
    }

    /// `unary [U|W|R unary…]`, right-associative.
    fn path(&mut self) -> Result<Node, PrismError> {
        self.enter()?;
        let r = self.path_inner();
        self.depth -= 1;
        r
    }

    fn path_inner(&mut self) -> Result<Node, PrismError> {
        let a = self.temporal_unary()?;
        let op = match &self.peek().tok {
            Tok::Ident("U") => Temporal::Until,
            Tok::Ident("W") => Temporal::WeakUntil,
            Tok::Ident("R") => Temporal::Release,
            _ => return Ok(a),
        };
        self.bump();
        self.refuse_bound()?;
        let b = self.path()?;
        let (line, col) = (a.line, a.col);
        Ok(Node::new(Kind::Temporal(op, vec![a, b]), line, col))
    }

    /// `(X|F|G) unary` or an expression.
    fn temporal_unary(&mut self) -> Result<Node, PrismError> {
        self.enter()?;
        let r = match self.prefix_operator() {
            Some(op) => {
                let t = self.bump();
                self.refuse_bound().and_then(|()| {
                    let a = self.temporal_unary()?;
                    Ok(Node::new(Kind::Temporal(op, vec![a]), t.line, t.col))
                })
            }
            None => self.level(Level::Ite, Mode::Path),
        };
        self.depth -= 1;
        r
    }

    fn prefix_operator(&self) -> Option<Temporal> {
        match &self.peek().tok {
            Tok::Ident("X") => Some(Temporal::Next),
            Tok::Ident("F") => Some(Temporal::Finally),
            Tok::Ident("G") => Some(Temporal::Globally),
            _ => None,
        }
    }

    /// Bounded temporal operators (`F<=5`, `U[1,3]`, `F>=k`) are refused.
    fn refuse_bound(&self) -> Result<(), PrismError> {
        if ["<", "<=", ">", ">=", "[", "="]
            .iter()
            .any(|s| self.is_sym(s))
        {
            return Err(self.err_here(PrismErrorKind::NotSupported(
                "bounded temporal operators (such as F<=5)".into(),
            )));
        }
        Ok(())
    }

    fn level(&mut self, level: Level, mode: Mode) -> Result<Node, PrismError> {
        self.enter()?;
        let e = self.level_inner(level, mode);
        self.depth -= 1;
        e
    }

    fn level_inner(&mut self, level: Level, mode: Mode) -> Result<Node, PrismError> {
        match level {
            Level::Ite => {
                let c = self.level(Level::Implies, mode)?;
                if self.eat_sym("?") {
                    let a = self.level(Level::Implies, mode)?;
                    self.sym(":")?;
                    let b = self.level(Level::Ite, mode)?;
                    let (line, col) = (c.line, c.col);
                    return Ok(Node::new(
                        Kind::Ite(c.boxed(), a.boxed(), b.boxed()),
                        line,
                        col,
                    ));
                }
                Ok(c)
            }
            Level::Implies => {
                let a = self.level(Level::Iff, mode)?;
                if self.eat_sym("=>") {
                    let b = self.level(Level::Implies, mode)?;
                    return Ok(bin(BinOp::Implies, a, b));
                }
                Ok(a)
            }
            Level::Iff => self.left(Level::Or, mode, &[("<=>", BinOp::Iff)]),
            Level::Or => self.left(Level::And, mode, &[("|", BinOp::Or)]),
            Level::And => self.left(Level::Not, mode, &[("&", BinOp::And)]),
            Level::Not => {
                if self.is_sym("!") {
                    let t = self.bump();
                    let e = self.level(Level::Not, mode)?;
                    Ok(Node::new(Kind::Not(e.boxed()), t.line, t.col))
                } else {
                    self.level(Level::Eq, mode)
                }
            }
            Level::Eq => self.left(Level::Rel, mode, &[("=", BinOp::Eq), ("!=", BinOp::Ne)]),
            Level::Rel => self.left(
                Level::Sum,
                mode,
                &[
                    ("<=", BinOp::Le),
                    (">=", BinOp::Ge),
                    ("<", BinOp::Lt),
                    (">", BinOp::Gt),
                ],
            ),
            Level::Sum => self.left(
                Level::Product,
                mode,
                &[("+", BinOp::Add), ("-", BinOp::Sub)],
            ),
            Level::Product => self.left(
                Level::Power,
                mode,
                &[("*", BinOp::Mul), ("/", BinOp::Div), ("%", BinOp::Mod)],
            ),
            Level::Power => {
                let a = self.level(Level::Unary, mode)?;
                if self.eat_sym("^") {
                    let b = self.level(Level::Power, mode)?;
                    return Ok(bin(BinOp::Pow, a, b));
                }
                Ok(a)
            }
            Level::Unary => {
                if self.is_sym("-") {
                    let t = self.bump();
                    let e = self.level(Level::Unary, mode)?;
                    Ok(match e.kind {
                        Kind::Int(i) if i != i64::MIN => Node::new(Kind::Int(-i), t.line, t.col),
                        Kind::Double(d) => Node::new(Kind::Double(-d), t.line, t.col),
                        _ => Node::new(Kind::Neg(e.boxed()), t.line, t.col),
                    })
                } else {
                    self.atom(mode)
                }
            }
        }
    }

    fn left(&mut self, next: Level, mode: Mode, ops: &[(&str, BinOp)]) -> Result<Node, PrismError> {
        let mut a = self.level(next, mode)?;
        'outer: loop {
            for (s, op) in ops {
                if self.is_sym(s) {
                    self.bump();
                    let b = self.level(next, mode)?;
                    a = bin(*op, a, b);
                    continue 'outer;
                }
            }
            return Ok(a);
        }
    }

    fn atom(&mut self, mode: Mode) -> Result<Node, PrismError> {
        let t = self.peek().clone();
        match t.tok {
            Tok::Int(i) => {
                self.bump();
                Ok(Node::new(Kind::Int(i), t.line, t.col))
            }
            Tok::Double(d) => {
                self.bump();
                Ok(Node::new(Kind::Double(d), t.line, t.col))
            }
            Tok::Sym("(") => {
                self.bump();
                let e = self.expr(mode)?;
                self.sym(")")?;
                Ok(e)
            }
            Tok::Str(s) => {
                if mode == Mode::Model {
                    return Err(PrismError::at(
                        t.line,
                        t.col,
                        PrismErrorKind::NotSupported(format!(
                            "label references (`\"{s}\"`) inside model expressions"
                        )),
                    ));
                }
                self.bump();
                Ok(Node::new(Kind::Label(s.to_string()), t.line, t.col))
            }
            Tok::Ident(name) => {
                if mode == Mode::Path {
                    if let Some(op) = self.prefix_operator() {
                        // Storm's rule: a prefix operator as an operand.
                        self.bump();
                        self.refuse_bound()?;
                        let a = self.temporal_unary()?;
                        return Ok(Node::new(Kind::Temporal(op, vec![a]), t.line, t.col));
                    }
                    if matches!(name, "P" | "Pmax" | "Pmin" | "R" | "Rmax" | "Rmin" | "S")
                        && matches!(
                            self.peek_at(1),
                            Tok::Sym("=" | "<" | "<=" | ">" | ">=" | "{")
                        )
                    {
                        return Err(self.err_here(PrismErrorKind::NotSupported(
                            "nested probability or reward operators".into(),
                        )));
                    }
                }
                self.bump();
                match name {
                    "true" => return Ok(Node::new(Kind::Bool(true), t.line, t.col)),
                    "false" => return Ok(Node::new(Kind::Bool(false), t.line, t.col)),
                    _ => {}
                }
                if self.is_sym("(") {
                    let Some(f) = Func::of(name) else {
                        return Err(PrismError::at(
                            t.line,
                            t.col,
                            PrismErrorKind::UnknownFunction(name.to_string()),
                        ));
                    };
                    self.bump();
                    let mut args = Vec::new();
                    loop {
                        args.push(self.expr(Mode::Model)?);
                        if !self.eat_sym(",") {
                            break;
                        }
                    }
                    self.sym(")")?;
                    let (lo, hi) = f.arity();
                    if args.len() < lo || args.len() > hi {
                        return Err(PrismError::at(
                            t.line,
                            t.col,
                            PrismErrorKind::Type(format!(
                                "`{}` takes {} arguments, not {}",
                                f.name(),
                                if lo == hi {
                                    lo.to_string()
                                } else {
                                    format!("at least {lo}")
                                },
                                args.len()
                            )),
                        ));
                    }
                    return Ok(Node::new(Kind::Call(f, args), t.line, t.col));
                }
                Ok(Node::new(Kind::Ident(name.to_string()), t.line, t.col))
            }
            _ => Err(self.expected("an expression")),
        }
    }
}

fn bin(op: BinOp, a: Node, b: Node) -> Node {
    let (line, col) = (a.line, a.col);
    Node::new(Kind::Bin(op, a.boxed(), b.boxed()), line, col)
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

/// Operator precedence for printing: higher binds tighter.
fn precedence(k: &Kind) -> u8 {
    match k {
        Kind::Temporal(Temporal::Until | Temporal::WeakUntil | Temporal::Release, _) => 0,
        Kind::Temporal(_, _) => 1,
        Kind::Ite(..) => 2,
        Kind::Bin(op, ..) => match op {
            BinOp::Implies => 3,
            BinOp::Iff => 4,
            BinOp::Or => 5,
            BinOp::And => 6,
            BinOp::Eq | BinOp::Ne => 8,
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => 9,
            BinOp::Add | BinOp::Sub => 10,
            BinOp::Mul | BinOp::Div | BinOp::Mod => 11,
            BinOp::Pow => 12,
        },
        Kind::Not(_) => 7,
        Kind::Neg(_) => 13,
        _ => 14,
    }
}

/// Prints an expression compactly (`sched=0&t=T-1`), with the parentheses
/// its structure needs: the names of the labels that property atoms become.
pub(crate) fn print(n: &Node) -> String {
    let mut s = String::new();
    print_into(n, &mut s);
    s
}

fn print_into(n: &Node, out: &mut String) {
    let child = |c: &Node, min: u8, out: &mut String| {
        if precedence(&c.kind) < min {
            out.push('(');
            print_into(c, out);
            out.push(')');
        } else {
            print_into(c, out);
        }
    };
    match &n.kind {
        Kind::Int(i) => out.push_str(&i.to_string()),
        Kind::Double(d) => out.push_str(&d.to_string()),
        Kind::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
        Kind::Ident(s) => out.push_str(s),
        Kind::Label(s) => {
            out.push('"');
            out.push_str(s);
            out.push('"');
        }
        Kind::Not(a) => {
            out.push('!');
            child(a, 7, out);
        }
        Kind::Neg(a) => {
            out.push('-');
            child(a, 13, out);
        }
        Kind::Bin(op, a, b) => {
            let p = precedence(&n.kind);
            // Left-associative operators take an equal-precedence left child
            // bare; `=>` and `^` are right-associative.
            let right_assoc = matches!(op, BinOp::Implies | BinOp::Pow);
            child(a, if right_assoc { p + 1 } else { p }, out);
            out.push_str(op.symbol());
            child(b, if right_assoc { p } else { p + 1 }, out);
        }
        Kind::Ite(c, a, b) => {
            child(c, 3, out);
            out.push('?');
            child(a, 3, out);
            out.push(':');
            child(b, 2, out);
        }
        Kind::Call(f, args) => {
            out.push_str(f.name());
            out.push('(');
            for (k, a) in args.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                print_into(a, out);
            }
            out.push(')');
        }
        Kind::Temporal(op, args) => {
            let word = match op {
                Temporal::Next => "X",
                Temporal::Finally => "F",
                Temporal::Globally => "G",
                Temporal::Until => "U",
                Temporal::WeakUntil => "W",
                Temporal::Release => "R",
            };
            if let [a] = args.as_slice() {
                out.push_str(word);
                out.push(' ');
                child(a, 1, out);
            } else if let [a, b] = args.as_slice() {
                child(a, 1, out);
                out.push(' ');
                out.push_str(word);
                out.push(' ');
                child(b, 0, out);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::lexer::tokenize;
    use super::*;

    fn expr(s: &str, mode: Mode) -> Node {
        let mut p = Parser::new(tokenize(s).unwrap());
        let e = p.expr(mode).unwrap();
        assert_eq!(p.peek().tok, Tok::Eof, "{s}");
        e
    }

    #[test]
    fn precedence_is_prisms() {
        let cases = [
            ("a ? b : c ? d : e", "a?b:c?d:e"),
            ("!x=1 & y<2 | z", "!x=1&y<2|z"),
            ("-2^2^3", "-2^2^3"),
            ("(a => b) => c", "(a=>b)=>c"),
            ("a => b => c", "a=>b=>c"),
            ("1 - (2 - 3)", "1-(2-3)"),
            ("min(x, y+1, 3) * ceil(N/3)", "min(x,y+1,3)*ceil(N/3)"),
        ];
        for (src, printed) in cases {
            assert_eq!(print(&expr(src, Mode::Model)), printed, "{src}");
        }
        // `!` binds looser than `=`: `!x=1` is `!(x=1)`.
        let e = expr("!x=1", Mode::Model);
        assert!(matches!(&e.kind, Kind::Not(a) if matches!(a.kind, Kind::Bin(BinOp::Eq, ..))));
    }

    #[test]
    fn temporal_operators_bind_looser_than_connectives() {
        let cases = [
            ("F a & b", "F a&b"),
            ("!\"bad\" U \"goal\"", "!\"bad\" U \"goal\""),
            ("F \"a\" & X \"b\"", "F \"a\"&(X \"b\")"),
            ("\"a\" U \"b\" U \"c\"", "\"a\" U \"b\" U \"c\""),
            ("(F a) & (G b)", "(F a)&(G b)"),
        ];
        for (src, printed) in cases {
            assert_eq!(print(&expr(src, Mode::Path)), printed, "{src}");
        }
        let e = expr("F sched=0 & t=T-1", Mode::Path);
        assert!(matches!(&e.kind, Kind::Temporal(Temporal::Finally, a)
            if matches!(a[0].kind, Kind::Bin(BinOp::And, ..))));
    }

    #[test]
    fn programs_parse_into_declarations() {
        let text = "pomdp\nobservables o endobservables\nconst int N;\nformula f = x<N;\n\
                    global g : bool;\nmodule m\n x : [0..N] init 1;\n [a] f -> 0.5:(x'=x+1) + 0.5:true;\nendmodule\n\
                    module m2 = m [x=y, a=b] endmodule\nobservable \"z\" = f;\n\
                    rewards \"r\"\n [a] true : 1;\n x>0 : 2;\nendrewards\ninit x=1 endinit\nlabel \"l\" = f;\n";
        let p = parse(tokenize(text).unwrap()).unwrap();
        assert_eq!(p.constants[0].value, None);
        assert_eq!(p.formulas[0].name, "f");
        assert_eq!(p.globals[0].ty, VarType::Bool);
        assert_eq!(p.modules.len(), 2);
        assert!(
            matches!(&p.modules[1].body, ModuleBody::Renamed { source, pairs, .. } if source == "m" && pairs.len() == 2)
        );
        assert_eq!(p.observable_exprs[0].name, "z");
        assert_eq!(p.rewards[0].items.len(), 2);
        assert!(p.init.is_some());
        assert_eq!(p.labels[0].name, "l");
    }
}
