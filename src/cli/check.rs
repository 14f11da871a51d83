//! `pomcheck check`: certified bounds on `Pr^max(b0 ⊨ φ)` for a model and
//! a formula, through [`crate::pipeline`].
//!
//! Human output: `LB ≤ Pr^max(b0 ⊨ φ) ≤ UB` and the sizes and timings;
//! `--json` prints one object with the keys `lower`, `upper`, `gap`,
//! `alpha_vectors`, `belief_points`, `automaton_states`, `product_states`,
//! `success_states`, `mec_seconds`, `solve_seconds`, `total_seconds`,
//! `converged` (and a few extra ones). `--policy-out FILE` writes the policy:
//! as the original SARSOP's `.policy` XML when the name ends in `.policy` or
//! `.xml` (over the states of the `.pomdp` that `pomcheck product` writes),
//! as JSON otherwise.

use std::sync::Arc;
use std::time::Duration;

use serde_json::{json, Value};

use super::progress::Live;

use super::common::{ModelArgs, PropsArgs, Query};
use super::{CliError, CliResult};
use crate::controller::{self, fsc};
use crate::pipeline::{self, Certificate, CheckConfig, CheckReport, Checked};
use crate::solver::{policy_xml, SolverKind};

/// Solver options shared by `check` and `simulate`.
#[derive(Clone, Debug, clap::Args)]
pub struct SolveOptions {
    /// The solver: sarsop, qmdp, fib, pbvi, lovejoy, lovejoy:M.
    #[arg(long, default_value = "sarsop")]
    pub solver: String,
    /// Stop when upper − lower ≤ EPS at the initial belief (0 needs --timeout).
    #[arg(long, value_name = "EPS", default_value_t = 1e-3)]
    pub precision: f64,
    /// Stop the solver after this many seconds.
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    /// Solve the discounted success value at this discount instead of the
    /// reachability problem at discount 1 (the paper's reference setting).
    #[arg(long, value_name = "GAMMA")]
    pub discount: Option<f64>,
    /// The most grid points `--solver lovejoy:M` may build (it refuses
    /// beyond; about 2.8 KB each).
    #[arg(long, value_name = "N", default_value_t = crate::solver::DEFAULT_MAX_GRID_POINTS)]
    pub max_grid_points: usize,
    /// Stop the solver after N backups: a budget of work, so the run (its
    /// bounds, policy and backups) is the same on every machine.
    #[arg(long, value_name = "N")]
    pub max_backups: Option<u64>,
    /// The solver's memory budget in MiB (its α-vectors, beliefs, belief
    /// graph and caches, counted as they grow; default 4096): past it the
    /// solver prunes, then stops with the bounds reached so far and the stop
    /// reason `memory`.
    #[arg(long, value_name = "MIB")]
    pub memory: Option<u64>,
    /// The most belief supports the certificate explores for a formula whose
    /// proxy is not exact (default 10,000; their product states are capped at
    /// 50·N). Beyond it supports count as not winning: raise it when the
    /// report says `truncated` (drone:7 `G !det & GF b` needs 73,262).
    #[arg(long, value_name = "N")]
    pub max_supports: Option<usize>,
    /// Show no live progress line on stderr (it is shown only on a terminal anyway).
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

impl SolveOptions {
    /// The check configuration these options describe.
    pub fn config(&self) -> Result<CheckConfig, CliError> {
        let solver: SolverKind = self.solver.parse()?;
        let mut config = CheckConfig {
            solver,
            precision: self.precision,
            timeout: self.timeout,
            discount: self.discount,
            max_grid_points: self.max_grid_points,
            max_backups: self.max_backups,
            ..CheckConfig::default()
        };
        if let Some(mib) = self.memory {
            config.memory = Some(mib.saturating_mul(1 << 20));
        }
        if let Some(n) = self.max_supports {
            let supports = &mut config.certify.supports;
            supports.max_supports = n;
            supports.max_entries = n.saturating_mul(50);
        }
        Ok(config)
    }
}

/// Arguments of `pomcheck check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The LTL formula, in Spot's syntax (e.g. `!C U A & !C U B`); or
    /// give `--props FILE`.
    pub formula: Option<String>,
    /// PRISM/Storm properties instead of a formula.
    #[command(flatten)]
    pub props: PropsArgs,
    /// Solver options.
    #[command(flatten)]
    pub solve: SolveOptions,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the policy behind the lower bound here: the α-vectors (`.policy`/`.xml`: SARSOP
    /// XML; otherwise JSON with plan links) when the lower bound is the solver's plan, else the
    /// controller that achieved it (pomcheck-fsc/1 JSON).
    #[arg(long, value_name = "FILE")]
    pub policy_out: Option<String>,
    /// Write the controller behind the lower bound as pomcheck-fsc/1 JSON.
    #[arg(long, value_name = "FILE")]
    pub controller_out: Option<String>,
    /// Write the controller behind the lower bound as Graphviz DOT (its reachable part).
    #[arg(long, value_name = "FILE")]
    pub controller_dot: Option<String>,
}

/// Loads the model and runs the pipeline on every query (the formula, or
/// the properties of `--props`).
///
/// Queries go through [`PropsArgs::queries`] even for a plain formula: for a
/// PRISM or DRN model with the sink that stands for disabled actions it
/// conjoins `G !"__disabled"`, without which `G !bad` would count the sink as
/// safe.
pub fn run_checks(
    model: &ModelArgs,
    formula: Option<&str>,
    props: &PropsArgs,
    solve: &SolveOptions,
) -> Result<Vec<(Query, Checked)>, CliError> {
    let config = solve.config()?;
    pipeline::validate(&config)?;
    let mut m = model.load()?;
    let queries = props.queries(formula, model, &mut m)?;
    let live = Live::line(solve.quiet);
    let several = queries.len() > 1;
    let all = queries
        .into_iter()
        .map(|q| {
            let prepared = pipeline::prepare(&m, &q.ltl, &config.product)?;
            let mut check = pipeline::Check::new(Arc::new(prepared), &config)?;
            let name = if several { q.name.as_str() } else { "" };
            loop {
                let p = check.step(Duration::from_millis(250));
                live.show(name, &p);
                if p.done() {
                    break;
                }
            }
            Ok((q, check.finish()))
        })
        .collect();
    live.finish();
    all
}

/// [`run_checks`] for commands that take exactly one query.
pub fn run_check(
    model: &ModelArgs,
    formula: Option<&str>,
    props: &PropsArgs,
    solve: &SolveOptions,
) -> Result<Checked, CliError> {
    let mut all = run_checks(model, formula, props, solve)?;
    match all.len() {
        1 => Ok(all.pop().expect("one").1),
        n => Err(format!("{n} properties: choose one with --property NAME").into()),
    }
}

/// The report as a JSON object.
pub fn report_json(r: &CheckReport) -> Value {
    json!({
        "lower": r.lower,
        "upper": r.upper,
        "gap": r.gap,
        "proxy_lower": r.proxy_lower,
        "proxy_exact": r.proxy_exact,
        "lower_source": r.lower_source,
        "upper_source": r.upper_source,
        "chain_states": r.chain_states,
        "certify_seconds": r.certify_seconds,
        "alpha_vectors": r.alpha_vectors,
        "belief_points": r.belief_points,
        "automaton_states": r.automaton_states,
        "product_states": r.product_states,
        "problem_states": r.problem_states,
        "success_states": r.success_states,
        "mec_seconds": r.mec_seconds,
        "prepare_seconds": r.prepare_seconds,
        "solve_seconds": r.solve_seconds,
        "total_seconds": r.total_seconds,
        "converged": r.converged,
        "stop": r.stop,
        "shortcut": r.shortcut,
        "mdp_upper": r.mdp_upper,
        "discount": r.discount,
        "solver": r.solver,
        "backups": r.backups,
    })
}

/// The certificate part of the JSON report: every controller evaluated and the support
/// analysis.
pub fn certificate_json(c: &Certificate) -> Value {
    let candidates: Vec<Value> = c
        .candidates
        .iter()
        .map(|k| {
            json!({
                "controller": k.name.to_string(),
                "lower": k.value.map(|v| v.0),
                "upper": k.value.map(|v| v.1),
                "nodes": k.nodes,
                "chain_states": k.chain_states,
                "seconds": k.seconds,
                "error": k.error.as_ref().map(|e| e.to_string()),
            })
        })
        .collect();
    let supports = c.supports.as_ref().map(|s| {
        json!({
            "supports": s.supports,
            "winning_per_pair": s.winning,
            "initial_wins": s.initial_wins,
            "truncated": s.truncated,
            "seconds": s.seconds,
        })
    });
    let search = c.search.as_ref().map(|s| {
        let families: Vec<Value> = s
            .families
            .iter()
            .map(|f| {
                json!({
                    "family": f.family.to_string(),
                    "how": f.how.to_string(),
                    "evaluations": f.evaluations,
                    "best": f.best,
                    "complete": f.complete,
                })
            })
            .collect();
        json!({
            "evaluations": s.evaluations,
            "best": s.best,
            "families": families,
            "cut": s.cut.map(|c| c.to_string()),
            "seconds": s.seconds,
        })
    });
    let objective_upper = c.objective_upper.as_ref().map(|u| {
        json!({
            "upper": u.upper,
            "mdp_upper": u.mdp_upper,
            "safety": u.safety,
            "backups": u.backups,
            "beliefs": u.beliefs,
            "cut": u.cut.map(|c| c.to_string()),
            "seconds": u.seconds,
        })
    });
    json!({
        "controller_nodes": c.controller.as_ref().map(|k| k.nodes.len()),
        "candidates": candidates,
        "supports": supports,
        "search": search,
        "objective_upper": objective_upper,
        "proxy_upper": c.proxy_upper,
        "cut": c.cut.map(|x| x.to_string()),
        "work": c.work,
    })
}

/// Whether the lower bound is the solver's own plan (expressible as α-vectors).
fn lower_is_plan(checked: &Checked) -> bool {
    checked.certificate.source.is_plan()
}

/// Writes the policy to `path` in the format its extension says (see [`Args::policy_out`]).
pub fn write_policy(path: &str, checked: &Checked) -> CliResult {
    let xml = path.ends_with(".policy") || path.ends_with(".xml");
    let text = if lower_is_plan(checked) {
        if xml {
            policy_xml::write(&checked.policy)
        } else {
            controller::alpha_file::write_json(&checked.policy, &checked.prepared.problem.pomdp)
        }
    } else if xml {
        return Err(format!(
            "the lower bound comes from the controller `{}`, which α-vectors cannot express: \
             give --policy-out a .json name (pomcheck-fsc/1)",
            checked.certificate.source
        )
        .into());
    } else {
        controller_text(checked)?
    };
    std::fs::write(path, text).map_err(|e| format!("cannot write `{path}`: {e}"))?;
    Ok(())
}

/// The controller behind the lower bound in the pomcheck-fsc/1 format.
fn controller_text(checked: &Checked) -> Result<String, CliError> {
    let c = checked
        .certificate
        .controller
        .as_ref()
        .ok_or("no controller is behind the lower bound (nothing was certified)")?;
    Ok(fsc::write(c, &checked.prepared.model))
}

/// The controller behind the lower bound as DOT, for a person to read: its equivalent nodes
/// merged first ([`controller::merge`](fn@controller::merge), which keeps its value), then its reachable part
/// ordered by the probability of reaching a node, at most 500 nodes, the cut stated.
fn controller_dot(checked: &Checked) -> Result<String, CliError> {
    let cert = &checked.certificate;
    let c = cert
        .controller
        .as_ref()
        .ok_or("no controller is behind the lower bound (nothing was certified)")?;
    let merged = controller::merge(c);
    let mut used: Vec<(u32, u32, u32)> = cert
        .used
        .iter()
        .filter_map(|&(n, a, z)| {
            let m = *merged.class.get(n as usize)?;
            (m != u32::MAX).then_some((m, a, z))
        })
        .collect();
    used.sort_unstable();
    used.dedup();
    let used = (!used.is_empty()).then_some(used.as_slice());
    let v = controller::view(&merged.controller, &checked.prepared.model, used, 500);
    Ok(controller::view::to_dot(&v, None))
}

/// Whether the certificate was cut by the deadline or its work budget (the
/// best controller proved so far stands).
pub fn cut_line(cert: &Certificate) -> Option<String> {
    let cut = cert.cut?;
    Some(if cert.proxy_exact {
        format!(
            "certificate: stopped early ({cut}); the bounds are the solver's, the plan's \
             controller was not built"
        )
    } else {
        format!(
            "certificate: stopped early ({cut}); the lower bound is the best controller proved by then"
        )
    })
}

/// What the support exploration found, when it hit its cap (the certificate
/// may then be weaker than it could be: `--max-supports` raises the cap).
pub fn supports_line(cert: &Certificate) -> Option<String> {
    let s = cert.supports.as_ref()?;
    if !s.truncated || cert.lower >= cert.upper - 1e-9 {
        return None;
    }
    let winning: usize = s.winning.iter().sum();
    Some(format!(
        "belief supports: the exploration stopped at its cap ({} supports, {} winning); \
         beyond it none counts as winning, so --max-supports N may raise the lower bound",
        s.supports, winning
    ))
}

/// The human-readable report lines.
pub fn report_lines(r: &CheckReport) -> Vec<String> {
    let value = if r.discount < 1.0 {
        format!("V_γ={}(b0 ⊨ φ)", r.discount)
    } else {
        "Pr^max(b0 ⊨ φ)".to_string()
    };
    let mut lines = vec![format!("{:.6} ≤ {value} ≤ {:.6}", r.lower, r.upper)];
    if r.chain_states > 0 {
        lines.push(format!(
            "lower bound: the exact value of controller `{}` (Markov chain of {} states, {:.3} s)",
            r.lower_source, r.chain_states, r.certify_seconds
        ));
    } else {
        lines.push(format!("lower bound: {}", r.lower_source));
    }
    if r.upper_source != "proxy" {
        lines.push(format!(
            "upper bound: {} (backups from above on φ's own value, below the proxy's)",
            r.upper_source
        ));
    }
    if !r.proxy_exact && r.discount >= 1.0 {
        if r.proxy_lower > r.lower + 1e-9 {
            lines.push(format!(
                "the reachability proxy reaches its accepting end components with probability \
                 ≥ {:.6}, but an agent that cannot see where it is may be unable to stay in them: \
                 that number overstates φ and is not printed as the lower bound",
                r.proxy_lower
            ));
        } else {
            lines.push(
                "the proxy is not exact for this formula (success does not imply φ); the lower \
                 bound comes from controllers evaluated on φ itself"
                    .into(),
            );
        }
    }
    lines.extend([
        format!(
            "gap {:.3e} ({}; solver stopped: {}), solver {}, {} backups",
            r.gap,
            match (r.converged, r.stop) {
                (true, _) => "converged",
                // The solver closed the proxy's gap; the certified lower
                // bound on φ is below the proxy's.
                (false, "converged") => "open on φ: the proxy's gap closed, not φ's",
                (false, _) => "not converged",
            },
            r.stop,
            r.solver,
            r.backups
        ),
        format!(
            "automaton {} states{}, product {} states, {} success, reachability POMDP {} states",
            r.automaton_states,
            if r.shortcut {
                " (reachability shortcut)"
            } else {
                ""
            },
            r.product_states,
            r.success_states,
            r.problem_states
        ),
        format!(
            "|Γ| {} α-vectors, {} belief points, MDP upper bound {:.6}",
            r.alpha_vectors, r.belief_points, r.mdp_upper
        ),
        format!(
            "time: MEC {:.3} s, preparation {:.3} s, solver {:.3} s, total {:.3} s",
            r.mec_seconds, r.prepare_seconds, r.solve_seconds, r.total_seconds
        ),
    ]);
    lines
}

/// Runs `pomcheck check`.
pub fn run(args: Args) -> CliResult {
    let all = run_checks(
        &args.model,
        args.formula.as_deref(),
        &args.props,
        &args.solve,
    )?;
    if args.policy_out.is_some() && all.len() > 1 {
        return Err("--policy-out needs one property: choose it with --property NAME".into());
    }
    if (args.controller_out.is_some() || args.controller_dot.is_some()) && all.len() > 1 {
        return Err(
            "--controller-out/--controller-dot need one property: choose it with --property NAME"
                .into(),
        );
    }
    if let (Some(path), Some((_, checked))) = (&args.policy_out, all.first()) {
        write_policy(path, checked)?;
    }
    if let (Some(path), Some((_, checked))) = (&args.controller_out, all.first()) {
        std::fs::write(path, controller_text(checked)?)
            .map_err(|e| format!("cannot write `{path}`: {e}"))?;
    }
    if let (Some(path), Some((_, checked))) = (&args.controller_dot, all.first()) {
        std::fs::write(path, controller_dot(checked)?)
            .map_err(|e| format!("cannot write `{path}`: {e}"))?;
    }
    if args.json {
        let mut objects: Vec<Value> = all
            .iter()
            .map(|(q, c)| {
                let mut o = report_json(&c.report);
                o["certificate"] = certificate_json(&c.certificate);
                o["property"] = json!(q.name);
                o["formula"] = json!(q.ltl);
                if q.negated {
                    // Pmin=? [φ]: the formula is ¬φ; Pmin(φ) = 1 − Pmax(¬φ).
                    let (lo, hi) = crate::props::flip_bounds(c.report.lower, c.report.upper);
                    o["negated"] = json!(true);
                    o["pmin"] = json!({"lower": lo, "upper": hi});
                }
                o
            })
            .collect();
        let out = if objects.len() == 1 {
            objects.pop().expect("one")
        } else {
            Value::Array(objects)
        };
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        for (i, (q, c)) in all.iter().enumerate() {
            if all.len() > 1 || q.name != "formula" {
                if i > 0 {
                    println!();
                }
                println!("{}: {}", q.name, q.ltl);
            }
            for line in report_lines(&c.report) {
                println!("{line}");
            }
            if q.negated {
                let (lo, hi) = crate::props::flip_bounds(c.report.lower, c.report.upper);
                println!("{lo:.6} ≤ Pr^min(b0 ⊨ φ) = 1 − Pr^max(b0 ⊨ ¬φ) ≤ {hi:.6} (Pmin=? is checked as Pmax of the negation above)");
            }
            if let Some(line) = supports_line(&c.certificate) {
                println!("{line}");
            }
            if let Some(line) = cut_line(&c.certificate) {
                println!("{line}");
            }
        }
    }
    Ok(())
}
