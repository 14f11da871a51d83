//! Breadth-first exploration of a parsed PRISM model from its initial
//! valuation: the reachable states, their enabled commands and successor
//! distributions, observations and labels.
//!
//! **Cost.** Commands are indexed by the value of the one variable that most
//! guards test with `var = constant` (the state variable of a flattened
//! model), so each state evaluates only the commands of its bucket plus the
//! commands without such a test: `O(reachable states × commands per bucket)`
//! instead of `O(states × commands)`. States are interned in a hash map from
//! valuation to index; the state limit is checked before each new state is
//! stored.

use std::collections::{BTreeMap, HashMap};

use super::explicit::{Choices, Explicit};
use super::expr::{EvalError, Value};
use super::syntax::{Command, Syntax};
use super::{PrismConfig, PrismError, PrismErrorKind};

/// The explored state space and each state's valuation.
pub(crate) struct Explored {
    pub explicit: Explicit,
    pub valuations: Vec<Vec<i64>>,
}

/// Explores `syn` from its initial valuation.
pub(crate) fn explore(syn: &Syntax, config: &PrismConfig) -> Result<Explored, PrismError> {
    let index = CommandIndex::new(syn);
    let init: Vec<i64> = syn.variables.iter().map(|v| v.init).collect();
    let mut ids: HashMap<Vec<i64>, u32> = HashMap::new();
    let mut valuations: Vec<Vec<i64>> = Vec::new();
    let mut obs_ids: HashMap<Vec<i64>, u32> = HashMap::new();
    let mut ex = Explicit {
        action_names: syn
            .actions
            .iter()
            .map(|a| {
                if a.is_empty() {
                    "_tau".to_string()
                } else {
                    a.clone()
                }
            })
            .collect(),
        ..Explicit::default()
    };
    let (ol, oc) = syn.observables_pos;
    intern(&init, &mut ids, &mut valuations, config, (ol, oc))?;
    let all_vars: Vec<usize> = (0..syn.variables.len()).collect();
    let mut n_entries = 0usize;
    let mut enabled: Vec<(u32, usize)> = Vec::new();
    let mut next = 0usize;
    while next < valuations.len() {
        let vals = valuations[next].clone();
        let state_name = valuation_name(syn, &vals, &all_vars);
        // Observation.
        let key: Vec<i64> = syn.observables.iter().map(|&v| vals[v]).collect();
        let n_obs = obs_ids.len() as u32;
        let o = *obs_ids.entry(key).or_insert_with(|| {
            ex.observation_names
                .push(valuation_name(syn, &vals, &syn.observables));
            n_obs
        });
        ex.observation_of.push(o);
        // Enabled commands, one per action.
        enabled.clear();
        for c in index.candidates(&vals) {
            let cmd = &syn.commands[c];
            let on = cmd
                .guard
                .eval_bool(&vals)
                .map_err(|e| eval_error(e, cmd.line, cmd.col, &state_name))?;
            if !on {
                continue;
            }
            if let Some(&(_, first)) = enabled.iter().find(|(a, _)| *a as usize == cmd.action) {
                let (a, b) = if syn.commands[first].line <= cmd.line {
                    (first, c)
                } else {
                    (c, first)
                };
                return Err(PrismError::at(
                    syn.commands[b].line,
                    syn.commands[b].col,
                    PrismErrorKind::OverlappingGuards {
                        action: syn.actions[cmd.action].clone(),
                        other_line: syn.commands[a].line,
                        state: state_name,
                    },
                ));
            }
            enabled.push((cmd.action as u32, c));
        }
        enabled.sort_unstable();
        let mut choices: Choices = Vec::with_capacity(enabled.len());
        for &(a, c) in &enabled {
            let dist = successors(
                syn,
                &syn.commands[c],
                &vals,
                &state_name,
                config,
                &mut ids,
                &mut valuations,
            )?;
            n_entries += dist.len();
            if n_entries > config.max_transitions {
                let cmd = &syn.commands[c];
                return Err(PrismError::at(
                    cmd.line,
                    cmd.col,
                    PrismErrorKind::TooManyTransitions {
                        limit: config.max_transitions,
                    },
                ));
            }
            choices.push((a, dist));
        }
        ex.choices.push(choices);
        ex.state_names.push(state_name);
        next += 1;
    }
    ex.labels = labels(syn, &valuations)?;
    ex.initial = 0;
    Ok(Explored {
        explicit: ex,
        valuations,
    })
}

/// The successor distribution of one enabled command.
fn successors(
    syn: &Syntax,
    cmd: &Command,
    vals: &[i64],
    state_name: &str,
    config: &PrismConfig,
    ids: &mut HashMap<Vec<i64>, u32>,
    valuations: &mut Vec<Vec<i64>>,
) -> Result<Vec<(u32, f64)>, PrismError> {
    let here = |kind| PrismError::at(cmd.line, cmd.col, kind);
    let action = || syn.actions[cmd.action].clone();
    let mut dist: Vec<(u32, f64)> = Vec::with_capacity(cmd.updates.len());
    let mut sum = 0.0;
    let mut target = vals.to_vec();
    for u in &cmd.updates {
        let p = match &u.prob {
            None => 1.0,
            Some(e) => e
                .eval(vals)
                .map_err(|e| eval_error(e, cmd.line, cmd.col, state_name))?
                .as_f64()
                .unwrap_or(f64::NAN),
        };
        if !(p.is_finite()
            && (-config.probability_tolerance..=1.0 + config.probability_tolerance).contains(&p))
        {
            return Err(here(PrismErrorKind::BadProbability {
                action: action(),
                value: p,
                state: state_name.to_string(),
            }));
        }
        sum += p;
        if p <= 0.0 {
            continue;
        }
        target.copy_from_slice(vals);
        for (v, e) in &u.assigns {
            let x = match e.eval(vals) {
                Ok(Value::Int(x)) => x,
                Ok(_) => return Err(eval_error(EvalError::Type, cmd.line, cmd.col, state_name)),
                Err(err) => return Err(eval_error(err, cmd.line, cmd.col, state_name)),
            };
            let decl = &syn.variables[*v];
            if x < decl.lo || x > decl.hi {
                return Err(here(PrismErrorKind::UpdateOutOfRange {
                    var: decl.name.clone(),
                    value: x,
                    lo: decl.lo,
                    hi: decl.hi,
                    state: state_name.to_string(),
                }));
            }
            target[*v] = x;
        }
        let t = intern(&target, ids, valuations, config, (cmd.line, cmd.col))?;
        dist.push((t, p));
    }
    if (sum - 1.0).abs() > config.probability_tolerance {
        return Err(here(PrismErrorKind::ProbabilitySum {
            action: action(),
            sum,
            state: state_name.to_string(),
        }));
    }
    if sum != 1.0 {
        for (_, p) in &mut dist {
            *p /= sum;
        }
    }
    Ok(dist)
}

fn intern(
    vals: &[i64],
    ids: &mut HashMap<Vec<i64>, u32>,
    valuations: &mut Vec<Vec<i64>>,
    config: &PrismConfig,
    (line, col): (usize, usize),
) -> Result<u32, PrismError> {
    if let Some(&id) = ids.get(vals) {
        return Ok(id);
    }
    if valuations.len() >= config.max_states {
        return Err(PrismError::at(
            line,
            col,
            PrismErrorKind::TooManyStates {
                limit: config.max_states,
            },
        ));
    }
    let id = valuations.len() as u32;
    ids.insert(vals.to_vec(), id);
    valuations.push(vals.to_vec());
    Ok(id)
}

fn labels(syn: &Syntax, valuations: &[Vec<i64>]) -> Result<BTreeMap<String, Vec<u32>>, PrismError> {
    let mut out = BTreeMap::new();
    for l in &syn.labels {
        let mut states = Vec::new();
        for (s, vals) in valuations.iter().enumerate() {
            let on = l.expr.eval_bool(vals).map_err(|e| {
                eval_error(
                    e,
                    l.line,
                    l.col,
                    &valuation_name(syn, vals, &(0..vals.len()).collect::<Vec<_>>()),
                )
            })?;
            if on {
                states.push(s as u32);
            }
        }
        out.insert(l.name.clone(), states);
    }
    Ok(out)
}

/// `s=3,o=1` for the variables `which`; `none` when `which` is empty.
pub(crate) fn valuation_name(syn: &Syntax, vals: &[i64], which: &[usize]) -> String {
    if which.is_empty() {
        return "none".to_string();
    }
    let mut s = String::new();
    for (k, &v) in which.iter().enumerate() {
        if k > 0 {
            s.push(',');
        }
        s.push_str(&syn.variables[v].name);
        s.push('=');
        s.push_str(&vals[v].to_string());
    }
    s
}

fn eval_error(e: EvalError, line: usize, col: usize, state: &str) -> PrismError {
    let what = match e {
        EvalError::Overflow => "integer overflow",
        EvalError::Type => "type mismatch",
    };
    PrismError::at(
        line,
        col,
        PrismErrorKind::Evaluation {
            what: what.to_string(),
            state: state.to_string(),
        },
    )
}

/// Commands bucketed by the value one variable must have for their guard.
struct CommandIndex {
    var: Option<usize>,
    buckets: HashMap<i64, Vec<usize>>,
    others: Vec<usize>,
}

impl CommandIndex {
    fn new(syn: &Syntax) -> CommandIndex {
        let mut conj: Vec<Vec<(usize, i64)>> = Vec::with_capacity(syn.commands.len());
        let mut counts = vec![0usize; syn.variables.len()];
        for c in &syn.commands {
            let mut v = Vec::new();
            c.guard.equality_conjuncts(&mut v);
            let mut seen: Vec<usize> = v.iter().map(|(x, _)| *x).collect();
            seen.sort_unstable();
            seen.dedup();
            for x in seen {
                counts[x] += 1;
            }
            conj.push(v);
        }
        let var = (0..counts.len())
            .filter(|&v| counts[v] > 0)
            .max_by_key(|&v| (counts[v], std::cmp::Reverse(v)));
        let mut buckets: HashMap<i64, Vec<usize>> = HashMap::new();
        let mut others = Vec::new();
        for (i, cs) in conj.iter().enumerate() {
            match var.and_then(|v| cs.iter().find(|(x, _)| *x == v)) {
                Some(&(_, value)) => buckets.entry(value).or_default().push(i),
                None => others.push(i),
            }
        }
        CommandIndex {
            var,
            buckets,
            others,
        }
    }

    /// The commands whose guard may hold in `vals`, in file order.
    fn candidates(&self, vals: &[i64]) -> Vec<usize> {
        let mut out = Vec::new();
        if let Some(b) = self.var.and_then(|v| self.buckets.get(&vals[v])) {
            out.extend_from_slice(b);
        }
        out.extend_from_slice(&self.others);
        out.sort_unstable();
        out
    }
}
