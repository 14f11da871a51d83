//! Linear temporal logic: formulas, Spot-syntax parser and printer,
//! negation normal form, semantics on lasso words and random formulas.
//!
//! This is the first stage of the pipeline: `pomcheck translate` and
//! `pomcheck check` parse the user's formula here ([`parse`]), the automaton
//! stage ([`crate::automaton::translate`](fn@crate::automaton::translate)) consumes the [`Formula`], and the
//! product uses [`Formula::as_reachability`] to skip the automaton altogether
//! for plain reachability objectives (the paper's "no state space
//! augmentation" shortcut).
//!
//! * [`parse`]: Spot's concrete syntax (precedence and associativity from
//!   Spot's grammar `spot/parsetl/parsetl.yy`), errors with a byte column.
//! * `Display` on [`Formula`] prints Spot syntax with the fewest
//!   parentheses, so that `parse(&f.to_string()) == Ok(f)`.
//! * [`nnf`]: a hash-consed store of formulas in negation normal form with
//!   the usual rewrite simplifications; the translator works on it.
//! * [`lasso`]: the semantics of a formula on an ultimately periodic word
//!   `u·v^ω`, evaluated directly (the oracle of the translator's tests).
//! * [`random`]: a seeded generator of random formulas.
//!
//! **Architecture invariant.** Knows nothing about automata or models.
//!
//! **Depth.** Every pass over a [`Formula`] is recursive; the parser refuses
//! formulas deeper than [`MAX_DEPTH`], so no pass can overflow the stack on
//! parsed input. (The alternative, iterative passes everywhere, costs a lot
//! of code for formulas nobody writes.)

use std::fmt;

pub mod lasso;
pub mod nnf;
mod parse;
mod print;
pub mod random;

pub use parse::{parse, parse_bytes, ParseError};

/// The deepest formula the parser accepts (nesting of operators and
/// parentheses).
pub const MAX_DEPTH: usize = 1000;

/// An LTL formula, as written (no normalisation): the parser's output and
/// the printer's input.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Formula {
    /// `true` (also `1`).
    True,
    /// `false` (also `0`).
    False,
    /// An atomic proposition.
    Atom(String),
    /// `!f` (also `~f`).
    Not(Box<Formula>),
    /// `f & g` (also `&&`, `/\`).
    And(Box<Formula>, Box<Formula>),
    /// `f | g` (also `||`, `\/`).
    Or(Box<Formula>, Box<Formula>),
    /// `f xor g` (also `^`).
    Xor(Box<Formula>, Box<Formula>),
    /// `f -> g` (also `=>`).
    Implies(Box<Formula>, Box<Formula>),
    /// `f <-> g` (also `<=>`).
    Equiv(Box<Formula>, Box<Formula>),
    /// `X f`: next.
    Next(Box<Formula>),
    /// `F f` (also `<>`): eventually.
    Finally(Box<Formula>),
    /// `G f` (also `[]`): always.
    Globally(Box<Formula>),
    /// `f U g`: strong until.
    Until(Box<Formula>, Box<Formula>),
    /// `f R g`: weak release.
    Release(Box<Formula>, Box<Formula>),
    /// `f W g`: weak until.
    WeakUntil(Box<Formula>, Box<Formula>),
    /// `f M g`: strong release.
    StrongRelease(Box<Formula>, Box<Formula>),
}

/// A reachability objective `stay U goal` (or `F goal` when `stay` is
/// `None`) with propositional `stay` and `goal`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reachability {
    /// The states the path may pass through before the goal (`None`: any).
    pub stay: Option<Formula>,
    /// The goal states.
    pub goal: Formula,
}

impl Formula {
    /// The operands of this formula, left to right.
    pub fn children(&self) -> Vec<&Formula> {
        use Formula::*;
        match self {
            True | False | Atom(_) => vec![],
            Not(a) | Next(a) | Finally(a) | Globally(a) => vec![a],
            And(a, b)
            | Or(a, b)
            | Xor(a, b)
            | Implies(a, b)
            | Equiv(a, b)
            | Until(a, b)
            | Release(a, b)
            | WeakUntil(a, b)
            | StrongRelease(a, b) => vec![a, b],
        }
    }

    /// The atomic propositions of the formula, sorted and deduplicated.
    pub fn atoms(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut stack = vec![self];
        while let Some(f) = stack.pop() {
            if let Formula::Atom(name) = f {
                out.push(name.clone());
            }
            stack.extend(f.children());
        }
        out.sort();
        out.dedup();
        out
    }

    /// The number of operators and atoms (the size of the syntax tree).
    pub fn size(&self) -> usize {
        let mut n = 0;
        let mut stack = vec![self];
        while let Some(f) = stack.pop() {
            n += 1;
            stack.extend(f.children());
        }
        n
    }

    /// The height of the syntax tree (an atom has depth 1), computed without
    /// recursion.
    pub fn depth(&self) -> usize {
        let mut best = 0;
        let mut stack = vec![(self, 1usize)];
        while let Some((f, d)) = stack.pop() {
            best = best.max(d);
            for c in f.children() {
                stack.push((c, d + 1));
            }
        }
        best
    }

    /// Whether the formula has no temporal operator.
    pub fn is_propositional(&self) -> bool {
        let mut stack = vec![self];
        while let Some(f) = stack.pop() {
            use Formula::*;
            match f {
                Next(_) | Finally(_) | Globally(_) | Until(..) | Release(..) | WeakUntil(..)
                | StrongRelease(..) => return false,
                _ => stack.extend(f.children()),
            }
        }
        true
    }

    /// Evaluates a propositional formula in the valuation `holds`; temporal
    /// operators are evaluated as if the word were constant (`X f`, `F f`,
    /// `G f` as `f`; `f U g`, `f M g` as `g`… ), which is their meaning on a
    /// word that repeats one letter forever.
    pub fn eval_propositional(&self, holds: &dyn Fn(&str) -> bool) -> bool {
        use Formula::*;
        match self {
            True => true,
            False => false,
            Atom(a) => holds(a),
            Not(a) => !a.eval_propositional(holds),
            And(a, b) => a.eval_propositional(holds) && b.eval_propositional(holds),
            Or(a, b) => a.eval_propositional(holds) || b.eval_propositional(holds),
            Xor(a, b) => a.eval_propositional(holds) != b.eval_propositional(holds),
            Implies(a, b) => !a.eval_propositional(holds) || b.eval_propositional(holds),
            Equiv(a, b) => a.eval_propositional(holds) == b.eval_propositional(holds),
            Next(a) | Finally(a) | Globally(a) => a.eval_propositional(holds),
            // On a constant word: a U b = b, a R b = b, a W b = a | b, a M b = a & b.
            Until(_, b) | Release(_, b) => b.eval_propositional(holds),
            WeakUntil(a, b) => a.eval_propositional(holds) || b.eval_propositional(holds),
            StrongRelease(a, b) => a.eval_propositional(holds) && b.eval_propositional(holds),
        }
    }

    /// Recognises the reachability objectives `F goal` and `stay U goal` with
    /// propositional `stay` and `goal`.
    pub fn as_reachability(&self) -> Option<Reachability> {
        match self {
            Formula::Finally(g) if g.is_propositional() => Some(Reachability {
                stay: None,
                goal: (**g).clone(),
            }),
            Formula::Until(s, g) if s.is_propositional() && g.is_propositional() => {
                Some(Reachability {
                    stay: if **s == Formula::True {
                        None
                    } else {
                        Some((**s).clone())
                    },
                    goal: (**g).clone(),
                })
            }
            _ => None,
        }
    }

    /// `!f`.
    pub fn negation(f: Formula) -> Formula {
        Formula::Not(Box::new(f))
    }

    /// An atomic proposition.
    pub fn atom(name: &str) -> Formula {
        Formula::Atom(name.to_string())
    }
}

impl fmt::Display for Formula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        print::write(self, &mut s);
        f.write_str(&s)
    }
}
