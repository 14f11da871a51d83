//! Obligation formulas to minimal-size weak deterministic automata by
//! formula progression.
//!
//! An *obligation* formula is, in negation normal form, a positive Boolean
//! combination of syntactic safety formulas (no `F`, `U`, `M`) and
//! syntactic co-safety formulas (no `G`, `R`, `W`). For each such component
//! the automaton tracks the *residual* of the component after the letters
//! read so far (the "after" function of Bacchus and Kabanza's progression,
//! also the derivatives of Esparza, Křetínský and Sickert, *A unified
//! translation of LTL into ω-automata*, 2018): `after(a U b, σ) =
//! after(b, σ) ∨ (after(a, σ) ∧ a U b)`, and so on. Residuals are kept in a
//! canonical disjunctive normal form whose atoms are temporal subformulas
//! (sorted clauses, no clause containing another), so there are finitely
//! many of them and equal residuals are equal states.
//!
//! A co-safety component holds exactly when its residual becomes `true` (a
//! good prefix has been read), a safety component exactly when its residual
//! never becomes `false`. Both values are absorbing, so every strongly
//! connected component of the automaton gives each component a fixed
//! status, and the run's final component decides acceptance: a weak
//! automaton, written as one Rabin pair (`Fin` = states of rejecting
//! cycles, `Inf` = states of accepting ones). Refinement then merges
//! equivalent states ([`super::translate`](fn@super::translate)), which for these automata gives
//! the minimal ones in all the formulas we checked (`G !C`: 1 state and a
//! sink; `!C U A & !C U B`: 4 and a sink).
//!
//! Cost: at most one state per tuple of residuals; in practice linear in the
//! number of temporal subformulas for the patterns. The alternative —
//! Safra–Piterman on these formulas as well — gives correct but larger
//! automata.

use super::rabin::{Dra, RabinPair};
use super::tableau::TooLarge;
use crate::ltl::nnf::{Node, NodeId, Store};
use std::collections::HashMap;

type Clause = Vec<NodeId>;
type Dnf = Vec<Clause>;

/// How the components combine.
#[derive(Clone, Debug)]
enum Comb {
    /// Component `i`; `true` when it is co-safety.
    Leaf(usize, bool),
    And(Vec<Comb>),
    Or(Vec<Comb>),
}

fn decompose(
    store: &Store,
    id: NodeId,
    cosafe: &[bool],
    safe: &[bool],
    leaves: &mut Vec<NodeId>,
) -> Option<Comb> {
    if cosafe[id as usize] || safe[id as usize] {
        leaves.push(id);
        return Some(Comb::Leaf(leaves.len() - 1, cosafe[id as usize]));
    }
    match store.node(id) {
        Node::And(xs) | Node::Or(xs) => {
            let mut parts = Vec::new();
            for &x in xs {
                parts.push(decompose(store, x, cosafe, safe, leaves)?);
            }
            Some(if matches!(store.node(id), Node::And(_)) {
                Comb::And(parts)
            } else {
                Comb::Or(parts)
            })
        }
        _ => None,
    }
}

fn eval(c: &Comb, status: &dyn Fn(usize, bool) -> bool) -> bool {
    match c {
        Comb::Leaf(i, co) => status(*i, *co),
        Comb::And(xs) => xs.iter().all(|x| eval(x, status)),
        Comb::Or(xs) => xs.iter().any(|x| eval(x, status)),
    }
}

struct Progression<'a> {
    store: &'a Store,
    memo: HashMap<(NodeId, u32), Dnf>,
}

fn normalise(store: &Store, mut d: Dnf) -> Dnf {
    for c in d.iter_mut() {
        c.sort_unstable();
        c.dedup();
    }
    d.retain(|c| {
        !c.contains(&Store::FALSE)
            && !c.iter().any(|&x| match store.node(x) {
                Node::Lit { ap, positive } => c.iter().any(|&y| {
                    matches!(store.node(y), Node::Lit { ap: a2, positive: p2 } if *a2 == *ap && *p2 != *positive)
                }),
                _ => false,
            })
    });
    for c in d.iter_mut() {
        c.retain(|&x| x != Store::TRUE);
    }
    d.sort_by(|a, b| a.len().cmp(&b.len()).then(a.cmp(b)));
    d.dedup();
    let mut kept: Dnf = Vec::new();
    for c in d {
        if !kept
            .iter()
            .any(|k| k.iter().all(|x| c.binary_search(x).is_ok()))
        {
            kept.push(c);
        }
    }
    kept.sort();
    kept
}

fn product(store: &Store, a: &Dnf, b: &Dnf) -> Dnf {
    let mut out = Vec::with_capacity(a.len() * b.len());
    for x in a {
        for y in b {
            let mut c = x.clone();
            c.extend_from_slice(y);
            out.push(c);
        }
    }
    normalise(store, out)
}

fn union(store: &Store, a: &Dnf, b: &Dnf) -> Dnf {
    let mut out = a.clone();
    out.extend(b.iter().cloned());
    normalise(store, out)
}

impl Progression<'_> {
    /// The formula as a residual (top-level Boolean structure expanded).
    fn dnf(&self, id: NodeId) -> Dnf {
        match self.store.node(id) {
            Node::True => vec![vec![]],
            Node::False => vec![],
            Node::And(xs) => xs.iter().fold(vec![vec![]], |acc, &x| {
                product(self.store, &acc, &self.dnf(x))
            }),
            Node::Or(xs) => xs
                .iter()
                .fold(vec![], |acc, &x| union(self.store, &acc, &self.dnf(x))),
            _ => vec![vec![id]],
        }
    }

    /// `after(id, letter)`.
    fn after(&mut self, id: NodeId, letter: u32) -> Dnf {
        if let Some(d) = self.memo.get(&(id, letter)) {
            return d.clone();
        }
        let s = self.store;
        let me: Dnf = vec![vec![id]];
        let d = match s.node(id).clone() {
            Node::True => vec![vec![]],
            Node::False => vec![],
            Node::Lit { ap, positive } => {
                if (letter >> ap & 1 == 1) == positive {
                    vec![vec![]]
                } else {
                    vec![]
                }
            }
            Node::And(xs) => {
                let mut acc = vec![vec![]];
                for x in xs {
                    let a = self.after(x, letter);
                    acc = product(s, &acc, &a);
                }
                acc
            }
            Node::Or(xs) => {
                let mut acc = vec![];
                for x in xs {
                    let a = self.after(x, letter);
                    acc = union(s, &acc, &a);
                }
                acc
            }
            Node::Next(a) => self.dnf(a),
            Node::Finally(a) => {
                let x = self.after(a, letter);
                union(s, &x, &me)
            }
            Node::Globally(a) => {
                let x = self.after(a, letter);
                product(s, &x, &me)
            }
            Node::Until(a, b) | Node::WeakUntil(a, b) => {
                let xb = self.after(b, letter);
                let xa = self.after(a, letter);
                union(s, &xb, &product(s, &xa, &me))
            }
            Node::Release(a, b) | Node::StrongRelease(a, b) => {
                let xb = self.after(b, letter);
                let xa = self.after(a, letter);
                product(s, &xb, &union(s, &xa, &me))
            }
        };
        self.memo.insert((id, letter), d.clone());
        d
    }

    fn after_dnf(&mut self, d: &Dnf, letter: u32) -> Dnf {
        let mut out: Dnf = Vec::new();
        for clause in d {
            let mut acc: Dnf = vec![vec![]];
            for &atom in clause {
                let a = self.after(atom, letter);
                acc = product(self.store, &acc, &a);
                if acc.is_empty() {
                    break;
                }
            }
            out.extend(acc);
        }
        normalise(self.store, out)
    }
}

/// The weak automaton of `root` when it is an obligation formula (`None`
/// otherwise), giving up beyond `limit` states. Not yet minimised.
pub fn translate(store: &Store, root: NodeId, limit: usize) -> Option<Result<Dra, TooLarge>> {
    let cosafe = store.cosafe_flags();
    let safe = store.safe_flags();
    let mut leaves = Vec::new();
    let comb = decompose(store, root, &cosafe, &safe, &mut leaves)?;
    Some(build(store, &comb, &leaves, limit))
}

fn build(store: &Store, comb: &Comb, leaves: &[NodeId], limit: usize) -> Result<Dra, TooLarge> {
    let l = 1usize << store.aps.len();
    let mut prog = Progression {
        store,
        memo: HashMap::new(),
    };
    let start: Vec<Dnf> = leaves.iter().map(|&x| prog.dnf(x)).collect();
    let mut states = vec![start.clone()];
    let mut ids: HashMap<Vec<Dnf>, u32> = HashMap::from([(start, 0)]);
    let mut delta: Vec<u32> = Vec::new();
    let mut i = 0;
    while i < states.len() {
        let s = states[i].clone();
        for a in 0..l as u32 {
            let t: Vec<Dnf> = s.iter().map(|d| prog.after_dnf(d, a)).collect();
            let id = match ids.get(&t) {
                Some(&id) => id,
                None => {
                    if states.len() >= limit {
                        return Err(TooLarge {
                            states: states.len(),
                        });
                    }
                    let id = states.len() as u32;
                    states.push(t.clone());
                    ids.insert(t, id);
                    id
                }
            };
            delta.push(id);
        }
        i += 1;
    }
    let n = states.len();
    let accepting: Vec<bool> = states
        .iter()
        .map(|s| {
            eval(comb, &|i, co| {
                if co {
                    s[i] == vec![Vec::<NodeId>::new()]
                } else {
                    !s[i].is_empty()
                }
            })
        })
        .collect();
    let succ: Vec<Vec<u32>> = (0..n)
        .map(|q| {
            let mut v = delta[q * l..(q + 1) * l].to_vec();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    let comp = crate::util::scc::components(&succ);
    let mut comp_size: HashMap<u32, usize> = HashMap::new();
    for &c in &comp {
        *comp_size.entry(c).or_default() += 1;
    }
    let on_cycle = |q: usize| comp_size[&comp[q]] > 1 || succ[q].contains(&(q as u32));
    let mut pair = RabinPair::default();
    for (q, &good) in accepting.iter().enumerate() {
        if on_cycle(q) {
            if good {
                pair.inf.push(q as u32);
            } else {
                pair.fin.push(q as u32);
            }
        }
    }
    Ok(Dra {
        aps: store.aps.clone(),
        n_states: n,
        initial: 0,
        delta,
        pairs: vec![pair],
    })
}
