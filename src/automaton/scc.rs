//! Strongly connected components (Tarjan 1972), iterative so that large
//! automata cannot overflow the stack. Used by the translator to prune
//! empty-language states, to optimise priorities and to find the final
//! components of weak automata. Cost: linear in nodes plus edges.

/// The components of the graph with adjacency `succ`: `comp[v]` is the
/// component of `v`; components are numbered in reverse topological order
/// (a component's successors have smaller numbers).
pub fn components(succ: &[Vec<u32>]) -> Vec<u32> {
    let n = succ.len();
    const NONE: u32 = u32::MAX;
    let mut index = vec![NONE; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut comp = vec![NONE; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut next_index = 0u32;
    let mut n_comp = 0u32;
    // Call stack of (node, next edge position).
    let mut calls: Vec<(u32, usize)> = Vec::new();
    for start in 0..n as u32 {
        if index[start as usize] != NONE {
            continue;
        }
        calls.push((start, 0));
        index[start as usize] = next_index;
        low[start as usize] = next_index;
        next_index += 1;
        stack.push(start);
        on_stack[start as usize] = true;
        while let Some(&mut (v, ref mut pos)) = calls.last_mut() {
            let vs = v as usize;
            if *pos < succ[vs].len() {
                let w = succ[vs][*pos];
                *pos += 1;
                let ws = w as usize;
                if index[ws] == NONE {
                    index[ws] = next_index;
                    low[ws] = next_index;
                    next_index += 1;
                    stack.push(w);
                    on_stack[ws] = true;
                    calls.push((w, 0));
                } else if on_stack[ws] {
                    low[vs] = low[vs].min(index[ws]);
                }
            } else {
                calls.pop();
                if let Some(&(u, _)) = calls.last() {
                    low[u as usize] = low[u as usize].min(low[vs]);
                }
                if low[vs] == index[vs] {
                    loop {
                        let w = stack.pop().expect("v is on the stack");
                        on_stack[w as usize] = false;
                        comp[w as usize] = n_comp;
                        if w == v {
                            break;
                        }
                    }
                    n_comp += 1;
                }
            }
        }
    }
    comp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_cycles_and_a_bridge() {
        let succ = vec![vec![1], vec![0, 2], vec![3], vec![2], vec![]];
        let c = components(&succ);
        assert_eq!(c[0], c[1]);
        assert_eq!(c[2], c[3]);
        assert_ne!(c[0], c[2]);
        assert!(c[2] < c[0]);
        assert_ne!(c[4], c[0]);
    }
}
