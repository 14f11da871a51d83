//! Merging a controller's equivalent nodes: the smallest controller that
//! behaves like the given one on every run, by partition refinement.
//!
//! Two nodes are *equivalent* when they play the same action distribution
//! and, for every played action and every observation, move to equivalent
//! nodes. Equivalence is the coarsest such partition (a bisimulation of the
//! controller read as a deterministic automaton over the letters
//! `(action, observation)` whose outputs are the action distributions), and
//! replacing each node by its class changes nothing a run can see: the Markov
//! chain of the merged controller on any model and automaton is the chain of
//! the original with the states `(s, q, n)` and `(s, q, n')` of equivalent `n,
//! n'` lumped, so the probability of every event over model states (and φ in
//! particular) is the same, exactly. The tests check that on the chain.
//!
//! Which nodes count: only the part reachable from the initial node along
//! played actions ([`Controller::reachable_nodes`]). Action distributions are
//! compared exactly as stored (bit for bit: `0.5` and `0.5000000000000001`
//! differ), so a merge never changes a probability. Successors of actions a
//! node never plays are ignored (no run takes them); the merged controller
//! points them at the node itself.
//!
//! Algorithm: Valmari and Lehtinen's partition refinement for deterministic
//! automata with partial transition functions (*Efficient minimization of
//! DFAs with partial transition functions*, STACS 2008): the nodes are split
//! by action distribution first, then refined Hopcroft style with two
//! refinable partitions, one of the nodes ("blocks") and one of the moves
//! ("cords", first grouped by letter); each split hands on only its smaller
//! half, so the cost is `O(m log m)` for `m` moves (played actions × the
//! model's observations, summed over the reachable nodes), independent of the
//! alphabet's size. Written here from the paper's description.
//!
//! *Alternative rejected*: Moore's round-by-round refinement (recompute every
//! node's signature until nothing splits). Simpler, but one round per level of
//! a plan's depth: quadratic on the long chains of nodes a plan controller has.

use std::collections::HashMap;

use super::{Controller, Node};

/// A merged controller and how it relates to the one it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Merged {
    /// The merged controller: one node per class, numbered by the first
    /// reachable node (breadth first) of each class, so the initial node is 0.
    pub controller: Controller,
    /// For each node of the original controller, its node in the merged one
    /// (`u32::MAX` for nodes the initial node cannot reach).
    pub class: Vec<u32>,
    /// Reachable nodes of the original controller.
    pub nodes_before: usize,
    /// Nodes of the merged controller.
    pub nodes_after: usize,
}

/// A refinable partition of `0..n` (Valmari and Lehtinen's data structure):
/// the elements of each set lie contiguously in `elems`, marked ones first.
struct Partition {
    elems: Vec<u32>,
    /// Position of each element in `elems`.
    loc: Vec<u32>,
    /// The set of each element.
    set_of: Vec<u32>,
    first: Vec<u32>,
    past: Vec<u32>,
    /// How many elements of each set are marked (they are its first ones).
    marked: Vec<u32>,
    /// Sets with a marked element.
    touched: Vec<u32>,
}

impl Partition {
    /// The partition whose sets are the elements of equal `key`, keys
    /// numbered `0..n_keys` (set `k` is key `k`'s).
    fn new(key: &[u32], n_keys: usize) -> Partition {
        let n = key.len();
        let mut count = vec![0u32; n_keys + 1];
        for &k in key {
            count[k as usize + 1] += 1;
        }
        for k in 0..n_keys {
            count[k + 1] += count[k];
        }
        let first: Vec<u32> = count[..n_keys].to_vec();
        let past: Vec<u32> = count[1..].to_vec();
        let mut fill = first.clone();
        let mut elems = vec![0u32; n];
        let mut loc = vec![0u32; n];
        for (e, &k) in key.iter().enumerate() {
            let i = fill[k as usize];
            fill[k as usize] += 1;
            elems[i as usize] = e as u32;
            loc[e] = i;
        }
        Partition {
            elems,
            loc,
            set_of: key.to_vec(),
            first,
            past,
            marked: vec![0; n_keys],
            touched: Vec::new(),
        }
    }

    fn sets(&self) -> usize {
        self.first.len()
    }

    fn mark(&mut self, e: u32) {
        let s = self.set_of[e as usize] as usize;
        let i = self.loc[e as usize];
        let j = self.first[s] + self.marked[s];
        if i < j {
            return; // already marked
        }
        let other = self.elems[j as usize];
        self.elems.swap(i as usize, j as usize);
        self.loc[e as usize] = j;
        self.loc[other as usize] = i;
        if self.marked[s] == 0 {
            self.touched.push(s as u32);
        }
        self.marked[s] += 1;
    }

    /// Splits every touched set into its marked and unmarked parts; the
    /// smaller part becomes a new set (appended), the larger keeps the index.
    fn split(&mut self) {
        while let Some(s) = self.touched.pop() {
            let s = s as usize;
            let j = self.first[s] + self.marked[s];
            self.marked[s] = 0;
            if j == self.past[s] {
                continue; // all marked: nothing splits
            }
            let z = self.first.len();
            let (new_first, new_past);
            if j - self.first[s] <= self.past[s] - j {
                (new_first, new_past) = (self.first[s], j);
                self.first[s] = j;
            } else {
                (new_first, new_past) = (j, self.past[s]);
                self.past[s] = j;
            }
            self.first.push(new_first);
            self.past.push(new_past);
            self.marked.push(0);
            for i in new_first..new_past {
                self.set_of[self.elems[i as usize] as usize] = z as u32;
            }
        }
    }
}

/// The bits of an action distribution, compared exactly.
fn act_key(node: &Node) -> Vec<(u32, u64)> {
    node.act.iter().map(|&(a, p)| (a, p.to_bits())).collect()
}

/// Merges the equivalent nodes of `c`'s reachable part (see the module doc).
pub fn merge(c: &Controller) -> Merged {
    let keep = c.reachable_nodes();
    let r = c.restrict(&keep);
    let k = r.nodes.len();
    let n_o = r.n_observations;

    // Blocks: first by action distribution, in order of first occurrence.
    let mut keys: HashMap<Vec<(u32, u64)>, u32> = HashMap::new();
    let key: Vec<u32> = r
        .nodes
        .iter()
        .map(|node| {
            let next = keys.len() as u32;
            *keys.entry(act_key(node)).or_insert(next)
        })
        .collect();
    let mut blocks = Partition::new(&key, keys.len());

    // Moves: (tail, letter, head) for the played actions, grouped by letter.
    let mut tail: Vec<u32> = Vec::new();
    let mut head: Vec<u32> = Vec::new();
    let mut letter: Vec<u32> = Vec::new();
    for (v, node) in r.nodes.iter().enumerate() {
        for &(a, _) in &node.act {
            for z in 0..n_o {
                let l = a as usize * n_o + z;
                tail.push(v as u32);
                head.push(node.next[l]);
                letter.push(l as u32);
            }
        }
    }
    let m = tail.len();
    let mut letter_index: HashMap<u32, u32> = HashMap::new();
    let cord_key: Vec<u32> = letter
        .iter()
        .map(|&l| {
            let next = letter_index.len() as u32;
            *letter_index.entry(l).or_insert(next)
        })
        .collect();
    let mut cords = Partition::new(&cord_key, letter_index.len());

    // The moves into each node.
    let mut in_offsets = vec![0usize; k + 1];
    for &h in &head {
        in_offsets[h as usize + 1] += 1;
    }
    for v in 0..k {
        in_offsets[v + 1] += in_offsets[v];
    }
    let mut fill = in_offsets.clone();
    let mut incoming = vec![0u32; m];
    for (t, &h) in head.iter().enumerate() {
        incoming[fill[h as usize]] = t as u32;
        fill[h as usize] += 1;
    }

    // Refinement: every cord splits the blocks by its tails; every new
    // block splits the cords by their heads. Block 0 never needs to be a
    // splitter: the moves into it are the rest of their cords.
    let (mut b, mut cord) = (1usize, 0usize);
    while cord < cords.sets() {
        for i in cords.first[cord]..cords.past[cord] {
            let t = cords.elems[i as usize] as usize;
            blocks.mark(tail[t]);
        }
        blocks.split();
        cord += 1;
        while b < blocks.sets() {
            for i in blocks.first[b]..blocks.past[b] {
                let v = blocks.elems[i as usize] as usize;
                for &t in &incoming[in_offsets[v]..in_offsets[v + 1]] {
                    cords.mark(t);
                }
            }
            cords.split();
            b += 1;
        }
    }

    // One node per block, numbered by the block's first node.
    let mut number = vec![u32::MAX; blocks.sets()];
    let mut representative: Vec<u32> = Vec::new();
    for v in 0..k {
        let s = blocks.set_of[v] as usize;
        if number[s] == u32::MAX {
            number[s] = representative.len() as u32;
            representative.push(v as u32);
        }
    }
    let class_of = |v: u32| number[blocks.set_of[v as usize] as usize];
    let nodes: Vec<Node> = representative
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let node = &r.nodes[v as usize];
            let mut next = vec![i as u32; r.n_actions * n_o];
            for &(a, _) in &node.act {
                let row = a as usize * n_o;
                for z in 0..n_o {
                    next[row + z] = class_of(node.next[row + z]);
                }
            }
            Node {
                act: node.act.clone(),
                next,
            }
        })
        .collect();
    let mut class = vec![u32::MAX; c.nodes.len()];
    for (i, &n) in keep.iter().enumerate() {
        class[n as usize] = class_of(i as u32);
    }
    let nodes_after = nodes.len();
    Merged {
        controller: Controller {
            initial: class_of(r.initial),
            nodes,
            n_actions: r.n_actions,
            n_observations: n_o,
        },
        class,
        nodes_before: k,
        nodes_after,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(a: u32, next: Vec<u32>) -> Node {
        Node {
            act: vec![(a, 1.0)],
            next,
        }
    }

    /// The slow definition: Moore's refinement to the fixpoint.
    fn moore_classes(c: &Controller) -> Vec<u32> {
        let n_o = c.n_observations;
        let mut class: Vec<u32> = {
            let mut keys: HashMap<Vec<(u32, u64)>, u32> = HashMap::new();
            c.nodes
                .iter()
                .map(|nd| {
                    let next = keys.len() as u32;
                    *keys.entry(act_key(nd)).or_insert(next)
                })
                .collect()
        };
        loop {
            let mut keys: HashMap<(u32, Vec<u32>), u32> = HashMap::new();
            let next: Vec<u32> = c
                .nodes
                .iter()
                .enumerate()
                .map(|(v, nd)| {
                    let mut sig = Vec::new();
                    for &(a, _) in &nd.act {
                        for z in 0..n_o {
                            sig.push(class[nd.next[a as usize * n_o + z] as usize]);
                        }
                    }
                    let fresh = keys.len() as u32;
                    *keys.entry((class[v], sig)).or_insert(fresh)
                })
                .collect();
            let before = class.iter().collect::<std::collections::HashSet<_>>().len();
            if keys.len() == before {
                return next;
            }
            class = next;
        }
    }

    #[test]
    fn a_chain_of_equal_nodes_merges_into_one_and_distinct_ones_stay() {
        // 0 → 1 → 2 → 0 all play action 0: one class. Node 3 plays action 1
        // and is unreachable: left out.
        let c = Controller {
            initial: 0,
            nodes: vec![
                node(0, vec![1, 1, 0, 0]),
                node(0, vec![2, 2, 1, 1]),
                node(0, vec![0, 0, 2, 2]),
                node(1, vec![3, 3, 3, 3]),
            ],
            n_actions: 2,
            n_observations: 2,
        };
        let m = merge(&c);
        assert_eq!((m.nodes_before, m.nodes_after), (3, 1));
        assert_eq!(m.class, vec![0, 0, 0, u32::MAX]);
        assert_eq!(m.controller.nodes[0].next[..2], [0, 0]);
        m.controller.validate().unwrap();

        // A counter that plays b at the third step: 0 →a 1 →a 2 →b 2.
        let c = Controller {
            initial: 0,
            nodes: vec![
                node(0, vec![1, 1, 0, 0]),
                node(0, vec![2, 2, 0, 0]),
                node(1, vec![2, 2, 2, 2]),
            ],
            n_actions: 2,
            n_observations: 2,
        };
        let m = merge(&c);
        assert_eq!(m.nodes_after, 3, "a counter is already minimal");
    }

    #[test]
    fn successors_of_unplayed_actions_do_not_separate_nodes() {
        // Nodes 1 and 2 play action 0 and go to 0; their entries for action 1
        // (never played) differ.
        let c = Controller {
            initial: 0,
            nodes: vec![
                node(1, vec![0, 0, 1, 2]),
                node(0, vec![0, 0, 1, 0]),
                node(0, vec![0, 0, 2, 2]),
            ],
            n_actions: 2,
            n_observations: 2,
        };
        let m = merge(&c);
        assert_eq!(m.nodes_after, 2);
        assert_eq!(m.class[1], m.class[2]);
    }

    #[test]
    fn randomised_distributions_are_compared_exactly() {
        let mut c = Controller {
            initial: 0,
            nodes: vec![
                node(0, vec![1, 2, 0, 0]),
                node(0, vec![1, 1, 0, 0]),
                node(0, vec![2, 2, 0, 0]),
            ],
            n_actions: 2,
            n_observations: 2,
        };
        c.nodes[1].act = vec![(0, 0.5), (1, 0.5)];
        c.nodes[1].next = vec![1, 1, 1, 1];
        c.nodes[2].act = vec![(0, 0.5), (1, 0.5000000000000001)];
        c.nodes[2].next = vec![2, 2, 2, 2];
        assert_eq!(merge(&c).nodes_after, 3);
        c.nodes[2].act = vec![(0, 0.5), (1, 0.5)];
        assert_eq!(merge(&c).nodes_after, 1 + 1);
    }

    #[test]
    fn the_merge_is_the_coarsest_equivalence_on_random_controllers() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
        for round in 0..300 {
            let n = rng.random_range(1..40);
            let (n_a, n_o) = (rng.random_range(1..4), rng.random_range(1..4));
            let nodes = (0..n)
                .map(|_| {
                    let a = rng.random_range(0..n_a) as u32;
                    let act = if rng.random_bool(0.2) && n_a > 1 {
                        vec![(0, 0.5), (1, 0.5)]
                    } else {
                        vec![(a, 1.0)]
                    };
                    // Few distinct successors, so that classes are large.
                    let next = (0..n_a * n_o)
                        .map(|_| rng.random_range(0..n.min(1 + round % 6)) as u32)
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
            let m = merge(&c);
            m.controller.validate().unwrap();
            let r = c.restrict(&c.reachable_nodes());
            let moore = moore_classes(&r);
            let keep = c.reachable_nodes();
            for i in 0..keep.len() {
                for j in 0..keep.len() {
                    assert_eq!(
                        moore[i] == moore[j],
                        m.class[keep[i] as usize] == m.class[keep[j] as usize],
                        "round {round}: nodes {} and {}",
                        keep[i],
                        keep[j]
                    );
                }
            }
            // Every merged node behaves as each node of its class.
            for (i, &v) in keep.iter().enumerate() {
                let mv = m.class[v as usize] as usize;
                assert_eq!(m.controller.nodes[mv].act, r.nodes[i].act);
                for &(a, _) in &r.nodes[i].act {
                    for z in 0..n_o {
                        let l = a as usize * n_o + z;
                        let succ = keep[r.nodes[i].next[l] as usize];
                        assert_eq!(m.controller.nodes[mv].next[l], m.class[succ as usize]);
                    }
                }
            }
        }
    }
}
