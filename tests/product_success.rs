//! Success states per Rabin pair, against the reference implementation's
//! whole-MEC rule, and MECs of products.

use pomcheck::automaton::Dra;
use pomcheck::graph::{maximal_end_components, Mecs};
use pomcheck::product::fixtures::{fg_dra, stay_or_go};
use pomcheck::product::success::success_states;
use pomcheck::product::{build, explore, Product, ProductConfig};

/// The reference's rule: a whole MEC of the product is accepting when its
/// automaton states meet `Inf` and miss `Fin` of some pair.
fn whole_mec_rule(product: &Product, dra: &Dra) -> Vec<bool> {
    let n = product.mdp.n_states();
    let mecs = maximal_end_components(&product.mdp, &vec![true; n]);
    let members = mecs.members();
    let mut success = vec![false; n];
    for states in &members {
        let qs: Vec<u32> = states
            .iter()
            .map(|&p| product.aut_state[p as usize])
            .collect();
        let accepted = dra.pairs.iter().any(|pair| {
            qs.iter().any(|q| pair.inf.contains(q)) && !qs.iter().any(|q| pair.fin.contains(q))
        });
        if accepted {
            for &p in states {
                success[p as usize] = true;
            }
        }
    }
    success
}

#[test]
fn the_whole_mec_rule_misses_an_accepting_end_component_inside_a_mec() {
    let model = stay_or_go();
    let dra = fg_dra("p");
    let product = explore(&model, &dra, &ProductConfig::default()).unwrap();
    // x_q1, y_q0 (each state reads its own label on entry), in one MEC
    // that meets Fin {q0} and Inf {q1}.
    assert_eq!(product.model_state, vec![0, 1]);
    assert_eq!(product.aut_state, vec![1, 0]);
    let n = product.mdp.n_states();
    let mecs = maximal_end_components(&product.mdp, &vec![true; n]);
    assert_eq!(mecs.count, 1);
    assert!(mecs.component.iter().all(|&c| c != Mecs::NONE));

    let reference = whole_mec_rule(&product, &dra);
    assert_eq!(reference, vec![false, false]);
    let ours = success_states(&product.mdp, &product.aut_state, &dra);
    // Only (x, q1), with `stay`: the end component avoiding Fin.
    assert_eq!(ours.success, vec![true, false]);
    assert_eq!(ours.mecs, 1);

    // The value: 1 (stay at x forever); the reference rule would give 0.
    let p = build(&model, &dra, &ProductConfig::default()).unwrap();
    let (lo, hi) = p.mdp_value();
    assert!(lo > 1.0 - 1e-9 && hi == 1.0, "[{lo}, {hi}]");
}

#[test]
fn without_the_inner_end_component_fg_fails() {
    // Make `stay` at x leave to y too: then every end component visits y
    // (label !p) infinitely often and F G p has value 0.
    let mut model = stay_or_go();
    model.transitions[0] =
        pomcheck::model::SparseMatrix::from_rows(2, vec![vec![(1, 1.0)], vec![(0, 1.0)]]);
    let dra = fg_dra("p");
    let product = explore(&model, &dra, &ProductConfig::default()).unwrap();
    let ours = success_states(&product.mdp, &product.aut_state, &dra);
    assert!(ours.success.iter().all(|&s| !s));
    let p = build(&model, &dra, &ProductConfig::default()).unwrap();
    assert_eq!(p.mdp_value(), (0.0, 0.0));
    assert_eq!(p.stats.success_states, 0);
}
