//! How likely a run is to meet each node of a controller: the numbers the
//! drawing and the table order nodes by, and the share of runs that leave a
//! drawn part. For display, never a bound on φ.
//!
//! The controller runs on the model alone: the Markov chain over reachable
//! pairs `(s, n)` (model state, node), `P((s,n) → (s',n')) = Σ_a act(n)(a) ·
//! T(s'|s,a) · Σ_{z: η(n,a,z)=n'} O(z|s',a)`. The automaton plays no part (a
//! controller never reads it), so this chain is the projection of the one
//! [`crate::chain`] evaluates, and usually much smaller.
//!
//! **What [`Occupation::reach`] is.** For node `n`, the probability that a
//! run ever visits `n` when `n` can be entered at most once per run, which is
//! exact in two cases, flagged by [`Occupation::exact`]: `n` lies on no cycle
//! through another node (the DAG-like part of a plan's controller: a run
//! enters it once, and stays for a while when it loops on itself), or `n`
//! occurs only in bottom SCCs of the chain (the recurrent part: a run that
//! settles in such an SCC visits all of it). Otherwise it is the union bound
//! `min(1, expected entries into n)`, an upper bound on that probability. It
//! comes from one pass: the expected visits of the transient states (the
//! chain's SCCs in topological order, each swept with Gauss–Seidel mass
//! pushing until the mass still inside is below `epsilon` of what entered,
//! capped by [`OccupationConfig::max_work`]: mass left over is reported as
//! [`Occupation::unresolved`]), counting entries into each node, and the
//! probability of settling in each bottom SCC.
//!
//! **The cut.** [`Occupation::visit_probability`] is the probability that a
//! run ever visits one of a set of nodes (the hidden ones of a drawing): the
//! same pass with those nodes' states made absorbing, exact up to the
//! iteration's tolerance, since a run is absorbed at most once.
//!
//! Cost: building is `O(pairs · |act| · successors · observations)`, each
//! pass `O(edges)` per sweep; the size is checked while exploring (over
//! [`OccupationConfig::max_states`] is an error, and the callers fall back to
//! breadth-first order).
//!
//! *Alternatives rejected*: the exact probability of visiting every node (one
//! reachability problem per node: quadratic on a 30,000-node controller);
//! expected visits alone (infinite on the recurrent part, which is what a
//! controller for `G F b` is about); the most probable path to a node (cheap,
//! but a node reached by many paths looks improbable).

use std::collections::{HashMap, HashSet};

use super::{Controller, ControllerError};
use crate::model::Pomdp;
use crate::util::intern::{Budget, Exceeded, Interner};
use crate::util::scc::{strongly_connected_components, Digraph};

/// Limits of the computation.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupationConfig {
    /// Refuse chains with more `(state, node)` pairs (default 2,000,000).
    pub max_states: usize,
    /// Refuse chains whose estimated memory exceeds this (default 512 MiB:
    /// a page's tab has less room than a process).
    pub max_bytes: u64,
    /// The most edge visits of one pass (default `5·10⁸`); beyond it every
    /// remaining SCC gets one sweep and the mass left inside is unresolved.
    pub max_work: u64,
    /// A transient SCC is swept until the mass inside is below this share of
    /// the mass that entered it (default `1e-12`).
    pub epsilon: f64,
}

impl Default for OccupationConfig {
    fn default() -> OccupationConfig {
        OccupationConfig {
            max_states: 2_000_000,
            max_bytes: 1 << 29,
            max_work: 500_000_000,
            epsilon: 1e-12,
        }
    }
}

/// Why the occupation was not computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OccupationError {
    /// The controller is malformed or not for this model.
    #[error("controller: {0}")]
    Controller(#[from] ControllerError),
    /// The chain over model states and nodes is over a limit.
    #[error("the chain over model states and controller nodes needs {0}")]
    TooLarge(#[from] Exceeded),
}

/// The chain over `(model state, node)` pairs, in compressed sparse rows.
#[derive(Clone, Debug)]
struct PairChain {
    node: Vec<u32>,
    offsets: Vec<usize>,
    targets: Vec<u32>,
    probs: Vec<f64>,
    initial: Vec<(u32, f64)>,
    /// Whether each pair lies in a bottom SCC, and which one.
    bottom: Vec<u32>,
    n_bottom: usize,
    /// The `(node, action, observation)` moves with positive probability.
    used: Vec<(u32, u32, u32)>,
}

const NOT_BOTTOM: u32 = u32::MAX;

/// Bytes one pair costs, conservatively: its index entry and key, its node,
/// row offset, bottom number and the passes' per-pair vectors.
const BYTES_PER_PAIR: u64 = 120;
/// Bytes one edge costs (target, probability, and its copy in the SCC graph).
const BYTES_PER_EDGE: u64 = 24;

impl PairChain {
    fn n(&self) -> usize {
        self.node.len()
    }

    fn row(&self, s: usize) -> (&[u32], &[f64]) {
        let r = self.offsets[s]..self.offsets[s + 1];
        (&self.targets[r.clone()], &self.probs[r])
    }

    fn digraph(&self) -> Digraph {
        Digraph {
            offsets: self.offsets.clone(),
            targets: self.targets.clone(),
        }
    }
}

/// How likely a run is to meet each node (see the module doc).
#[derive(Clone, Debug)]
pub struct Occupation {
    /// Per node of the controller: the probability of ever visiting it, or
    /// an upper bound on it where `exact` is false; 0 for nodes a run never
    /// meets.
    pub reach: Vec<f64>,
    /// Whether `reach[n]` is the probability itself.
    pub exact: Vec<bool>,
    /// The `(node, action, observation)` moves with positive probability,
    /// sorted.
    pub used: Vec<(u32, u32, u32)>,
    /// Pairs `(state, node)` of the chain.
    pub pairs: usize,
    /// Probability mass the pass left unresolved (at most about `epsilon`
    /// unless the work cap bit).
    pub unresolved: f64,
    chain: PairChain,
    config: OccupationConfig,
}

/// What one pass of mass pushing found.
struct Flow {
    /// Mass absorbed at each pair, entering from another node or at the start.
    absorbed_new: Vec<f64>,
    /// Mass absorbed at each pair, entering from the same node.
    absorbed_same: Vec<f64>,
    /// Expected entries into each node at non-absorbing pairs.
    entries: Vec<f64>,
    unresolved: f64,
}

/// Explores the pair chain of `c` on `model`.
fn build(
    c: &Controller,
    model: &Pomdp,
    limits: &OccupationConfig,
) -> Result<PairChain, OccupationError> {
    c.validate()?;
    if c.n_actions != model.n_actions() || c.n_observations != model.n_observations() {
        return Err(ControllerError::WrongShape {
            what: "the controller's actions × observations".into(),
            given: c.n_actions * c.n_observations,
            expected: model.n_actions() * model.n_observations(),
        }
        .into());
    }
    let n_o = c.n_observations;
    let mut pairs: Interner<(u32, u32)> = Interner::new(
        Budget {
            max_items: limits.max_states,
            max_bytes: limits.max_bytes,
        },
        BYTES_PER_PAIR,
    );
    let mut initial: Vec<(u32, f64)> = Vec::new();
    for &(s, p) in &model.initial {
        initial.push((pairs.intern((s, c.initial))?, p));
    }
    let mut offsets = vec![0usize];
    let mut targets: Vec<u32> = Vec::new();
    let mut probs: Vec<f64> = Vec::new();
    let mut row: Vec<(u32, f64)> = Vec::new();
    let mut used: HashSet<(u32, u32, u32)> = HashSet::new();
    let mut next = 0;
    while next < pairs.len() {
        let (s, n) = pairs.keys()[next];
        next += 1;
        row.clear();
        let node = &c.nodes[n as usize];
        for &(a, pa) in &node.act {
            let obs = &model.observation_probs[a as usize];
            for (s2, pt) in model.transitions[a as usize].row(s as usize).iter() {
                for (z, po) in obs.row(s2 as usize).iter() {
                    let n2 = node.next[a as usize * n_o + z as usize];
                    used.insert((n, a, z));
                    let t = pairs.intern((s2, n2))?;
                    row.push((t, pa * pt * po));
                }
            }
        }
        row.sort_unstable_by_key(|e| e.0);
        for &(t, p) in &row {
            if targets.len() > *offsets.last().expect("offsets") && targets.last() == Some(&t) {
                *probs.last_mut().expect("an entry") += p;
            } else {
                targets.push(t);
                probs.push(p);
            }
        }
        offsets.push(targets.len());
        pairs.charge(BYTES_PER_EDGE * (targets.len() - offsets[offsets.len() - 2]) as u64)?;
    }
    let node: Vec<u32> = pairs.keys().iter().map(|p| p.1).collect();
    drop(pairs);
    let mut used: Vec<(u32, u32, u32)> = used.into_iter().collect();
    used.sort_unstable();
    let mut chain = PairChain {
        node,
        offsets,
        targets,
        probs,
        initial,
        bottom: Vec::new(),
        n_bottom: 0,
        used,
    };
    // Bottom SCCs: components no edge leaves.
    let g = chain.digraph();
    let sccs = strongly_connected_components(&g, &vec![true; chain.n()]);
    let mut leaves = vec![false; sccs.count];
    for s in 0..chain.n() {
        let k = sccs.component[s];
        if g.successors(s)
            .iter()
            .any(|&t| sccs.component[t as usize] != k)
        {
            leaves[k as usize] = true;
        }
    }
    let mut number = vec![NOT_BOTTOM; sccs.count];
    let mut n_bottom = 0u32;
    chain.bottom = (0..chain.n())
        .map(|s| {
            let k = sccs.component[s] as usize;
            if leaves[k] {
                return NOT_BOTTOM;
            }
            if number[k] == NOT_BOTTOM {
                number[k] = n_bottom;
                n_bottom += 1;
            }
            number[k]
        })
        .collect();
    chain.n_bottom = n_bottom as usize;
    Ok(chain)
}

/// Pushes the initial mass through the pairs that are not `absorb`ing (they
/// must all be transient: `absorb` contains every bottom pair).
fn flow(chain: &PairChain, absorb: &[bool], n_nodes: usize, config: &OccupationConfig) -> Flow {
    let n = chain.n();
    let include: Vec<bool> = absorb.iter().map(|&a| !a).collect();
    let sccs = strongly_connected_components(&chain.digraph(), &include);
    // Pairs grouped by component, sources (high indices) first.
    let mut start = vec![0usize; sccs.count + 1];
    for (s, _) in include.iter().enumerate().filter(|x| *x.1) {
        start[sccs.count - sccs.component[s] as usize] += 1;
    }
    for k in 0..sccs.count {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; start[sccs.count]];
    for (s, _) in include.iter().enumerate().filter(|x| *x.1) {
        let k = sccs.count - 1 - sccs.component[s] as usize;
        order[fill[k]] = s as u32;
        fill[k] += 1;
    }
    let mut out = Flow {
        absorbed_new: vec![0.0; n],
        absorbed_same: vec![0.0; n],
        entries: vec![0.0; n_nodes],
        unresolved: 0.0,
    };
    let mut mass = vec![0.0f64; n];
    for &(s, p) in &chain.initial {
        let s = s as usize;
        if absorb[s] {
            out.absorbed_new[s] += p;
        } else {
            mass[s] += p;
            out.entries[chain.node[s] as usize] += p;
        }
    }
    let mut work = 0u64;
    for k in 0..sccs.count {
        let members = &order[start[k]..start[k + 1]];
        let inflow: f64 = members.iter().map(|&s| mass[s as usize]).sum();
        if inflow == 0.0 {
            continue;
        }
        loop {
            for &s in members {
                let s = s as usize;
                let m = std::mem::take(&mut mass[s]);
                if m == 0.0 {
                    continue;
                }
                let from = chain.node[s];
                let (targets, probs) = chain.row(s);
                work += targets.len() as u64;
                for (&t, &p) in targets.iter().zip(probs) {
                    let t = t as usize;
                    let q = m * p;
                    let same = chain.node[t] == from;
                    if absorb[t] {
                        if same {
                            out.absorbed_same[t] += q;
                        } else {
                            out.absorbed_new[t] += q;
                        }
                    } else {
                        if !same {
                            out.entries[chain.node[t] as usize] += q;
                        }
                        mass[t] += q;
                    }
                }
            }
            let inside: f64 = members.iter().map(|&s| mass[s as usize]).sum();
            if inside <= config.epsilon * inflow || work > config.max_work {
                out.unresolved += inside;
                for &s in members {
                    mass[s as usize] = 0.0;
                }
                break;
            }
        }
    }
    out
}

/// How likely a run of `c` on `model` is to meet each node.
pub fn occupation(
    c: &Controller,
    model: &Pomdp,
    config: &OccupationConfig,
) -> Result<Occupation, OccupationError> {
    let chain = build(c, model, config)?;
    let n_nodes = c.nodes.len();
    let absorb: Vec<bool> = chain.bottom.iter().map(|&b| b != NOT_BOTTOM).collect();
    let f = flow(&chain, &absorb, n_nodes, config);
    // Settling in each bottom SCC, and the nodes each one visits.
    let mut settle = vec![0.0f64; chain.n_bottom];
    let mut same: HashMap<(u32, u32), f64> = HashMap::new();
    for s in 0..chain.n() {
        let b = chain.bottom[s];
        if b != NOT_BOTTOM {
            settle[b as usize] += f.absorbed_new[s] + f.absorbed_same[s];
            if f.absorbed_same[s] > 0.0 {
                *same.entry((b, chain.node[s])).or_default() += f.absorbed_same[s];
            }
        }
    }
    let mut in_bottom: Vec<(u32, u32)> = (0..chain.n())
        .filter(|&s| chain.bottom[s] != NOT_BOTTOM)
        .map(|s| (chain.bottom[s], chain.node[s]))
        .collect();
    in_bottom.sort_unstable();
    in_bottom.dedup();
    let mut reach = f.entries.clone();
    for &(b, n) in &in_bottom {
        let already = same.get(&(b, n)).copied().unwrap_or(0.0);
        reach[n as usize] += (settle[b as usize] - already).max(0.0);
    }
    for r in &mut reach {
        *r = r.min(1.0);
    }
    // Exactness: no cycle through another node, or only in bottom SCCs.
    let mut node_edges: Vec<Vec<u32>> = vec![Vec::new(); n_nodes];
    let mut transient = vec![false; n_nodes];
    let mut met = vec![false; n_nodes];
    for s in 0..chain.n() {
        let n = chain.node[s];
        met[n as usize] = true;
        if chain.bottom[s] == NOT_BOTTOM {
            transient[n as usize] = true;
        }
        for &t in chain.row(s).0 {
            let m = chain.node[t as usize];
            if m != n {
                node_edges[n as usize].push(m);
            }
        }
    }
    let mut offsets = vec![0usize];
    let mut targets = Vec::new();
    for e in &mut node_edges {
        e.sort_unstable();
        e.dedup();
        targets.extend_from_slice(e);
        offsets.push(targets.len());
    }
    let node_graph = Digraph { offsets, targets };
    let node_sccs = strongly_connected_components(&node_graph, &met);
    let mut size = vec![0usize; node_sccs.count];
    for n in 0..n_nodes {
        if met[n] {
            size[node_sccs.component[n] as usize] += 1;
        }
    }
    let exact: Vec<bool> = (0..n_nodes)
        .map(|n| !met[n] || !transient[n] || size[node_sccs.component[n] as usize] == 1)
        .collect();
    Ok(Occupation {
        reach,
        exact,
        used: chain.used.clone(),
        pairs: chain.n(),
        unresolved: f.unresolved,
        chain,
        config: config.clone(),
    })
}

impl Occupation {
    /// The probability that a run ever visits a node `n` with `set[n]`
    /// (up to the pass's tolerance).
    pub fn visit_probability(&self, set: &[bool]) -> f64 {
        let chain = &self.chain;
        let hidden = |s: usize| set.get(chain.node[s] as usize).copied().unwrap_or(false);
        let absorb: Vec<bool> = (0..chain.n())
            .map(|s| chain.bottom[s] != NOT_BOTTOM || hidden(s))
            .collect();
        let f = flow(chain, &absorb, set.len(), &self.config);
        let mut bottom_hidden = vec![false; chain.n_bottom];
        for s in 0..chain.n() {
            if chain.bottom[s] != NOT_BOTTOM && hidden(s) {
                bottom_hidden[chain.bottom[s] as usize] = true;
            }
        }
        let p: f64 = (0..chain.n())
            .filter(|&s| {
                hidden(s)
                    || (chain.bottom[s] != NOT_BOTTOM && bottom_hidden[chain.bottom[s] as usize])
            })
            .map(|s| f.absorbed_new[s] + f.absorbed_same[s])
            .sum();
        p.min(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Node;
    use crate::model::SparseMatrix;
    use rand::{Rng, SeedableRng};

    /// A POMDP from per-action transition and observation rows.
    fn pomdp(t: Vec<Vec<Vec<(u32, f64)>>>, o: Vec<Vec<Vec<(u32, f64)>>>, n_o: usize) -> Pomdp {
        let n_s = t[0].len();
        let n_a = t.len();
        Pomdp {
            states: (0..n_s).map(|s| format!("s{s}")).collect(),
            actions: (0..n_a).map(|a| format!("a{a}")).collect(),
            observations: (0..n_o).map(|z| format!("o{z}")).collect(),
            discount: 1.0,
            transitions: t
                .into_iter()
                .map(|m| SparseMatrix::from_rows(n_s, m))
                .collect(),
            observation_probs: o
                .into_iter()
                .map(|m| SparseMatrix::from_rows(n_o, m))
                .collect(),
            rewards: vec![vec![0.0; n_s]; n_a],
            initial: vec![(0, 1.0)],
            ..Pomdp::default()
        }
    }

    fn node(a: u32, next: Vec<u32>) -> Node {
        Node {
            act: vec![(a, 1.0)],
            next,
        }
    }

    /// The probability of ever visiting a node of `set`: the linear system
    /// on the pairs that can reach it, by dense Gaussian elimination.
    fn brute_force(chain: &PairChain, set: &[bool]) -> f64 {
        let n = chain.n();
        let target: Vec<bool> = (0..n).map(|s| set[chain.node[s] as usize]).collect();
        // Pairs that can reach a target pair.
        let mut can = target.clone();
        loop {
            let mut changed = false;
            for s in 0..n {
                if !can[s] && chain.row(s).0.iter().any(|&t| can[t as usize]) {
                    can[s] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let unknown: Vec<usize> = (0..n).filter(|&s| can[s] && !target[s]).collect();
        let mut col = vec![usize::MAX; n];
        for (i, &s) in unknown.iter().enumerate() {
            col[s] = i;
        }
        let u = unknown.len();
        let mut a = vec![vec![0.0f64; u + 1]; u];
        for (i, &s) in unknown.iter().enumerate() {
            a[i][i] += 1.0;
            let (ts, ps) = chain.row(s);
            for (&t, &p) in ts.iter().zip(ps) {
                let t = t as usize;
                if target[t] {
                    a[i][u] += p;
                } else if col[t] != usize::MAX {
                    a[i][col[t]] -= p;
                }
            }
        }
        for k in 0..u {
            let piv = (k..u)
                .max_by(|&x, &y| a[x][k].abs().total_cmp(&a[y][k].abs()))
                .unwrap();
            a.swap(k, piv);
            let d = a[k][k];
            for x in a[k].iter_mut() {
                *x /= d;
            }
            let row = a[k].clone();
            for (r, other) in a.iter_mut().enumerate() {
                if r != k && other[k] != 0.0 {
                    let f = other[k];
                    for (x, &y) in other.iter_mut().zip(&row) {
                        *x -= f * y;
                    }
                }
            }
        }
        let value = |s: usize| {
            if target[s] {
                1.0
            } else if col[s] != usize::MAX {
                a[col[s]][u]
            } else {
                0.0
            }
        };
        chain
            .initial
            .iter()
            .map(|&(s, p)| p * value(s as usize))
            .sum()
    }

    #[test]
    fn a_fork_is_visited_by_halves_and_a_loop_is_bounded_from_above() {
        // s0 →a s1 (o1) or s2 (o2), each half; s1, s2 stay, seen as o1, o2.
        let m = pomdp(
            vec![vec![
                vec![(1, 0.5), (2, 0.5)],
                vec![(1, 1.0)],
                vec![(2, 1.0)],
            ]],
            vec![vec![vec![(0, 1.0)], vec![(1, 1.0)], vec![(2, 1.0)]]],
            3,
        );
        let c = Controller {
            initial: 0,
            nodes: vec![
                node(0, vec![0, 1, 2]),
                node(0, vec![1, 1, 1]),
                node(0, vec![2, 2, 2]),
            ],
            n_actions: 1,
            n_observations: 3,
        };
        let occ = occupation(&c, &m, &OccupationConfig::default()).unwrap();
        assert_eq!(occ.reach, vec![1.0, 0.5, 0.5]);
        assert_eq!(occ.exact, vec![true, true, true]);
        assert_eq!(occ.used, vec![(0, 0, 1), (0, 0, 2), (1, 0, 1), (2, 0, 2)]);
        assert!((occ.visit_probability(&[false, true, false]) - 0.5).abs() < 1e-12);
        assert!((occ.visit_probability(&[false, true, true]) - 1.0).abs() < 1e-12);

        // s0 →a s0 (o0) or the end (o1), each half. Nodes 0 ↔ 1 on o0, node 2
        // at the end: node 1 is visited with probability 1/2, but entered
        // 1/2 + 1/8 + … = 2/3 times on average.
        let m = pomdp(
            vec![vec![vec![(0, 0.5), (1, 0.5)], vec![(1, 1.0)]]],
            vec![vec![vec![(0, 1.0)], vec![(1, 1.0)]]],
            2,
        );
        let c = Controller {
            initial: 0,
            nodes: vec![
                node(0, vec![1, 2]),
                node(0, vec![0, 2]),
                node(0, vec![2, 2]),
            ],
            n_actions: 1,
            n_observations: 2,
        };
        let occ = occupation(&c, &m, &OccupationConfig::default()).unwrap();
        assert!((occ.reach[1] - 2.0 / 3.0).abs() < 1e-9, "{:?}", occ.reach);
        assert_eq!(occ.exact, vec![false, false, true]);
        assert!((occ.reach[2] - 1.0).abs() < 1e-9);
        assert!((occ.visit_probability(&[false, true, false]) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn reach_is_the_visit_probability_where_exact_and_above_it_elsewhere() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(11);
        let mut exact_seen = 0;
        let mut bounds_seen = 0;
        for round in 0..120 {
            let (n_s, n_a, n_o) = (
                rng.random_range(1..6),
                rng.random_range(1..3),
                rng.random_range(1..4),
            );
            let dist = |n: usize, rng: &mut rand::rngs::SmallRng| {
                let k = rng.random_range(1..=n.min(3));
                let mut e: Vec<(u32, f64)> = (0..k)
                    .map(|_| (rng.random_range(0..n) as u32, rng.random_range(0.1..1.0)))
                    .collect();
                e.sort_by_key(|x| x.0);
                e.dedup_by_key(|x| x.0);
                let sum: f64 = e.iter().map(|x| x.1).sum();
                e.iter().map(|&(i, p)| (i, p / sum)).collect::<Vec<_>>()
            };
            let t = (0..n_a)
                .map(|_| (0..n_s).map(|_| dist(n_s, &mut rng)).collect())
                .collect();
            let o = (0..n_a)
                .map(|_| (0..n_s).map(|_| dist(n_o, &mut rng)).collect())
                .collect();
            let m = pomdp(t, o, n_o);
            let n_nodes = rng.random_range(1..8);
            let nodes = (0..n_nodes)
                .map(|_| {
                    let act = if n_a > 1 && rng.random_bool(0.3) {
                        vec![(0, 0.5), (1, 0.5)]
                    } else {
                        vec![(rng.random_range(0..n_a) as u32, 1.0)]
                    };
                    let next = (0..n_a * n_o)
                        .map(|_| rng.random_range(0..n_nodes) as u32)
                        .collect();
                    Node { act, next }
                })
                .collect();
            let c = Controller {
                initial: 0,
                nodes,
                n_actions: n_a,
                n_observations: n_o,
            };
            let occ = occupation(&c, &m, &OccupationConfig::default()).unwrap();
            for n in 0..n_nodes {
                let mut set = vec![false; n_nodes];
                set[n] = true;
                let truth = brute_force(&occ.chain, &set);
                if occ.exact[n] {
                    exact_seen += 1;
                    assert!(
                        (occ.reach[n] - truth).abs() < 1e-7,
                        "round {round} node {n}: {} vs {truth}",
                        occ.reach[n]
                    );
                } else {
                    bounds_seen += 1;
                    assert!(occ.reach[n] >= truth - 1e-7, "round {round} node {n}");
                }
                assert!(
                    (occ.visit_probability(&set) - truth).abs() < 1e-7,
                    "round {round} node {n}: cut {} vs {truth}",
                    occ.visit_probability(&set)
                );
            }
            let set: Vec<bool> = (0..n_nodes).map(|_| rng.random_bool(0.4)).collect();
            let truth = brute_force(&occ.chain, &set);
            assert!(
                (occ.visit_probability(&set) - truth).abs() < 1e-7,
                "round {round}"
            );
        }
        assert!(
            exact_seen > 100 && bounds_seen > 20,
            "{exact_seen} {bounds_seen}"
        );
    }
}
