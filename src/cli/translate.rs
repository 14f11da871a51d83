//! `pomcheck translate`: an LTL formula to a deterministic Rabin automaton,
//! printed as HOA (default), DOT or JSON, with optional statistics.

use super::CliResult;
use crate::automaton::{dot, hoa, translate, view::AutomatonView};
use crate::ltl;

/// The output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Hanoi Omega-Automata v1 (readable by Spot's autfilt).
    Hoa,
    /// Graphviz.
    Dot,
    /// The plain-data view as JSON (states, edges with labels, pairs).
    Json,
}

/// Arguments of `pomcheck translate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The formula, in Spot's syntax (e.g. `!C U A & !C U B`).
    pub formula: String,
    /// The output format.
    #[arg(long, value_enum, default_value_t = Format::Hoa)]
    pub format: Format,
    /// Print states, edges, pairs and translation time instead of the
    /// automaton.
    #[arg(long)]
    pub stats: bool,
}

/// A parse error rendered with the formula and a caret, so that `error: …`
/// reads `error: column 4: expected a formula after 'U'` followed by the
/// formula and the caret line.
#[derive(Debug)]
struct Rendered(String);

impl std::fmt::Display for Rendered {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Rendered {}

/// Runs `pomcheck translate`.
pub fn run(args: Args) -> CliResult {
    let formula = ltl::parse(&args.formula).map_err(|e| Rendered(e.render(&args.formula)))?;
    let start = web_time::Instant::now();
    let dra = translate(&formula)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    if args.stats {
        let view = AutomatonView::of(&dra);
        println!("formula: {formula}");
        println!("states: {}", dra.n_states);
        println!("edges: {}", view.edges.len());
        println!("pairs: {}", dra.pairs.len());
        println!("ms: {ms:.3}");
        return Ok(());
    }
    match args.format {
        Format::Hoa => print!("{}", hoa::to_hoa(&dra)),
        Format::Dot => print!("{}", dot::to_dot(&dra)),
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&AutomatonView::of(&dra))?
        ),
    }
    Ok(())
}
