//! Expressions of the PRISM subset: integer, double and Boolean values over
//! the module's integer variables, type-checked once when parsed and
//! evaluated per state during exploration.
//!
//! Constants are substituted by the parser, so an expression only refers to
//! variables by index into the valuation. Division `/` always yields a double,
//! as in PRISM (`1/3` is a probability, not zero).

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
}

/// An expression tree.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Expr {
    Int(i64),
    Double(f64),
    Bool(bool),
    /// The variable at this index of the valuation.
    Var(usize),
    Not(Box<Expr>),
    Neg(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
}

/// A static type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Ty {
    Int,
    Double,
    Bool,
}

impl Ty {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Ty::Int => "int",
            Ty::Double => "double",
            Ty::Bool => "bool",
        }
    }

    fn is_numeric(self) -> bool {
        matches!(self, Ty::Int | Ty::Double)
    }
}

/// A runtime value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Value {
    Int(i64),
    Double(f64),
    Bool(bool),
}

impl Value {
    pub(crate) fn as_f64(self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(i as f64),
            Value::Double(d) => Some(d),
            Value::Bool(_) => None,
        }
    }

    pub(crate) fn into_expr(self) -> Expr {
        match self {
            Value::Int(i) => Expr::Int(i),
            Value::Double(d) => Expr::Double(d),
            Value::Bool(b) => Expr::Bool(b),
        }
    }
}

/// What can go wrong while evaluating a well-typed expression.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum EvalError {
    /// Integer overflow in `+`, `-`, `*` or unary minus.
    Overflow,
    /// A type mismatch (cannot happen after [`Expr::ty`] accepted the tree).
    Type,
}

impl Expr {
    /// The static type, or a message saying which operand is wrong.
    pub(crate) fn ty(&self) -> Result<Ty, String> {
        Ok(match self {
            Expr::Int(_) | Expr::Var(_) => Ty::Int,
            Expr::Double(_) => Ty::Double,
            Expr::Bool(_) => Ty::Bool,
            Expr::Not(e) => {
                expect(e.ty()?, Ty::Bool, "`!`")?;
                Ty::Bool
            }
            Expr::Neg(e) => {
                let t = e.ty()?;
                if !t.is_numeric() {
                    return Err(format!("unary `-` applied to a {}", t.name()));
                }
                t
            }
            Expr::Bin(op, a, b) => {
                let (ta, tb) = (a.ty()?, b.ty()?);
                match op {
                    BinOp::And | BinOp::Or | BinOp::Implies | BinOp::Iff => {
                        expect(ta, Ty::Bool, op_name(*op))?;
                        expect(tb, Ty::Bool, op_name(*op))?;
                        Ty::Bool
                    }
                    BinOp::Eq | BinOp::Ne => {
                        if ta.is_numeric() != tb.is_numeric() {
                            return Err(format!(
                                "`{}` compares a {} with a {}",
                                op_name(*op),
                                ta.name(),
                                tb.name()
                            ));
                        }
                        Ty::Bool
                    }
                    BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => {
                        numeric(ta, *op)?;
                        numeric(tb, *op)?;
                        Ty::Bool
                    }
                    BinOp::Add | BinOp::Sub | BinOp::Mul => {
                        numeric(ta, *op)?;
                        numeric(tb, *op)?;
                        if ta == Ty::Int && tb == Ty::Int {
                            Ty::Int
                        } else {
                            Ty::Double
                        }
                    }
                    BinOp::Div => {
                        numeric(ta, *op)?;
                        numeric(tb, *op)?;
                        Ty::Double
                    }
                }
            }
        })
    }

    /// Evaluates the expression on a valuation of the variables.
    pub(crate) fn eval(&self, vals: &[i64]) -> Result<Value, EvalError> {
        Ok(match self {
            Expr::Int(i) => Value::Int(*i),
            Expr::Double(d) => Value::Double(*d),
            Expr::Bool(b) => Value::Bool(*b),
            Expr::Var(v) => Value::Int(*vals.get(*v).ok_or(EvalError::Type)?),
            Expr::Not(e) => Value::Bool(!e.eval_bool(vals)?),
            Expr::Neg(e) => match e.eval(vals)? {
                Value::Int(i) => Value::Int(i.checked_neg().ok_or(EvalError::Overflow)?),
                Value::Double(d) => Value::Double(-d),
                Value::Bool(_) => return Err(EvalError::Type),
            },
            Expr::Bin(op, a, b) => match op {
                BinOp::And => Value::Bool(a.eval_bool(vals)? && b.eval_bool(vals)?),
                BinOp::Or => Value::Bool(a.eval_bool(vals)? || b.eval_bool(vals)?),
                BinOp::Implies => Value::Bool(!a.eval_bool(vals)? || b.eval_bool(vals)?),
                BinOp::Iff => Value::Bool(a.eval_bool(vals)? == b.eval_bool(vals)?),
                _ => arith(*op, a.eval(vals)?, b.eval(vals)?)?,
            },
        })
    }

    /// Evaluates a Boolean expression.
    pub(crate) fn eval_bool(&self, vals: &[i64]) -> Result<bool, EvalError> {
        match self.eval(vals)? {
            Value::Bool(b) => Ok(b),
            _ => Err(EvalError::Type),
        }
    }

    /// The top-level conjuncts of the form `var = constant` (either side),
    /// used to index commands by the value of one variable.
    pub(crate) fn equality_conjuncts(&self, out: &mut Vec<(usize, i64)>) {
        match self {
            Expr::Bin(BinOp::And, a, b) => {
                a.equality_conjuncts(out);
                b.equality_conjuncts(out);
            }
            Expr::Bin(BinOp::Eq, a, b) => match (&**a, &**b) {
                (Expr::Var(v), Expr::Int(c)) | (Expr::Int(c), Expr::Var(v)) => out.push((*v, *c)),
                _ => {}
            },
            _ => {}
        }
    }
}

fn expect(t: Ty, want: Ty, what: &str) -> Result<(), String> {
    if t == want {
        Ok(())
    } else {
        Err(format!(
            "`{what}` needs a {}, found a {}",
            want.name(),
            t.name()
        ))
    }
}

fn numeric(t: Ty, op: BinOp) -> Result<(), String> {
    if t.is_numeric() {
        Ok(())
    } else {
        Err(format!("`{}` applied to a {}", op_name(op), t.name()))
    }
}

pub(crate) fn op_name(op: BinOp) -> &'static str {
    match op {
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
    }
}

fn arith(op: BinOp, a: Value, b: Value) -> Result<Value, EvalError> {
    if let (Value::Int(x), Value::Int(y)) = (a, b) {
        return Ok(match op {
            BinOp::Eq => Value::Bool(x == y),
            BinOp::Ne => Value::Bool(x != y),
            BinOp::Lt => Value::Bool(x < y),
            BinOp::Le => Value::Bool(x <= y),
            BinOp::Gt => Value::Bool(x > y),
            BinOp::Ge => Value::Bool(x >= y),
            BinOp::Add => Value::Int(x.checked_add(y).ok_or(EvalError::Overflow)?),
            BinOp::Sub => Value::Int(x.checked_sub(y).ok_or(EvalError::Overflow)?),
            BinOp::Mul => Value::Int(x.checked_mul(y).ok_or(EvalError::Overflow)?),
            BinOp::Div => Value::Double(x as f64 / y as f64),
            _ => return Err(EvalError::Type),
        });
    }
    if let (Value::Bool(x), Value::Bool(y)) = (a, b) {
        return match op {
            BinOp::Eq => Ok(Value::Bool(x == y)),
            BinOp::Ne => Ok(Value::Bool(x != y)),
            _ => Err(EvalError::Type),
        };
    }
    let (x, y) = (
        a.as_f64().ok_or(EvalError::Type)?,
        b.as_f64().ok_or(EvalError::Type)?,
    );
    Ok(match op {
        BinOp::Eq => Value::Bool(x == y),
        BinOp::Ne => Value::Bool(x != y),
        BinOp::Lt => Value::Bool(x < y),
        BinOp::Le => Value::Bool(x <= y),
        BinOp::Gt => Value::Bool(x > y),
        BinOp::Ge => Value::Bool(x >= y),
        BinOp::Add => Value::Double(x + y),
        BinOp::Sub => Value::Double(x - y),
        BinOp::Mul => Value::Double(x * y),
        BinOp::Div => Value::Double(x / y),
        _ => return Err(EvalError::Type),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(op: BinOp, x: Expr, y: Expr) -> Expr {
        Expr::Bin(op, Box::new(x), Box::new(y))
    }

    #[test]
    fn division_is_double_and_types_check() {
        let e = b(BinOp::Div, Expr::Int(1), Expr::Int(3));
        assert_eq!(e.ty(), Ok(Ty::Double));
        assert_eq!(e.eval(&[]), Ok(Value::Double(1.0 / 3.0)));
        let bad = b(BinOp::And, Expr::Var(0), Expr::Bool(true));
        assert!(bad.ty().is_err());
        let g = b(
            BinOp::And,
            b(BinOp::Eq, Expr::Var(0), Expr::Int(2)),
            b(BinOp::Ge, Expr::Var(1), Expr::Int(1)),
        );
        assert_eq!(g.eval_bool(&[2, 1]), Ok(true));
        assert_eq!(g.eval_bool(&[2, 0]), Ok(false));
        let mut c = Vec::new();
        g.equality_conjuncts(&mut c);
        assert_eq!(c, vec![(0, 2)]);
    }

    #[test]
    fn overflow_is_an_error() {
        let e = b(BinOp::Add, Expr::Int(i64::MAX), Expr::Var(0));
        assert_eq!(e.eval(&[1]), Err(EvalError::Overflow));
    }
}
