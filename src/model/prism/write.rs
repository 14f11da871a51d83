//! Writing a POMDP as an explicit one-module PRISM program: the form of the
//! published benchmark files (`observables o`, one module, a state variable
//! `s` and an observation variable `o`), which any PRISM reader loads.
//!
//! **Where it fits.** `pomcheck convert MODEL -o OUT.prism` calls
//! [`explicit_program`]; reading the output back (here, in Storm or PRISM)
//! gives the same model: the same states in the same order, the same enabled
//! choices per state (so the same disabled-action sink), the same labels and
//! reward structures. Probabilities are printed in Rust's shortest
//! round-trip form, so the values read back are the very same `f64`s; a
//! first block of never-enabled commands fixes the order of the actions so
//! that a reader explores the states in the same order.
//!
//! **What a state enables** comes from [`super::PrismModel::enabled`] for
//! PRISM and DRN models; for other models every action is enabled
//! everywhere. The sink for disabled actions is not written: the reader
//! makes it again. Cost: linear in the model.

use std::fmt::Write;

use super::{RewardStructure, DISABLED_LABEL};
use crate::model::Pomdp;

/// The program text. `enabled[s]` lists the actions state `s` enables
/// (empty: a deadlock); `None` enables every action in every state. The
/// sink (the state labelled `__disabled`) is dropped, so it must be last.
pub fn explicit_program(
    pomdp: &Pomdp,
    enabled: Option<&[Vec<u32>]>,
    rewards: &[RewardStructure],
    source: &str,
) -> String {
    let sink = pomdp
        .labels
        .state
        .get(DISABLED_LABEL)
        .and_then(|v| v.first().copied());
    let n = match sink {
        Some(s) if s as usize + 1 == pomdp.n_states() => pomdp.n_states() - 1,
        _ => pomdp.n_states(),
    };
    let obs_of = |s: usize| -> u32 {
        pomdp
            .observation_probs
            .first()
            .and_then(|m| m.row(s).cols.first().copied())
            .unwrap_or(0)
    };
    let n_obs = (0..n).map(obs_of).max().map_or(1, |o| o as usize + 1);
    let all: Vec<u32> = (0..pomdp.n_actions() as u32).collect();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "// written by pomcheck convert from {source}: {n} states, {} actions, {n_obs} observations",
        pomdp.n_actions()
    );
    out.push_str("pomdp\n\nobservables o endobservables\n\nmodule model\n");
    let _ = writeln!(out, "  s : [0..{}];", n.saturating_sub(1));
    let _ = writeln!(out, "  o : [0..{}];", n_obs.saturating_sub(1));
    // Never enabled: they fix the order of the actions, and with it the
    // order in which a reader explores successors (unlabelled choices
    // first, then the labelled ones), so the states read back in this order.
    let (taus, named): (Vec<&String>, Vec<&String>) =
        pomdp.actions.iter().partition(|a| a.starts_with("_tau"));
    for a in taus.into_iter().chain(named) {
        let _ = writeln!(out, "  [{a}] false -> true;");
    }
    for s in 0..n {
        let acts = enabled.and_then(|e| e.get(s)).map_or(&all[..], |v| v);
        for &a in acts {
            let row = pomdp.transitions[a as usize].row(s);
            let _ = write!(out, "  [{}] s={s} ->", pomdp.actions[a as usize]);
            for (k, (t, p)) in row.iter().enumerate() {
                let sep = if k == 0 { " " } else { " + " };
                let _ = write!(out, "{sep}{p} : (s'={t}) & (o'={})", obs_of(t as usize));
            }
            out.push_str(";\n");
        }
    }
    out.push_str("endmodule\n\n");
    let init: Vec<String> = pomdp
        .initial
        .iter()
        .map(|&(s, _)| format!("(s={s} & o={})", obs_of(s as usize)))
        .collect();
    let _ = writeln!(out, "init {} endinit\n", init.join(" | "));
    for (name, states) in &pomdp.labels.state {
        if name == DISABLED_LABEL {
            continue;
        }
        let cond: Vec<String> = states
            .iter()
            .filter(|&&s| (s as usize) < n)
            .map(|s| format!("s={s}"))
            .collect();
        let cond = if cond.is_empty() {
            "false".to_string()
        } else {
            cond.join(" | ")
        };
        let _ = writeln!(out, "label \"{name}\" = {cond};");
    }
    for r in rewards {
        out.push('\n');
        match &r.name {
            Some(name) => {
                let _ = writeln!(out, "rewards \"{name}\"");
            }
            None => out.push_str("rewards\n"),
        }
        for (s, &x) in r.state.iter().enumerate().take(n) {
            if x != 0.0 {
                let _ = writeln!(out, "  s={s} : {x};");
            }
        }
        for (a, per_state) in r.action.iter().enumerate() {
            for (s, &x) in per_state.iter().enumerate().take(n) {
                if x != 0.0 {
                    let _ = writeln!(out, "  [{}] s={s} : {x};", pomdp.actions[a]);
                }
            }
        }
        out.push_str("endrewards\n");
    }
    out
}
