//! Both printed bounds on the cases whose values are known by hand
//! (`ltl-semantics.md` §5 and §6, issue 24): the lower bound is a named
//! controller's exact value, the upper bound the smaller of the proxy's and
//! φ's own; each must meet the hand-computed value, and the report must say
//! which mechanism found it. Also: a certificate cut by its work budget or
//! its deadline says so and stays sound, and random formulas × random models
//! run through the whole check without a panic.

use std::path::PathBuf;

use pomcheck::ltl;
use pomcheck::model::load::load_model;
use pomcheck::model::{Labels, Pomdp, SparseMatrix};
use pomcheck::pipeline::{self, CheckConfig, Source, UpperSource};
use pomcheck::search::Cut;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn model(name: &str) -> Pomdp {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/ltl")
        .join(name);
    load_model(path.to_str().unwrap()).unwrap()
}

fn config() -> CheckConfig {
    CheckConfig {
        precision: 1e-6,
        timeout: None,
        max_backups: Some(20_000),
        ..CheckConfig::default()
    }
}

/// The bounds of `phi` on `m` meet `value` from both sides (within `tol`).
fn meets(m: &Pomdp, phi: &str, value: f64, tol: f64) -> pipeline::Checked {
    let c = pipeline::check_full(m, phi, &config()).unwrap();
    let r = &c.report;
    assert!(
        r.lower <= value + 1e-12 && r.upper >= value - 1e-12,
        "{phi}: [{}, {}] excludes the value {value}",
        r.lower,
        r.upper
    );
    assert!(
        r.lower >= value - tol && r.upper <= value + tol,
        "{phi}: [{}, {}] is not within {tol} of {value} (lower from {}, upper from {})",
        r.lower,
        r.upper,
        r.lower_source,
        r.upper_source
    );
    c
}

#[test]
fn guess_g_p_is_one_half_on_both_sides() {
    let c = meets(&model("guess.json"), "G p", 0.5, 1e-9);
    assert_eq!(c.certificate.upper_source, UpperSource::Safety);
    assert!(c.certificate.proxy_upper > 0.999, "the proxy says 1");
    assert_eq!(c.report.upper_source, "safety fixpoint");
}

#[test]
fn alternate_g_f_p_is_one() {
    let c = meets(&model("alternate.json"), "G F p", 1.0, 1e-9);
    assert_ne!(c.certificate.source, Source::Always("a".into()));
}

#[test]
fn co_safe_f_g_is_one_half_from_the_exact_proxy() {
    let c = meets(&model("cosafe.json"), "F g", 0.5, 1e-6);
    assert!(c.report.proxy_exact);
    assert_eq!(c.certificate.source, Source::ProxyPlan);
    assert_eq!(c.certificate.upper_source, UpperSource::Proxy);
}

#[test]
fn per_pair_f_g_p_is_one() {
    meets(&model("perpair.json"), "F G p", 1.0, 1e-9);
}

#[test]
fn sense_g_p_is_nine_tenths_on_both_sides() {
    let c = meets(&model("sense.json"), "G p", 0.9, 1e-9);
    assert_eq!(c.certificate.upper_source, UpperSource::Safety);
}

#[test]
fn blind_f_g_p_is_one_by_the_two_node_search() {
    // §6's transient mass: "alternate a1, a0" wins surely, while every
    // support the agent can hold contains the ¬p state `s2`, so the support
    // certificate is 0; the controller search finds the alternation.
    let m = model("blind.json");
    let c = meets(&m, "F G p", 1.0, 1e-9);
    match &c.certificate.source {
        Source::Search { family, .. } => {
            assert_eq!(family.memory, 2, "{family}");
            assert!(!family.reads_observation);
        }
        other => panic!("the lower bound comes from {other}, not the search"),
    }
    let supports = c.certificate.supports.as_ref().expect("supports ran");
    assert_eq!(supports.winning, vec![0], "no support wins: {supports:?}");
    // The controller written out evaluates to the same value.
    let ctrl = c.certificate.controller.as_ref().unwrap();
    let text = pomcheck::controller::fsc::write(ctrl, &m);
    let ev = pipeline::evaluate(&m, "F G p", &text, &Default::default()).unwrap();
    assert_eq!(ev.report.exact.map(|f| f.to_string()), Some("1".into()));
    // Without the search nothing certifies it.
    let mut no_search = config();
    no_search.certify.search = None;
    let c = pipeline::check_full(&m, "F G p", &no_search).unwrap();
    assert_eq!(c.report.lower, 0.0, "{:?}", c.report);
}

#[test]
fn safety_formulas_get_their_own_upper_bound() {
    // "guess" relabelled: each formula says "never enter `bad`" in its own
    // words, so its value is ½ (the first action is a blind guess), while
    // the proxy's accepting end components {x}, {y} are reached surely.
    let mut m = model("guess.json");
    m.labels.state.insert("q".into(), vec![0, 1, 2]);
    m.labels.state.insert("bad".into(), vec![3]);
    m.labels.state.insert("req".into(), vec![0]);
    m.labels.state.insert("ack".into(), vec![1, 2]);
    for phi in ["G (p -> X q)", "G !bad & G (req -> X ack)", "G (p | X q)"] {
        let c = meets(&m, phi, 0.5, 1e-9);
        assert_eq!(c.certificate.upper_source, UpperSource::Safety, "{phi}");
        assert!(c.certificate.proxy_upper > 0.999, "{phi}: the proxy says 1");
    }
}

#[test]
fn drone_7_never_detected_and_patrolling_b_is_one_minus_one_ninety_sixth() {
    // The agent may start next to A and step onto it at once (2 of its 48
    // cells, 1/4 each): 1/96 is lost whatever the drone does, and one backup
    // at b0 proves it; after hovering once the drone wins surely, which the
    // guided supports and the support planner find at the default settings
    // (full enumeration needs 92,841 supports).
    let m = load_model("drone:7:unrestricted").unwrap();
    let c = pipeline::check_full(&m, "G !det & GF b", &CheckConfig::default()).unwrap();
    let value = 1.0 - 1.0 / 96.0;
    let r = &c.report;
    assert!(r.lower >= value - 1e-9, "{r:?}");
    assert!(r.upper <= value + 1e-9, "{r:?}");
    assert!(c.certificate.supports.as_ref().unwrap().supports <= 10_000);
}

#[test]
fn a_cut_certificate_says_so_and_stays_sound() {
    let m = model("blind.json");
    let mut tight = config();
    tight.certify.max_work = 30;
    let c = pipeline::check_full(&m, "F G p", &tight).unwrap();
    assert_eq!(c.certificate.cut, Some(Cut::Work), "{:?}", c.certificate);
    assert!(c.report.lower <= c.report.upper);
    assert!(
        c.certificate
            .candidates
            .iter()
            .any(|k| k.name == Source::Uniform),
        "the uniform strategy is always evaluated"
    );
    let mut late = config();
    late.certify.deadline = Some(web_time::Instant::now());
    let c = pipeline::check_full(&m, "F G p", &late).unwrap();
    assert_eq!(c.certificate.cut, Some(Cut::Deadline));
    assert!(c.report.lower <= c.report.upper);
}

/// A random model with `n` states, 1–3 actions, 1–3 observations and
/// labels `p`, `q`, sometimes with an unreachable or absorbing state.
fn random_model(rng: &mut StdRng) -> Pomdp {
    let n = rng.random_range(1..=6);
    let n_a = rng.random_range(1..=3);
    let k = rng.random_range(1..=3);
    let row = |rng: &mut StdRng, cols: usize| -> Vec<(u32, f64)> {
        let m = rng.random_range(1..=cols.min(3));
        let mut c: Vec<u32> = (0..m).map(|_| rng.random_range(0..cols as u32)).collect();
        c.sort_unstable();
        c.dedup();
        let w = 1.0 / c.len() as f64;
        c.into_iter().map(|j| (j, w)).collect()
    };
    let transitions = (0..n_a)
        .map(|_| SparseMatrix::from_rows(n, (0..n).map(|_| row(rng, n))))
        .collect();
    let observation_probs = (0..n_a)
        .map(|_| SparseMatrix::from_rows(k, (0..n).map(|_| row(rng, k))))
        .collect();
    let mut labels = Labels::default();
    for name in ["p", "q"] {
        let v: Vec<u32> = (0..n as u32).filter(|_| rng.random_bool(0.5)).collect();
        labels.state.insert(name.into(), v);
    }
    Pomdp {
        states: (0..n).map(|i| format!("s{i}")).collect(),
        actions: (0..n_a).map(|i| format!("a{i}")).collect(),
        observations: (0..k).map(|i| format!("o{i}")).collect(),
        discount: 1.0,
        transitions,
        observation_probs,
        rewards: vec![vec![0.0; n]; n_a],
        initial: vec![(0, 1.0)],
        labels,
        terminal: Vec::new(),
    }
}

#[test]
fn random_formulas_on_random_models_never_panic() {
    let mut rng = StdRng::seed_from_u64(27);
    let aps = vec!["p".to_string(), "q".to_string()];
    let mut ran = 0;
    for round in 0..150 {
        let m = random_model(&mut rng);
        let size = rng.random_range(1..9);
        let phi = ltl::random::of_size(&mut rng, &aps, size);
        let text = phi.to_string();
        let mut config = CheckConfig {
            precision: 1e-4,
            timeout: None,
            max_backups: Some(rng.random_range(10..3_000)),
            ..CheckConfig::default()
        };
        // Now and then a budget that cuts the certificate.
        if round % 5 == 0 {
            config.certify.max_work = rng.random_range(1..2_000);
        }
        let Ok(c) = pipeline::check_full(&m, &text, &config) else {
            continue;
        };
        let r = &c.report;
        assert!(
            (0.0..=1.0).contains(&r.lower) && (0.0..=1.0).contains(&r.upper),
            "round {round} {text}: {r:?}"
        );
        assert!(r.lower <= r.upper + 1e-12, "round {round} {text}: {r:?}");
        ran += 1;
    }
    assert!(ran >= 100, "only {ran} rounds ran");
}
