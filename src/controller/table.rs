//! A controller as a table: one row per reachable node — its action
//! (distribution), its successor per observation, how likely a run is to
//! visit it — the most visited first, paged and searched by name. What a
//! person reads when the drawing has too many nodes (`pomcheck evaluate …
//! --controller-table`, the page's table view).
//!
//! Rows are the nodes a run can reach, in the order of the drawing
//! ([`super::view`](fn@super::view): [`Occupation::reach`] descending, ties breadth first; breadth
//! first when no occupation is given). A row's moves are the `(action,
//! observation)` pairs that occur with positive probability (the
//! occupation's, else the exact evaluation's `used` moves, else every
//! observation of every played action), grouped by action and successor:
//! `hover: N, NE → 3`; a group holding every observation of the model is
//! written `*`.
//!
//! Search ([`TableQuery::search`]): whitespace-separated terms, all of which
//! must match, case-insensitively; a term matches a row when it is part of
//! the name of an action the node plays or of an observation among its
//! moves (`*` holds them all), or when it is the node's number (`12` or
//! `#12`). Cost: building is linear in the moves; a page scans the rows once
//! (thousands of rows in well under a millisecond), so no index is kept.

use serde::Serialize;

use super::occupation::Occupation;
use super::view::ViewOrder;
use super::Controller;
use crate::model::Pomdp;

/// The moves of one action to one successor.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableMove {
    /// The action's name.
    pub action: String,
    /// The observations after which the node moves to `node` (`["*"]`: all
    /// of the model's).
    pub observations: Vec<String>,
    /// The successor node.
    pub node: u32,
}

/// One node.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableRow {
    /// The node's index in the controller.
    pub node: u32,
    /// Whether it is the initial node.
    pub initial: bool,
    /// `(action name, probability)`.
    pub act: Vec<(String, f64)>,
    /// Its moves, by action then first observation.
    pub next: Vec<TableMove>,
    /// The probability that a run ever visits it ([`Occupation::reach`]).
    pub reach: Option<f64>,
    /// Whether `reach` is that probability itself, not an upper bound on it.
    pub reach_exact: bool,
    /// Lower-case names the search looks at.
    #[serde(skip)]
    names: Vec<String>,
}

/// The table of a controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerTable {
    /// Every reachable node, in `order`.
    pub rows: Vec<TableRow>,
    /// How the rows are ordered.
    #[serde(serialize_with = "order_name")]
    pub order: ViewOrder,
    /// The model's observation names, lower case (what `*` stands for).
    #[serde(skip)]
    observations: Vec<String>,
}

fn order_name<S: serde::Serializer>(o: &ViewOrder, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(o.name())
}

/// Which rows to show.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TableQuery {
    /// Search terms (empty: every row).
    pub search: String,
    /// Matching rows to skip.
    pub offset: usize,
    /// The most rows to return.
    pub limit: usize,
}

/// One page of a table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TablePage {
    /// The rows, in the table's order.
    pub rows: Vec<TableRow>,
    /// Rows matching the search.
    pub matching: usize,
    /// Rows in the table.
    pub total: usize,
    /// The offset asked for.
    pub offset: usize,
}

/// The table of `c`'s reachable part on `model` (see the module doc).
pub fn table(
    c: &Controller,
    model: &Pomdp,
    used: Option<&[(u32, u32, u32)]>,
    occ: Option<&Occupation>,
) -> ControllerTable {
    let n_o = c.n_observations;
    let mut moves: Vec<Vec<(u32, u32)>> = vec![Vec::new(); c.nodes.len()];
    match occ.map(|o| o.used.as_slice()).or(used) {
        Some(list) => {
            for &(n, a, z) in list {
                moves[n as usize].push((a, z));
            }
        }
        None => {
            for (n, node) in c.nodes.iter().enumerate() {
                for &(a, _) in &node.act {
                    moves[n].extend((0..n_o as u32).map(|z| (a, z)));
                }
            }
        }
    }
    for m in &mut moves {
        m.sort_unstable();
        m.dedup();
    }
    // Reachable nodes, breadth first.
    let mut seen = vec![false; c.nodes.len()];
    let mut order = vec![c.initial];
    seen[c.initial as usize] = true;
    let mut i = 0;
    while i < order.len() {
        let n = order[i];
        i += 1;
        for &(a, z) in &moves[n as usize] {
            let m = c.successor(n, a, z);
            if !seen[m as usize] {
                seen[m as usize] = true;
                order.push(m);
            }
        }
    }
    if let Some(o) = occ {
        order.sort_by(|&x, &y| o.reach[y as usize].total_cmp(&o.reach[x as usize]));
    }
    let rows = order
        .iter()
        .map(|&n| {
            let node = &c.nodes[n as usize];
            // Group (action, successor) → observations, in move order.
            let mut next: Vec<TableMove> = Vec::new();
            let mut counts: Vec<usize> = Vec::new();
            for &(a, z) in &moves[n as usize] {
                let m = c.successor(n, a, z);
                let action = &model.actions[a as usize];
                let observation = model.observations[z as usize].clone();
                match next.iter().position(|g| g.node == m && &g.action == action) {
                    Some(g) => {
                        next[g].observations.push(observation);
                        counts[g] += 1;
                    }
                    None => {
                        next.push(TableMove {
                            action: action.clone(),
                            observations: vec![observation],
                            node: m,
                        });
                        counts.push(1);
                    }
                }
            }
            for (g, &k) in next.iter_mut().zip(&counts) {
                if k == n_o && n_o > 1 {
                    g.observations = vec!["*".into()];
                }
            }
            let act: Vec<(String, f64)> = node
                .act
                .iter()
                .map(|&(a, p)| (model.actions[a as usize].clone(), p))
                .collect();
            let mut names: Vec<String> = act.iter().map(|(a, _)| a.to_lowercase()).collect();
            for g in &next {
                names.extend(g.observations.iter().map(|z| z.to_lowercase()));
            }
            names.sort();
            names.dedup();
            TableRow {
                node: n,
                initial: n == c.initial,
                act,
                next,
                reach: occ.map(|o| o.reach[n as usize]),
                reach_exact: occ.is_some_and(|o| o.exact[n as usize]),
                names,
            }
        })
        .collect();
    ControllerTable {
        rows,
        observations: model
            .observations
            .iter()
            .map(|z| z.to_lowercase())
            .collect(),
        order: if occ.is_some() {
            ViewOrder::Reach
        } else {
            ViewOrder::BreadthFirst
        },
    }
}

impl TableRow {
    /// Whether every term of `terms` (lower case, each with whether it is
    /// part of some observation's name) matches this row.
    fn matches(&self, terms: &[(String, bool)]) -> bool {
        terms.iter().all(|(t, observation)| {
            let number = t.strip_prefix('#').unwrap_or(t);
            number.parse::<u32>().ok() == Some(self.node)
                || self.names.iter().any(|name| {
                    if name == "*" {
                        *observation
                    } else {
                        name.contains(t.as_str())
                    }
                })
        })
    }
}

impl ControllerTable {
    /// The rows matching `q.search`, from `q.offset`, at most `q.limit`.
    pub fn page(&self, q: &TableQuery) -> TablePage {
        let terms: Vec<(String, bool)> = q
            .search
            .split_whitespace()
            .map(|t| {
                let t = t.to_lowercase();
                let observation = self.observations.iter().any(|z| z.contains(&t));
                (t, observation)
            })
            .collect();
        let mut matching = 0;
        let mut rows = Vec::new();
        for row in &self.rows {
            if row.matches(&terms) {
                if matching >= q.offset && rows.len() < q.limit {
                    rows.push(row.clone());
                }
                matching += 1;
            }
        }
        TablePage {
            rows,
            matching,
            total: self.rows.len(),
            offset: q.offset,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::occupation::{occupation, OccupationConfig};
    use crate::controller::view::tests::fork;

    #[test]
    fn rows_are_ordered_by_reach_grouped_and_searchable() {
        let (c, m) = fork();
        let occ = occupation(&c, &m, &OccupationConfig::default()).unwrap();
        let t = table(&c, &m, None, Some(&occ));
        let nodes: Vec<u32> = t.rows.iter().map(|r| r.node).collect();
        assert_eq!(nodes, vec![0, 2, 1]);
        assert_eq!(
            t.rows[0].next,
            vec![
                TableMove {
                    action: "a".into(),
                    observations: vec!["o1".into()],
                    node: 1
                },
                TableMove {
                    action: "a".into(),
                    observations: vec!["o2".into()],
                    node: 2
                }
            ]
        );
        assert_eq!(t.rows[1].reach, Some(0.7));
        let page = |search: &str, offset, limit| {
            t.page(&TableQuery {
                search: search.into(),
                offset,
                limit,
            })
        };
        let p = page("O1", 0, 10);
        assert_eq!(p.matching, 2, "nodes 0 and 1 see o1");
        assert_eq!(
            p.rows.iter().map(|r| r.node).collect::<Vec<_>>(),
            vec![0, 1]
        );
        assert_eq!(page("#2", 0, 10).rows[0].node, 2);
        assert_eq!(page("a o2", 0, 10).matching, 2);
        assert_eq!(page("nothing", 0, 10).matching, 0);
        let p = page("", 1, 1);
        assert_eq!(
            (p.matching, p.total, p.rows.len(), p.rows[0].node),
            (3, 3, 1, 2)
        );
        // Structural moves: every observation, grouped as `*` where they agree.
        let t = table(&c, &m, None, None);
        assert_eq!(t.rows.len(), 4);
        assert_eq!(t.rows[1].node, 3);
        assert_eq!(t.rows[1].next[0].observations, vec!["*".to_string()]);
        let q = |search: &str| TableQuery {
            search: search.into(),
            offset: 0,
            limit: 10,
        };
        assert_eq!(t.page(&q("o0")).matching, 4, "`*` holds o0");
        assert_eq!(t.page(&q("b")).matching, 0, "`*` holds no action");
    }
}
