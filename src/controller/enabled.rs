//! A controller that never plays a disabled action: every disabled action
//! it would play is replaced by the first enabled one.
//!
//! Where the agent sees which actions are disabled
//! ([`DisabledActions`]: the initial support shares one set, and so does
//! every observation's), the set is a function of the last observation, or
//! of "no observation yet". The new controller's node is the old node paired
//! with that set (by index among the distinct sets, so few pairs), and plays
//! the old node's distribution with each disabled action's mass moved to the
//! lowest enabled action. After a replaced action the memory moves on as if
//! the replaced action had been played.
//!
//! Why it is worth at least as much for a reachability target that the sink
//! cannot reach (the product's success states under `G !"__disabled"`): the
//! two controllers agree on every history until the old one plays a disabled
//! action; from there the old one sits in the sink with value 0, and the new
//! one goes on with a value of at least 0. And the new one never enters the
//! sink, so `G !"__disabled"` holds on every run. Cost: linear in the new
//! nodes' successor tables.

use std::collections::HashMap;

use super::{Controller, Node};
use crate::model::DisabledActions;

/// `controller` with every disabled action replaced by the lowest enabled
/// one of the set the agent sees (see the module doc); only the nodes a run
/// can reach are kept.
pub fn avoid_disabled(controller: &Controller, disabled: &DisabledActions) -> Controller {
    let (n_a, n_o) = (controller.n_actions, controller.n_observations);
    // The distinct sets: index 0 the initial one, then one per new set seen
    // among the observations.
    let mut sets: Vec<&[bool]> = vec![&disabled.initial];
    let set_of_observation: Vec<u32> = (0..n_o)
        .map(|z| {
            let set = disabled
                .of_observation
                .get(z)
                .map_or(disabled.initial.as_slice(), |s| s.as_slice());
            match sets.iter().position(|&s| s == set) {
                Some(i) => i as u32,
                None => {
                    sets.push(set);
                    sets.len() as u32 - 1
                }
            }
        })
        .collect();
    let mut index: HashMap<(u32, u32), u32> = HashMap::new();
    let mut order: Vec<(u32, u32)> = Vec::new();
    let mut intern = |key: (u32, u32), order: &mut Vec<(u32, u32)>| -> u32 {
        *index.entry(key).or_insert_with(|| {
            order.push(key);
            order.len() as u32 - 1
        })
    };
    let initial = intern((controller.initial, 0), &mut order);
    let mut nodes: Vec<Node> = Vec::new();
    while nodes.len() < order.len() {
        let (old, set) = order[nodes.len()];
        let node = &controller.nodes[old as usize];
        let mask = sets[set as usize];
        let replacement = (0..n_a).find(|&a| !mask.get(a).copied().unwrap_or(false));
        // `played[a]`: the old action whose successors `a` takes.
        let mut played: Vec<Option<u32>> = vec![None; n_a];
        let mut act: Vec<(u32, f64)> = Vec::new();
        for &(a, p) in &node.act {
            let to = match replacement {
                Some(r) if mask.get(a as usize).copied().unwrap_or(false) => r as u32,
                _ => a,
            };
            let slot = &mut played[to as usize];
            if slot.is_none() || to == a {
                *slot = Some(a);
            }
            match act.iter_mut().find(|e| e.0 == to) {
                Some(e) => e.1 += p,
                None => act.push((to, p)),
            }
        }
        act.sort_unstable_by_key(|e| e.0);
        let mut next = vec![initial; n_a * n_o];
        for (a, from) in played.iter().enumerate() {
            let Some(from) = *from else { continue };
            for z in 0..n_o {
                let target = node.next[from as usize * n_o + z];
                next[a * n_o + z] = intern((target, set_of_observation[z]), &mut order);
            }
        }
        nodes.push(Node { act, next });
    }
    Controller {
        initial,
        nodes,
        n_actions: n_a,
        n_observations: n_o,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two actions, two observations; action 1 is disabled after
    /// observation 1 (and initially enabled).
    fn disabled() -> DisabledActions {
        DisabledActions {
            sink: 0,
            of_state: Vec::new(),
            of_observation: vec![vec![false, false], vec![false, true]],
            initial: vec![false, false],
        }
    }

    #[test]
    fn a_disabled_action_is_replaced_and_memory_follows_the_old_one() {
        // One node playing action 1 forever; after observation z it stays.
        let c = Controller {
            initial: 0,
            nodes: vec![Node {
                act: vec![(1, 1.0)],
                next: vec![0, 0, 0, 0],
            }],
            n_actions: 2,
            n_observations: 2,
        };
        let d = avoid_disabled(&c, &disabled());
        d.validate().unwrap();
        // (node 0, initial set) and (node 0, after observation 1); after
        // observation 0 the set equals the initial one, so that node is
        // shared.
        assert_eq!(d.nodes.len(), 2);
        assert_eq!(d.nodes[0].act, vec![(1, 1.0)]);
        assert_eq!(d.nodes[1].act, vec![(0, 1.0)]);
        // The replaced action 0 moves on as action 1 did.
        assert_eq!(d.nodes[1].next[0], 0);
        assert_eq!(d.nodes[1].next[1], 1);
        // No reachable node plays a disabled action after observation 1.
        for z in 0..2 {
            for (a, _) in &d.nodes[0].act {
                let n = d.nodes[0].next[*a as usize * 2 + z] as usize;
                let bad = z == 1 && d.nodes[n].act.iter().any(|e| e.0 == 1);
                assert!(!bad);
            }
        }
    }

    #[test]
    fn a_mixed_node_keeps_its_enabled_part() {
        let c = Controller {
            initial: 0,
            nodes: vec![
                Node {
                    act: vec![(0, 0.25), (1, 0.75)],
                    next: vec![1, 1, 0, 0],
                },
                Node {
                    act: vec![(1, 1.0)],
                    next: vec![1, 1, 1, 1],
                },
            ],
            n_actions: 2,
            n_observations: 2,
        };
        let d = avoid_disabled(&c, &disabled());
        d.validate().unwrap();
        assert_eq!(d.nodes[0].act, vec![(0, 0.25), (1, 0.75)]);
        // Old node 0 again after action 1 and observation 1: all its mass on
        // action 0, whose successors (old node 1) it takes.
        let after = &d.nodes[d.nodes[0].next[2 + 1] as usize];
        assert_eq!(after.act, vec![(0, 1.0)]);
        let next = &d.nodes[after.next[1] as usize];
        assert_eq!(next.act, vec![(0, 1.0)], "old node 1 after observation 1");
        let next = &d.nodes[after.next[0] as usize];
        assert_eq!(next.act, vec![(1, 1.0)], "old node 1 after observation 0");
    }
}
