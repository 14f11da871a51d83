//! Each construct of the PRISM language in a small program whose explicit
//! model is known: the built model is compared, state by state, with a
//! hand-written explicit program (one module, one command per state and
//! action, the same variable names) — states by name, enabled actions,
//! distributions, observation partition, labels and initial belief — and,
//! where the semantics is the point (synchronisation, deadlocks, Storm's
//! one-choice rule, rewards), with the POMDP's rows directly.

use std::collections::{BTreeMap, BTreeSet};

use pomcheck::model::prism::{self, PrismConfig, PrismModel, DISABLED_LABEL};

fn read(text: &str, consts: &[(&str, &str)]) -> PrismModel {
    let config = PrismConfig {
        constants: consts
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
        ..PrismConfig::default()
    };
    prism::parse_with(text, &config).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn state(m: &PrismModel, name: &str) -> usize {
    m.pomdp
        .states
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no state {name} in {:?}", m.pomdp.states))
}

/// Per state name: enabled action → distribution over state names.
type Table = BTreeMap<String, BTreeMap<String, Vec<(String, f64)>>>;

fn table(m: &PrismModel) -> Table {
    let p = &m.pomdp;
    let mut out = Table::new();
    for (s, acts) in m.enabled.iter().enumerate() {
        let mut row = BTreeMap::new();
        for &a in acts {
            let mut d: Vec<(String, f64)> = p.transitions[a as usize]
                .row(s)
                .iter()
                .map(|(t, x)| (p.states[t as usize].clone(), x))
                .collect();
            d.sort_by(|x, y| x.0.cmp(&y.0));
            row.insert(p.actions[a as usize].clone(), d);
        }
        out.insert(p.states[s].clone(), row);
    }
    out
}

/// The observation partition, as sets of state names.
fn partition(m: &PrismModel) -> BTreeSet<BTreeSet<String>> {
    let p = &m.pomdp;
    let mut by: BTreeMap<u32, BTreeSet<String>> = BTreeMap::new();
    for s in 0..p.n_states() {
        if m.sink == Some(s as u32) {
            continue;
        }
        let o = p.observation_probs[0].row(s).cols[0];
        by.entry(o).or_default().insert(p.states[s].clone());
    }
    by.into_values().collect()
}

fn labels(m: &PrismModel) -> BTreeMap<String, BTreeSet<String>> {
    m.pomdp
        .labels
        .state
        .iter()
        .filter(|(k, _)| k.as_str() != DISABLED_LABEL)
        .map(|(k, v)| {
            (
                k.clone(),
                v.iter()
                    .map(|&s| m.pomdp.states[s as usize].clone())
                    .collect(),
            )
        })
        .collect()
}

fn initial(m: &PrismModel) -> BTreeMap<String, String> {
    m.pomdp
        .initial
        .iter()
        .map(|&(s, x)| (m.pomdp.states[s as usize].clone(), format!("{x:.12}")))
        .collect()
}

/// Asserts that `program` (with `consts`) builds the model `explicit` does.
fn same(program: &str, consts: &[(&str, &str)], explicit: &str) -> PrismModel {
    let a = read(program, consts);
    let b = read(explicit, &[]);
    let (ta, tb) = (table(&a), table(&b));
    assert_eq!(
        ta.keys().collect::<Vec<_>>(),
        tb.keys().collect::<Vec<_>>(),
        "states"
    );
    for (s, row) in &tb {
        let got = &ta[s];
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            row.keys().collect::<Vec<_>>(),
            "actions of {s}"
        );
        for (act, d) in row {
            let g = &got[act];
            assert_eq!(g.len(), d.len(), "{s} [{act}]: {g:?} vs {d:?}");
            for ((t1, p1), (t2, p2)) in g.iter().zip(d) {
                assert_eq!(t1, t2, "{s} [{act}]");
                assert!((p1 - p2).abs() < 1e-12, "{s} [{act}] -> {t1}: {p1} vs {p2}");
            }
        }
    }
    assert_eq!(partition(&a), partition(&b), "observations");
    assert_eq!(labels(&a), labels(&b), "labels");
    assert_eq!(initial(&a), initial(&b), "initial belief");
    assert_eq!(a.counts, b.counts, "Storm's counts");
    assert_eq!(a.sink.is_some(), b.sink.is_some(), "sink");
    a
}

#[test]
fn synchronisation_multiplies_interleaving_and_blocking() {
    let program = "pomdp\nobservables a, b endobservables\n\
        module m1\n  a : [0..2];\n  [go] a=0 -> 0.5:(a'=1) + 0.5:(a'=2);\n  [] a=1 -> (a'=2);\nendmodule\n\
        module m2\n  b : bool;\n  [go] !b -> 0.2:(b'=true) + 0.8:true;\n  [] b -> true;\nendmodule\n";
    let explicit = "pomdp\nobservables a, b endobservables\nmodule e\n  a : [0..2];\n  b : bool;\n\
        [go] a=0 & !b -> 0.1:(a'=1)&(b'=true) + 0.4:(a'=1) + 0.1:(a'=2)&(b'=true) + 0.4:(a'=2);\n\
        [_tau_m1] a=1 & !b -> (a'=2);\n\
        [_tau_m1] a=1 & b -> (a'=2);\n\
        [_tau_m2] a=1 & b -> true;\n\
        [_tau_m2] a=2 & b -> true;\nendmodule\n";
    let m = same(program, &[], explicit);
    // a=2, b=false: m1 has no command and blocks m2's [go]: a deadlock,
    // with Storm's self-loop and a note naming the blocked command.
    let d = state(&m, "a=2,b=false");
    assert_eq!(m.deadlocks, vec![d as u32]);
    for t in &m.pomdp.transitions {
        assert_eq!(t.row(d).cols, &[d as u32]);
    }
    assert!(
        m.warnings[0].contains("[go] of module m2 (line 10) is blocked by module m1"),
        "{:?}",
        m.warnings
    );
    let c = m.counts.unwrap();
    assert_eq!((c.states, c.choices, c.transitions), (5, 6, 9));
}

#[test]
fn several_unlabelled_commands_of_one_module_are_told_apart() {
    let program = "pomdp\nobservables s endobservables\nmodule m\n  s : [0..2];\n\
        [] s=0 -> (s'=1);\n  [] s=0 -> (s'=2);\n  [] s>0 -> true;\nendmodule\n";
    let explicit = "pomdp\nobservables s endobservables\nmodule e\n  s : [0..2];\n\
        [_tau_1] s=0 -> (s'=1);\n  [_tau_2] s=0 -> (s'=2);\n  [_tau] s=1 -> true;\n  [_tau] s=2 -> true;\nendmodule\n";
    same(program, &[], explicit);
}

#[test]
fn renaming_formulas_and_constants() {
    let program = "pomdp\nobservables x, y endobservables\nconst int p1 = 1;\nconst int p2 = K;\n\
        const N;\nconst int K = 4/2;\nformula f = x + p1;\n\
        module a\n  x : [0..N];\n  [step] x < N -> (x'=min(f, N));\nendmodule\n\
        module b = a [x=y, p1=p2, step=jump] endmodule\nlabel \"end\" = x=N & y=N;\n";
    let explicit = "pomdp\nobservables x, y endobservables\nmodule e\n  x : [0..2];\n  y : [0..2];\n\
        [step] x=0 & y=0 -> (x'=1);\n  [step] x=1 & y=0 -> (x'=2);\n\
        [step] x=0 & y=2 -> (x'=1);\n  [step] x=1 & y=2 -> (x'=2);\n\
        [jump] x=0 & y=0 -> (y'=2);\n  [jump] x=1 & y=0 -> (y'=2);\n  [jump] x=2 & y=0 -> (y'=2);\nendmodule\n\
        label \"end\" = x=2 & y=2;\n";
    let m = same(program, &[("N", "2")], explicit);
    let consts = m.scope.constants();
    assert!(
        consts.contains(&("K".to_string(), "2".to_string())),
        "{consts:?}"
    );
    assert!(
        consts.contains(&("N".to_string(), "2".to_string())),
        "{consts:?}"
    );
}

#[test]
fn functions_conditionals_and_real_division() {
    let program =
        "pomdp\nobservables s endobservables\nconst double q = 0.3;\nmodule m\n  s : [0..4];\n\
        [a] s=0 -> (s=0 ? q : 0.5) : (s'=ceil(7/2)) + 1-q : (s'=floor(7/2));\n\
        [a] s>=3 -> pow(2,-1) : (s'=mod(s+1, 5)) + 0.5 : (s'=round(log(4,2)));\n\
        [a] s=2 -> (s'=max(s-2, 1));\n\
        [a] s=1 -> (s'=s*2 > 1 ? 0 : 1);\nendmodule\n";
    let explicit = "pomdp\nobservables s endobservables\nmodule e\n  s : [0..4];\n\
        [a] s=0 -> 0.3:(s'=4) + 0.7:(s'=3);\n  [a] s=3 -> 0.5:(s'=4) + 0.5:(s'=2);\n\
        [a] s=4 -> 0.5:(s'=0) + 0.5:(s'=2);\n  [a] s=2 -> (s'=1);\n  [a] s=1 -> (s'=0);\nendmodule\n";
    same(program, &[], explicit);
}

#[test]
fn bool_global_unbounded_and_uninitialised_variables() {
    let program = "pomdp\nobservables x endobservables\nglobal g : bool;\nmodule m\n  x : [1..3];\n  k : int;\n\
        [t] !g -> (g'=true) & (k'=k-1);\n  [t] g & x<3 -> (x'=x+1) & (k'=k*2);\n  [t] g & x=3 -> true;\nendmodule\n";
    let explicit = "pomdp\nobservables x endobservables\nglobal g : bool;\nmodule e\n  x : [1..3];\n  k : [-4..0] init 0;\n\
        [t] !g & x=1 & k=0 -> (g'=true) & (k'=-1);\n  [t] g & x=1 & k=-1 -> (x'=2) & (k'=-2);\n\
        [t] g & x=2 & k=-2 -> (x'=3) & (k'=-4);\n  [t] g & x=3 & k=-4 -> true;\nendmodule\n";
    let m = same(program, &[], explicit);
    assert_eq!(m.pomdp.states[0], "g=false,x=1,k=0");
    assert_eq!(m.variables, vec!["g", "x", "k"]);
}

#[test]
fn init_endinit_gives_a_uniform_initial_belief() {
    let program = "pomdp\nobservables o endobservables\nmodule m\n  s : [0..3];\n  o : [0..1];\n\
        [a] true -> (s'=min(s+1,3));\nendmodule\ninit s<2 endinit\n";
    let explicit = "pomdp\nobservables o endobservables\nmodule e\n  s : [0..3];\n  o : [0..1];\n\
        [a] s=0 & o=0 -> (s'=1);\n  [a] s=1 & o=0 -> (s'=2);\n  [a] s=2 & o=0 -> (s'=3);\n  [a] s=3 & o=0 -> true;\n\
        [a] s=0 & o=1 -> (s'=1);\n  [a] s=1 & o=1 -> (s'=2);\n  [a] s=2 & o=1 -> (s'=3);\n  [a] s=3 & o=1 -> true;\n\
        endmodule\ninit (s=0 | s=1) endinit\n";
    let m = same(program, &[], explicit);
    assert_eq!(m.pomdp.initial.len(), 4);
    assert!(m.pomdp.initial.iter().all(|&(_, x)| x == 0.25));
    // The initial states show two observations: the reader says the agent
    // does not see which before it acts.
    assert!(
        m.warnings
            .iter()
            .any(|w| w.contains("2 different observations")),
        "{:?}",
        m.warnings
    );
}

#[test]
fn observables_and_observable_expressions() {
    let program = "pomdp\nobservables a endobservables\nobservable \"hi\" = b > 1;\nmodule m\n  a : [0..1];\n  b : [0..3];\n\
        [u] b<3 -> 0.5:(b'=b+1) + 0.5:(a'=1-a);\n  [u] b=3 -> (b'=0);\nendmodule\n";
    let explicit = "pomdp\nobservables a endobservables\nobservable \"hi\" = b > 1;\nmodule e\n  a : [0..1];\n  b : [0..3];\n\
        [u] a=0 & b=0 -> 0.5:(b'=1) + 0.5:(a'=1);\n  [u] a=1 & b=0 -> 0.5:(b'=1) + 0.5:(a'=0);\n\
        [u] a=0 & b=1 -> 0.5:(b'=2) + 0.5:(a'=1);\n  [u] a=1 & b=1 -> 0.5:(b'=2) + 0.5:(a'=0);\n\
        [u] a=0 & b=2 -> 0.5:(b'=3) + 0.5:(a'=1);\n  [u] a=1 & b=2 -> 0.5:(b'=3) + 0.5:(a'=0);\n\
        [u] a=0 & b=3 -> (b'=0);\n  [u] a=1 & b=3 -> (b'=0);\nendmodule\n";
    let m = same(program, &[], explicit);
    // Storm's count: the valuations of (a, hi).
    assert_eq!(m.counts.unwrap().observations, 4);
    assert!(m.pomdp.observations.contains(&"a=1,hi=true".to_string()));
}

#[test]
fn one_choice_states_take_their_choice_and_others_go_to_the_sink() {
    // s=0, 1, 2 share o=0 and each enables one action, not the same one:
    // Storm's rule, each takes its choice whatever the agent picks.
    let forced = read(
        "pomdp\nobservables o endobservables\nmodule m\n  s : [0..3];\n  o : [0..1];\n\
         [a] s=0 -> 0.5:(s'=1) + 0.5:(s'=2);\n  [b] s=1 -> (s'=3)&(o'=1);\n  [c] s=2 -> (s'=3)&(o'=1);\nendmodule\n",
        &[],
    );
    assert_eq!(forced.sink, None);
    let (s1, s3) = (state(&forced, "s=1,o=0"), state(&forced, "s=3,o=1"));
    for t in &forced.pomdp.transitions {
        assert_eq!(t.row(s1).cols, &[s3 as u32]);
    }
    assert_eq!(forced.deadlocks, vec![s3 as u32]);
    // With one state enabling two actions the sets must agree: an error.
    let e = prism::parse(
        "pomdp\nobservables o endobservables\nmodule m\n  s : [0..3];\n  o : [0..1];\n\
         [a] s=0 -> 0.5:(s'=1) + 0.5:(s'=2);\n  [b] s=0 -> (s'=1);\n  [b] s=1 -> (s'=3)&(o'=1);\n  [c] s=2 -> (s'=3)&(o'=1);\nendmodule\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("enable different actions"), "{e}");
    // Observed action sets: disabled actions lead to the sink.
    let sink = read(
        "pomdp\nobservables s endobservables\nmodule m\n  s : [0..1];\n\
         [a] s=0 -> (s'=1);\n  [b] s=0 -> true;\n  [a] s=1 -> true;\nendmodule\n",
        &[],
    );
    let s1 = state(&sink, "s=1");
    let b = sink.pomdp.actions.iter().position(|a| a == "b").unwrap();
    assert_eq!(
        sink.pomdp.transitions[b].row(s1).cols,
        &[sink.sink.unwrap()]
    );
}

#[test]
fn rewards_are_read_and_kept() {
    let m = read(
        "pomdp\nobservables s endobservables\nmodule m\n  s : [0..2];\n\
         [a] s<2 -> (s'=s+1);\n  [b] s<2 -> true;\n  [] s=2 -> true;\nendmodule\n\
         rewards \"cost\"\n  [a] true : 2;\n  [a] s=1 : 0.5;\n  s=2 : 7;\n  [] true : 1;\nendrewards\nrewards\n  [b] true : 3;\nendrewards\n",
        &[],
    );
    assert_eq!(m.rewards.len(), 2);
    let cost = &m.rewards[0];
    assert_eq!(cost.name.as_deref(), Some("cost"));
    let act = |n: &str| m.pomdp.actions.iter().position(|a| a == n).unwrap();
    let (s0, s1, s2) = (state(&m, "s=0"), state(&m, "s=1"), state(&m, "s=2"));
    assert_eq!(cost.action[act("a")][s0], 2.0);
    assert_eq!(cost.action[act("a")][s1], 2.5);
    assert_eq!(cost.action[act("b")][s1], 0.0);
    assert_eq!(cost.action[act("_tau")][s2], 1.0);
    assert_eq!(cost.state[s2], 7.0);
    assert_eq!(m.rewards[1].name, None);
    assert_eq!(m.rewards[1].action[act("b")][s0], 3.0);
    // The POMDP itself keeps zero rewards (probabilities only).
    assert!(m.pomdp.rewards.iter().flatten().all(|&r| r == 0.0));
}

#[test]
fn undefined_constants_are_listed_without_exploring() {
    let text = "pomdp\nobservables x endobservables\nconst int N;\nconst double p;\nconst bool b;\nconst K;\nconst int D = 2;\n\
                module m\n  x : [0..N];\nendmodule\n";
    let u = prism::undefined_constants(text).unwrap();
    let got: Vec<(String, prism::ConstType, usize, usize)> = u
        .into_iter()
        .map(|c| (c.name, c.ty, c.line, c.column))
        .collect();
    assert_eq!(
        got,
        vec![
            ("N".into(), prism::ConstType::Int, 3, 11),
            ("p".into(), prism::ConstType::Double, 4, 14),
            ("b".into(), prism::ConstType::Bool, 5, 12),
            ("K".into(), prism::ConstType::Int, 6, 7),
        ]
    );
    assert_eq!(
        prism::parse_constants("N=5, R=3,K=min(1,2)").unwrap(),
        vec![
            ("N".to_string(), "5".to_string()),
            ("R".to_string(), "3".to_string()),
            ("K".to_string(), "min(1,2)".to_string())
        ]
    );
    assert!(prism::parse_constants("N=1:5").is_err());
    assert!(prism::parse_constants("N").is_err());
}

#[test]
fn the_memory_limit_stops_exploration_with_an_error() {
    let text = "pomdp\nobservables s endobservables\nmodule m\n  s : [0..100000];\n  [a] s<100000 -> (s'=s+1);\nendmodule\n";
    let config = PrismConfig {
        memory: pomcheck::model::memory::MemoryLimit { bytes: 1 << 20 },
        ..PrismConfig::default()
    };
    let e = prism::parse_with(text, &config).unwrap_err();
    assert!(matches!(e.kind, prism::PrismErrorKind::TooLarge(_)), "{e}");
    assert_eq!((e.line, e.column), (5, 3));
    assert!(e.to_string().contains("memory limit"), "{e}");
}
