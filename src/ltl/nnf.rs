//! Formulas in negation normal form, hash-consed in a [`Store`]: the
//! representation the translator works on.
//!
//! Every node is built by a smart constructor that applies the usual
//! rewrite rules (constants, idempotence, flattening and sorting of `&` and
//! `|`, complementary literals, `F F a = F a`, `G G a = G a`, `true U b = F b`,
//! `false R b = G b`, …; see Somenzi and Bloem, *Efficient Büchi automata
//! from LTL formulae*, CAV 2000, for the classical list). Because nodes are
//! unique, two formulas are syntactically equal (modulo those rules) exactly
//! when their [`NodeId`]s are equal, so automaton states made of node sets
//! compare in constant time per node. Children always have smaller ids than
//! their parents, so a loop over ids in increasing order is a bottom-up pass
//! (no recursion).
//!
//! Negation is pushed to the atoms with the dualities `!(a U b) = !a R !b`,
//! `!(a W b) = !a M !b`, `!X a = X !a`, `!F a = G !a`; `->`, `<->` and `xor`
//! are expanded, with memoisation per (subformula, polarity) so that nested
//! `<->` stay linear.
//!
//! Cost: one hash lookup per constructed node.

use super::Formula;
use std::collections::HashMap;

/// The index of a node in a [`Store`].
pub type NodeId = u32;

/// A formula node in negation normal form.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Node {
    /// `true`.
    True,
    /// `false`.
    False,
    /// The atomic proposition of index `ap` (in [`Store::aps`]) or its
    /// negation.
    Lit {
        /// The index of the proposition.
        ap: u32,
        /// `false` for `!ap`.
        positive: bool,
    },
    /// A conjunction of at least two nodes, sorted, without duplicates.
    And(Vec<NodeId>),
    /// A disjunction of at least two nodes, sorted, without duplicates.
    Or(Vec<NodeId>),
    /// `X a`.
    Next(NodeId),
    /// `F a`.
    Finally(NodeId),
    /// `G a`.
    Globally(NodeId),
    /// `a U b`.
    Until(NodeId, NodeId),
    /// `a R b`.
    Release(NodeId, NodeId),
    /// `a W b`.
    WeakUntil(NodeId, NodeId),
    /// `a M b`.
    StrongRelease(NodeId, NodeId),
}

/// A hash-consed set of NNF formulas over fixed atomic propositions.
#[derive(Clone, Debug, Default)]
pub struct Store {
    /// The atomic propositions; `Lit { ap, .. }` indexes this list.
    pub aps: Vec<String>,
    nodes: Vec<Node>,
    index: HashMap<Node, NodeId>,
}

impl Store {
    /// An empty store over `aps`.
    pub fn new(aps: Vec<String>) -> Store {
        let mut s = Store {
            aps,
            nodes: Vec::new(),
            index: HashMap::new(),
        };
        s.intern(Node::True);
        s.intern(Node::False);
        s
    }

    /// The id of `true`.
    pub const TRUE: NodeId = 0;
    /// The id of `false`.
    pub const FALSE: NodeId = 1;

    /// A store over `f.atoms()` holding the negation normal form of `f`, and
    /// the id of that form.
    pub fn from_formula(f: &Formula) -> (Store, NodeId) {
        let mut s = Store::new(f.atoms());
        let id = s.add(f);
        (s, id)
    }

    /// Adds the negation normal form of `f`; its atoms must be in
    /// [`Store::aps`] (unknown atoms are added at the end).
    pub fn add(&mut self, f: &Formula) -> NodeId {
        let mut memo = HashMap::new();
        self.nnf(f, false, &mut memo)
    }

    /// The node of `id`.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id as usize]
    }

    /// The number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the store holds only `true` and `false`.
    pub fn is_empty(&self) -> bool {
        self.nodes.len() <= 2
    }

    fn intern(&mut self, n: Node) -> NodeId {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = self.nodes.len() as NodeId;
        self.nodes.push(n.clone());
        self.index.insert(n, id);
        id
    }

    fn nnf(
        &mut self,
        f: &Formula,
        neg: bool,
        memo: &mut HashMap<(*const Formula, bool), NodeId>,
    ) -> NodeId {
        let key = (f as *const Formula, neg);
        if let Some(&id) = memo.get(&key) {
            return id;
        }
        use Formula::*;
        let id = match f {
            True => self.constant(!neg),
            False => self.constant(neg),
            Atom(name) => {
                let ap = match self.aps.iter().position(|a| a == name) {
                    Some(i) => i,
                    None => {
                        self.aps.push(name.clone());
                        self.aps.len() - 1
                    }
                };
                self.lit(ap as u32, !neg)
            }
            Not(a) => self.nnf(a, !neg, memo),
            And(a, b) | Or(a, b) => {
                let x = self.nnf(a, neg, memo);
                let y = self.nnf(b, neg, memo);
                if matches!(f, And(..)) != neg {
                    self.and(vec![x, y])
                } else {
                    self.or(vec![x, y])
                }
            }
            Implies(a, b) => {
                // a -> b = !a | b; negated: a & !b.
                let x = self.nnf(a, !neg, memo);
                let y = self.nnf(b, neg, memo);
                if neg {
                    self.and(vec![x, y])
                } else {
                    self.or(vec![x, y])
                }
            }
            Equiv(a, b) | Xor(a, b) => {
                // a <-> b = (a & b) | (!a & !b); xor is its negation.
                let same = matches!(f, Equiv(..)) != neg;
                let pa = self.nnf(a, false, memo);
                let na = self.nnf(a, true, memo);
                let pb = self.nnf(b, false, memo);
                let nb = self.nnf(b, true, memo);
                let (l, r) = if same {
                    (self.and(vec![pa, pb]), self.and(vec![na, nb]))
                } else {
                    (self.and(vec![pa, nb]), self.and(vec![na, pb]))
                };
                self.or(vec![l, r])
            }
            Next(a) => {
                let x = self.nnf(a, neg, memo);
                self.next(x)
            }
            Finally(a) | Globally(a) => {
                let x = self.nnf(a, neg, memo);
                if matches!(f, Finally(_)) != neg {
                    self.finally(x)
                } else {
                    self.globally(x)
                }
            }
            Until(a, b) | Release(a, b) | WeakUntil(a, b) | StrongRelease(a, b) => {
                let x = self.nnf(a, neg, memo);
                let y = self.nnf(b, neg, memo);
                let kind = match (f, neg) {
                    (Until(..), false) | (Release(..), true) => 0,
                    (Release(..), false) | (Until(..), true) => 1,
                    (WeakUntil(..), false) | (StrongRelease(..), true) => 2,
                    _ => 3,
                };
                match kind {
                    0 => self.until(x, y),
                    1 => self.release(x, y),
                    2 => self.weak_until(x, y),
                    _ => self.strong_release(x, y),
                }
            }
        };
        memo.insert(key, id);
        id
    }

    /// `true` or `false`.
    pub fn constant(&mut self, value: bool) -> NodeId {
        if value {
            Store::TRUE
        } else {
            Store::FALSE
        }
    }

    /// The literal `ap` or `!ap`.
    pub fn lit(&mut self, ap: u32, positive: bool) -> NodeId {
        self.intern(Node::Lit { ap, positive })
    }

    /// The negation normal form of `!id`.
    pub fn negate(&mut self, id: NodeId) -> NodeId {
        match self.node(id).clone() {
            Node::True => Store::FALSE,
            Node::False => Store::TRUE,
            Node::Lit { ap, positive } => self.lit(ap, !positive),
            Node::And(xs) => {
                let ys = xs.iter().map(|&x| self.negate(x)).collect();
                self.or(ys)
            }
            Node::Or(xs) => {
                let ys = xs.iter().map(|&x| self.negate(x)).collect();
                self.and(ys)
            }
            Node::Next(a) => {
                let x = self.negate(a);
                self.next(x)
            }
            Node::Finally(a) => {
                let x = self.negate(a);
                self.globally(x)
            }
            Node::Globally(a) => {
                let x = self.negate(a);
                self.finally(x)
            }
            Node::Until(a, b) => {
                let (x, y) = (self.negate(a), self.negate(b));
                self.release(x, y)
            }
            Node::Release(a, b) => {
                let (x, y) = (self.negate(a), self.negate(b));
                self.until(x, y)
            }
            Node::WeakUntil(a, b) => {
                let (x, y) = (self.negate(a), self.negate(b));
                self.strong_release(x, y)
            }
            Node::StrongRelease(a, b) => {
                let (x, y) = (self.negate(a), self.negate(b));
                self.weak_until(x, y)
            }
        }
    }

    fn junction(&mut self, xs: Vec<NodeId>, conj: bool) -> NodeId {
        let (unit, zero) = if conj {
            (Store::TRUE, Store::FALSE)
        } else {
            (Store::FALSE, Store::TRUE)
        };
        let mut flat = Vec::with_capacity(xs.len());
        for x in xs {
            match self.node(x) {
                Node::And(ys) if conj => flat.extend_from_slice(ys),
                Node::Or(ys) if !conj => flat.extend_from_slice(ys),
                _ => flat.push(x),
            }
        }
        flat.retain(|&x| x != unit);
        if flat.contains(&zero) {
            return zero;
        }
        flat.sort_unstable();
        flat.dedup();
        // Complementary literals.
        for w in 0..flat.len() {
            if let Node::Lit { ap, positive } = *self.node(flat[w]) {
                if let Some(&c) = self.index.get(&Node::Lit {
                    ap,
                    positive: !positive,
                }) {
                    if flat.binary_search(&c).is_ok() {
                        return zero;
                    }
                }
            }
        }
        match flat.len() {
            0 => unit,
            1 => flat[0],
            _ => self.intern(if conj {
                Node::And(flat)
            } else {
                Node::Or(flat)
            }),
        }
    }

    /// The conjunction of `xs` (simplified).
    pub fn and(&mut self, xs: Vec<NodeId>) -> NodeId {
        self.junction(xs, true)
    }

    /// The disjunction of `xs` (simplified).
    pub fn or(&mut self, xs: Vec<NodeId>) -> NodeId {
        self.junction(xs, false)
    }

    /// `X a`.
    pub fn next(&mut self, a: NodeId) -> NodeId {
        match a {
            Store::TRUE | Store::FALSE => a,
            _ => self.intern(Node::Next(a)),
        }
    }

    /// `F a`.
    pub fn finally(&mut self, a: NodeId) -> NodeId {
        match self.node(a) {
            Node::True | Node::False | Node::Finally(_) => a,
            // F G F a = G F a.
            Node::Globally(b) if matches!(self.node(*b), Node::Finally(_)) => a,
            _ => self.intern(Node::Finally(a)),
        }
    }

    /// `G a`.
    pub fn globally(&mut self, a: NodeId) -> NodeId {
        match self.node(a) {
            Node::True | Node::False | Node::Globally(_) => a,
            // G F G a = F G a.
            Node::Finally(b) if matches!(self.node(*b), Node::Globally(_)) => a,
            _ => self.intern(Node::Globally(a)),
        }
    }

    /// `a U b`.
    pub fn until(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if b == Store::TRUE || b == Store::FALSE || a == Store::FALSE || a == b {
            return b;
        }
        if a == Store::TRUE {
            return self.finally(b);
        }
        self.intern(Node::Until(a, b))
    }

    /// `a R b`.
    pub fn release(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if b == Store::TRUE || b == Store::FALSE || a == Store::TRUE || a == b {
            return b;
        }
        if a == Store::FALSE {
            return self.globally(b);
        }
        self.intern(Node::Release(a, b))
    }

    /// `a W b`.
    pub fn weak_until(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if b == Store::TRUE || a == Store::TRUE {
            return Store::TRUE;
        }
        if a == Store::FALSE || a == b {
            return b;
        }
        if b == Store::FALSE {
            return self.globally(a);
        }
        self.intern(Node::WeakUntil(a, b))
    }

    /// `a M b`.
    pub fn strong_release(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if b == Store::FALSE || a == Store::FALSE {
            return Store::FALSE;
        }
        if a == Store::TRUE || a == b {
            return b;
        }
        if b == Store::TRUE {
            return self.finally(a);
        }
        self.intern(Node::StrongRelease(a, b))
    }

    /// The ids of every node reachable from `root`, in increasing order
    /// (children before parents).
    pub fn reachable(&self, root: NodeId) -> Vec<NodeId> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack = vec![root];
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x as usize], true) {
                continue;
            }
            stack.extend(self.children(x));
        }
        (0..self.nodes.len() as NodeId)
            .filter(|&x| seen[x as usize])
            .collect()
    }

    /// The operands of a node.
    pub fn children(&self, id: NodeId) -> Vec<NodeId> {
        match self.node(id) {
            Node::True | Node::False | Node::Lit { .. } => vec![],
            Node::And(xs) | Node::Or(xs) => xs.clone(),
            Node::Next(a) | Node::Finally(a) | Node::Globally(a) => vec![*a],
            Node::Until(a, b)
            | Node::Release(a, b)
            | Node::WeakUntil(a, b)
            | Node::StrongRelease(a, b) => vec![*a, *b],
        }
    }

    /// For every node, whether it is syntactically co-safe (no `G`, `R`,
    /// `W`): indexed by node id.
    pub fn cosafe_flags(&self) -> Vec<bool> {
        self.flags(|n| {
            !matches!(
                n,
                Node::Globally(_) | Node::Release(..) | Node::WeakUntil(..)
            )
        })
    }

    /// For every node, whether it is syntactically safe (no `F`, `U`, `M`):
    /// indexed by node id.
    pub fn safe_flags(&self) -> Vec<bool> {
        self.flags(|n| {
            !matches!(
                n,
                Node::Finally(_) | Node::Until(..) | Node::StrongRelease(..)
            )
        })
    }

    fn flags(&self, ok: impl Fn(&Node) -> bool) -> Vec<bool> {
        let mut out = vec![true; self.nodes.len()];
        for id in 0..self.nodes.len() {
            let n = &self.nodes[id];
            out[id] = ok(n) && self.children(id as NodeId).iter().all(|&c| out[c as usize]);
        }
        out
    }

    /// Whether the node is a literal or a constant.
    pub fn is_literal(&self, id: NodeId) -> bool {
        matches!(self.node(id), Node::True | Node::False | Node::Lit { .. })
    }

    /// Converts a node back to a [`Formula`] (for printing and tests).
    pub fn to_formula(&self, id: NodeId) -> Formula {
        let b = |x: NodeId| Box::new(self.to_formula(x));
        match self.node(id) {
            Node::True => Formula::True,
            Node::False => Formula::False,
            Node::Lit { ap, positive } => {
                let a = Formula::Atom(self.aps[*ap as usize].clone());
                if *positive {
                    a
                } else {
                    Formula::negation(a)
                }
            }
            Node::And(xs) | Node::Or(xs) => {
                let and = matches!(self.node(id), Node::And(_));
                let mut it = xs.iter();
                let mut acc = self.to_formula(*it.next().expect("two operands at least"));
                for &x in it {
                    acc = if and {
                        Formula::And(Box::new(acc), b(x))
                    } else {
                        Formula::Or(Box::new(acc), b(x))
                    };
                }
                acc
            }
            Node::Next(a) => Formula::Next(b(*a)),
            Node::Finally(a) => Formula::Finally(b(*a)),
            Node::Globally(a) => Formula::Globally(b(*a)),
            Node::Until(x, y) => Formula::Until(b(*x), b(*y)),
            Node::Release(x, y) => Formula::Release(b(*x), b(*y)),
            Node::WeakUntil(x, y) => Formula::WeakUntil(b(*x), b(*y)),
            Node::StrongRelease(x, y) => Formula::StrongRelease(b(*x), b(*y)),
        }
    }
}
