//! Values of the test models, known by hand, through the product: a PRISM
//! file and a DRN file of one model, and a `.prism` converted to `.pomdp`
//! (with its labels sidecar), give the same reachability problem and the
//! same bounds.
//!
//! The bounds come from an exact finite-horizon belief search on the
//! reachability POMDP (lower: success collected within the horizon; upper:
//! the product's sound MDP upper bound at the leaves), so they are certified
//! without the SARSOP solver. The tiger's value is 0.85 (listen once, open
//! the door away from the sound); both bounds meet there.

use pomcheck::ltl;
use pomcheck::model::prism::{self, labels_sidecar, PrismModel};
use pomcheck::model::{cassandra, drn, labels, Pomdp};
use pomcheck::product::{reduce, ProductConfig, ReachabilityProblem};
use pomcheck::props;

fn read(name: &str) -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/prism/").to_string() + name;
    std::fs::read_to_string(path).unwrap()
}

fn problem(m: &PrismModel, property: &str) -> ReachabilityProblem {
    let p = props::parse_property(property, m).unwrap();
    let mut pomdp = m.pomdp.clone();
    p.apply_labels(&mut pomdp);
    problem_of(&pomdp, &p.ltl)
}

fn problem_of(pomdp: &Pomdp, ltl: &str) -> ReachabilityProblem {
    let f = ltl::parse(ltl).unwrap();
    reduce(pomdp, &f, &ProductConfig::default()).unwrap()
}

/// `(lower, upper)` on the value of the unnormalised belief `beta` with
/// `depth` steps of exact lookahead.
fn bounds(p: &ReachabilityProblem, beta: &[(u32, f64)], depth: usize) -> (f64, f64) {
    let succ: f64 = beta
        .iter()
        .filter(|(s, _)| p.success[*s as usize])
        .map(|x| x.1)
        .sum();
    let rest: Vec<(u32, f64)> = beta
        .iter()
        .copied()
        .filter(|(s, _)| !p.success[*s as usize])
        .collect();
    let optimistic: f64 = rest
        .iter()
        .map(|&(s, b)| b * p.state_upper[s as usize])
        .sum();
    if depth == 0 || optimistic == 0.0 {
        return (succ, succ + optimistic);
    }
    let m = &p.pomdp;
    let mut best = (0.0f64, 0.0f64);
    for a in 0..m.n_actions() {
        // β'_{a,o}(s') = Σ_s β(s) T(s'|s,a) O(o|s',a), split by observation.
        let mut next: std::collections::BTreeMap<u32, std::collections::BTreeMap<u32, f64>> =
            Default::default();
        for &(s, b) in &rest {
            for (t, pt) in m.transitions[a].row(s as usize).iter() {
                for (o, po) in m.observation_probs[a].row(t as usize).iter() {
                    *next.entry(o).or_default().entry(t).or_default() += b * pt * po;
                }
            }
        }
        let (mut lo, mut hi) = (0.0, 0.0);
        for (_, beta2) in next {
            let beta2: Vec<(u32, f64)> = beta2.into_iter().collect();
            let (l, h) = bounds(p, &beta2, depth - 1);
            lo += l;
            hi += h;
        }
        best = (best.0.max(lo), best.1.max(hi));
    }
    (succ + best.0, succ + best.1)
}

fn value(p: &ReachabilityProblem) -> (f64, f64) {
    bounds(p, &p.pomdp.initial, 6)
}

#[test]
fn tiger_value_is_0_85_from_prism_and_drn() {
    let a = prism::parse(&read("tiger.prism")).unwrap();
    let b = drn::parse(&read("tiger.drn")).unwrap();
    let pa = problem(&a, "Pmax=? [ F \"won\" ]");
    let pb = problem(&b, "Pmax=? [ F \"won\" ]");
    assert_eq!(pa.stats.product_states, pb.stats.product_states);
    assert_eq!(pa.pomdp.n_states(), pb.pomdp.n_states());
    let (va, vb) = (value(&pa), value(&pb));
    for (lo, hi) in [va, vb] {
        assert!(
            (lo - 0.85).abs() < 1e-12 && (hi - 0.85).abs() < 1e-12,
            "[{lo}, {hi}]"
        );
    }
    // The fully observable MDP knows where the tiger is: its bound is 1.
    assert!((pa.mdp_value().1 - 1.0).abs() < 1e-6);
    // Opening a door at once is worth 1/2; the disabled second listen can
    // never help (the sink is rejecting): still 0.85 with `G !"lost"`.
    let pc = problem(&a, "Pmax=? [ G !\"lost\" & F \"done\" ]");
    let (lo, hi) = value(&pc);
    assert!(
        (lo - 0.85).abs() < 1e-12 && (hi - 0.85).abs() < 1e-12,
        "[{lo}, {hi}]"
    );
    // Without the sink conjunct a safety objective would be fooled by the
    // sink: entering it (a second listen) keeps `G !"lost"` true forever.
    let fooled = problem_of(&a.pomdp, "G !\"lost\"");
    assert!((value(&fooled).0 - 1.0).abs() < 1e-12);
    let honest = problem(&a, "Pmax=? [ G !\"lost\" ]");
    let (lo, hi) = value(&honest);
    assert!(
        (lo - 0.85).abs() < 1e-12 && (hi - 0.85).abs() < 1e-12,
        "[{lo}, {hi}]"
    );
}

#[test]
fn grid_prism_drn_and_converted_pomdp_agree() {
    let a = prism::parse(&read("grid.prism")).unwrap();
    let b = drn::parse(&read("grid.drn")).unwrap();
    let property = "Pmax=? [ !\"trap\" U \"goal\" ]";
    let pa = problem(&a, property);
    let pb = problem(&b, property);
    // .prism → .pomdp + sidecar → the same problem.
    let mut c = cassandra::parse(&cassandra::write(&a.pomdp)).unwrap();
    labels::apply(
        &mut c,
        &labels::parse_sidecar(&labels_sidecar(&a.pomdp)).unwrap(),
    )
    .unwrap();
    let pc = problem_of(&c, &props::parse_property(property, &a).unwrap().ltl);
    let depth = 3;
    let init = |p: &ReachabilityProblem| bounds(p, &p.pomdp.initial, depth);
    let (va, vb, vc) = (init(&pa), init(&pb), init(&pc));
    assert_eq!(pa.stats.product_states, pb.stats.product_states);
    assert_eq!(pa.stats.product_states, pc.stats.product_states);
    for v in [vb, vc] {
        assert!(
            (v.0 - va.0).abs() < 1e-9 && (v.1 - va.1).abs() < 1e-9,
            "{v:?} vs {va:?}"
        );
    }
    let (ma, mb) = (pa.mdp_value(), pb.mdp_value());
    assert!((ma.0 - mb.0).abs() < 1e-9 && (ma.1 - mb.1).abs() < 1e-9);
    // Sound: lower ≤ upper ≤ the MDP upper bound. The goal is at least 4
    // moves away, so 3 steps collect nothing yet.
    assert!(va.0 <= va.1 + 1e-12 && va.1 <= ma.1 + 1e-9, "{va:?} {ma:?}");
    assert_eq!(va.0, 0.0);
    // Walking along the walls avoids the trap surely when the cell is known.
    assert!((ma.1 - 1.0).abs() < 1e-6, "{ma:?}");
}

/// SARSOP's certified bounds on `problem`, to `precision` or a budget of
/// 1,000 backups (never the clock: Tiger converges to 1e-6 after 2).
fn sarsop(p: &ReachabilityProblem, precision: f64) -> (f64, f64) {
    use pomcheck::solver::{self, SolverConfig, SolverKind, StateBounds};
    let bounds = StateBounds {
        upper: Some(p.state_upper.clone()),
        lower: Some(p.state_lower.clone()),
    };
    let config = SolverConfig {
        precision,
        max_backups: Some(1_000),
        ..SolverConfig::default()
    };
    let s = solver::solve(
        SolverKind::Sarsop,
        std::sync::Arc::new(p.pomdp.clone()),
        bounds,
        config,
    )
    .unwrap();
    (s.progress.lower, s.progress.upper)
}

#[test]
fn sarsop_gives_the_same_bounds_on_prism_drn_and_converted_pomdp() {
    let a = prism::parse(&read("tiger.prism")).unwrap();
    let b = drn::parse(&read("tiger.drn")).unwrap();
    let property = "Pmax=? [ F \"won\" ]";
    let (pa, pb) = (problem(&a, property), problem(&b, property));
    let mut c = cassandra::parse(&cassandra::write(&a.pomdp)).unwrap();
    labels::apply(
        &mut c,
        &labels::parse_sidecar(&labels_sidecar(&a.pomdp)).unwrap(),
    )
    .unwrap();
    let pc = problem_of(&c, &props::parse_property(property, &a).unwrap().ltl);
    let (va, vb, vc) = (sarsop(&pa, 1e-6), sarsop(&pb, 1e-6), sarsop(&pc, 1e-6));
    for v in [va, vb, vc] {
        assert!(
            v.0 <= 0.85 + 1e-9 && 0.85 <= v.1 + 1e-9,
            "{v:?} must contain 0.85"
        );
        assert!(v.1 - v.0 <= 1e-6, "{v:?} did not converge");
    }
    for v in [vb, vc] {
        assert!(
            (v.0 - va.0).abs() < 1e-9 && (v.1 - va.1).abs() < 1e-9,
            "{v:?} vs {va:?}"
        );
    }
}

/// `Pmin(φ) = 1 − Pmax(¬φ)` over the same observation-based strategies: on
/// the tiger, `Pmin(F "won") = 0.15` (listen, then open the door the sound
/// came from), while `Pmax(F "won") = 0.85`.
#[test]
fn pmin_is_one_minus_pmax_of_the_negation() {
    let a = prism::parse(&read("tiger.prism")).unwrap();
    let p = props::parse_property("Pmin=? [ F \"won\" ]", &a).unwrap();
    assert!(p.negated);
    let mut pomdp = a.pomdp.clone();
    p.apply_labels(&mut pomdp);
    let (lo, hi) = value(&problem_of(&pomdp, &p.ltl));
    assert!(
        (lo - 0.85).abs() < 1e-12 && (hi - 0.85).abs() < 1e-12,
        "Pmax(¬F won) in [{lo}, {hi}]"
    );
    let (min_lo, min_hi) = props::flip_bounds(lo, hi);
    assert!(min_lo <= min_hi);
    assert!(
        (min_lo - 0.15).abs() < 1e-12 && (min_hi - 0.15).abs() < 1e-12,
        "Pmin in [{min_lo}, {min_hi}]"
    );
    // The command line prints the flipped bounds too.
    let dir = std::env::temp_dir().join(format!("pomcheck-pmin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let props_file = dir.join("tiger.props");
    std::fs::write(
        &props_file,
        "\"lo\": Pmin=? [ F \"won\" ];\n\"hi\": Pmax=? [ F \"won\" ];\n",
    )
    .unwrap();
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/prism/tiger.prism");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pomcheck"))
        .args([
            "check",
            model,
            "--props",
            props_file.to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v.as_array().unwrap();
    assert_eq!(rows[0]["negated"], true);
    let (l, u) = (
        rows[0]["pmin"]["lower"].as_f64().unwrap(),
        rows[0]["pmin"]["upper"].as_f64().unwrap(),
    );
    assert!(
        l <= 0.15 + 1e-9 && 0.15 - 1e-9 <= u && u - l < 1e-3,
        "[{l}, {u}]"
    );
    assert!(rows[1].get("negated").is_none());
    std::fs::remove_dir_all(&dir).ok();
}
