//! Grading submissions on the page: the command line's `evaluate --policy A B … --threshold θ`,
//! one file per request.
//!
//! **Where it fits.** The page's grading panel and its assignment links send `grade_start` (the
//! formula and the threshold) and then one `grade` per submitted file; each answer is the row
//! the command line prints for that file ([`crate::pipeline::evaluate::GradeRow`], the verdict
//! by [`crate::pipeline::evaluate::verdict`]), so the page's rule is the core's and the rows are
//! identical. The rows are kept so that the CSV and JSON exports are the core's writers
//! ([`to_csv`], [`to_json`]) over them. One file per request lets the page show each row as it
//! comes; the [`Grader`] keeps the formula's automaton (and, for α-vector files, the
//! reachability problem) between them.
//!
//! *Alternative rejected*: grading a whole folder in one request — the page could then show
//! nothing until the last file, and a folder of large files would pass through one message.

use super::outward::{ceil_text, floor_text};
use super::protocol::{ErrorReply, GradeReply, GradeStarted};
use crate::model::Pomdp;
use crate::pipeline::evaluate::{check_threshold, to_csv, to_json, GradeRow, GradeSummary, Grader};
use crate::pipeline::EvaluateConfig;

/// A grading in progress: the grader, the threshold and the rows so far.
pub struct Grading {
    grader: Grader,
    model: String,
    formula: String,
    threshold: Option<f64>,
    rows: Vec<GradeRow>,
}

impl Grading {
    /// Starts grading on `model` (shown as `model_name` in the JSON) for `formula` (already
    /// with the sink's conjunct where the model has one): a bad threshold or formula is an
    /// error here, before any file is read.
    pub fn new(
        model: &Pomdp,
        model_name: &str,
        formula: &str,
        threshold: Option<f64>,
        config: &EvaluateConfig,
    ) -> Result<(Grading, GradeStarted), ErrorReply> {
        if let Some(t) = threshold {
            check_threshold(t).map_err(|e| ErrorReply::new("threshold", e))?;
        }
        let grader = Grader::new(model, formula, config).map_err(|e| match &e {
            crate::pipeline::PipelineError::Formula { error, rendered } => ErrorReply {
                column: Some(error.column()),
                caret: Some(rendered.clone()),
                ..ErrorReply::new(
                    "formula",
                    format!("column {}: {}", error.column(), error.message()),
                )
            },
            _ => ErrorReply::new("grade", e),
        })?;
        let started = GradeStarted {
            formula: formula.to_string(),
            threshold,
        };
        Ok((
            Grading {
                grader,
                model: model_name.to_string(),
                formula: formula.to_string(),
                threshold,
                rows: Vec::new(),
            },
            started,
        ))
    }

    /// Grades one file: its row (an unreadable or foreign file is a row with its error).
    pub fn grade(&mut self, model: &Pomdp, name: &str, text: &str) -> GradeReply {
        let row = self.grader.grade(model, name, text, self.threshold);
        let reply = GradeReply {
            lower_text: row.lower.map(|x| floor_text(x, 6)),
            upper_text: row.upper.map(|x| ceil_text(x, 6)),
            index: self.rows.len(),
            row: row.clone(),
            summary: GradeSummary::default(),
        };
        self.rows.push(row);
        GradeReply {
            summary: GradeSummary::of(&self.rows),
            ..reply
        }
    }

    /// The rows as the command line's `--csv`.
    pub fn csv(&self) -> String {
        to_csv(&self.rows)
    }

    /// The rows as the command line's `--json`.
    pub fn json(&self) -> String {
        to_json(&self.model, &self.formula, self.threshold, &self.rows)
    }
}
