//! What the command line shows while it works: a live line for `check` (time, stage, backups,
//! bounds, gap) and a bar for `bench` (models done, rows, time left), on stderr.
//!
//! Both read the progress the pipeline reports ([`crate::pipeline::CheckProgress`], the same
//! values the web worker streams to the page), and both are drawn by `indicatif`, which draws
//! nothing when stderr is not a terminal; `--quiet` hides them too. So a pipe, a redirect or
//! `--json` output stays exactly what it was, and only a person at a terminal sees them.

use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::pipeline::CheckProgress;

/// A live line on stderr (hidden when stderr is not a terminal, or `quiet`).
pub struct Live {
    bar: ProgressBar,
}

impl Live {
    /// A spinner line for one check.
    pub fn line(quiet: bool) -> Live {
        let bar = ProgressBar::with_draw_target(None, target(quiet));
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        bar.enable_steady_tick(Duration::from_millis(200));
        Live { bar }
    }

    /// A bar over `total` models for `bench`.
    pub fn bar(total: u64, quiet: bool) -> Live {
        let bar = ProgressBar::with_draw_target(Some(total), target(quiet));
        let style = ProgressStyle::with_template(
            "[{elapsed_precise}] {bar:30} {pos}/{len} models · {msg} · time left ~{eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        Live { bar }
    }

    /// Shows a check's progress (`name`: what is checked, shown first when not empty).
    pub fn show(&self, name: &str, p: &CheckProgress) {
        let s = &p.solver;
        let prefix = if name.is_empty() {
            String::new()
        } else {
            format!("{name}: ")
        };
        self.bar.set_message(format!(
            "{prefix}{:.1} s, {}, {} backups, LB {:.6}, UB {:.6}, gap {:.2e} (proxy)",
            p.elapsed,
            p.stage.name(),
            s.backups,
            s.lower.max(0.0),
            s.upper.min(1.0),
            s.gap().max(0.0)
        ));
    }

    /// Sets the bar's message.
    pub fn message(&self, text: String) {
        self.bar.set_message(text);
    }

    /// One more model done.
    pub fn inc(&self) {
        self.bar.inc(1);
    }

    /// Removes the line or bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

fn target(quiet: bool) -> ProgressDrawTarget {
    if quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    }
}
