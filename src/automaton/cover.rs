//! Letter sets as small sums of cubes: the edge labels of the printers.
//!
//! A transition table maps every letter (a bitmask over the propositions)
//! to a successor; the printers show, for each pair of states, the set of
//! letters between them as a disjunction of conjunctions of literals. The
//! cover is the irredundant sum of products of Minato and Morreale
//! (Minato, *Fast generation of irredundant sum-of-products forms from
//! binary decision diagrams*, 1992), computed on truth tables: no cube can
//! be dropped and none can lose a literal. Cost: `O(2^k · k)` per letter set
//! over `k` propositions.

use crate::ltl::Formula;

/// A conjunction of literals: `pos` propositions true, `neg` false.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Cube {
    /// Bits of the propositions that must hold.
    pub pos: u32,
    /// Bits of the propositions that must not hold.
    pub neg: u32,
}

impl Cube {
    /// Whether `letter` satisfies the cube.
    pub fn contains(&self, letter: u32) -> bool {
        letter & self.pos == self.pos && letter & self.neg == 0
    }
}

/// An irredundant cover of the letters `a` with `set[a]` (a truth table of
/// `2^n_vars` entries), cubes sorted.
pub fn cover(n_vars: usize, set: &[bool]) -> Vec<Cube> {
    let mut cubes = isop(set, set, n_vars);
    cubes.sort();
    cubes
}

fn table(cubes: &[Cube], n_vars: usize) -> Vec<bool> {
    (0..1u32 << n_vars)
        .map(|a| cubes.iter().any(|c| c.contains(a)))
        .collect()
}

fn isop(lower: &[bool], upper: &[bool], n_vars: usize) -> Vec<Cube> {
    if lower.iter().all(|&b| !b) {
        return vec![];
    }
    if upper.iter().all(|&b| b) {
        return vec![Cube { pos: 0, neg: 0 }];
    }
    let v = n_vars - 1;
    let half = 1usize << v;
    let (l0, l1) = lower.split_at(half);
    let (u0, u1) = upper.split_at(half);
    let only0: Vec<bool> = l0.iter().zip(u1).map(|(&l, &u)| l && !u).collect();
    let only1: Vec<bool> = l1.iter().zip(u0).map(|(&l, &u)| l && !u).collect();
    let c0 = isop(&only0, u0, v);
    let c1 = isop(&only1, u1, v);
    let r0 = table(&c0, v);
    let r1 = table(&c1, v);
    let rest: Vec<bool> = (0..half)
        .map(|i| (l0[i] && !r0[i]) || (l1[i] && !r1[i]))
        .collect();
    let both: Vec<bool> = u0.iter().zip(u1).map(|(&a, &b)| a && b).collect();
    let cs = isop(&rest, &both, v);
    let bit = 1u32 << v;
    let mut out: Vec<Cube> = c0
        .into_iter()
        .map(|c| Cube {
            neg: c.neg | bit,
            ..c
        })
        .collect();
    out.extend(c1.into_iter().map(|c| Cube {
        pos: c.pos | bit,
        ..c
    }));
    out.extend(cs);
    out
}

/// The letters from state `q` of a transition table, grouped by successor:
/// `(target, cover)` in order of targets.
pub fn edges_of(delta: &[u32], n_vars: usize, q: usize) -> Vec<(u32, Vec<Cube>)> {
    let l = 1usize << n_vars;
    let row = &delta[q * l..(q + 1) * l];
    let mut targets: Vec<u32> = row.to_vec();
    targets.sort_unstable();
    targets.dedup();
    targets
        .into_iter()
        .map(|t| {
            let set: Vec<bool> = row.iter().map(|&x| x == t).collect();
            (t, cover(n_vars, &set))
        })
        .collect()
}

/// A cover in Spot's syntax over `aps`: `a & !b | c`, `true`, `false`.
pub fn to_spot(cubes: &[Cube], aps: &[String]) -> String {
    if cubes.is_empty() {
        return "false".into();
    }
    let terms: Vec<String> = cubes
        .iter()
        .map(|c| {
            let mut lits = Vec::new();
            for (i, name) in aps.iter().enumerate() {
                let atom = Formula::Atom(name.clone()).to_string();
                if c.pos >> i & 1 == 1 {
                    lits.push(atom);
                } else if c.neg >> i & 1 == 1 {
                    lits.push(format!("!{atom}"));
                }
            }
            if lits.is_empty() {
                "true".to_string()
            } else {
                lits.join(" & ")
            }
        })
        .collect();
    terms.join(" | ")
}

/// A cover in HOA syntax (propositions by index): `0&!1 | 2`, `t`, `f`.
pub fn to_hoa(cubes: &[Cube], n_vars: usize) -> String {
    if cubes.is_empty() {
        return "f".into();
    }
    let terms: Vec<String> = cubes
        .iter()
        .map(|c| {
            let lits: Vec<String> = (0..n_vars)
                .filter_map(|i| {
                    if c.pos >> i & 1 == 1 {
                        Some(i.to_string())
                    } else if c.neg >> i & 1 == 1 {
                        Some(format!("!{i}"))
                    } else {
                        None
                    }
                })
                .collect();
            if lits.is_empty() {
                "t".to_string()
            } else {
                lits.join("&")
            }
        })
        .collect();
    terms.join(" | ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn covers_are_exact_and_small() {
        // a | b over two variables: two cubes.
        let set = [false, true, true, true];
        let c = cover(2, &set);
        assert_eq!(c.len(), 2);
        for a in 0..4u32 {
            assert_eq!(c.iter().any(|x| x.contains(a)), set[a as usize]);
        }
        assert_eq!(cover(2, &[true; 4]), vec![Cube { pos: 0, neg: 0 }]);
        assert_eq!(cover(0, &[true]), vec![Cube { pos: 0, neg: 0 }]);
    }
}
