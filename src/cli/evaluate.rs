//! `pomcheck evaluate`: the certified probability that given policies
//! satisfy φ, through [`crate::pipeline::evaluate`](mod@crate::pipeline::evaluate).
//!
//! A policy is a `pomcheck-fsc/1` controller (`docs/controller-format.md`),
//! Pomcheck's policy JSON (`check --policy-out`), or a SARSOP `.policy` over
//! the reachability problem `pomcheck product` writes.
//!
//! **One policy** (`--policy FILE`): human output is the interval and the
//! chain's size; `--json` an object with `lower`, `upper`, `kind`, `nodes`,
//! `chain_states`, `chain_transitions`, `bsccs`, `accepting_bsccs`,
//! `seconds` (and the Monte Carlo estimate with `--episodes N`). `--merge`
//! merges the controller's equivalent nodes ([`crate::controller::merge`](fn@crate::controller::merge)),
//! evaluates the merged one too and uses it for the outputs below;
//! `--controller-out`, `--controller-dot` and `--controller-table` write the
//! controller, its drawing and its table ([`crate::controller::table`]).
//!
//! **Grading** (several files, a directory — read recursively, sorted by
//! path, hidden files skipped —, `--threshold θ` or `--csv`): one row per
//! file ([`GradeRow`]), as a table, `--csv` or `--json`; the exit status is
//! 0 when every row was evaluated and, with a threshold, passed, 1 otherwise
//! (a summary on stderr says why).

use std::path::Path;

use serde_json::json;

use super::common::{ModelArgs, PropsArgs};
use super::CliResult;
use crate::controller::occupation::{occupation, OccupationConfig};
use crate::controller::table::{table, TableQuery};
use crate::controller::view::{format_probability, to_dot, view_with};
use crate::controller::{fsc, merge, Controller};
use crate::model::Pomdp;
use crate::pipeline::evaluate::{
    check_threshold, to_csv, to_json, GradeRow, GradeSummary, Grader, Verdict,
};
use crate::pipeline::{EvaluateConfig, Evaluated};
use crate::policy::{ControllerRunner, SimulationConfig};

/// Arguments of `pomcheck evaluate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The LTL formula, in Spot's syntax; or give `--props FILE`.
    pub formula: Option<String>,
    /// PRISM/Storm properties instead of a formula (one: `--property NAME`).
    #[command(flatten)]
    pub props: PropsArgs,
    /// The policy files (pomcheck-fsc/1 JSON, Pomcheck policy JSON or SARSOP `.policy`), or
    /// directories of them; more than one, or a directory, grades them (one row each)
    #[arg(long, value_name = "FILE", num_args = 1.., required = true)]
    pub policy: Vec<String>,
    /// Grade against this threshold: pass iff the certified lower bound is ≥ θ (or the exact
    /// value, when known), fail iff the upper bound is < θ, otherwise undecided
    #[arg(long, value_name = "θ")]
    pub threshold: Option<f64>,
    /// Print the grades as CSV (grading mode)
    #[arg(long)]
    pub csv: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Merge the controller's equivalent nodes, evaluate the merged controller too, and use it
    /// for --controller-out/-dot/-table (one policy)
    #[arg(long)]
    pub merge: bool,
    /// Write the controller evaluated (merged with --merge) as pomcheck-fsc/1 JSON
    #[arg(long, value_name = "FILE")]
    pub controller_out: Option<String>,
    /// Write its drawing as Graphviz DOT: the most visited nodes, the cut stated
    #[arg(long, value_name = "FILE")]
    pub controller_dot: Option<String>,
    /// The most nodes --controller-dot draws
    #[arg(long, value_name = "N", default_value_t = 500)]
    pub max_nodes: usize,
    /// Print the controller as a table: node, reach, action, successors, most visited first
    #[arg(long)]
    pub controller_table: bool,
    /// Only the table rows matching these terms (action or observation names, node numbers)
    #[arg(long, value_name = "TERMS", default_value = "")]
    pub table_search: String,
    /// Table rows to skip
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub table_offset: usize,
    /// The most table rows printed
    #[arg(long, value_name = "N", default_value_t = 50)]
    pub table_limit: usize,
    /// Also estimate the value by this many simulated episodes.
    #[arg(long, default_value_t = 0)]
    pub episodes: usize,
    /// Seed of the simulation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Steps after which an episode counts as not satisfied.
    #[arg(long, default_value_t = 100_000)]
    pub max_steps: usize,
    /// Belief nodes explored for a greedy α-vector policy (then its fallback).
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    pub max_beliefs: usize,
}

/// Runs `pomcheck evaluate`.
pub fn run(args: Args) -> CliResult {
    if let Some(t) = args.threshold {
        check_threshold(t)?;
    }
    if args.csv && args.json {
        return Err("give --csv or --json, not both".into());
    }
    let mut m = args.model.load()?;
    let mut queries = args
        .props
        .queries(args.formula.as_deref(), &args.model, &mut m)?;
    if queries.len() != 1 {
        return Err(format!(
            "{} properties: choose one with --property NAME",
            queries.len()
        )
        .into());
    }
    let query = queries.pop().expect("one");
    let config = EvaluateConfig {
        max_beliefs: args.max_beliefs,
        ..EvaluateConfig::default()
    };
    let grading = args.policy.len() > 1
        || args.threshold.is_some()
        || args.csv
        || args.policy.iter().any(|p| Path::new(p).is_dir());
    if grading {
        grade(&args, &m, &query.ltl, &config)
    } else {
        single(&args, &m, &query.ltl, &config)
    }
}

/// The files to grade: explicit files as given, directories walked.
fn policy_files(paths: &[String]) -> Result<Vec<(String, std::path::PathBuf)>, String> {
    let mut out = Vec::new();
    for p in paths {
        let path = Path::new(p);
        if path.is_dir() {
            let mut found = Vec::new();
            walk(path, "", &mut found).map_err(|e| format!("cannot read `{p}`: {e}"))?;
            if found.is_empty() {
                return Err(format!("no policy files in `{p}`"));
            }
            found.sort();
            let base = p.trim_end_matches('/');
            for rel in found {
                out.push((format!("{base}/{rel}"), path.join(&rel)));
            }
        } else {
            out.push((p.clone(), path.to_path_buf()));
        }
    }
    Ok(out)
}

/// The non-hidden files under `dir`, as `/`-separated paths relative to it
/// (directory symlinks are not followed).
fn walk(dir: &Path, prefix: &str, out: &mut Vec<String>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        let rel = if prefix.is_empty() {
            name
        } else {
            format!("{prefix}/{name}")
        };
        let kind = entry.file_type()?;
        if kind.is_dir() {
            walk(&entry.path(), &rel, out)?;
        } else if kind.is_file() || (kind.is_symlink() && entry.path().is_file()) {
            out.push(rel);
        }
    }
    Ok(())
}

/// Grading mode: one row per file.
fn grade(args: &Args, m: &Pomdp, formula: &str, config: &EvaluateConfig) -> CliResult {
    if args.episodes > 0
        || args.merge
        || args.controller_out.is_some()
        || args.controller_dot.is_some()
        || args.controller_table
    {
        return Err(
            "--episodes, --merge and --controller-* apply to one policy, not to grading".into(),
        );
    }
    let files = policy_files(&args.policy)?;
    let mut grader = Grader::new(m, formula, config)?;
    let rows: Vec<GradeRow> = files
        .iter()
        .map(|(name, path)| match std::fs::read(path) {
            Err(e) => GradeRow::failed(name, format!("cannot read the file: {e}")),
            Ok(bytes) => match String::from_utf8(bytes) {
                Err(_) => GradeRow::failed(name, "not a text file (not UTF-8)"),
                Ok(text) => grader.grade(m, name, &text, args.threshold),
            },
        })
        .collect();
    if args.json {
        println!(
            "{}",
            to_json(&args.model.model, formula, args.threshold, &rows)
        );
    } else if args.csv {
        print!("{}", to_csv(&rows));
    } else {
        print!("{}", grade_table(&rows));
    }
    let s = GradeSummary::of(&rows);
    let not_passed = s.error
        + if args.threshold.is_some() {
            s.fail + s.undecided
        } else {
            0
        };
    let line = match args.threshold {
        Some(t) => format!(
            "{} policies, threshold {t}: {} pass, {} fail, {} undecided, {} error",
            s.total, s.pass, s.fail, s.undecided, s.error
        ),
        None => format!(
            "{} policies: {} evaluated, {} error",
            s.total,
            s.total - s.error,
            s.error
        ),
    };
    if not_passed > 0 {
        return Err(format!("{line} ({not_passed} did not pass)").into());
    }
    if !args.json && !args.csv {
        println!("{line}");
    }
    Ok(())
}

/// The grades as an aligned text table.
fn grade_table(rows: &[GradeRow]) -> String {
    let header = [
        "file", "verdict", "lower", "upper", "exact", "nodes", "chain", "error",
    ];
    let cells: Vec<[String; 8]> = rows
        .iter()
        .map(|r| {
            let num = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.9}"));
            [
                r.file.clone(),
                r.verdict.map_or("-", Verdict::name).to_string(),
                num(r.lower),
                num(r.upper),
                r.exact.clone().unwrap_or_default(),
                r.nodes.map_or(String::new(), |n| n.to_string()),
                r.chain_states.map_or(String::new(), |n| n.to_string()),
                r.error
                    .as_deref()
                    .map_or(String::new(), |e| e.replace('\n', " ")),
            ]
        })
        .collect();
    let mut width = header.map(|h| h.chars().count());
    for c in &cells {
        for (w, x) in width.iter_mut().zip(c.iter()) {
            *w = (*w).max(x.chars().count());
        }
    }
    let line = |c: &[String]| {
        let mut s = String::new();
        for (i, x) in c.iter().enumerate() {
            if i + 1 == c.len() {
                s.push_str(x);
            } else {
                s.push_str(x);
                s.push_str(&" ".repeat(width[i] - x.chars().count() + 2));
            }
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(&header.map(str::to_string));
    for c in &cells {
        out.push_str(&line(c));
    }
    out
}

/// One policy: the evaluation, optionally merged, drawn and tabulated.
fn single(args: &Args, m: &Pomdp, formula: &str, config: &EvaluateConfig) -> CliResult {
    let path = &args.policy[0];
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read `{path}`: {e}"))?;
    let mut grader = Grader::new(m, formula, config)?;
    let ev = grader.evaluate(m, &text)?;
    let merged = if args.merge {
        let start = web_time::Instant::now();
        let mg = merge(&ev.controller);
        let merge_seconds = start.elapsed().as_secs_f64();
        let e = crate::chain::evaluate(m, &ev.dra, &mg.controller, &config.chain)
            .map_err(|e| format!("the merged controller: {e}"))?
            .0;
        Some((mg, e, merge_seconds))
    } else {
        None
    };
    let shown: &Controller = merged
        .as_ref()
        .map_or(&ev.controller, |(mg, _, _)| &mg.controller);
    let mc = if args.episodes > 0 {
        let runner = ControllerRunner::new(m, &ev.dra, &ev.controller, &ev.chain)
            .ok_or("the formula's propositions are not labels of the model")?;
        let sim = SimulationConfig {
            max_steps: args.max_steps,
            seed: args.seed,
            record: false,
        };
        Some(runner.monte_carlo(args.episodes, 0, &sim))
    } else {
        None
    };
    let r = &ev.report;
    if args.json {
        let mut v = json!({
            "lower": r.lower,
            "upper": r.upper,
            "kind": r.kind.name(),
            "nodes": r.nodes,
            "chain_states": r.chain_states,
            "chain_transitions": r.chain_transitions,
            "bsccs": r.bsccs,
            "accepting_bsccs": r.accepting_bsccs,
            "automaton_states": r.automaton_states,
            "converged": r.converged,
            "exact": r.exact.map(|f| f.to_string()),
            "seconds": r.seconds,
            "formula": formula,
        });
        if let Some(mc) = &mc {
            v["monte_carlo"] = json!({
                "estimate": mc.estimate,
                "ci_low": mc.ci_low,
                "ci_high": mc.ci_high,
                "episodes": mc.episodes,
                "successes": mc.successes,
                "truncated": mc.truncated,
                "seed": args.seed,
            });
        }
        if let Some((mg, e, seconds)) = &merged {
            v["merged"] = json!({
                "nodes": mg.nodes_after,
                "merge_seconds": seconds,
                "seconds": e.seconds,
                "lower": e.lower,
                "upper": e.upper,
                "exact": e.exact.map(|f| f.to_string()),
                "chain_states": e.states,
            });
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print_single(&ev, mc.as_ref(), args.seed);
        if let Some((mg, e, seconds)) = &merged {
            println!(
                "merged: {} nodes → {} in {seconds:.3} s; {:.9} ≤ Pr^C(b0 ⊨ φ) ≤ {:.9}{} (chain: {} states, {:.3} s)",
                mg.nodes_before,
                mg.nodes_after,
                e.lower,
                e.upper,
                e.exact.map_or(String::new(), |f| format!(", exactly {f}")),
                e.states,
                e.seconds
            );
        }
    }
    outputs(args, m, shown)
}

fn print_single(ev: &Evaluated, mc: Option<&crate::policy::MonteCarlo>, seed: u64) {
    let r = &ev.report;
    println!(
        "{:.9} ≤ Pr^C(b0 ⊨ φ) ≤ {:.9}   (controller: {} nodes, {})",
        r.lower,
        r.upper,
        r.nodes,
        r.kind.name()
    );
    if let Some(f) = r.exact {
        println!("exactly {f} (the model's probabilities read as the fractions they denote)");
    }
    println!(
        "Markov chain: {} states, {} transitions, {} bottom SCCs ({} accepting); automaton {} states; {:.3} s",
        r.chain_states, r.chain_transitions, r.bsccs, r.accepting_bsccs, r.automaton_states, r.seconds
    );
    if let Some(mc) = mc {
        println!(
            "Monte Carlo: {:.4} (95% CI [{:.4}, {:.4}]) from {} of {} episodes, seed {}",
            mc.estimate, mc.ci_low, mc.ci_high, mc.successes, mc.episodes, seed
        );
    }
}

/// `--controller-out`, `--controller-dot`, `--controller-table`.
fn outputs(args: &Args, m: &Pomdp, c: &Controller) -> CliResult {
    if let Some(path) = &args.controller_out {
        std::fs::write(path, fsc::write(c, m))
            .map_err(|e| format!("cannot write `{path}`: {e}"))?;
    }
    if args.controller_dot.is_none() && !args.controller_table {
        return Ok(());
    }
    let occ = match occupation(c, m, &OccupationConfig::default()) {
        Ok(o) => Some(o),
        Err(e) => {
            eprintln!("note: nodes in breadth-first order: {e}");
            None
        }
    };
    if let Some(path) = &args.controller_dot {
        let v = view_with(c, m, None, occ.as_ref(), args.max_nodes);
        std::fs::write(path, to_dot(&v, None))
            .map_err(|e| format!("cannot write `{path}`: {e}"))?;
    }
    if args.controller_table {
        let t = table(c, m, None, occ.as_ref());
        let page = t.page(&TableQuery {
            search: args.table_search.clone(),
            offset: args.table_offset,
            limit: args.table_limit,
        });
        let shown = if page.rows.is_empty() {
            "no rows".to_string()
        } else {
            format!("rows {}–{}", page.offset + 1, page.offset + page.rows.len())
        };
        println!(
            "controller table: {shown} of {} matching ({} reachable nodes, {} order; reach = probability of ever visiting the node, ≤ where an upper bound)",
            page.matching,
            page.total,
            t.order.name()
        );
        println!("node\treach\taction\tsuccessors");
        for row in &page.rows {
            let act: Vec<String> = row
                .act
                .iter()
                .map(|(a, p)| {
                    if row.act.len() == 1 {
                        a.clone()
                    } else {
                        format!("{a} {p}")
                    }
                })
                .collect();
            let next: Vec<String> = row
                .next
                .iter()
                .map(|g| {
                    let who = if row.act.len() == 1 {
                        String::new()
                    } else {
                        format!("{}: ", g.action)
                    };
                    format!("{who}{} → {}", g.observations.join(", "), g.node)
                })
                .collect();
            let reach = row.reach.map_or("-".to_string(), |p| {
                format!(
                    "{}{}",
                    if row.reach_exact { "" } else { "≤ " },
                    format_probability(p)
                )
            });
            println!(
                "{}{}\t{}\t{}\t{}",
                row.node,
                if row.initial { " (initial)" } else { "" },
                reach,
                act.join(", "),
                next.join("; ")
            );
        }
    }
    Ok(())
}
