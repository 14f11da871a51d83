//! Finite-state controllers: the policies whose value Pomcheck can *prove*.
//!
//! A controller `C = (N, n0, act, η)` has finitely many memory nodes; node `n`
//! plays action `a` with probability `act(n)(a)`, and after playing `a` and
//! observing `z` moves to node `η(n, a, z)`. It reads observations only — never
//! the hidden state or the automaton state — so it is an observation-based
//! strategy of the POMDP, and the probability that it satisfies φ is a lower
//! bound on `Pr^max(b0 ⊨ φ)`. [`crate::chain`] computes that probability
//! exactly (up to certified rounding) on the Markov chain the controller
//! induces.
//!
//! In the pipeline (formula → automaton → product → solver → **controller →
//! chain**) this module is where every policy becomes one data type:
//! - the solver's α-vector plans ([`from_plan`]): one node per α-vector, its
//!   action, and the vector its plan continues with per observation;
//! - memoryless controllers ([`memoryless`]): "always `a`" or uniform;
//! - the belief-support strategies of [`crate::support`], combined with a plan;
//! - a user's file in the `pomcheck-fsc/1` JSON format ([`fsc`],
//!   documented in `docs/controller-format.md`);
//! - a greedy α-vector policy with no plan links (a SARSOP `.policy`), by
//!   exploring the beliefs it reaches ([`greedy`](fn@greedy));
//! - any of these with PRISM's disabled actions replaced by enabled ones
//!   ([`avoid_disabled`], where the agent sees which are disabled).
//!
//! The controller acts on the *model*: its actions and observations are the
//! model's (the reachability problem's extra `done` observation never occurs
//! on the model). [`view`](fn@view) turns the part a run can reach into plain data for
//! drawing (the page's Graphviz view, `pomcheck check --controller-dot`).
//!
//! **Invariant.** A `Controller` handed to [`crate::chain`] has passed
//! [`Controller::validate`]: every node's action distribution sums to 1 (up to
//! `1e-9`, then renormalised), and every successor index is in range.

pub mod alpha_file;
pub mod enabled;
pub mod fsc;
pub mod greedy;
pub mod merge;
pub mod occupation;
pub mod table;
pub mod view;

pub use enabled::avoid_disabled;
pub use greedy::greedy;
pub use merge::{merge, Merged};
pub use occupation::{occupation, Occupation, OccupationConfig};
pub use view::{view, ControllerView};

use crate::model::Distribution;
use crate::solver::AlphaPolicy;

/// One memory node: an action distribution and a successor per action and
/// observation.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// `(action, probability)` pairs, sorted by action, probabilities > 0
    /// summing to 1.
    pub act: Distribution,
    /// `next[a · n_observations + z]`: the node after action `a` and
    /// observation `z`.
    pub next: Vec<u32>,
}

/// A finite-state controller over a model with `n_actions` actions and
/// `n_observations` observations.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    /// The initial node.
    pub initial: u32,
    /// The nodes.
    pub nodes: Vec<Node>,
    /// Actions of the model it acts on.
    pub n_actions: usize,
    /// Observations of the model it acts on.
    pub n_observations: usize,
}

/// Why a controller was refused. Field paths follow the JSON format
/// (`nodes[2].act`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// The controller has no node.
    #[error("the controller has no node")]
    Empty,
    /// A node index is out of range.
    #[error("field `{field}`: node {node} is out of range (the controller has {n_nodes} nodes)")]
    NodeOutOfRange {
        /// Where the index occurs.
        field: String,
        /// The index given.
        node: u64,
        /// How many nodes there are.
        n_nodes: usize,
    },
    /// An action distribution is not a distribution.
    #[error("field `{field}`: the action probabilities sum to {sum}, not 1")]
    BadDistribution {
        /// The node's `act` field.
        field: String,
        /// Their sum.
        sum: f64,
    },
    /// A probability is negative or not a number.
    #[error("field `{field}`: probability {value} is not in [0, 1]")]
    BadProbability {
        /// Where.
        field: String,
        /// The value.
        value: f64,
    },
    /// A played action has no successor for some observation.
    #[error(
        "field `{field}`: no successor for observation `{observation}` (give it, or a \"*\" entry)"
    )]
    MissingSuccessor {
        /// The `next[action]` field.
        field: String,
        /// The observation's name.
        observation: String,
    },
    /// A name is not one of the model's.
    #[error("field `{field}`: `{name}` is not {kind} of the model")]
    UnknownName {
        /// Where.
        field: String,
        /// The name.
        name: String,
        /// "an action" or "an observation".
        kind: &'static str,
    },
    /// Names that are not the model's (a controller for another model): all
    /// of the file's unknown names, the first where `field` says.
    #[error(
        "field `{field}`: {}",
        foreign_names(.actions, .observations, .model_actions, .model_observations)
    )]
    ForeignNames {
        /// The first place an unknown name occurs.
        field: String,
        /// The file's action names the model does not have.
        actions: Vec<String>,
        /// The file's observation names the model does not have.
        observations: Vec<String>,
        /// The model's action names (shortened).
        model_actions: String,
        /// The model's observation names (shortened).
        model_observations: String,
    },
    /// The table sizes do not match the model.
    #[error("{what}: {given}, the model has {expected}")]
    WrongShape {
        /// What was counted.
        what: String,
        /// The number given.
        given: usize,
        /// The model's number.
        expected: usize,
    },
    /// Not JSON, or not the expected structure.
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde_json's message.
        message: String,
    },
    /// A field has the wrong type or content.
    #[error("field `{field}`: {message}")]
    Field {
        /// The field path.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The policy does not fit the model (or the product it is over).
    #[error("{0}")]
    Mismatch(String),
    /// The controller would exceed its size limit.
    #[error("the controller needs more than {limit} nodes")]
    TooLarge {
        /// The limit.
        limit: usize,
    },
}

/// The message of [`ControllerError::ForeignNames`].
fn foreign_names(
    actions: &[String],
    observations: &[String],
    model_actions: &str,
    model_observations: &str,
) -> String {
    let list = |names: &[String]| alpha_file::preview(names);
    let mut given = Vec::new();
    let mut model = Vec::new();
    if !actions.is_empty() {
        given.push(format!("actions {}", list(actions)));
        model.push(format!("actions: {model_actions}"));
    }
    if !observations.is_empty() {
        given.push(format!("observations {}", list(observations)));
        model.push(format!("observations: {model_observations}"));
    }
    format!(
        "names the model does not have: {} (the model's {}): a controller for another model?",
        given.join("; "),
        model.join("; its ")
    )
}

impl Controller {
    /// The node after playing `a` in node `n` and observing `z`.
    pub fn successor(&self, n: u32, a: u32, z: u32) -> u32 {
        self.nodes[n as usize].next[a as usize * self.n_observations + z as usize]
    }

    /// Checks sizes, indices and distributions (see the module invariant).
    pub fn validate(&self) -> Result<(), ControllerError> {
        if self.nodes.is_empty() {
            return Err(ControllerError::Empty);
        }
        let n_nodes = self.nodes.len();
        if self.initial as usize >= n_nodes {
            return Err(ControllerError::NodeOutOfRange {
                field: "initial".into(),
                node: self.initial as u64,
                n_nodes,
            });
        }
        let width = self.n_actions * self.n_observations;
        for (i, node) in self.nodes.iter().enumerate() {
            if node.next.len() != width {
                return Err(ControllerError::WrongShape {
                    what: format!("nodes[{i}].next entries"),
                    given: node.next.len(),
                    expected: width,
                });
            }
            if let Some(&bad) = node.next.iter().find(|&&m| m as usize >= n_nodes) {
                return Err(ControllerError::NodeOutOfRange {
                    field: format!("nodes[{i}].next"),
                    node: bad as u64,
                    n_nodes,
                });
            }
            let mut sum = 0.0;
            for &(a, p) in &node.act {
                if a as usize >= self.n_actions {
                    return Err(ControllerError::WrongShape {
                        what: format!("nodes[{i}].act action index {a}"),
                        given: a as usize + 1,
                        expected: self.n_actions,
                    });
                }
                if !(0.0..=1.0).contains(&p) {
                    return Err(ControllerError::BadProbability {
                        field: format!("nodes[{i}].act"),
                        value: p,
                    });
                }
                sum += p;
            }
            if (sum - 1.0).abs() > 1e-9 {
                return Err(ControllerError::BadDistribution {
                    field: format!("nodes[{i}].act"),
                    sum,
                });
            }
        }
        Ok(())
    }

    /// The nodes reachable from the initial node along played actions (any
    /// observation), in breadth-first order.
    pub fn reachable_nodes(&self) -> Vec<u32> {
        let mut seen = vec![false; self.nodes.len()];
        let mut order = vec![self.initial];
        seen[self.initial as usize] = true;
        let mut next = 0;
        while next < order.len() {
            let n = order[next] as usize;
            next += 1;
            for &(a, _) in &self.nodes[n].act {
                let row = a as usize * self.n_observations;
                for &m in &self.nodes[n].next[row..row + self.n_observations] {
                    if !seen[m as usize] {
                        seen[m as usize] = true;
                        order.push(m);
                    }
                }
            }
        }
        order
    }

    /// The controller restricted to `keep` (a list of nodes closed under
    /// the successors of played actions, e.g. [`Controller::reachable_nodes`]
    /// or the nodes a chain visits), renumbered in that order. Successors of
    /// unplayed actions, or outside `keep`, go to the new node 0.
    pub fn restrict(&self, keep: &[u32]) -> Controller {
        let mut index = vec![u32::MAX; self.nodes.len()];
        for (i, &n) in keep.iter().enumerate() {
            index[n as usize] = i as u32;
        }
        let nodes = keep
            .iter()
            .map(|&n| {
                let node = &self.nodes[n as usize];
                Node {
                    act: node.act.clone(),
                    next: node
                        .next
                        .iter()
                        .map(|&m| match index[m as usize] {
                            u32::MAX => 0,
                            i => i,
                        })
                        .collect(),
                }
            })
            .collect();
        Controller {
            initial: match index[self.initial as usize] {
                u32::MAX => 0,
                i => i,
            },
            nodes,
            n_actions: self.n_actions,
            n_observations: self.n_observations,
        }
    }
}

/// The one-node controller that plays `act` forever ("always `a`" when it
/// is a single action, the uniform random strategy when it is uniform).
pub fn memoryless(act: Distribution, n_actions: usize, n_observations: usize) -> Controller {
    Controller {
        initial: 0,
        nodes: vec![Node {
            act,
            next: vec![0; n_actions * n_observations],
        }],
        n_actions,
        n_observations,
    }
}

/// The controller of the plan that starts with α-vector `start` of `policy`:
/// one node per vector, playing its action; after observation `z` the node of
/// the vector its plan continues with (a blind vector continues with itself:
/// "repeat the action"). `n_observations` is the model's count: the policy's
/// vectors may be over a problem with more observations (the reachability
/// problem's `done`), which never occur on the model.
///
/// Returns `None` when the policy records no plan links (a greedy policy:
/// use [`greedy`](fn@greedy)). Only the vectors the plan can reach are kept.
pub fn from_plan(
    policy: &AlphaPolicy,
    start: usize,
    n_actions: usize,
    n_observations: usize,
) -> Option<Controller> {
    if !policy.has_plans() || start >= policy.vectors.len() {
        return None;
    }
    let nodes = (0..policy.vectors.len())
        .map(|i| {
            let a = policy.vectors[i].action;
            let mut next = vec![i as u32; n_actions * n_observations];
            let row = a as usize * n_observations;
            for z in 0..n_observations {
                next[row + z] = policy.next(i, z as u32) as u32;
            }
            Node {
                act: vec![(a, 1.0)],
                next,
            }
        })
        .collect();
    let full = Controller {
        initial: start as u32,
        nodes,
        n_actions,
        n_observations,
    };
    let keep = full.reachable_nodes();
    Some(full.restrict(&keep))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::AlphaVector;

    #[test]
    fn a_plan_becomes_one_node_per_reachable_vector() {
        let v = |action| AlphaVector {
            action,
            values: vec![0.0],
        };
        // Vector 2 plays action 1, then vector 0 after observation 0 and 1
        // after observation 1; vector 3 is not on the plan.
        let policy = AlphaPolicy {
            vectors: vec![v(0), v(1), v(1), v(0)],
            successors: vec![None, None, Some(vec![0, 1, 2]), Some(vec![3, 3, 3])],
        };
        let c = from_plan(&policy, 2, 2, 2).expect("plans");
        assert_eq!(c.nodes.len(), 3);
        assert_eq!(c.initial, 0);
        assert_eq!(c.nodes[0].act, vec![(1, 1.0)]);
        assert_eq!(c.successor(0, 1, 0), 1, "vector 0 is the second node");
        assert_eq!(c.successor(0, 1, 1), 2);
        assert_eq!(c.successor(1, 0, 1), 1, "a blind vector repeats itself");
        c.validate().unwrap();
        let greedy_only = AlphaPolicy {
            successors: Vec::new(),
            ..policy
        };
        assert!(from_plan(&greedy_only, 0, 2, 2).is_none());
    }

    #[test]
    fn validation_names_the_field() {
        let mut c = memoryless(vec![(0, 0.5), (1, 0.4)], 2, 1);
        assert!(matches!(
            c.validate(),
            Err(ControllerError::BadDistribution { .. })
        ));
        c.nodes[0].act = vec![(0, 1.0)];
        c.nodes[0].next[1] = 7;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("nodes[0].next") && e.contains("node 7"), "{e}");
    }
}
