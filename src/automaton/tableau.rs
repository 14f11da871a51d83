//! LTL to a transition-based Büchi automaton: the tableau of Couvreur
//! (*On-the-fly verification of linear temporal logic*, FM 1999), which
//! builds a transition-based generalised Büchi automaton (one acceptance set
//! per `U`, `F`, `M` subformula), followed by the usual counter
//! degeneralisation into a single acceptance set, and the removal of states
//! with an empty language.
//!
//! A state is a set of NNF subformulas (their conjunction). Each formula
//! unfolds one step into alternatives `(literals, next obligations,
//! postponed eventualities)`: `a U b` into `b` or `a ∧ X(a U b)` with
//! `a U b` postponed, `a R b` into `b ∧ a` or `b ∧ X(a R b)`, and so on. A
//! transition is in the acceptance set of an eventuality unless it postpones
//! it. Alternatives implied by another one (fewer obligations, fewer
//! postponed eventualities, weaker letter condition) are dropped, as in
//! LTL2BA (Gastin and Oddoux, CAV 2001). This automaton feeds the
//! Safra–Piterman determinisation ([`super::safra`]); it is only used for
//! formulas that are not obligations (those go through
//! [`super::progress`]).
//!
//! Cost: exponential in the formula in the worst case, as any LTL to Büchi
//! translation; small for the formulas of the specification patterns.

use crate::ltl::nnf::{Node, NodeId, Store};
use std::collections::HashMap;

/// A transition-based Büchi automaton over letters `0..n_letters`.
#[derive(Clone, Debug)]
pub struct Tba {
    /// The number of states.
    pub n_states: usize,
    /// The initial state.
    pub initial: u32,
    /// The number of letters.
    pub n_letters: usize,
    /// `edges[q * n_letters + letter]`: the successors `(target, accepting)`.
    pub edges: Vec<Vec<(u32, bool)>>,
}

impl Tba {
    /// Whether every state has at most one successor per letter.
    pub fn is_deterministic(&self) -> bool {
        self.edges.iter().all(|e| e.len() <= 1)
    }
}

/// The automaton grew beyond the limit.
#[derive(Clone, Copy, Debug)]
pub struct TooLarge {
    /// How many states were built when giving up.
    pub states: usize,
}

#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
struct Alt {
    pos: u32,
    neg: u32,
    next: Vec<NodeId>,
    pend: Vec<NodeId>,
}

fn union_sorted(a: &[NodeId], b: &[NodeId]) -> Vec<NodeId> {
    let mut v = Vec::with_capacity(a.len() + b.len());
    v.extend_from_slice(a);
    v.extend_from_slice(b);
    v.sort_unstable();
    v.dedup();
    v
}

fn subset(a: &[NodeId], b: &[NodeId]) -> bool {
    a.iter().all(|x| b.binary_search(x).is_ok())
}

/// Whether alternative `a` makes `b` useless: weaker letter condition, fewer
/// obligations, fewer postponed eventualities.
fn dominates(a: &Alt, b: &Alt) -> bool {
    a.pos & !b.pos == 0
        && a.neg & !b.neg == 0
        && subset(&a.next, &b.next)
        && subset(&a.pend, &b.pend)
}

fn prune(mut alts: Vec<Alt>) -> Vec<Alt> {
    alts.retain(|a| a.pos & a.neg == 0);
    alts.sort_by(|a, b| {
        (a.next.len() + a.pend.len() + (a.pos | a.neg).count_ones() as usize)
            .cmp(&(b.next.len() + b.pend.len() + (b.pos | b.neg).count_ones() as usize))
    });
    alts.dedup();
    let mut kept: Vec<Alt> = Vec::new();
    for a in alts {
        if !kept.iter().any(|k| dominates(k, &a)) {
            kept.push(a);
        }
    }
    kept
}

fn product(xs: &[Alt], ys: &[Alt]) -> Vec<Alt> {
    let mut out = Vec::with_capacity(xs.len() * ys.len());
    for x in xs {
        for y in ys {
            out.push(Alt {
                pos: x.pos | y.pos,
                neg: x.neg | y.neg,
                next: union_sorted(&x.next, &y.next),
                pend: union_sorted(&x.pend, &y.pend),
            });
        }
    }
    prune(out)
}

struct Expander<'a> {
    store: &'a Store,
    memo: HashMap<NodeId, Vec<Alt>>,
}

impl Expander<'_> {
    /// The obligations `X a` puts on the next state: `a` itself, or its
    /// conjuncts.
    fn obligation(&self, a: NodeId) -> Vec<NodeId> {
        match self.store.node(a) {
            Node::True => vec![],
            Node::And(xs) => xs.clone(),
            _ => vec![a],
        }
    }

    fn postpone(&self, id: NodeId, eventuality: bool) -> Alt {
        Alt {
            next: vec![id],
            pend: if eventuality { vec![id] } else { vec![] },
            ..Alt::default()
        }
    }

    fn expand(&mut self, id: NodeId) -> Vec<Alt> {
        if let Some(a) = self.memo.get(&id) {
            return a.clone();
        }
        let alts = match self.store.node(id).clone() {
            Node::True => vec![Alt::default()],
            Node::False => vec![],
            Node::Lit { ap, positive } => vec![Alt {
                pos: if positive { 1 << ap } else { 0 },
                neg: if positive { 0 } else { 1 << ap },
                ..Alt::default()
            }],
            Node::And(xs) => {
                let mut acc = vec![Alt::default()];
                for x in xs {
                    let e = self.expand(x);
                    acc = product(&acc, &e);
                }
                acc
            }
            Node::Or(xs) => {
                let mut acc = Vec::new();
                for x in xs {
                    acc.extend(self.expand(x));
                }
                prune(acc)
            }
            Node::Next(a) => {
                if a == Store::FALSE {
                    vec![]
                } else {
                    vec![Alt {
                        next: self.obligation(a),
                        ..Alt::default()
                    }]
                }
            }
            Node::Finally(a) => {
                let mut v = self.expand(a);
                v.push(self.postpone(id, true));
                prune(v)
            }
            Node::Globally(a) => {
                let e = self.expand(a);
                product(&e, &[self.postpone(id, false)])
            }
            Node::Until(a, b) | Node::WeakUntil(a, b) => {
                let strong = matches!(self.store.node(id), Node::Until(..));
                let mut v = self.expand(b);
                let ea = self.expand(a);
                v.extend(product(&ea, &[self.postpone(id, strong)]));
                prune(v)
            }
            Node::Release(a, b) | Node::StrongRelease(a, b) => {
                let strong = matches!(self.store.node(id), Node::StrongRelease(..));
                let mut ea = self.expand(a);
                ea.push(self.postpone(id, strong));
                let eb = self.expand(b);
                product(&eb, &prune(ea))
            }
        };
        self.memo.insert(id, alts.clone());
        alts
    }
}

/// Builds the Büchi automaton of `root` (letters over `store.aps`), giving up
/// beyond `limit` states.
pub fn build(store: &Store, root: NodeId, limit: usize) -> Result<Tba, TooLarge> {
    let n_letters = 1usize << store.aps.len();
    let eventualities: Vec<NodeId> = store
        .reachable(root)
        .into_iter()
        .filter(|&x| {
            matches!(
                store.node(x),
                Node::Finally(_) | Node::Until(..) | Node::StrongRelease(..)
            )
        })
        .collect();
    let k = eventualities.len();
    if k > 63 {
        return Err(TooLarge { states: 0 });
    }
    let full: u64 = (1u64 << k) - 1;
    let ev_bit: HashMap<NodeId, u64> = eventualities
        .iter()
        .enumerate()
        .map(|(i, &e)| (e, 1u64 << i))
        .collect();
    let mut ex = Expander {
        store,
        memo: HashMap::new(),
    };

    // Generalised automaton: states are sets of formulas.
    let initial_set = ex.obligation(root);
    let mut sets: Vec<Vec<NodeId>> = vec![initial_set.clone()];
    let mut set_id: HashMap<Vec<NodeId>, u32> = HashMap::from([(initial_set, 0)]);
    // tgba[s][letter] = list of (target set, acceptance mask).
    let mut tgba: Vec<Vec<Vec<(u32, u64)>>> = Vec::new();
    let mut s = 0;
    while s < sets.len() {
        let mut alts = vec![Alt::default()];
        for &f in &sets[s].clone() {
            let e = ex.expand(f);
            alts = product(&alts, &e);
        }
        let mut per_letter = Vec::with_capacity(n_letters);
        for letter in 0..n_letters as u32 {
            let mut matching: Vec<Alt> = alts
                .iter()
                .filter(|a| a.pos & !letter == 0 && a.neg & letter == 0)
                .map(|a| Alt {
                    pos: 0,
                    neg: 0,
                    next: a.next.clone(),
                    pend: a.pend.clone(),
                })
                .collect();
            matching = prune(matching);
            let mut succ = Vec::with_capacity(matching.len());
            for a in matching {
                let id = match set_id.get(&a.next) {
                    Some(&id) => id,
                    None => {
                        let id = sets.len() as u32;
                        if sets.len() >= limit {
                            return Err(TooLarge { states: sets.len() });
                        }
                        sets.push(a.next.clone());
                        set_id.insert(a.next.clone(), id);
                        id
                    }
                };
                let pend: u64 = a.pend.iter().map(|e| ev_bit[e]).fold(0, |x, y| x | y);
                succ.push((id, full & !pend));
            }
            per_letter.push(succ);
        }
        tgba.push(per_letter);
        s += 1;
    }

    // Degeneralise: state (set, level).
    let mut states: Vec<(u32, usize)> = vec![(0, 0)];
    let mut state_id: HashMap<(u32, usize), u32> = HashMap::from([((0, 0), 0)]);
    let mut edges: Vec<Vec<(u32, bool)>> = Vec::new();
    let mut q = 0;
    while q < states.len() {
        let (set, level) = states[q];
        for letter_edges in &tgba[set as usize] {
            let mut out: Vec<(u32, bool)> = Vec::new();
            for &(t, mask) in letter_edges {
                let mut l = level;
                while l < k && mask >> l & 1 == 1 {
                    l += 1;
                }
                let accepting = l == k;
                if accepting {
                    l = 0;
                    while l < k && mask >> l & 1 == 1 {
                        l += 1;
                    }
                    if l == k {
                        l = 0;
                    }
                }
                let id = match state_id.get(&(t, l)) {
                    Some(&id) => id,
                    None => {
                        if states.len() >= limit {
                            return Err(TooLarge {
                                states: states.len(),
                            });
                        }
                        let id = states.len() as u32;
                        states.push((t, l));
                        state_id.insert((t, l), id);
                        id
                    }
                };
                out.push((id, accepting));
            }
            // Keep the accepting copy of a duplicated edge.
            out.sort_by_key(|&(t, acc)| (t, !acc));
            out.dedup_by_key(|e| e.0);
            edges.push(out);
        }
        q += 1;
    }
    let tba = Tba {
        n_states: states.len(),
        initial: 0,
        n_letters,
        edges,
    };
    Ok(prune_empty(&tba))
}

/// Removes the states from which no accepting cycle is reachable. The result
/// may have zero states reachable other than an initial state with no
/// successors (empty language).
pub fn prune_empty(tba: &Tba) -> Tba {
    let n = tba.n_states;
    let l = tba.n_letters;
    let succ: Vec<Vec<u32>> = (0..n)
        .map(|q| {
            let mut v: Vec<u32> = (0..l)
                .flat_map(|a| tba.edges[q * l + a].iter().map(|e| e.0))
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    let comp = crate::util::scc::components(&succ);
    let n_comp = comp.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut accepting = vec![false; n_comp];
    for q in 0..n {
        for a in 0..l {
            for &(t, acc) in &tba.edges[q * l + a] {
                if acc && comp[t as usize] == comp[q] {
                    accepting[comp[q] as usize] = true;
                }
            }
        }
    }
    // Components are numbered so that successors come first.
    let mut useful_comp = accepting.clone();
    let mut by_comp: Vec<Vec<usize>> = vec![Vec::new(); n_comp];
    for q in 0..n {
        by_comp[comp[q] as usize].push(q);
    }
    for c in 0..n_comp {
        if useful_comp[c] {
            continue;
        }
        useful_comp[c] = by_comp[c].iter().any(|&q| {
            succ[q]
                .iter()
                .any(|&t| comp[t as usize] as usize != c && useful_comp[comp[t as usize] as usize])
        });
    }
    let useful = |q: usize| useful_comp[comp[q] as usize];
    // Renumber the useful states reachable from the initial one.
    let mut new_id = vec![u32::MAX; n];
    let mut order = vec![tba.initial as usize];
    new_id[tba.initial as usize] = 0;
    let mut i = 0;
    while i < order.len() {
        let q = order[i];
        for &t in &succ[q] {
            if useful(t as usize) && new_id[t as usize] == u32::MAX {
                new_id[t as usize] = order.len() as u32;
                order.push(t as usize);
            }
        }
        i += 1;
    }
    let mut edges = Vec::with_capacity(order.len() * l);
    for &q in &order {
        for a in 0..l {
            let e: Vec<(u32, bool)> = if useful(q) {
                tba.edges[q * l + a]
                    .iter()
                    .filter(|e| useful(e.0 as usize))
                    .map(|&(t, acc)| (new_id[t as usize], acc))
                    .collect()
            } else {
                vec![]
            };
            edges.push(e);
        }
    }
    Tba {
        n_states: order.len(),
        initial: 0,
        n_letters: l,
        edges,
    }
}

/// Direct-simulation reduction (Etessami and Holzmann, *Optimizing Büchi
/// automata*, CONCUR 2000; Somenzi and Bloem 2000): `q'` simulates `q` when
/// every transition of `q` is matched by one of `q'` on the same letter, at
/// least as accepting, to a state simulating the target. Mutually similar
/// states are merged, and transitions to a state simulated by a sibling
/// transition (same letter, at least as accepting) are dropped; both
/// preserve the language and reduce the nondeterminism Safra–Piterman pays
/// for. Cost: `O(n^2 · letters · edges)` per refinement round.
pub fn reduce(tba: &Tba) -> Tba {
    reduce_with(tba, simulation(tba))
}

/// The direct simulation relation: `sim[q * n + r]` when `r` simulates `q`.
pub fn simulation(tba: &Tba) -> Vec<bool> {
    let n = tba.n_states;
    let l = tba.n_letters;
    let mut sim = vec![true; n * n];
    loop {
        let mut changed = false;
        for q in 0..n {
            for r in 0..n {
                if q == r || !sim[q * n + r] {
                    continue;
                }
                let ok = (0..l).all(|a| {
                    tba.edges[q * l + a].iter().all(|&(t, acc)| {
                        tba.edges[r * l + a]
                            .iter()
                            .any(|&(u, acc2)| (acc2 || !acc) && sim[t as usize * n + u as usize])
                    })
                });
                if !ok {
                    sim[q * n + r] = false;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    sim
}

fn reduce_with(tba: &Tba, sim: Vec<bool>) -> Tba {
    let n = tba.n_states;
    let l = tba.n_letters;
    // Classes of mutual simulation.
    let mut class = vec![u32::MAX; n];
    let mut reps: Vec<usize> = Vec::new();
    for q in 0..n {
        if class[q] != u32::MAX {
            continue;
        }
        class[q] = reps.len() as u32;
        for r in q + 1..n {
            if class[r] == u32::MAX && sim[q * n + r] && sim[r * n + q] {
                class[r] = reps.len() as u32;
            }
        }
        reps.push(q);
    }
    let k = reps.len();
    let csim = |c: u32, d: u32| sim[reps[c as usize] * n + reps[d as usize]];
    let mut edges: Vec<Vec<(u32, bool)>> = vec![Vec::new(); k * l];
    for q in 0..n {
        for a in 0..l {
            let c = class[q] as usize;
            for &(t, acc) in &tba.edges[q * l + a] {
                edges[c * l + a].push((class[t as usize], acc));
            }
        }
    }
    for e in edges.iter_mut() {
        e.sort_by_key(|&(t, acc)| (t, !acc));
        e.dedup_by_key(|x| x.0);
        let all = e.clone();
        e.retain(|&(t, acc)| {
            !all.iter()
                .any(|&(u, acc2)| u != t && (acc2 || !acc) && csim(t, u))
        });
    }
    prune_empty(&Tba {
        n_states: k,
        initial: class[tba.initial as usize],
        n_letters: l,
        edges,
    })
}
