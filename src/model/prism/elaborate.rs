//! From a parsed [`Program`] and the constants given on the command line to a
//! typed [`Model`] the explorer runs: every name resolved, every expression
//! type-checked, renamed modules copied out.
//!
//! **Where it fits.** Between [`super::syntax`] (the grammar) and
//! [`super::explore`] (the state space). [`Resolver`] also serves
//! [`crate::props`], whose atoms are PRISM expressions over the same
//! variables, constants and formulas.
//!
//! **Names** (PRISM's rules, `ModulesFile.tidyUp`): formulas are expanded
//! first, then modules are renamed, so a renamed copy of a module renames the
//! identifiers of the formulas it uses too; constants may be declared after
//! their use and are evaluated on demand (a cycle is an error); a constant
//! without a value takes the one given in [`super::PrismConfig::constants`],
//! else it is an error naming `--const NAME=…`. An `int` constant, bound or
//! initial value written with `/` gets the floor of its exact value, as Storm
//! does (`const int K = 4/2;`); an expression with a `double` in it is a type
//! error there. Constant subexpressions are folded, so guards such as
//! `x = N-1` reach the explorer as `x = 3`, which its command index uses.
//!
//! **Cost.** Linear in the program, plus the size of formula expansions
//! (capped by [`EXPANSION_BUDGET`] nodes so that a chain of formulas each
//! using the previous twice is an error, not an exponential blow-up).

use std::collections::HashMap;

use super::expr::{Expr, Ty, Value};
use super::lexer;
use super::syntax::{
    self, BinOp, ConstDecl, DeclType, Func, Kind, ModuleBody, Node, Program, VarDecl, VarType,
};
use super::{PrismError, PrismErrorKind};

/// Expression nodes that formula expansion may create in total.
pub(crate) const EXPANSION_BUDGET: usize = 20_000_000;

/// Storm's range for an unbounded `int` variable (32 bits).
const UNBOUNDED: (i64, i64) = (-(1 << 31), (1 << 31) - 1);

/// A state variable.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Var {
    pub name: String,
    pub lo: i64,
    pub hi: i64,
    /// Its initial value (the range's low end, or `false`, when not given).
    pub init: i64,
    /// Whether the declaration gave an initial value.
    pub has_init: bool,
    pub is_bool: bool,
    /// The module that owns it; `None` for a global.
    pub module: Option<usize>,
}

/// One probabilistic branch.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Update {
    /// `None`: probability one.
    pub prob: Option<Expr>,
    /// `(variable, value)`.
    pub assigns: Vec<(usize, Expr)>,
}

/// A guarded command of a module.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Command {
    /// Index into [`Model::actions`]; `None` for `[]`.
    pub action: Option<usize>,
    pub guard: Expr,
    pub updates: Vec<Update>,
    pub line: usize,
    pub col: usize,
    /// For `[]` commands: the 1-based position among the module's `[]`
    /// commands (names the choice when several are enabled at once).
    pub ordinal: usize,
}

/// A module after renaming.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Module {
    pub name: String,
    pub commands: Vec<Command>,
    /// The labelled actions it has commands for, sorted.
    pub alphabet: Vec<usize>,
}

/// An item of a reward structure.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RewardItem {
    /// `None`: a state reward; `Some(None)`: `[]`; `Some(Some(a))`: action `a`.
    pub action: Option<Option<usize>>,
    pub guard: Expr,
    pub value: Expr,
    pub line: usize,
    pub col: usize,
}

/// `rewards ["name"] … endrewards`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Rewards {
    pub name: Option<String>,
    pub items: Vec<RewardItem>,
}

/// A named Boolean or integer expression (labels, observables).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Named {
    pub name: String,
    pub expr: Expr,
    pub ty: Ty,
    pub line: usize,
    pub col: usize,
}

/// The initial states.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Init {
    /// One state: every variable's initial value.
    Values(Vec<i64>),
    /// `init … endinit`: every valuation satisfying it.
    Expr(Expr, usize, usize),
}

/// A program ready to explore.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Model {
    pub vars: Vec<Var>,
    pub modules: Vec<Module>,
    /// Labelled action names; a command's `action` indexes this.
    pub actions: Vec<String>,
    /// Per module, the name of its unlabelled action (`_tau`, or
    /// `_tau_<module>` when several modules have `[]` commands).
    pub tau_names: Vec<String>,
    /// Action names in order of first appearance in the program (labelled
    /// actions and the `[]` actions of each module): the POMDP's order.
    pub action_order: Vec<String>,
    pub labels: Vec<Named>,
    pub observables: Vec<usize>,
    pub observable_exprs: Vec<Named>,
    pub observables_pos: (usize, usize),
    pub rewards: Vec<Rewards>,
    pub init: Init,
    /// Every constant's value, in declaration order.
    pub constants: Vec<(String, Value)>,
    /// Given constants the program does not declare.
    pub unused_given: Vec<String>,
}

/// How a name was declared, for [`Resolver`].
#[derive(Clone, Debug)]
enum Slot {
    /// Not evaluated yet: the declaration.
    Pending(ConstDecl),
    /// Being evaluated (a cycle if met again).
    Busy(usize, usize),
    Done(Value),
}

/// How an expression is resolved.
#[derive(Clone, Copy, Default)]
pub(crate) struct Ctx<'r> {
    /// Module renaming applied to names that are not formulas.
    pub rename: Option<&'r HashMap<String, String>>,
    /// Whether variables may appear (not in constants, bounds, inits).
    pub allow_vars: bool,
    /// Whether to fold constant subexpressions into literals.
    pub no_fold: bool,
}

/// Names and their meaning: constants (evaluated on demand), formulas and
/// variables. The model's and, for properties, the property file's.
#[derive(Clone, Debug, Default)]
pub(crate) struct Resolver {
    consts: HashMap<String, Slot>,
    /// Declaration order of the constants.
    const_order: Vec<String>,
    formulas: HashMap<String, (usize, Node)>,
    vars: HashMap<String, (usize, bool)>,
    given: HashMap<String, String>,
    used_given: Vec<String>,
    /// Formulas being expanded (cycle detection).
    stack: Vec<usize>,
    budget: usize,
}

impl Resolver {
    /// An empty resolver with constant values `given` (name, text).
    pub(crate) fn new(given: &[(String, String)]) -> Resolver {
        Resolver {
            given: given.iter().cloned().collect(),
            budget: EXPANSION_BUDGET,
            ..Resolver::default()
        }
    }

    fn taken(&self, name: &str) -> bool {
        self.consts.contains_key(name)
            || self.formulas.contains_key(name)
            || self.vars.contains_key(name)
    }

    fn fresh(&self, name: &str, line: usize, col: usize) -> Result<(), PrismError> {
        if self.taken(name) {
            return Err(PrismError::at(
                line,
                col,
                PrismErrorKind::DuplicateName(name.into()),
            ));
        }
        Ok(())
    }

    /// Declares a constant (evaluated when first used, or by
    /// [`Resolver::evaluate_constants`]).
    pub(crate) fn declare_constant(&mut self, c: &ConstDecl) -> Result<(), PrismError> {
        self.fresh(&c.name, c.line, c.col)?;
        self.consts.insert(c.name.clone(), Slot::Pending(c.clone()));
        self.const_order.push(c.name.clone());
        Ok(())
    }

    /// Declares a constant with a known value.
    pub(crate) fn define_constant(&mut self, name: &str, v: Value) {
        self.consts.insert(name.to_string(), Slot::Done(v));
        self.const_order.push(name.to_string());
    }

    /// Declares a formula.
    pub(crate) fn declare_formula(&mut self, name: &str, body: &Node) -> Result<(), PrismError> {
        self.fresh(name, body.line, body.col)?;
        let key = self.formulas.len();
        self.formulas.insert(name.to_string(), (key, body.clone()));
        Ok(())
    }

    /// Declares a variable.
    pub(crate) fn declare_var(&mut self, name: &str, index: usize, is_bool: bool) {
        self.vars.insert(name.to_string(), (index, is_bool));
    }

    /// Evaluates every declared constant, in declaration order.
    pub(crate) fn evaluate_constants(&mut self) -> Result<Vec<(String, Value)>, PrismError> {
        let names = self.const_order.clone();
        let mut out = Vec::with_capacity(names.len());
        for n in names {
            let v = self.constant(&n)?;
            out.push((n, v));
        }
        Ok(out)
    }

    /// Given names no declaration used.
    pub(crate) fn unused_given(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .given
            .keys()
            .filter(|k| !self.used_given.contains(k))
            .cloned()
            .collect();
        v.sort();
        v
    }

    /// The value of constant `name` (which must be declared).
    fn constant(&mut self, name: &str) -> Result<Value, PrismError> {
        let slot = self.consts.get(name).cloned().unwrap_or(Slot::Busy(1, 1));
        let decl = match slot {
            Slot::Done(v) => return Ok(v),
            Slot::Busy(line, col) => {
                return Err(PrismError::at(
                    line,
                    col,
                    PrismErrorKind::Cycle(name.to_string()),
                ))
            }
            Slot::Pending(decl) => decl,
        };
        self.consts
            .insert(name.to_string(), Slot::Busy(decl.line, decl.col));
        let v = self.constant_value(&decl)?;
        self.consts.insert(name.to_string(), Slot::Done(v));
        Ok(v)
    }

    fn constant_value(&mut self, decl: &ConstDecl) -> Result<Value, PrismError> {
        let ctx = Ctx {
            no_fold: true,
            ..Ctx::default()
        };
        let what = format!("constant `{}`", decl.name);
        match &decl.value {
            Some(node) => self.typed_constant(node, decl.ty, &what, ctx),
            None => {
                let Some(text) = self.given.get(&decl.name).cloned() else {
                    return Err(PrismError::at(
                        decl.line,
                        decl.col,
                        PrismErrorKind::UndefinedConstant(decl.name.clone()),
                    ));
                };
                self.used_given.push(decl.name.clone());
                let bad = |reason: String| {
                    PrismError::at(
                        decl.line,
                        decl.col,
                        PrismErrorKind::BadConstantValue {
                            name: decl.name.clone(),
                            value: text.clone(),
                            reason,
                        },
                    )
                };
                let toks = lexer::tokenize(&text).map_err(|e| bad(e.kind.to_string()))?;
                let mut p = syntax::Parser::new(toks);
                let node = p
                    .expr(syntax::Mode::Model)
                    .map_err(|e| bad(e.kind.to_string()))?;
                if p.peek().tok != lexer::Tok::Eof {
                    return Err(bad("expected a value".into()));
                }
                self.typed_constant(&node, decl.ty, &what, ctx)
                    .map_err(|e| bad(e.kind.to_string()))
            }
        }
    }

    /// A variable-free expression converted to the declared type.
    fn typed_constant(
        &mut self,
        node: &Node,
        ty: DeclType,
        what: &str,
        ctx: Ctx<'_>,
    ) -> Result<Value, PrismError> {
        let (e, t) = self.resolve(node, ctx)?;
        let err = |m: String| PrismError::at(node.line, node.col, PrismErrorKind::Type(m));
        let v = e
            .eval(&[])
            .map_err(|x| err(format!("cannot evaluate {what}: {x}")))?;
        match (ty, t) {
            (DeclType::Int, Ty::Int) | (DeclType::Bool, Ty::Bool) | (DeclType::Double, Ty::Double) => {
                Ok(v)
            }
            (DeclType::Double, Ty::Int) => Ok(Value::Double(v.as_f64().unwrap_or(f64::NAN))),
            (DeclType::Int, Ty::Double) => e
                .eval_rational()
                .and_then(|r| r.floor())
                .map(Value::Int)
                .ok_or_else(|| {
                    err(format!(
                        "{what} is declared int but its value is a double (write floor(…) or ceil(…))"
                    ))
                }),
            _ => Err(err(format!(
                "{what} is declared {} but its value is a {}",
                match ty {
                    DeclType::Int => "int",
                    DeclType::Double => "double",
                    DeclType::Bool => "bool",
                },
                t.name()
            ))),
        }
    }

    /// An integer from a variable-free expression (bounds, initial values).
    pub(crate) fn int_constant(
        &mut self,
        node: &Node,
        what: &str,
        rename: Option<&HashMap<String, String>>,
    ) -> Result<i64, PrismError> {
        let ctx = Ctx {
            rename,
            no_fold: true,
            ..Ctx::default()
        };
        match self.typed_constant(node, DeclType::Int, what, ctx)? {
            Value::Int(i) => Ok(i),
            _ => Err(PrismError::at(
                node.line,
                node.col,
                PrismErrorKind::Type(format!("{what} must be an integer")),
            )),
        }
    }

    /// Resolves `node` and checks it has type `want` (`Double` accepts ints).
    pub(crate) fn typed(
        &mut self,
        node: &Node,
        want: Ty,
        what: &str,
        ctx: Ctx<'_>,
    ) -> Result<Expr, PrismError> {
        let (e, t) = self.resolve(node, ctx)?;
        let ok = t == want || (want == Ty::Double && t == Ty::Int);
        if !ok {
            return Err(PrismError::at(
                node.line,
                node.col,
                PrismErrorKind::Type(format!(
                    "{what} must be {}, found {}",
                    article(want),
                    article(t)
                )),
            ));
        }
        Ok(e)
    }

    /// Resolves names and types an expression.
    pub(crate) fn resolve(&mut self, node: &Node, ctx: Ctx<'_>) -> Result<(Expr, Ty), PrismError> {
        if self.budget == 0 {
            return Err(PrismError::at(
                node.line,
                node.col,
                PrismErrorKind::NotSupported("formula expansions this large".into()),
            ));
        }
        self.budget -= 1;
        let err = |m: String| PrismError::at(node.line, node.col, PrismErrorKind::Type(m));
        let (e, t) = match &node.kind {
            Kind::Int(i) => (Expr::Int(*i), Ty::Int),
            Kind::Double(d) => (Expr::Double(*d), Ty::Double),
            Kind::Bool(b) => (Expr::Bool(*b), Ty::Bool),
            Kind::Ident(name) => return self.ident(name, node, ctx),
            Kind::Label(l) => {
                return Err(PrismError::at(
                    node.line,
                    node.col,
                    PrismErrorKind::NotSupported(format!(
                        "label references (`\"{l}\"`) inside expressions"
                    )),
                ))
            }
            Kind::Temporal(..) => {
                return Err(err("temporal operators inside an expression".into()))
            }
            Kind::Not(a) => {
                let (x, tx) = self.resolve(a, ctx)?;
                if tx != Ty::Bool {
                    return Err(err(format!("`!` needs a bool, found {}", article(tx))));
                }
                (Expr::Not(Box::new(x)), Ty::Bool)
            }
            Kind::Neg(a) => {
                let (x, tx) = self.resolve(a, ctx)?;
                if !tx.is_numeric() {
                    return Err(err(format!("unary `-` applied to {}", article(tx))));
                }
                (Expr::Neg(Box::new(x)), tx)
            }
            Kind::Bin(op, a, b) => {
                let (x, tx) = self.resolve(a, ctx)?;
                let (y, ty) = self.resolve(b, ctx)?;
                let t = bin_type(*op, tx, ty).map_err(err)?;
                (Expr::Bin(*op, Box::new(x), Box::new(y)), t)
            }
            Kind::Ite(c, a, b) => {
                let (xc, tc) = self.resolve(c, ctx)?;
                if tc != Ty::Bool {
                    return Err(err(format!(
                        "the condition of `? :` must be a bool, found {}",
                        article(tc)
                    )));
                }
                let (x, tx) = self.resolve(a, ctx)?;
                let (y, ty) = self.resolve(b, ctx)?;
                let t = match (tx, ty) {
                    (Ty::Bool, Ty::Bool) => Ty::Bool,
                    (Ty::Int, Ty::Int) => Ty::Int,
                    (p, q) if p.is_numeric() && q.is_numeric() => Ty::Double,
                    (p, q) => {
                        return Err(err(format!(
                            "the branches of `? :` are {} and {}",
                            article(p),
                            article(q)
                        )))
                    }
                };
                (Expr::Ite(Box::new(xc), Box::new(x), Box::new(y)), t)
            }
            Kind::Call(f, args) => {
                let mut xs = Vec::with_capacity(args.len());
                let mut ts = Vec::with_capacity(args.len());
                for a in args {
                    let (x, t) = self.resolve(a, ctx)?;
                    xs.push(x);
                    ts.push(t);
                }
                let t = call_type(*f, &ts).map_err(err)?;
                (Expr::Call(*f, xs), t)
            }
        };
        if ctx.no_fold || !is_literal_tree(&e) {
            return Ok((e, t));
        }
        match e.eval(&[]) {
            Ok(v) => Ok((v.into_expr(), t)),
            Err(x) => Err(err(format!("cannot evaluate: {x}"))),
        }
    }

    fn ident(&mut self, name: &str, node: &Node, ctx: Ctx<'_>) -> Result<(Expr, Ty), PrismError> {
        // Formulas are expanded before renaming, as PRISM does.
        if let Some((key, body)) = self.formulas.get(name).cloned() {
            if self.stack.contains(&key) {
                return Err(PrismError::at(
                    node.line,
                    node.col,
                    PrismErrorKind::Cycle(name.to_string()),
                ));
            }
            self.stack.push(key);
            let r = self.resolve(&body, ctx);
            self.stack.pop();
            return r;
        }
        let renamed = ctx
            .rename
            .and_then(|m| m.get(name))
            .map_or(name, String::as_str);
        if let Some(&(v, is_bool)) = self.vars.get(renamed) {
            if !ctx.allow_vars {
                return Err(PrismError::at(
                    node.line,
                    node.col,
                    PrismErrorKind::Type(format!(
                        "`{renamed}` is a variable; a constant expression is needed here"
                    )),
                ));
            }
            return Ok(if is_bool {
                (Expr::BoolVar(v), Ty::Bool)
            } else {
                (Expr::Var(v), Ty::Int)
            });
        }
        if self.consts.contains_key(renamed) {
            let v = self.constant(renamed)?;
            return Ok((v.into_expr(), v.ty()));
        }
        Err(PrismError::at(
            node.line,
            node.col,
            PrismErrorKind::UnknownIdentifier(name.to_string()),
        ))
    }
}

/// Whether every leaf of `e` is a literal (so it can be folded).
fn is_literal_tree(e: &Expr) -> bool {
    match e {
        Expr::Int(_) | Expr::Double(_) | Expr::Bool(_) => true,
        Expr::Var(_) | Expr::BoolVar(_) => false,
        Expr::Not(a) | Expr::Neg(a) => is_literal(a),
        Expr::Bin(_, a, b) => is_literal(a) && is_literal(b),
        Expr::Ite(c, a, b) => is_literal(c) && is_literal(a) && is_literal(b),
        Expr::Call(_, xs) => xs.iter().all(is_literal),
    }
}

fn is_literal(e: &Expr) -> bool {
    matches!(e, Expr::Int(_) | Expr::Double(_) | Expr::Bool(_))
}

/// `an int`, `a double`, `a bool`.
pub(crate) fn article(t: Ty) -> String {
    match t {
        Ty::Int => "an int".into(),
        Ty::Double => "a double".into(),
        Ty::Bool => "a bool".into(),
    }
}

fn bin_type(op: BinOp, a: Ty, b: Ty) -> Result<Ty, String> {
    let numeric = |t: Ty| -> Result<(), String> {
        if t.is_numeric() {
            Ok(())
        } else {
            Err(format!("`{}` applied to {}", op.symbol(), article(t)))
        }
    };
    Ok(match op {
        BinOp::And | BinOp::Or | BinOp::Implies | BinOp::Iff => {
            for t in [a, b] {
                if t != Ty::Bool {
                    return Err(format!(
                        "`{}` needs bools, found {}",
                        op.symbol(),
                        article(t)
                    ));
                }
            }
            Ty::Bool
        }
        BinOp::Eq | BinOp::Ne => {
            if a.is_numeric() != b.is_numeric() {
                return Err(format!(
                    "`{}` compares {} with {}",
                    op.symbol(),
                    article(a),
                    article(b)
                ));
            }
            Ty::Bool
        }
        BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => {
            numeric(a)?;
            numeric(b)?;
            Ty::Bool
        }
        BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Pow => {
            numeric(a)?;
            numeric(b)?;
            if a == Ty::Int && b == Ty::Int {
                Ty::Int
            } else {
                Ty::Double
            }
        }
        BinOp::Div => {
            numeric(a)?;
            numeric(b)?;
            Ty::Double
        }
        BinOp::Mod => {
            if a != Ty::Int || b != Ty::Int {
                return Err(format!(
                    "`%` needs ints, found {} and {}",
                    article(a),
                    article(b)
                ));
            }
            Ty::Int
        }
    })
}

fn call_type(f: Func, ts: &[Ty]) -> Result<Ty, String> {
    if let Some(t) = ts.iter().find(|t| !t.is_numeric()) {
        return Err(format!("`{}` applied to {}", f.name(), article(*t)));
    }
    let all_int = ts.iter().all(|&t| t == Ty::Int);
    Ok(match f {
        Func::Min | Func::Max | Func::Pow => {
            if all_int {
                Ty::Int
            } else {
                Ty::Double
            }
        }
        Func::Floor | Func::Ceil | Func::Round => Ty::Int,
        Func::Mod => {
            if !all_int {
                return Err("`mod` needs ints".into());
            }
            Ty::Int
        }
        Func::Log => Ty::Double,
    })
}

/// Labels the explorer and properties may not redefine.
const RESERVED_LABELS: &[&str] = &["init", "deadlock"];

/// Resolves a program with constant values `given`.
pub(crate) fn elaborate(
    program: &Program,
    given: &[(String, String)],
) -> Result<Model, PrismError> {
    let mut r = Resolver::new(given);
    for c in &program.constants {
        r.declare_constant(c)?;
    }
    for f in &program.formulas {
        if r.taken(&f.name) {
            return Err(PrismError::at(
                f.line,
                f.col,
                PrismErrorKind::DuplicateName(f.name.clone()),
            ));
        }
        r.declare_formula(&f.name, &f.body)?;
    }
    let constants = r.evaluate_constants()?;

    // Modules: names, renaming maps, variables.
    let mut module_index: HashMap<&str, usize> = HashMap::new();
    for (k, m) in program.modules.iter().enumerate() {
        if module_index.insert(m.name.as_str(), k).is_some() {
            return Err(PrismError::at(
                m.line,
                m.col,
                PrismErrorKind::DuplicateName(m.name.clone()),
            ));
        }
    }
    if program.modules.is_empty() {
        return Err(PrismError::at(
            program.end.0,
            program.end.1,
            PrismErrorKind::NoModule,
        ));
    }
    let mut vars: Vec<Var> = Vec::new();
    let declare = |r: &mut Resolver,
                   vars: &mut Vec<Var>,
                   d: &VarDecl,
                   name: String,
                   module: Option<usize>,
                   rename: Option<&HashMap<String, String>>|
     -> Result<(), PrismError> {
        if r.taken(&name) {
            return Err(PrismError::at(
                d.line,
                d.col,
                PrismErrorKind::DuplicateName(name),
            ));
        }
        let (lo, hi, is_bool) = match &d.ty {
            VarType::Bool => (0, 1, true),
            VarType::Int => (UNBOUNDED.0, UNBOUNDED.1, false),
            VarType::Range(lo, hi) => {
                let lo = r.int_constant(lo, &format!("the low end of `{name}`"), rename)?;
                let hi = r.int_constant(hi, &format!("the high end of `{name}`"), rename)?;
                (lo, hi, false)
            }
        };
        if lo > hi {
            return Err(PrismError::at(
                d.line,
                d.col,
                PrismErrorKind::EmptyRange { var: name, lo, hi },
            ));
        }
        let init = match &d.init {
            None if matches!(d.ty, VarType::Int) => 0.clamp(lo, hi),
            None => lo,
            Some(e) if is_bool => {
                let ctx = Ctx {
                    rename,
                    no_fold: true,
                    ..Ctx::default()
                };
                let x = r.typed(e, Ty::Bool, &format!("the initial value of `{name}`"), ctx)?;
                match x.eval(&[]) {
                    Ok(Value::Bool(b)) => i64::from(b),
                    _ => {
                        return Err(PrismError::at(
                            e.line,
                            e.col,
                            PrismErrorKind::Type("cannot evaluate the initial value".into()),
                        ))
                    }
                }
            }
            Some(e) => {
                let v = r.int_constant(e, &format!("the initial value of `{name}`"), rename)?;
                if v < lo || v > hi {
                    return Err(PrismError::at(
                        e.line,
                        e.col,
                        PrismErrorKind::InitOutOfRange {
                            var: name,
                            value: v,
                            lo,
                            hi,
                        },
                    ));
                }
                v
            }
        };
        r.declare_var(&name, vars.len(), is_bool);
        vars.push(Var {
            name,
            lo,
            hi,
            init,
            has_init: d.init.is_some(),
            is_bool,
            module,
        });
        Ok(())
    };
    for g in &program.globals {
        declare(&mut r, &mut vars, g, g.name.clone(), None, None)?;
    }
    // Per module: its source (itself or the module it copies) and renaming.
    let mut sources: Vec<(usize, Option<HashMap<String, String>>)> = Vec::new();
    for (k, m) in program.modules.iter().enumerate() {
        let (src, map) = match &m.body {
            ModuleBody::Plain { .. } => (k, None),
            ModuleBody::Renamed {
                source,
                source_line,
                source_col,
                pairs,
            } => {
                let src = match module_index.get(source.as_str()) {
                    Some(&s) if matches!(program.modules[s].body, ModuleBody::Plain { .. }) => s,
                    Some(_) => {
                        return Err(PrismError::at(
                            *source_line,
                            *source_col,
                            PrismErrorKind::NotSupported(
                                "renaming a module that is itself renamed (copy the original)"
                                    .into(),
                            ),
                        ))
                    }
                    None => {
                        return Err(PrismError::at(
                            *source_line,
                            *source_col,
                            PrismErrorKind::UnknownModule(source.clone()),
                        ))
                    }
                };
                let mut map = HashMap::new();
                for (from, to, line, col) in pairs {
                    if map.insert(from.clone(), to.clone()).is_some() {
                        return Err(PrismError::at(
                            *line,
                            *col,
                            PrismErrorKind::DuplicateName(from.clone()),
                        ));
                    }
                }
                (src, Some(map))
            }
        };
        let ModuleBody::Plain { vars: decls, .. } = &program.modules[src].body else {
            unreachable!("sources are plain modules");
        };
        for d in decls {
            let name = map
                .as_ref()
                .and_then(|m| m.get(&d.name))
                .cloned()
                .unwrap_or_else(|| d.name.clone());
            declare(&mut r, &mut vars, d, name, Some(k), map.as_ref())?;
        }
        sources.push((src, map));
    }

    // Actions and commands.
    let mut actions: Vec<String> = Vec::new();
    let mut action_order: Vec<String> = Vec::new();
    let tau_modules: Vec<usize> = (0..program.modules.len())
        .filter(|&k| {
            let ModuleBody::Plain { commands, .. } = &program.modules[sources[k].0].body else {
                return false;
            };
            commands.iter().any(|c| c.action.is_none())
        })
        .collect();
    let tau_names: Vec<String> = program
        .modules
        .iter()
        .map(|m| {
            if tau_modules.len() > 1 {
                format!("_tau_{}", m.name)
            } else {
                "_tau".to_string()
            }
        })
        .collect();
    let mut modules = Vec::with_capacity(program.modules.len());
    for (k, m) in program.modules.iter().enumerate() {
        let (src, map) = &sources[k];
        let ModuleBody::Plain { commands, .. } = &program.modules[*src].body else {
            unreachable!("sources are plain modules");
        };
        let ctx = Ctx {
            rename: map.as_ref(),
            allow_vars: true,
            no_fold: false,
        };
        let mut out = Vec::with_capacity(commands.len());
        let mut alphabet = Vec::new();
        let mut ordinal = 0;
        for c in commands {
            let action = match &c.action {
                None => {
                    ordinal += 1;
                    if !action_order.contains(&tau_names[k]) {
                        action_order.push(tau_names[k].clone());
                    }
                    None
                }
                Some(a) => {
                    let a = map
                        .as_ref()
                        .and_then(|m| m.get(a))
                        .cloned()
                        .unwrap_or_else(|| a.clone());
                    let i = match actions.iter().position(|x| *x == a) {
                        Some(i) => i,
                        None => {
                            actions.push(a.clone());
                            action_order.push(a);
                            actions.len() - 1
                        }
                    };
                    alphabet.push(i);
                    Some(i)
                }
            };
            let guard = r.typed(&c.guard, Ty::Bool, "a guard", ctx)?;
            let mut updates = Vec::with_capacity(c.updates.len());
            for u in &c.updates {
                let prob = match &u.prob {
                    None => None,
                    Some(p) => Some(r.typed(p, Ty::Double, "a probability", ctx)?),
                };
                let mut assigns: Vec<(usize, Expr)> = Vec::with_capacity(u.assigns.len());
                for a in &u.assigns {
                    let name = map
                        .as_ref()
                        .and_then(|m| m.get(&a.var))
                        .map_or(a.var.as_str(), String::as_str);
                    let Some(&(v, is_bool)) = r.vars.get(name) else {
                        return Err(PrismError::at(
                            a.line,
                            a.col,
                            PrismErrorKind::UnknownIdentifier(a.var.clone()),
                        ));
                    };
                    if let Some(owner) = vars[v].module {
                        if owner != k {
                            return Err(PrismError::at(
                                a.line,
                                a.col,
                                PrismErrorKind::NotWritable {
                                    var: name.to_string(),
                                    module: m.name.clone(),
                                    owner: program.modules[owner].name.clone(),
                                },
                            ));
                        }
                    }
                    if assigns.iter().any(|(w, _)| *w == v) {
                        return Err(PrismError::at(
                            a.line,
                            a.col,
                            PrismErrorKind::DuplicateAssignment(name.to_string()),
                        ));
                    }
                    let want = if is_bool { Ty::Bool } else { Ty::Int };
                    let (e, t) = r.resolve(&a.value, ctx)?;
                    if t != want {
                        let hint = if t == Ty::Double {
                            " (`/` is real division: write floor(…) or ceil(…))"
                        } else {
                            ""
                        };
                        return Err(PrismError::at(
                            a.value.line,
                            a.value.col,
                            PrismErrorKind::Type(format!(
                                "`{name}` is {} but is assigned {}{hint}",
                                article(want)
                                    .trim_start_matches("an ")
                                    .trim_start_matches("a "),
                                article(t)
                            )),
                        ));
                    }
                    assigns.push((v, e));
                }
                updates.push(Update { prob, assigns });
            }
            out.push(Command {
                action,
                guard,
                updates,
                line: c.line,
                col: c.col,
                ordinal: if c.action.is_none() { ordinal } else { 0 },
            });
        }
        alphabet.sort_unstable();
        alphabet.dedup();
        modules.push(Module {
            name: m.name.clone(),
            commands: out,
            alphabet,
        });
    }

    let full = Ctx {
        allow_vars: true,
        ..Ctx::default()
    };
    let mut labels: Vec<Named> = Vec::new();
    for l in &program.labels {
        if labels.iter().any(|x| x.name == l.name) || RESERVED_LABELS.contains(&l.name.as_str()) {
            return Err(PrismError::at(
                l.line,
                l.col,
                PrismErrorKind::DuplicateName(l.name.clone()),
            ));
        }
        let expr = r.typed(&l.expr, Ty::Bool, "a label", full)?;
        labels.push(Named {
            name: l.name.clone(),
            expr,
            ty: Ty::Bool,
            line: l.line,
            col: l.col,
        });
    }
    let mut observables = Vec::new();
    for (name, line, col) in &program.observables {
        match r.vars.get(name.as_str()) {
            Some(&(v, _)) => {
                if observables.contains(&v) {
                    return Err(PrismError::at(
                        *line,
                        *col,
                        PrismErrorKind::DuplicateName(name.clone()),
                    ));
                }
                observables.push(v);
            }
            None => {
                return Err(PrismError::at(
                    *line,
                    *col,
                    PrismErrorKind::UndeclaredObservable(name.clone()),
                ))
            }
        }
    }
    let mut observable_exprs: Vec<Named> = Vec::new();
    for o in &program.observable_exprs {
        if observable_exprs.iter().any(|x| x.name == o.name) {
            return Err(PrismError::at(
                o.line,
                o.col,
                PrismErrorKind::DuplicateName(o.name.clone()),
            ));
        }
        let (expr, ty) = r.resolve(&o.expr, full)?;
        if ty == Ty::Double {
            return Err(PrismError::at(
                o.expr.line,
                o.expr.col,
                PrismErrorKind::Type(
                    "an observable must be an int or a bool, found a double".into(),
                ),
            ));
        }
        observable_exprs.push(Named {
            name: o.name.clone(),
            expr,
            ty,
            line: o.line,
            col: o.col,
        });
    }
    let Some(observables_pos) = program.observables_pos else {
        return Err(PrismError::at(
            program.end.0,
            program.end.1,
            PrismErrorKind::NoObservables,
        ));
    };
    let mut rewards = Vec::new();
    for block in &program.rewards {
        let mut items = Vec::new();
        for it in &block.items {
            let action = match &it.action {
                None => None,
                Some(None) => Some(None),
                Some(Some(a)) => match actions.iter().position(|x| x == a) {
                    Some(i) => Some(Some(i)),
                    None => {
                        return Err(PrismError::at(
                            it.line,
                            it.col,
                            PrismErrorKind::UnknownAction(a.clone()),
                        ))
                    }
                },
            };
            let guard = r.typed(&it.guard, Ty::Bool, "a reward guard", full)?;
            let value = r.typed(&it.value, Ty::Double, "a reward", full)?;
            items.push(RewardItem {
                action,
                guard,
                value,
                line: it.line,
                col: it.col,
            });
        }
        rewards.push(Rewards {
            name: block.name.clone(),
            items,
        });
    }
    let init = match &program.init {
        None => Init::Values(vars.iter().map(|v| v.init).collect()),
        Some((node, line, col)) => {
            if let Some(v) = vars.iter().find(|v| v.has_init) {
                return Err(PrismError::at(
                    *line,
                    *col,
                    PrismErrorKind::Type(format!(
                        "init…endinit and the initial value of `{}` cannot both be given",
                        v.name
                    )),
                ));
            }
            Init::Expr(r.typed(node, Ty::Bool, "init…endinit", full)?, *line, *col)
        }
    };
    Ok(Model {
        vars,
        modules,
        actions,
        tau_names,
        action_order,
        labels,
        observables,
        observable_exprs,
        observables_pos,
        rewards,
        init,
        constants,
        unused_given: r.unused_given(),
    })
}

/// The scope a property file sees: the model's variables, constant values and
/// formulas.
pub(crate) fn scope_resolver(
    vars: &[(String, bool)],
    constants: &[(String, Value)],
    formulas: &[(String, Node)],
    given: &[(String, String)],
) -> Resolver {
    let mut r = Resolver::new(given);
    for (k, (name, is_bool)) in vars.iter().enumerate() {
        r.declare_var(name, k, *is_bool);
    }
    for (name, v) in constants {
        r.define_constant(name, *v);
    }
    for (name, body) in formulas {
        let key = r.formulas.len();
        r.formulas.insert(name.clone(), (key, body.clone()));
    }
    r
}

#[cfg(test)]
mod tests {
    use super::super::lexer::tokenize;
    use super::*;

    fn model(text: &str, given: &[(&str, &str)]) -> Result<Model, PrismError> {
        let p = syntax::parse(tokenize(text)?)?;
        let given: Vec<(String, String)> = given
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        elaborate(&p, &given)
    }

    #[test]
    fn constants_in_any_order_and_from_the_command_line() {
        let m = model(
            "pomdp\nobservables x endobservables\nconst int M = N*2;\nconst int N;\nconst int H = 7/2;\n\
             module a\n x : [0..M] init H;\n [] true -> true;\nendmodule\n",
            &[("N", "4"), ("Q", "1")],
        )
        .unwrap();
        assert_eq!((m.vars[0].lo, m.vars[0].hi, m.vars[0].init), (0, 8, 3));
        assert_eq!(m.unused_given, vec!["Q".to_string()]);
        let e = model(
            "pomdp\nobservables x endobservables\nconst int N;\nmodule a\n x : [0..N];\nendmodule\n",
            &[],
        )
        .unwrap_err();
        assert_eq!(e.kind, PrismErrorKind::UndefinedConstant("N".into()));
        assert_eq!((e.line, e.column), (3, 11));
        assert!(e.to_string().contains("--const N="), "{e}");
        let e = model(
            "pomdp\nobservables x endobservables\nconst int A = B;\nconst int B = A;\nmodule a\n x : [0..1];\nendmodule\n",
            &[],
        )
        .unwrap_err();
        assert!(matches!(e.kind, PrismErrorKind::Cycle(_)), "{e}");
    }

    #[test]
    fn renamed_modules_rename_variables_constants_actions_and_formulas() {
        let m = model(
            "pomdp\nobservables x endobservables\nconst int p1 = 1;\nconst int p2 = 2;\nformula f = x < p1;\n\
             module a\n x : [0..3];\n [go] f -> (x'=x+p1);\nendmodule\n\
             module b = a [x=y, p1=p2, go=run] endmodule\n",
            &[],
        )
        .unwrap();
        assert_eq!(m.vars[1].name, "y");
        assert_eq!(m.actions, vec!["go".to_string(), "run".to_string()]);
        // In `b` the formula reads `y < p2` and the update adds 2.
        let c = &m.modules[1].commands[0];
        assert_eq!(c.guard.eval_bool(&[0, 1]), Ok(true));
        assert_eq!(c.guard.eval_bool(&[0, 2]), Ok(false));
        assert_eq!(c.updates[0].assigns[0].0, 1);
        assert_eq!(c.updates[0].assigns[0].1.eval(&[0, 1]), Ok(Value::Int(3)));
    }
}
