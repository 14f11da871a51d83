//! Typed PRISM expressions over the variables of a state, evaluated per
//! state during exploration.
//!
//! [`super::elaborate`] builds them from the syntax tree: constants and
//! formulas are substituted, so an [`Expr`] refers only to literals and to
//! variables by index into the valuation (Boolean variables hold 0 or 1).
//!
//! **Semantics** (PRISM's, checked against Storm where they differ): `/` is
//! real division (`1/3` is a probability, not zero); `+ - *` on integers are
//! integer operations, and overflow is an error, never a wrapped value;
//! `floor`, `ceil` and `round` return integers (`round(x)` is
//! `floor(x + 0.5)`, so `round(-2.5) = -2` as in both tools); `mod` and `%`
//! take integers and return the non-negative remainder for a positive
//! divisor (`mod(-1, 3) = 2`); `pow` of two integers is an integer, except
//! that a negative exponent gives a double (`pow(2, -1) = 0.5`, as Storm);
//! `log(x, b)` is `ln x / ln b`;
//! `min`/`max` are integers when all their arguments are.
//!
//! [`Expr::eval_rational`] evaluates integer-only expressions with `/` in
//! exact fractions: an `int` constant or bound written `N/2` gets
//! `floor(N/2)`, which is what Storm does (PRISM refuses such files).

/// A binary operator (shared with the syntax tree).
pub(crate) use super::syntax::BinOp;
pub(crate) use super::syntax::Func;

/// A typed expression tree.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Expr {
    Int(i64),
    Double(f64),
    Bool(bool),
    /// An integer variable: its index in the valuation.
    Var(usize),
    /// A Boolean variable (0 or 1 in the valuation).
    BoolVar(usize),
    Not(Box<Expr>),
    Neg(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    Ite(Box<Expr>, Box<Expr>, Box<Expr>),
    Call(Func, Vec<Expr>),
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

    pub(crate) fn is_numeric(self) -> bool {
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

    pub(crate) fn ty(self) -> Ty {
        match self {
            Value::Int(_) => Ty::Int,
            Value::Double(_) => Ty::Double,
            Value::Bool(_) => Ty::Bool,
        }
    }

    /// The value as stored in a valuation (Booleans as 0 and 1).
    pub(crate) fn as_stored(self) -> Option<i64> {
        match self {
            Value::Int(i) => Some(i),
            Value::Bool(b) => Some(i64::from(b)),
            Value::Double(_) => None,
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Int(i) => write!(f, "{i}"),
            Value::Double(d) => write!(f, "{d}"),
            Value::Bool(b) => write!(f, "{b}"),
        }
    }
}

/// What can go wrong while evaluating a well-typed expression.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum EvalError {
    /// Integer overflow.
    Overflow,
    /// `mod(x, 0)`.
    DivisionByZero,
    /// `floor`, `ceil` or `round` of a value that is not a finite number in
    /// the integer range.
    NotAnInteger(f64),
    /// A type mismatch (cannot happen after the elaborator accepted the tree).
    Type,
}

impl std::fmt::Display for EvalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EvalError::Overflow => write!(f, "integer overflow"),
            EvalError::DivisionByZero => write!(f, "modulo by zero"),
            EvalError::NotAnInteger(x) => write!(f, "{x} is not a finite integer"),
            EvalError::Type => write!(f, "type mismatch"),
        }
    }
}

/// The integer `floor`/`ceil`/`round` of `x`, if it is one.
fn to_int(x: f64) -> Result<i64, EvalError> {
    if x.is_finite() && x >= i64::MIN as f64 && x < i64::MAX as f64 {
        Ok(x as i64)
    } else {
        Err(EvalError::NotAnInteger(x))
    }
}

fn int_mod(x: i64, y: i64) -> Result<i64, EvalError> {
    if y == 0 {
        return Err(EvalError::DivisionByZero);
    }
    x.checked_rem_euclid(y).ok_or(EvalError::Overflow)
}

fn int_pow(x: i64, y: i64) -> Result<i64, EvalError> {
    let y = u32::try_from(y).map_err(|_| EvalError::Overflow)?;
    x.checked_pow(y).ok_or(EvalError::Overflow)
}

impl Expr {
    /// Evaluates the expression on a valuation of the variables.
    pub(crate) fn eval(&self, vals: &[i64]) -> Result<Value, EvalError> {
        Ok(match self {
            Expr::Int(i) => Value::Int(*i),
            Expr::Double(d) => Value::Double(*d),
            Expr::Bool(b) => Value::Bool(*b),
            Expr::Var(v) => Value::Int(*vals.get(*v).ok_or(EvalError::Type)?),
            Expr::BoolVar(v) => Value::Bool(*vals.get(*v).ok_or(EvalError::Type)? != 0),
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
            Expr::Ite(c, a, b) => {
                let (pick, other) = if c.eval_bool(vals)? { (a, b) } else { (b, a) };
                // The branches' common type: an int branch of a double
                // conditional is a double.
                match (pick.eval(vals)?, other.static_double()) {
                    (Value::Int(i), true) => Value::Double(i as f64),
                    (v, _) => v,
                }
            }
            Expr::Call(f, args) => call(*f, args, vals)?,
        })
    }

    /// Whether the expression's static type is `double` (used to widen the
    /// int branch of a mixed conditional; computed on the tree).
    fn static_double(&self) -> bool {
        match self {
            Expr::Double(_) => true,
            Expr::Int(_) | Expr::Bool(_) | Expr::Var(_) | Expr::BoolVar(_) | Expr::Not(_) => false,
            Expr::Neg(e) => e.static_double(),
            Expr::Bin(op, a, b) => match op {
                BinOp::Div => true,
                BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Pow => {
                    a.static_double() || b.static_double()
                }
                _ => false,
            },
            Expr::Ite(_, a, b) => a.static_double() || b.static_double(),
            Expr::Call(f, args) => match f {
                Func::Min | Func::Max | Func::Pow => args.iter().any(Expr::static_double),
                Func::Log => true,
                Func::Floor | Func::Ceil | Func::Round | Func::Mod => false,
            },
        }
    }

    /// Evaluates a Boolean expression.
    pub(crate) fn eval_bool(&self, vals: &[i64]) -> Result<bool, EvalError> {
        match self.eval(vals)? {
            Value::Bool(b) => Ok(b),
            _ => Err(EvalError::Type),
        }
    }

    /// The exact value of a variable-free expression built from integers with
    /// `+ - * /`, unary minus, `min`, `max`, `floor`, `ceil`, `round`,
    /// `pow` with a non-negative exponent and `? :`, as a reduced fraction;
    /// `None` when it uses anything else (a double literal, a variable).
    pub(crate) fn eval_rational(&self) -> Option<Ratio> {
        Some(match self {
            Expr::Int(i) => Ratio::int(*i),
            Expr::Neg(e) => e.eval_rational()?.neg()?,
            Expr::Bin(op, a, b) => {
                let (x, y) = (a.eval_rational()?, b.eval_rational()?);
                match op {
                    BinOp::Add => x.add(y)?,
                    BinOp::Sub => x.add(y.neg()?)?,
                    BinOp::Mul => x.mul(y)?,
                    BinOp::Div => x.div(y)?,
                    BinOp::Pow => {
                        let e = y.as_int()?;
                        let mut r = Ratio::int(1);
                        for _ in 0..u32::try_from(e).ok().filter(|&e| e <= 256)? {
                            r = r.mul(x)?;
                        }
                        r
                    }
                    _ => return None,
                }
            }
            Expr::Ite(c, a, b) => {
                if c.eval_bool(&[]).ok()? {
                    a.eval_rational()?
                } else {
                    b.eval_rational()?
                }
            }
            Expr::Call(f, args) => {
                let vs: Option<Vec<Ratio>> = args.iter().map(Expr::eval_rational).collect();
                let vs = vs?;
                match f {
                    Func::Min => vs.into_iter().reduce(|a, b| if b.lt(a) { b } else { a })?,
                    Func::Max => vs.into_iter().reduce(|a, b| if a.lt(b) { b } else { a })?,
                    Func::Floor => Ratio::int(vs.first()?.floor()?),
                    Func::Ceil => Ratio::int(vs.first()?.neg()?.floor()?.checked_neg()?),
                    Func::Round => Ratio::int(vs.first()?.add(Ratio::new(1, 2)?)?.floor()?),
                    _ => return None,
                }
            }
            _ => return None,
        })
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

/// An exact fraction `num/den` (`den > 0`, reduced), for integer constants
/// written with `/`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Ratio {
    num: i128,
    den: i128,
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl Ratio {
    fn new(num: i128, den: i128) -> Option<Ratio> {
        if den == 0 {
            return None;
        }
        let g = gcd(num, den).max(1);
        let s = if den < 0 { -1 } else { 1 };
        Some(Ratio {
            num: s * num / g,
            den: s * den / g,
        })
    }

    fn int(i: i64) -> Ratio {
        Ratio {
            num: i128::from(i),
            den: 1,
        }
    }

    fn neg(self) -> Option<Ratio> {
        Some(Ratio {
            num: self.num.checked_neg()?,
            den: self.den,
        })
    }

    fn add(self, o: Ratio) -> Option<Ratio> {
        Ratio::new(
            self.num
                .checked_mul(o.den)?
                .checked_add(o.num.checked_mul(self.den)?)?,
            self.den.checked_mul(o.den)?,
        )
    }

    fn mul(self, o: Ratio) -> Option<Ratio> {
        Ratio::new(self.num.checked_mul(o.num)?, self.den.checked_mul(o.den)?)
    }

    fn div(self, o: Ratio) -> Option<Ratio> {
        Ratio::new(self.num.checked_mul(o.den)?, self.den.checked_mul(o.num)?)
    }

    fn lt(self, o: Ratio) -> bool {
        // Both denominators are positive; the products fit for the values
        // constants take (a failed multiplication compares as not less).
        match (self.num.checked_mul(o.den), o.num.checked_mul(self.den)) {
            (Some(a), Some(b)) => a < b,
            _ => false,
        }
    }

    /// `⌊num/den⌋`, if it fits an `i64`.
    pub(crate) fn floor(self) -> Option<i64> {
        i64::try_from(self.num.div_euclid(self.den)).ok()
    }

    fn as_int(self) -> Option<i64> {
        (self.den == 1).then(|| i64::try_from(self.num).ok())?
    }
}

fn call(f: Func, args: &[Expr], vals: &[i64]) -> Result<Value, EvalError> {
    let arg =
        |k: usize| -> Result<Value, EvalError> { args.get(k).ok_or(EvalError::Type)?.eval(vals) };
    let num = |k: usize| -> Result<f64, EvalError> { arg(k)?.as_f64().ok_or(EvalError::Type) };
    Ok(match f {
        Func::Min | Func::Max => {
            let mut vs = Vec::with_capacity(args.len());
            for k in 0..args.len() {
                vs.push(arg(k)?);
            }
            if vs.iter().all(|v| matches!(v, Value::Int(_))) {
                let ints = vs.iter().filter_map(|v| match v {
                    Value::Int(i) => Some(*i),
                    _ => None,
                });
                let r = if f == Func::Min {
                    ints.min()
                } else {
                    ints.max()
                };
                Value::Int(r.ok_or(EvalError::Type)?)
            } else {
                let mut r: Option<f64> = None;
                for v in vs {
                    let x = v.as_f64().ok_or(EvalError::Type)?;
                    r = Some(match r {
                        None => x,
                        Some(y) if f == Func::Min => y.min(x),
                        Some(y) => y.max(x),
                    });
                }
                Value::Double(r.ok_or(EvalError::Type)?)
            }
        }
        Func::Floor => match arg(0)? {
            Value::Int(i) => Value::Int(i),
            v => Value::Int(to_int(v.as_f64().ok_or(EvalError::Type)?.floor())?),
        },
        Func::Ceil => match arg(0)? {
            Value::Int(i) => Value::Int(i),
            v => Value::Int(to_int(v.as_f64().ok_or(EvalError::Type)?.ceil())?),
        },
        Func::Round => match arg(0)? {
            Value::Int(i) => Value::Int(i),
            v => Value::Int(to_int((v.as_f64().ok_or(EvalError::Type)? + 0.5).floor())?),
        },
        Func::Pow => match (arg(0)?, arg(1)?) {
            (Value::Int(x), Value::Int(y)) if y >= 0 => Value::Int(int_pow(x, y)?),
            _ => Value::Double(num(0)?.powf(num(1)?)),
        },
        Func::Mod => match (arg(0)?, arg(1)?) {
            (Value::Int(x), Value::Int(y)) => Value::Int(int_mod(x, y)?),
            _ => return Err(EvalError::Type),
        },
        Func::Log => Value::Double(num(0)?.ln() / num(1)?.ln()),
    })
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
            BinOp::Pow if y >= 0 => Value::Int(int_pow(x, y)?),
            BinOp::Pow => Value::Double((x as f64).powf(y as f64)),
            BinOp::Mod => Value::Int(int_mod(x, y)?),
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
        BinOp::Pow => Value::Double(x.powf(y)),
        _ => return Err(EvalError::Type),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(op: BinOp, x: Expr, y: Expr) -> Expr {
        Expr::Bin(op, Box::new(x), Box::new(y))
    }

    fn call(f: Func, args: Vec<Expr>) -> Expr {
        Expr::Call(f, args)
    }

    #[test]
    fn division_is_real_and_functions_follow_prism_and_storm() {
        assert_eq!(
            b(BinOp::Div, Expr::Int(1), Expr::Int(3)).eval(&[]),
            Ok(Value::Double(1.0 / 3.0))
        );
        let half = || b(BinOp::Div, Expr::Int(5), Expr::Int(2));
        assert_eq!(call(Func::Ceil, vec![half()]).eval(&[]), Ok(Value::Int(3)));
        assert_eq!(call(Func::Floor, vec![half()]).eval(&[]), Ok(Value::Int(2)));
        assert_eq!(
            call(Func::Round, vec![Expr::Double(-2.5)]).eval(&[]),
            Ok(Value::Int(-2))
        );
        assert_eq!(
            call(Func::Round, vec![Expr::Double(2.5)]).eval(&[]),
            Ok(Value::Int(3))
        );
        assert_eq!(
            call(Func::Mod, vec![Expr::Int(-1), Expr::Int(3)]).eval(&[]),
            Ok(Value::Int(2))
        );
        assert_eq!(
            call(Func::Pow, vec![Expr::Int(2), Expr::Int(3)]).eval(&[]),
            Ok(Value::Int(8))
        );
        assert_eq!(
            call(Func::Pow, vec![Expr::Int(2), Expr::Int(-1)]).eval(&[]),
            Ok(Value::Double(0.5))
        );
        assert_eq!(
            call(
                Func::Max,
                vec![Expr::Var(0), Expr::Int(1), Expr::Double(0.5)]
            )
            .eval(&[3]),
            Ok(Value::Double(3.0))
        );
        assert_eq!(
            call(Func::Min, vec![Expr::Var(0), Expr::Int(1)]).eval(&[3]),
            Ok(Value::Int(1))
        );
        let log = call(Func::Log, vec![Expr::Int(8), Expr::Int(2)]).eval(&[]);
        assert!(matches!(log, Ok(Value::Double(x)) if (x - 3.0).abs() < 1e-12));
        assert_eq!(
            call(Func::Mod, vec![Expr::Int(1), Expr::Int(0)]).eval(&[]),
            Err(EvalError::DivisionByZero)
        );
        let ite = Expr::Ite(
            Box::new(Expr::BoolVar(0)),
            Box::new(Expr::Int(1)),
            Box::new(Expr::Double(0.5)),
        );
        assert_eq!(ite.eval(&[1]), Ok(Value::Double(1.0)));
    }

    #[test]
    fn overflow_is_an_error() {
        let e = b(BinOp::Add, Expr::Int(i64::MAX), Expr::Var(0));
        assert_eq!(e.eval(&[1]), Err(EvalError::Overflow));
        let e = b(BinOp::Mul, Expr::Int(i64::MAX / 2 + 1), Expr::Int(2));
        assert_eq!(e.eval(&[]), Err(EvalError::Overflow));
    }

    #[test]
    fn rational_constants_are_exact() {
        let e = b(
            BinOp::Mul,
            b(BinOp::Div, Expr::Int(1), Expr::Int(3)),
            Expr::Int(9),
        );
        assert_eq!(e.eval_rational().and_then(Ratio::floor), Some(3));
        let e = Expr::Neg(Box::new(b(BinOp::Div, Expr::Int(7), Expr::Int(2))));
        assert_eq!(e.eval_rational().and_then(Ratio::floor), Some(-4));
        assert_eq!(
            b(BinOp::Div, Expr::Int(1), Expr::Int(0)).eval_rational(),
            None
        );
        assert_eq!(
            b(BinOp::Mul, Expr::Double(0.5), Expr::Int(2)).eval_rational(),
            None
        );
    }
}
