//! Sound MDP reachability values and MECs, against brute force on small
//! random MDPs and against closed-form values.

use pomcheck::graph::{
    interval_iteration, maximal_end_components, prob0_max, prob1_max, IntervalConfig, Mdp,
    MdpBuilder, Mecs,
};
use pomcheck::product::fixtures::{eventually_dra, fully_observable_gamble};
use pomcheck::product::{build, ProductConfig};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A random MDP: each state gets 1..=3 choices with 1..=3 successors.
fn random_mdp(rng: &mut StdRng, n: usize) -> Mdp {
    let mut b = MdpBuilder::new();
    for _ in 0..n {
        for a in 0..rng.random_range(1..=3u32) {
            let k = rng.random_range(1..=3usize);
            let mut succ: Vec<u32> = (0..k).map(|_| rng.random_range(0..n as u32)).collect();
            succ.sort_unstable();
            succ.dedup();
            let w: Vec<f64> = succ.iter().map(|_| rng.random_range(1..4) as f64).collect();
            let total: f64 = w.iter().sum();
            b.push_choice(a, succ.iter().zip(&w).map(|(&t, &x)| (t, x / total)));
        }
        b.finish_state();
    }
    b.build()
}

/// Whether `set` is an end component: every state keeps a choice inside it
/// and those choices connect it strongly.
fn is_end_component(m: &Mdp, set: &[bool]) -> bool {
    let n = m.n_states();
    let members: Vec<usize> = (0..n).filter(|&s| set[s]).collect();
    if members.is_empty() {
        return false;
    }
    let inside = |c: usize| m.successors(c).iter().all(|&t| set[t as usize]);
    if members.iter().any(|&s| !m.choices(s).any(inside)) {
        return false;
    }
    // Strong connectivity: everything reaches and is reached from members[0].
    let reach = |forward: bool| {
        let mut seen = vec![false; n];
        let mut stack = vec![members[0]];
        seen[members[0]] = true;
        while let Some(s) = stack.pop() {
            for &t in &members {
                if seen[t] {
                    continue;
                }
                let (from, to) = if forward { (s, t) } else { (t, s) };
                if m.choices(from)
                    .any(|c| inside(c) && m.successors(c).contains(&(to as u32)))
                {
                    seen[t] = true;
                    stack.push(t);
                }
            }
        }
        members.iter().all(|&s| seen[s])
    };
    reach(true) && reach(false)
}

#[test]
fn mecs_are_the_maximal_end_components_by_brute_force() {
    let mut rng = StdRng::seed_from_u64(11);
    for _ in 0..300 {
        let n = rng.random_range(1..=8usize);
        let m = random_mdp(&mut rng, n);
        let mut ecs: Vec<Vec<bool>> = Vec::new();
        for mask in 1u32..(1 << n) {
            let set: Vec<bool> = (0..n).map(|s| mask & (1 << s) != 0).collect();
            if is_end_component(&m, &set) {
                ecs.push(set);
            }
        }
        let subset = |a: &[bool], b: &[bool]| a.iter().zip(b).all(|(&x, &y)| !x || y);
        let mut maximal: Vec<Vec<u32>> = ecs
            .iter()
            .filter(|e| !ecs.iter().any(|f| f != *e && subset(e, f)))
            .map(|e| (0..n as u32).filter(|&s| e[s as usize]).collect())
            .collect();
        maximal.sort();
        let mecs = maximal_end_components(&m, &vec![true; n]);
        let mut ours = mecs.members();
        ours.sort();
        assert_eq!(ours, maximal);
        for s in 0..n {
            for c in m.choices(s) {
                let expected = mecs.component[s] != Mecs::NONE
                    && m.successors(c)
                        .iter()
                        .all(|&t| mecs.component[t as usize] == mecs.component[s]);
                assert_eq!(mecs.stays[c], expected);
            }
        }
    }
}

/// Solves `A x = b` by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for i in 0..n {
        let p = (i..n)
            .max_by(|&x, &y| a[x][i].abs().total_cmp(&a[y][i].abs()))
            .unwrap();
        a.swap(i, p);
        b.swap(i, p);
        for r in 0..n {
            if r != i {
                let f = a[r][i] / a[i][i];
                let pivot = a[i].clone();
                for (x, y) in a[r].iter_mut().zip(&pivot).skip(i) {
                    *x -= f * y;
                }
                b[r] -= f * b[i];
            }
        }
    }
    (0..n).map(|i| b[i] / a[i][i]).collect()
}

/// `max_σ Pr(◇ target)` by enumerating memoryless deterministic policies
/// (they suffice for maximal reachability) and solving each Markov chain.
fn brute_force_values(m: &Mdp, target: &[bool]) -> Vec<f64> {
    let n = m.n_states();
    let mut best = vec![0.0f64; n];
    let sizes: Vec<usize> = (0..n).map(|s| m.choices(s).len()).collect();
    let mut pick = vec![0usize; n];
    loop {
        // The chain's graph: which states reach the target?
        let mut reach = target.to_vec();
        let mut changed = true;
        while changed {
            changed = false;
            for s in 0..n {
                if !reach[s] && sizes[s] > 0 {
                    let c = m.choices(s).start + pick[s];
                    if m.successors(c).iter().any(|&t| reach[t as usize]) {
                        reach[s] = true;
                        changed = true;
                    }
                }
            }
        }
        let mut a = vec![vec![0.0; n]; n];
        let mut b = vec![0.0; n];
        for s in 0..n {
            a[s][s] = 1.0;
            if target[s] {
                b[s] = 1.0;
            } else if reach[s] {
                let c = m.choices(s).start + pick[s];
                for (&t, &p) in m.successors(c).iter().zip(m.probabilities(c)) {
                    a[s][t as usize] -= p;
                }
            }
        }
        let x = solve(a, b);
        for s in 0..n {
            best[s] = best[s].max(x[s]);
        }
        // Next policy.
        let mut i = 0;
        loop {
            if i == n {
                return best;
            }
            pick[i] += 1;
            if pick[i] < sizes[i].max(1) {
                break;
            }
            pick[i] = 0;
            i += 1;
        }
    }
}

#[test]
fn interval_iteration_brackets_the_exact_values_of_random_mdps() {
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..300 {
        let n = rng.random_range(2..=7usize);
        let m = random_mdp(&mut rng, n);
        let target: Vec<bool> = (0..n).map(|_| rng.random_bool(0.25)).collect();
        let exact = brute_force_values(&m, &target);
        let b = interval_iteration(&m, &target, &IntervalConfig::default());
        assert!(b.converged);
        let p0 = prob0_max(&m, &target);
        let p1 = prob1_max(&m, &target);
        for s in 0..n {
            assert!(
                b.lower[s] <= exact[s] + 1e-12 && exact[s] <= b.upper[s] + 1e-12,
                "state {s}: {} not in [{}, {}]",
                exact[s],
                b.lower[s],
                b.upper[s]
            );
            assert!(b.upper[s] - b.lower[s] <= 1e-9);
            assert_eq!(p0[s], exact[s] < 1e-12, "prob0 of {s}");
            assert_eq!(p1[s], exact[s] > 1.0 - 1e-12, "prob1 of {s}");
        }
    }
}

#[test]
fn value_iteration_from_above_sticks_at_one_in_an_end_component() {
    let gamble = fully_observable_gamble();
    let m = Mdp::from_transitions(&gamble.transitions);
    let target = [false, false, true, false];
    // Plain value iteration from above, with only the target and the graph
    // sink fixed: {start, detour} keeps value 1 (`wait` to each other).
    let mut v = [1.0, 1.0, 1.0, 0.0];
    for _ in 0..10_000 {
        for s in [0usize, 1] {
            v[s] = m
                .choices(s)
                .map(|c| {
                    m.successors(c)
                        .iter()
                        .zip(m.probabilities(c))
                        .map(|(&t, &p)| p * v[t as usize])
                        .sum::<f64>()
                })
                .fold(0.0, f64::max);
        }
    }
    assert_eq!(v[0], 1.0);
    assert_eq!(v[1], 1.0);
    // Interval iteration collapses the end component and finds 0.6.
    let b = interval_iteration(&m, &target, &IntervalConfig::default());
    for s in 0..2 {
        assert!(b.lower[s] <= 0.6 && 0.6 <= b.upper[s]);
        assert!(b.upper[s] - b.lower[s] <= 1e-9);
    }
}

#[test]
fn fully_observable_model_mdp_value_is_six_tenths() {
    // The POMDP value of this model equals its MDP value (observation =
    // state); the solvers check their side against the same fixture.
    let p = build(
        &fully_observable_gamble(),
        &eventually_dra("goal"),
        &ProductConfig::default(),
    )
    .unwrap();
    let (lo, hi) = p.mdp_value();
    assert!(lo <= 0.6 && 0.6 <= hi && hi - lo <= 1e-9, "[{lo}, {hi}]");
}
