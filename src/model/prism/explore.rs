//! Breadth-first exploration of an elaborated PRISM model from its initial
//! states: the reachable states of the product of its modules, their choices
//! and successor distributions, observations, labels and rewards.
//!
//! **Semantics** (PRISM's and Storm's, `PrismNextStateGenerator`): a state is
//! a valuation of all variables. Its choices are, in this order, every
//! enabled `[]` command of every module (modules interleave), then for each
//! labelled action in order of first appearance, the combinations of one
//! enabled command for it in *every* module whose alphabet holds it (a module
//! without such an enabled command blocks the action); a combination's
//! distribution is the product of its commands' distributions, each update
//! applied to the old state. Targets reached twice in one choice are merged,
//! zero probabilities dropped. A state without choices is a deadlock (the
//! builder gives it a self-loop, and props the label `"deadlock"`).
//!
//! **Actions.** A labelled choice is named by its action; two enabled
//! combinations of one action in one state are an error (Storm's POMDP
//! canonicaliser refuses them too). `[]` choices of a module are named
//! `_tau` (`_tau_<module>` when several modules have `[]` commands); when a
//! module enables several `[]` commands at once, each gets its own name
//! `…_k` (its position among the module's `[]` commands), as Storm tells
//! unlabelled choices apart by the command they come from.
//!
//! **Cost.** Per module, commands are indexed by the value of the variable
//! its guards most often test with `var = constant`, so a state evaluates
//! only the commands of its bucket plus those without such a test. States
//! live in one flat array of values with an open-addressing index (no second
//! copy per state); the state, transition and memory limits of
//! [`PrismConfig`] are checked as states and transitions are added, so a
//! model too large is an error, never an abort.

use std::collections::{BTreeMap, HashMap};

use super::elaborate::{Command, Init, Model};
use super::explicit::{Choices, Explicit};
use super::expr::EvalError;
use super::{PrismConfig, PrismError, PrismErrorKind};
use crate::model::memory::MemoryError;

/// The most valuations `init … endinit` may make the explorer enumerate.
pub(crate) const MAX_INIT_VALUATIONS: u64 = 20_000_000;

/// The explored state space, with what the builder and `props` need.
pub(crate) struct Explored {
    pub explicit: Explicit,
    /// Per state, the value of every variable (Booleans as 0/1).
    pub valuations: Vec<Vec<i64>>,
    /// Per reward structure: per state its state reward, and per state and
    /// choice (in the order of [`Explicit::choices`]) its action reward.
    pub rewards: Vec<(Vec<f64>, Vec<Vec<f64>>)>,
    /// Things worth telling the user (deadlocks, actions that never fire).
    pub warnings: Vec<String>,
}

/// Reachable valuations, stored flat, with a hash index.
struct Store {
    width: usize,
    data: Vec<i64>,
    /// Open addressing: state index + 1, 0 for empty.
    table: Vec<u32>,
    len: usize,
}

fn hash(vals: &[i64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &v in vals {
        h = (h.rotate_left(5) ^ v as u64).wrapping_mul(0x0100_0000_01b3_5bd1);
    }
    h ^ (h >> 29)
}

impl Store {
    fn new(width: usize) -> Store {
        Store {
            width,
            data: Vec::new(),
            table: vec![0; 1024],
            len: 0,
        }
    }

    fn state(&self, i: usize) -> &[i64] {
        &self.data[i * self.width..(i + 1) * self.width]
    }

    fn find(&self, vals: &[i64]) -> Result<u32, usize> {
        let mask = self.table.len() - 1;
        let mut k = hash(vals) as usize & mask;
        loop {
            match self.table[k] {
                0 => return Err(k),
                id if self.state(id as usize - 1) == vals => return Ok(id - 1),
                _ => k = (k + 1) & mask,
            }
        }
    }

    /// The index of `vals`, and whether it is new.
    fn intern(&mut self, vals: &[i64]) -> (u32, bool) {
        match self.find(vals) {
            Ok(id) => (id, false),
            Err(slot) => {
                let id = self.len as u32;
                self.data.extend_from_slice(vals);
                self.len += 1;
                self.table[slot] = id + 1;
                if self.len * 2 > self.table.len() {
                    self.grow();
                }
                (id, true)
            }
        }
    }

    fn grow(&mut self) {
        let size = self.table.len() * 2;
        self.table = vec![0; size];
        let mask = size - 1;
        for id in 0..self.len {
            let mut k = hash(self.state(id)) as usize & mask;
            while self.table[k] != 0 {
                k = (k + 1) & mask;
            }
            self.table[k] = id as u32 + 1;
        }
    }
}

/// Commands of one module bucketed by the value one variable must have.
struct CommandIndex {
    var: Option<usize>,
    buckets: HashMap<i64, Vec<usize>>,
    others: Vec<usize>,
}

impl CommandIndex {
    fn new(commands: &[Command], n_vars: usize) -> CommandIndex {
        let mut conj: Vec<Vec<(usize, i64)>> = Vec::with_capacity(commands.len());
        let mut counts = vec![0usize; n_vars];
        for c in commands {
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
            .filter(|&v| counts[v] > 1)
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
    fn candidates(&self, vals: &[i64], out: &mut Vec<usize>) {
        out.clear();
        if let Some(b) = self.var.and_then(|v| self.buckets.get(&vals[v])) {
            out.extend_from_slice(b);
        }
        if out.is_empty() {
            out.extend_from_slice(&self.others);
            return;
        }
        out.extend_from_slice(&self.others);
        out.sort_unstable();
    }
}

/// Action names, interned.
struct Names {
    names: Vec<String>,
    ids: HashMap<String, u32>,
}

impl Names {
    fn id(&mut self, name: &str) -> u32 {
        if let Some(&i) = self.ids.get(name) {
            return i;
        }
        let i = self.names.len() as u32;
        self.names.push(name.to_string());
        self.ids.insert(name.to_string(), i);
        i
    }
}

/// `s=3,b=true` for the variables `which`; `none` when `which` is empty.
pub(crate) fn valuation_name(m: &Model, vals: &[i64], which: &[usize]) -> String {
    if which.is_empty() {
        return "none".to_string();
    }
    let mut s = String::new();
    for (k, &v) in which.iter().enumerate() {
        if k > 0 {
            s.push(',');
        }
        s.push_str(&m.vars[v].name);
        s.push('=');
        push_value(&mut s, vals[v], m.vars[v].is_bool);
    }
    s
}

fn push_value(s: &mut String, v: i64, is_bool: bool) {
    if is_bool {
        s.push_str(if v != 0 { "true" } else { "false" });
    } else {
        s.push_str(&v.to_string());
    }
}

fn state_name(m: &Model, vals: &[i64]) -> String {
    let all: Vec<usize> = (0..m.vars.len()).collect();
    valuation_name(m, vals, &all)
}

fn eval_error(e: EvalError, line: usize, col: usize, state: String) -> PrismError {
    PrismError::at(
        line,
        col,
        PrismErrorKind::Evaluation {
            what: e.to_string(),
            state,
        },
    )
}

/// One enabled command's branches: `(probability, update index)`.
type Branches = Vec<(f64, usize)>;

/// The explorer's working state.
struct Explorer<'m> {
    m: &'m Model,
    config: &'m PrismConfig,
    store: Store,
    index: Vec<CommandIndex>,
    names: Names,
    entries: usize,
    /// Estimated bytes per stored state (see [`Explorer::check_memory`]).
    per_state: u64,
}

impl Explorer<'_> {
    fn intern(&mut self, vals: &[i64], line: usize, col: usize) -> Result<u32, PrismError> {
        if let Ok(id) = self.store.find(vals) {
            return Ok(id);
        }
        if self.store.len >= self.config.max_states {
            return Err(PrismError::at(
                line,
                col,
                PrismErrorKind::TooManyStates {
                    limit: self.config.max_states,
                },
            ));
        }
        self.check_memory(line, col)?;
        Ok(self.store.intern(vals).0)
    }

    /// Refuses to grow past the memory limit: the final POMDP stores, per
    /// state and action, a transition row, an observation row and a reward
    /// (about 48 bytes), plus the valuation (twice), the name and the index.
    fn check_memory(&self, line: usize, col: usize) -> Result<(), PrismError> {
        let estimate = (self.store.len as u64 + 1)
            .saturating_mul(self.per_state + 48 * self.names.names.len().max(1) as u64)
            .saturating_add((self.entries as u64).saturating_mul(12));
        self.config
            .memory
            .check_bytes(estimate)
            .map_err(|e: MemoryError| PrismError::at(line, col, PrismErrorKind::TooLarge(e)))
    }

    /// The branches of an enabled command, probabilities checked.
    fn branches(&self, cmd: &Command, vals: &[i64], action: &str) -> Result<Branches, PrismError> {
        let tol = self.config.probability_tolerance;
        let here = |kind| PrismError::at(cmd.line, cmd.col, kind);
        let mut out = Vec::with_capacity(cmd.updates.len());
        let mut sum = 0.0;
        for (k, u) in cmd.updates.iter().enumerate() {
            let p = match &u.prob {
                None => 1.0,
                Some(e) => e
                    .eval(vals)
                    .map_err(|x| eval_error(x, cmd.line, cmd.col, state_name(self.m, vals)))?
                    .as_f64()
                    .unwrap_or(f64::NAN),
            };
            if !(p.is_finite() && (-tol..=1.0 + tol).contains(&p)) {
                return Err(here(PrismErrorKind::BadProbability {
                    action: action.to_string(),
                    value: p,
                    state: state_name(self.m, vals),
                }));
            }
            sum += p;
            if p > 0.0 {
                out.push((p, k));
            }
        }
        if (sum - 1.0).abs() > tol {
            return Err(here(PrismErrorKind::ProbabilitySum {
                action: action.to_string(),
                sum,
                state: state_name(self.m, vals),
            }));
        }
        if sum != 1.0 {
            for (p, _) in &mut out {
                *p /= sum;
            }
        }
        Ok(out)
    }

    /// The distribution of one combination of commands (one per module).
    fn distribution(
        &mut self,
        cmds: &[(usize, usize)],
        vals: &[i64],
        action: &str,
    ) -> Result<Vec<(u32, f64)>, PrismError> {
        let m = self.m;
        let mut lists: Vec<Branches> = Vec::with_capacity(cmds.len());
        for &(k, c) in cmds {
            lists.push(self.branches(&m.modules[k].commands[c], vals, action)?);
        }
        let mut dist: Vec<(u32, f64)> = Vec::new();
        let mut pick = vec![0usize; cmds.len()];
        let mut target = vals.to_vec();
        let mut writer: Vec<usize> = vec![usize::MAX; vals.len()];
        'combos: loop {
            let mut p = 1.0;
            target.copy_from_slice(vals);
            for (j, &(k, c)) in cmds.iter().enumerate() {
                let cmd = &m.modules[k].commands[c];
                let (q, u) = lists[j][pick[j]];
                p *= q;
                for (v, e) in &cmd.updates[u].assigns {
                    let x = e
                        .eval(vals)
                        .map_err(|x| eval_error(x, cmd.line, cmd.col, state_name(m, vals)))?;
                    let Some(x) = x.as_stored() else {
                        return Err(eval_error(
                            EvalError::NotAnInteger(x.as_f64().unwrap_or(f64::NAN)),
                            cmd.line,
                            cmd.col,
                            state_name(m, vals),
                        ));
                    };
                    let var = &m.vars[*v];
                    if x < var.lo || x > var.hi {
                        return Err(PrismError::at(
                            cmd.line,
                            cmd.col,
                            PrismErrorKind::UpdateOutOfRange {
                                var: var.name.clone(),
                                value: x,
                                lo: var.lo,
                                hi: var.hi,
                                state: state_name(m, vals),
                            },
                        ));
                    }
                    if writer[*v] != usize::MAX && writer[*v] != j {
                        let (k0, c0) = cmds[writer[*v]];
                        return Err(PrismError::at(
                            cmd.line,
                            cmd.col,
                            PrismErrorKind::SyncConflict {
                                var: var.name.clone(),
                                module: m.modules[k].name.clone(),
                                other_module: m.modules[k0].name.clone(),
                                other_line: m.modules[k0].commands[c0].line,
                                state: state_name(m, vals),
                            },
                        ));
                    }
                    writer[*v] = j;
                    target[*v] = x;
                }
            }
            for w in writer.iter_mut() {
                *w = usize::MAX;
            }
            if p > 0.0 {
                let (k, c) = cmds[0];
                let cmd = &m.modules[k].commands[c];
                let t = self.intern(&target, cmd.line, cmd.col)?;
                dist.push((t, p));
            }
            // Next combination (odometer).
            for j in (0..pick.len()).rev() {
                pick[j] += 1;
                if pick[j] < lists[j].len() {
                    continue 'combos;
                }
                pick[j] = 0;
            }
            break;
        }
        dist.sort_by_key(|&(t, _)| t);
        let mut merged: Vec<(u32, f64)> = Vec::with_capacity(dist.len());
        for (t, p) in dist {
            match merged.last_mut() {
                Some((u, q)) if *u == t => *q += p,
                _ => merged.push((t, p)),
            }
        }
        self.entries += merged.len();
        if self.entries > self.config.max_transitions {
            let (k, c) = cmds[0];
            let cmd = &m.modules[k].commands[c];
            return Err(PrismError::at(
                cmd.line,
                cmd.col,
                PrismErrorKind::TooManyTransitions {
                    limit: self.config.max_transitions,
                },
            ));
        }
        Ok(merged)
    }
}

/// Why a deadlock state has no choice: a synchronisation a module blocked.
struct Blocked {
    action: String,
    module: String,
    line: usize,
    blocker: String,
}

/// Explores `m` from its initial states.
pub(crate) fn explore(m: &Model, config: &PrismConfig) -> Result<Explored, PrismError> {
    let width = m.vars.len();
    let mut names = Names {
        names: Vec::new(),
        ids: HashMap::new(),
    };
    for a in &m.action_order {
        names.id(a);
    }
    let mut ex = Explorer {
        m,
        config,
        store: Store::new(width),
        index: m
            .modules
            .iter()
            .map(|md| CommandIndex::new(&md.commands, width))
            .collect(),
        names,
        entries: 0,
        per_state: 96 + 40 * width as u64,
    };
    let initial = initial_states(&mut ex)?;

    let mut obs_ids: HashMap<Vec<i64>, u32> = HashMap::new();
    let mut observation_of = Vec::new();
    let mut observation_names = Vec::new();
    let mut choices: Vec<Choices> = Vec::new();
    // Per state and choice: the labelled action it came from (`None`: `[]`).
    let mut kinds: Vec<Vec<Option<usize>>> = Vec::new();
    let mut fired = vec![false; m.actions.len()];
    let mut enabled_somewhere = vec![false; m.actions.len()];
    let mut deadlocks = 0usize;
    let mut first_deadlock: Option<(String, Option<Blocked>)> = None;

    let n_mod = m.modules.len();
    let mut cand = Vec::new();
    // Per module: enabled commands (indices), in file order.
    let mut enabled: Vec<Vec<usize>> = vec![Vec::new(); n_mod];
    let mut next = 0usize;
    while next < ex.store.len {
        let vals = ex.store.state(next).to_vec();
        // Observation.
        let mut key: Vec<i64> = m.observables.iter().map(|&v| vals[v]).collect();
        for o in &m.observable_exprs {
            let v = o
                .expr
                .eval(&vals)
                .map_err(|x| eval_error(x, o.line, o.col, state_name(m, &vals)))?;
            key.push(v.as_stored().unwrap_or(0));
        }
        let n_obs = obs_ids.len() as u32;
        let o = *obs_ids.entry(key.clone()).or_insert_with(|| {
            observation_names.push(observation_name(m, &vals, &key));
            n_obs
        });
        observation_of.push(o);

        // Enabled commands per module.
        for ((module, index), en) in m.modules.iter().zip(&ex.index).zip(enabled.iter_mut()) {
            index.candidates(&vals, &mut cand);
            en.clear();
            for &c in &cand {
                let cmd = &module.commands[c];
                let on = cmd
                    .guard
                    .eval_bool(&vals)
                    .map_err(|x| eval_error(x, cmd.line, cmd.col, state_name(m, &vals)))?;
                if on {
                    en.push(c);
                }
            }
        }
        let mut ch: Choices = Vec::new();
        let mut kind: Vec<Option<usize>> = Vec::new();
        // Unlabelled commands interleave.
        for (k, en) in enabled.iter().enumerate() {
            let taus: Vec<usize> = en
                .iter()
                .copied()
                .filter(|&c| m.modules[k].commands[c].action.is_none())
                .collect();
            for &c in &taus {
                let name = if taus.len() == 1 {
                    m.tau_names[k].clone()
                } else {
                    format!("{}_{}", m.tau_names[k], m.modules[k].commands[c].ordinal)
                };
                let id = ex.names.id(&name);
                let dist = ex.distribution(&[(k, c)], &vals, &name)?;
                ch.push((id, dist));
                kind.push(None);
            }
        }
        // Labelled actions synchronise.
        let mut acts: Vec<usize> = enabled
            .iter()
            .enumerate()
            .flat_map(|(k, cs)| {
                cs.iter()
                    .filter_map(move |&c| m.modules[k].commands[c].action)
            })
            .collect();
        acts.sort_unstable();
        acts.dedup();
        let mut blocked_here: Option<Blocked> = None;
        for a in acts {
            enabled_somewhere[a] = true;
            let mut combo: Vec<(usize, usize)> = Vec::new();
            let mut blocked = None;
            for (k, en) in enabled.iter().enumerate() {
                if m.modules[k].alphabet.binary_search(&a).is_err() {
                    continue;
                }
                let mine: Vec<usize> = en
                    .iter()
                    .copied()
                    .filter(|&c| m.modules[k].commands[c].action == Some(a))
                    .collect();
                match mine.as_slice() {
                    [] => {
                        blocked = Some(k);
                        break;
                    }
                    [c] => combo.push((k, *c)),
                    [c0, c1, ..] => {
                        let (l0, l1) = (&m.modules[k].commands[*c0], &m.modules[k].commands[*c1]);
                        return Err(PrismError::at(
                            l1.line,
                            l1.col,
                            PrismErrorKind::OverlappingGuards {
                                action: m.actions[a].clone(),
                                other_line: l0.line,
                                state: state_name(m, &vals),
                            },
                        ));
                    }
                }
            }
            if let Some(b) = blocked {
                if blocked_here.is_none() {
                    let owner = enabled.iter().enumerate().find_map(|(k, cs)| {
                        cs.iter()
                            .find(|&&c| m.modules[k].commands[c].action == Some(a))
                            .map(|&c| (k, c))
                    });
                    if let Some((k, c)) = owner {
                        blocked_here = Some(Blocked {
                            action: m.actions[a].clone(),
                            module: m.modules[k].name.clone(),
                            line: m.modules[k].commands[c].line,
                            blocker: m.modules[b].name.clone(),
                        });
                    }
                }
                continue;
            }
            fired[a] = true;
            let id = ex.names.id(&m.actions[a]);
            let dist = ex.distribution(&combo, &vals, &m.actions[a])?;
            ch.push((id, dist));
            kind.push(Some(a));
        }
        if ch.is_empty() {
            deadlocks += 1;
            if first_deadlock.is_none() {
                first_deadlock = Some((state_name(m, &vals), blocked_here.take()));
            }
        }
        // Sorted by action name id, as the builder expects (stable, and the
        // ids of one state's choices are distinct).
        let mut paired: Vec<_> = ch.into_iter().zip(kind).collect();
        paired.sort_by_key(|(c, _)| c.0);
        let (sorted, kind): (Choices, Vec<Option<usize>>) = paired.into_iter().unzip();
        kinds.push(kind);
        choices.push(sorted);
        next += 1;
    }

    let n = ex.store.len;
    let valuations: Vec<Vec<i64>> = (0..n).map(|i| ex.store.state(i).to_vec()).collect();
    let state_names: Vec<String> = valuations.iter().map(|v| state_name(m, v)).collect();
    let labels = labels(m, &valuations)?;
    let rewards = rewards(m, &valuations, &kinds)?;
    let mut warnings = Vec::new();
    if deadlocks > 0 {
        let (first, blocked) = first_deadlock.unwrap_or_default();
        let mut w = format!(
            "{deadlocks} reachable state{} enable no command (as PRISM and Storm do, each gets a self-loop and the label \"deadlock\"); the first is {first}",
            if deadlocks == 1 { "" } else { "s" },
        );
        if let Some(b) = blocked {
            w.push_str(&format!(
                ", where [{}] of module {} (line {}) is blocked by module {}",
                b.action, b.module, b.line, b.blocker
            ));
        }
        warnings.push(w);
    }
    for (a, name) in m.actions.iter().enumerate() {
        if enabled_somewhere[a] && !fired[a] {
            warnings.push(format!(
                "action [{name}] never fires: some module enables it in a reachable state, but the modules that share it never enable it together"
            ));
        }
    }
    let explicit = Explicit {
        state_names,
        observation_of,
        observation_names,
        action_names: ex.names.names,
        choices,
        labels,
        initial,
    };
    Ok(Explored {
        explicit,
        valuations,
        rewards,
        warnings,
    })
}

/// `x=1,…` for the observable variables, then `name=value` for each
/// observable expression; `none` when there are none.
fn observation_name(m: &Model, vals: &[i64], key: &[i64]) -> String {
    let mut s = if m.observables.is_empty() {
        String::new()
    } else {
        valuation_name(m, vals, &m.observables)
    };
    for (o, v) in m.observable_exprs.iter().zip(&key[m.observables.len()..]) {
        if !s.is_empty() {
            s.push(',');
        }
        s.push_str(&o.name);
        s.push('=');
        push_value(&mut s, *v, o.ty == super::expr::Ty::Bool);
    }
    if s.is_empty() {
        s.push_str("none");
    }
    s
}

/// The initial states: the initial valuation, or every valuation satisfying
/// `init … endinit`, enumerated over the variables' ranges.
fn initial_states(ex: &mut Explorer<'_>) -> Result<Vec<u32>, PrismError> {
    let m = ex.m;
    match &m.init {
        Init::Values(v) => {
            let (l, c) = m.observables_pos;
            Ok(vec![ex.intern(v, l, c)?])
        }
        Init::Expr(e, line, col) => {
            // Variables the expression fixes with a top-level `v = c`
            // conjunct are not enumerated (`init x=0 & y<3 endinit`).
            let mut fixed: Vec<Option<i64>> = vec![None; m.vars.len()];
            let mut eqs = Vec::new();
            e.equality_conjuncts(&mut eqs);
            for (v, c) in eqs {
                if fixed[v].is_some_and(|d| d != c) || c < m.vars[v].lo || c > m.vars[v].hi {
                    return Err(PrismError::at(*line, *col, PrismErrorKind::NoInitialState));
                }
                fixed[v] = Some(c);
            }
            let (lo, hi): (Vec<i64>, Vec<i64>) = m
                .vars
                .iter()
                .zip(&fixed)
                .map(|(v, f)| f.map_or((v.lo, v.hi), |c| (c, c)))
                .unzip();
            let count = lo.iter().zip(&hi).fold(1u64, |acc, (l, h)| {
                acc.saturating_mul((h - l).unsigned_abs().saturating_add(1))
            });
            if count > MAX_INIT_VALUATIONS {
                return Err(PrismError::at(
                    *line,
                    *col,
                    PrismErrorKind::TooManyInitialValuations {
                        count,
                        limit: MAX_INIT_VALUATIONS,
                    },
                ));
            }
            let mut vals = lo.clone();
            let mut out = Vec::new();
            'all: loop {
                let on = e
                    .eval_bool(&vals)
                    .map_err(|x| eval_error(x, *line, *col, state_name(m, &vals)))?;
                if on {
                    out.push(ex.intern(&vals, *line, *col)?);
                }
                for k in (0..vals.len()).rev() {
                    if vals[k] < hi[k] {
                        vals[k] += 1;
                        continue 'all;
                    }
                    vals[k] = lo[k];
                }
                break;
            }
            if out.is_empty() {
                return Err(PrismError::at(*line, *col, PrismErrorKind::NoInitialState));
            }
            Ok(out)
        }
    }
}

fn labels(m: &Model, valuations: &[Vec<i64>]) -> Result<BTreeMap<String, Vec<u32>>, PrismError> {
    let mut out = BTreeMap::new();
    for l in &m.labels {
        let mut states = Vec::new();
        for (s, vals) in valuations.iter().enumerate() {
            let on = l
                .expr
                .eval_bool(vals)
                .map_err(|x| eval_error(x, l.line, l.col, state_name(m, vals)))?;
            if on {
                states.push(s as u32);
            }
        }
        out.insert(l.name.clone(), states);
    }
    Ok(out)
}

fn reward_value(
    m: &Model,
    it: &super::elaborate::RewardItem,
    vals: &[i64],
) -> Result<f64, PrismError> {
    let err = |x| eval_error(x, it.line, it.col, state_name(m, vals));
    if !it.guard.eval_bool(vals).map_err(err)? {
        return Ok(0.0);
    }
    Ok(it
        .value
        .eval(vals)
        .map_err(err)?
        .as_f64()
        .unwrap_or(f64::NAN))
}

/// Per reward structure: state rewards, and action rewards per choice.
#[allow(clippy::type_complexity)]
fn rewards(
    m: &Model,
    valuations: &[Vec<i64>],
    kinds: &[Vec<Option<usize>>],
) -> Result<Vec<(Vec<f64>, Vec<Vec<f64>>)>, PrismError> {
    let mut out = Vec::with_capacity(m.rewards.len());
    for r in &m.rewards {
        let mut state = vec![0.0; valuations.len()];
        let mut action: Vec<Vec<f64>> = kinds.iter().map(|k| vec![0.0; k.len()]).collect();
        for (s, vals) in valuations.iter().enumerate() {
            for it in &r.items {
                match it.action {
                    None => state[s] += reward_value(m, it, vals)?,
                    Some(a) => {
                        for (c, kind) in kinds[s].iter().enumerate() {
                            if *kind == a {
                                action[s][c] += reward_value(m, it, vals)?;
                            }
                        }
                    }
                }
            }
        }
        out.push((state, action));
    }
    Ok(out)
}
