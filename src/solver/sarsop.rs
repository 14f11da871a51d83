//! SARSOP: successive approximation of the reachable space under optimal
//! policies (Kurniawati, Hsu and Lee, RSS 2008), with certified bounds at any
//! discount in `(0, 1]`.
//!
//! **The loop.** A belief graph grows from `b0`. Each *trial* walks down
//! from the root: at a node `b` at depth `t` it takes the action that
//! maximises the upper bound `Q̄(b, a)` and the observation that maximises
//! `p(o | b, a) · (U(b') − L(b') − ε_t γ^{−(t+1)})`, carrying the targets
//! `L_t`, `U_t` of the paper's Algorithm 2 (the values the child must reach
//! for the root to reach `L(b0)` and `L(b0) + ε_t`); it stops where
//! `U(b) ≤ max(U_t, L(b) + ε_t γ^{−t})`. The trial target is
//! `ε_t = ½ (U(b0) − L(b0))` (the original's "trial improvement factor").
//! Then every node of the path is backed up, leaf first: one new α-vector
//! for the best lower-bound action (a point-based backup) and one new
//! sawtooth point value (an upper-bound backup).
//!
//! **Simplifications, said plainly.** The paper's bin heuristic predicts
//! `V̂(b)` from beliefs with similar bounds; we use `V̂(b) = L(b)`, which makes
//! its clause of the stopping test always hold, so the test is the upper
//! target above. δ-dominance is taken with δ → 0 over the graph's beliefs:
//! when the α set has grown by 10% (doubled, at γ = 1), a vector survives
//! only if it is the best at some active belief (the witness test the
//! original applies to its belief tree). Belief nodes are pruned, as in the paper, where the bounds
//! rule an action out (`Q̄(b, a) < L(b)`): such subtrees are not sampled,
//! count as inactive and witness no α-vector. They stay in memory, and their
//! sawtooth points stay in the upper bound, which they only tighten.
//!
//! **Discount 1** (HSVI-RP's lessons, Ho et al., UAI 2024): `γ^{−t}` never
//! grows, so the depth test uses a pseudo-discount `0.999999` (only there,
//! never in values), trial depth is capped (64 at first, doubled whenever
//! the root gap stalls over 16 trials), a belief already on the current path
//! is not entered again, and children whose gap is zero (an upper bound of
//! 0, say) are never chosen. The initial upper bound (the product's MDP
//! values) is often flat there: every action ties at the ceiling and the
//! plain argmax names the first action, which at a border leaves the belief
//! unchanged, so trials ended at once and the lower bound stayed at 0
//! (RockSample at γ = 1). So at γ = 1 the trial's action is, among the
//! actions whose fresh upper value is within a relative `1e-9` of the best,
//! the one with the highest lower value `Q(b, a)` (what the plans found so
//! far achieve after `a`: this is what makes trials sense before sampling
//! in RockSample, where the fully observable heuristic never would), then
//! the highest `Σ_s b(s) Q_h(s, a)`, the fully observable MDP's action
//! values at a heuristic discount 0.99 (the private `guide` module, computed
//! once, never a bound); actions with no child the trial may enter are
//! skipped. (RockSample \[7,7\] φ3 at γ = 1: the guidance alone left the gap
//! at 3e-2 after 60 s; with the lower value first it closes to 1e-3 in
//! 1.5 s.) After a trial that changed nothing, the next one explores
//! (HSVI-RP's remedy for deterministic trials repeating): each step takes a
//! random tied action with probability 1/4, a random action with 1/20, and
//! draws the observation by probability, from the seeded
//! [`SolverConfig::seed`]; so does the trial after one that only crept (the
//! root bounds moved by less than a thousandth of the gap and no belief was
//! added), which otherwise repeats the same loop of beliefs, each backup
//! adding a sliver of value (refuel-06). "Stalled" needs 100,000 idle trials
//! in a row at γ = 1 (1,000 at γ < 1). A trial also stops where its node's
//! gap times the probability of the path there is below `REACH_CUT` of the
//! root gap: at γ = 1 breadth near the root, not one deep path, is what
//! closes the root gap when observations branch. From time to time (a
//! share of the trials' work, `SWEEP_EVERY`) the upper bound is also swept
//! over all expanded active beliefs (backups only, so still sound), and
//! when its schedule says so the certified fixpoint pass of
//! `fixpoint.rs` lowers the sawtooth where the graph has exact end
//! components that backups from above can never leave. The sweep goes on
//! over several units of work, `SWEEP_CHUNK` nodes at a time, so that no
//! unit runs long past a deadline.
//!
//! **Corner trials** (γ = 1). Every sawtooth term starts from the corner
//! values `c · y`, and they start at the MDP and FIB values: on a model whose
//! every observation is noisy no belief the search from `b0` reaches comes
//! near a corner, so the corners would stay there, and every leaf with
//! them (`gridworld:3`: a one-step backup at `e_s` gives the MDP value back,
//! its children being as far from any point). So some trials start at a
//! corner belief `e_s` instead, in the same graph (their points and
//! α-vectors serve every belief): the corner whose gap, times the graph's
//! belief mass on `s`, is largest, while that exceeds `CORNER_CUT` of the
//! root gap and the corner trials have taken less than `CORNER_SHARE` of
//! the backups; a corner whose trial did not lower its upper value counts
//! half as much the next time (on drone \[5,5\] the corners' upper values
//! are the true 1, their gaps the lower bound's). The corner nodes' upper
//! values, sound at `e_s`, become corner values at geometrically spaced
//! backup counts ([`UpperBound::lower_corners`]: each time every cached
//! node value is rescanned once). `gridworld:3` φ1 after 60 s: root gap
//! 1.69e-3 against 2.6e-3 without; `gridworld:10` φ1 at 1e-3: 9.8 s
//! against 30.8 s (docs/results.md, fourth round). The lower bound
//! starts from a memoryless plan (`memoryless.rs`), and at
//! geometrically spaced backup counts takes the graph's own policy as a
//! plan (`graph_plan.rs`; the walk that reads it goes on over units of
//! work, `GRAPH_PLAN_CHUNK` refreshed nodes each: one whole walk on
//! `gridworld:3` at 130,000 backups took 6.3 s); a backup adds a vector only
//! when it gains `MIN_GAIN` of the node's gap, and trials stop at
//! `MAX_DEPTH`. The model solved has its settled states revealed
//! ([`super::settle`]): on `gridworld:3` φ1 the 60 s gap goes from
//! 1.69e-3 to 1.40e-3, and `gridworld:10` φ1 at 1e-3 converges in 3.8 s
//! instead of 9.8 s (docs/results.md, fifth round).
//!
//! **Runs reproduce.** A trial, its backups, the upkeep and bounded chunks
//! of the pruning pass, the sweep and the graph-plan walk form one unit of
//! work (`run.rs`); nothing here
//! reads the clock, so the same seed gives the same run however it is
//! sliced.
//!
//! **Soundness** is the bounds' business: see [`super::lower`] and
//! [`super::upper`]. The root values printed are the best certified ones
//! seen, so they only tighten; `lower ≤ upper` is asserted in debug builds.
//!
//! **Design notes** (from the original's source). Nodes are interned beliefs
//! (the graph merges equal beliefs); each caches its best α with the α
//! stamp it was computed at, and its upper value with the sawtooth log
//! position, so a refresh compares only against what changed. Buffers
//! (splitter, backup scratch) are allocated once per solver.

use std::sync::Arc;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::belief::{BeliefId, BeliefStore, Splitter};
use super::fixpoint::{Child, Edge, Fixpoint, View};
use super::frontier;
use super::graph_plan;
use super::guide::{Guide, GuideConfig};
use super::lower::{Link, LowerBound};
use super::memoryless;
use super::problem::{self, InitConfig, Prepared, WorkCaps};
use super::rounding::{dot_with_error, l1_up, up};
use super::run::{Counters, Method, Work};
use super::upper::UpperBound;
use super::{AlphaPolicy, SolverConfig, SolverError, StateBounds};
use crate::model::Pomdp;

#[derive(Clone, Debug)]
struct Node {
    lower: f64,
    alpha: Option<(u64, f64)>,
    alpha_stamp: u64,
    upper: f64,
    upper_stamp: usize,
    edges: Option<Vec<Edge>>,
}

impl Node {
    fn fresh() -> Node {
        Node {
            lower: f64::NEG_INFINITY,
            alpha: None,
            alpha_stamp: 0,
            upper: f64::INFINITY,
            upper_stamp: 0,
            edges: None,
        }
    }
}

/// The SARSOP solver; see the module doc.
pub struct Sarsop {
    prep: Prepared,
    store: BeliefStore,
    nodes: Vec<Node>,
    lower: LowerBound,
    upper: UpperBound,
    splitter: Splitter,
    scratch: Vec<f64>,
    choice: Vec<usize>,
    q_low: Vec<f64>,
    q_up: Vec<f64>,
    fresh: Vec<bool>,
    order: Vec<usize>,
    path: Vec<u32>,
    on_path: Vec<bool>,
    active: Vec<bool>,
    n_active: usize,
    /// Active beliefs that have been expanded (sampled): what the original
    /// SARSOP reports as its belief count.
    n_expanded: usize,
    backups: u64,
    trials: u64,
    depth_cap: usize,
    stall_check: (u64, f64),
    alpha_after_prune: usize,
    backups_at_node_prune: u64,
    last_sweep: u64,
    /// The upper sweep in progress (γ = 1): the node below which it goes on.
    sweep_next: Option<u32>,
    idle_trials: u32,
    /// Tie-breaking guidance at discount 1 (never a bound).
    guide: Option<Guide>,
    /// Candidate actions of the current trial step, best first.
    /// Trial action candidates: (action, tied with the best upper value,
    /// (primary, secondary) ranking keys).
    ranked: Vec<(usize, bool, (f64, f64))>,
    /// Seeded randomness for exploring trials (discount 1 only). `StdRng`
    /// (ChaCha12), not `SmallRng`: the latter is Xoshiro128++ on wasm32 and
    /// Xoshiro256++ on x86-64, so the page and the CLI explored differently.
    rng: StdRng,
    /// Whether the current trial explores: the previous one changed nothing.
    explore: bool,
    /// The α pruning pass in progress, if any.
    prune_pass: Option<PrunePass>,
    /// The certified fixpoint upper bound over the explored graph (γ = 1).
    fixpoint: Fixpoint,
    /// The backup count at which the next graph-plan pass runs (γ = 1).
    next_graph_plan: u64,
    /// The graph-plan pass in progress, if any (γ = 1).
    graph_plan: Option<GraphPlanPass>,
    /// Trials from the corner beliefs (γ = 1).
    corners: Corners,
    /// Children of all expanded nodes (for [`Sarsop::bytes`]).
    children: usize,
    /// The plan behind the printed lower bound: the vector whose certified
    /// value at `b0` was the best seen, and that value. It is what
    /// [`Method::policy`] exports (at γ = 1), so the printed bound is always
    /// the exported plan's.
    root_plan: Option<(u64, f64)>,
    /// Whether the wrap-up's graph-plan pass has started.
    wrapping: bool,
    /// Whether the graph-plan pass under way is the wrap-up's.
    final_pass: bool,
    /// Roots of the next frontier trials, the last first ([`super::frontier`]).
    frontier: Vec<u32>,
    /// Whether the last frontier was empty (cleared when a trial finds new
    /// beliefs).
    frontier_dry: bool,
    /// The memoryless family under evaluation (γ = 1): the first units of
    /// work go on with it, before any trial.
    pending_memoryless: Option<memoryless::Pending>,
}

/// Bytes held by a solver's growing structures, by part.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Bytes {
    /// The belief store and the graph's nodes and edges.
    pub beliefs: usize,
    /// The α-vectors.
    pub lower: usize,
    /// The sawtooth points.
    pub upper: usize,
    /// The fixpoint's exact beliefs and caches.
    pub fixpoint: usize,
}

impl Bytes {
    /// The sum.
    pub fn total(&self) -> usize {
        self.beliefs + self.lower + self.upper + self.fixpoint
    }
}

/// The corner beliefs `e_s` as extra roots of trials (γ = 1): every
/// sawtooth term starts from the corner values, `c · y`, and a belief
/// search from `b0` never comes near a corner, so without these the corners
/// stay at the initial bound (the MDP and FIB values) for good.
#[derive(Clone, Debug)]
struct Corners {
    /// The node of `e_s`, once created (`u32::MAX` before).
    node: Vec<u32>,
    /// The gap at `e_s` as last seen (the corner value minus the best
    /// α-vector's entry, at first): with `weight` and `occupancy`, which
    /// corner the next trial takes, and whether one is worth taking at all.
    gap: Vec<f64>,
    /// Halved after each trial that did not lower the corner's upper value
    /// (a corner whose gap is the lower bound's, as on drone \[5,5\] where
    /// the upper value is the true 1 everywhere, is soon left alone).
    weight: Vec<f64>,
    /// Certified corner values found so far, `≥ V*(e_s)`: written into the
    /// sawtooth at the backup counts of `next_apply`.
    values: Vec<f64>,
    /// `Σ b(s)` over the expanded beliefs: how much of the graph a corner
    /// value reaches (a sawtooth term at `y` reads `c(s)` with weight `y(s)`).
    occupancy: Vec<f64>,
    /// Backups done by corner trials.
    backups: u64,
    /// The backup count at which `values` next go into the sawtooth.
    next_apply: u64,
}

/// At γ = 1, the most of the backups that trials from the corner beliefs
/// take (see [`Corners`]). `gridworld:3` φ1 after 100,000 backups: root gap
/// 1.91e-3 with an eighth, 1.87e-3 with a quarter, 1.98e-3 with half, and
/// 2.6e-3 after 60 s (135,000 backups) without corner trials.
const CORNER_SHARE: f64 = 0.25;

/// A corner trial is worth taking while the best corner's priority (see
/// [`Sarsop::corner_trial`]) exceeds this share of the root gap.
const CORNER_CUT: f64 = 0.01;

/// The corner values go into the sawtooth first after this many backups,
/// then each time the count has doubled: each time, every cached node value
/// is rescanned in full once (every term changed), so the cost is a
/// logarithmic number of such rescans.
const CORNER_APPLY_FIRST: u64 = 1024;

const PSEUDO_DISCOUNT: f64 = 0.999_999;

/// At discount 1, the share of a node's gap a backup's new α-vector must
/// gain there to be added. Pruning cannot shrink the set at γ = 1 (every
/// kept vector keeps the vectors its plan continues with, and those keep
/// theirs), so vectors that gain a sliver only pile up: on drone [7,7] every
/// backup added one (25,319 vectors for 1,703 beliefs, 10 s, 968 MiB);
/// with this threshold 2,594 vectors, 1.4 s, 119 MiB. Ten times larger
/// starves the lower bound (slivers around loops are how it grows there).
const MIN_GAIN: f64 = 1e-3;

/// The deepest a trial may go at discount 1 (the cap starts at 64 and
/// doubles while the root gap stalls). Trials end at their own criterion
/// long before on every benchmark we run (at most a few hundred steps); the
/// cap is there because a trial is one unit of work that no deadline cuts
/// (slices end at trial boundaries), and each step of one expands a new
/// belief: uncapped, one trial on `gridworld:3` went 20,000 steps and
/// 900,000 beliefs deep.
const MAX_DEPTH: usize = 1024;

/// At discount 1 a trial also stops where the node's gap, weighted by the
/// probability of the observations that led there, is at most this share
/// of the root gap: it can move the root by no more. Without it trials ran
/// as deep as the depth cap allows along one improbable path (gridworld:10
/// φ1: 200 trials of about 190 steps, and 99.6% of the root's probability
/// left the expanded graph within 10 steps), and the root gap, which is the
/// gaps of the shallow leaves, hardly moved: 1.6e-3 after 60 s, 1.0e-3 with
/// this cut. A pure depth cap did as well there (8 steps), but a
/// deterministic chain of moves (RockSample) needs depth, not breadth; the
/// weight says which one a path is.
const REACH_CUT: f64 = 1e-4;

/// At discount 1 the upper bound is swept over every expanded active belief
/// (backups from above only) each time the trials have done `1 /
/// SWEEP_EVERY` of the expanded count in backups, so sweeps cost a bounded
/// multiple of the trials' work. Every 10 trials, as before, made the sweep
/// most of the work once trials were short (gridworld:10 φ1: 27,000
/// backups in 60 s instead of 64,000); drone-4-1 wants them often (its
/// loops are closed from above by sweeps): [0.8941, 0.9364] every 10
/// trials, [0.8906, 0.9401] with `SWEEP_EVERY = 1`, [0.8970, 0.9351] with 4.
const SWEEP_EVERY: u64 = 4;

/// Expanded nodes one unit of work backs up in the upper sweep: the sweep
/// goes on over the next units, from the newest node down, so that a unit
/// stays short and a deadline is kept to within one (a whole sweep of
/// drone-4-1's 60,000 beliefs took 10 s, and ran past a 60 s timeout by
/// as much).
const SWEEP_CHUNK: u32 = 1024;

/// The share of the memory budget the α set may fill with dense vectors
/// before it turns to class vectors (see [`Sarsop::compact_lower`]).
const DENSE_SHARE: f64 = 0.125;

/// The first graph-plan pass runs after this many backups, the next one
/// after twice as many as the last ran at (γ = 1; see
/// [`Sarsop::graph_plan_step`]): passes at geometrically spaced counts take
/// a bounded share of the work and add at most a logarithmic number of
/// families.
const GRAPH_PLAN_FIRST: u64 = 256;

/// The most term evaluations one graph-plan evaluation may take.
const GRAPH_PLAN_WORK: u64 = 100_000_000;

/// The term evaluations of a graph-plan evaluation per unit of work (about
/// 50 ms): the evaluation goes on over units, so that no unit runs long past
/// a deadline (one evaluation of 2,300 members on drone-5-3 took 2.7 s).
const GRAPH_PLAN_EVAL_CHUNK: u64 = 4_000_000;

/// The nodes whose lower value a graph-plan walk refreshes per unit of work
/// before it goes on at the next unit (about 100 members, 50 to 100 ms on
/// `gridworld:3` at 100,000 backups). A count of nodes, not of the α
/// entries scanned: how many a refresh scans depends on when the node was
/// last refreshed, which the root's refresh at every slice's end changes,
/// so a count of entries could make the run depend on the slicing.
const GRAPH_PLAN_CHUNK: u64 = 4096;

/// The α pruning pass starts when the set has grown by this factor since
/// the last one (γ < 1, γ = 1). At γ = 1 a pass removes little, since kept
/// vectors keep their plans' vectors (gridworld:10 φ1: 2 to 5 of 6,000 to
/// 8,000 vectors; drone-4-1: 3 to 6%), while its witness scan refreshes
/// every active belief: there it waits for the set to double.
const PRUNE_GROWTH: (f64, f64) = (1.1, 2.0);

/// Nodes one call of the α pruning pass takes witnesses from.
const PRUNE_CHUNK: u32 = 4096;

/// The heuristic discount of the discount-1 guidance: distance counts (a
/// step costs 1%), yet values 100 steps away remain visible.
const GUIDE: GuideConfig = GuideConfig {
    gamma: 0.99,
    tolerance: 1e-9,
    max_sweeps: 20_000,
};

/// Upper Q-values within this (relative) of the best count as tied at
/// discount 1, and are ranked by their lower value, then the guidance.
const TIE: f64 = 1e-9;

/// At discount 1, after a trial that changed nothing, each step of the next
/// one takes a random tied action with the first probability, a random
/// action with the second, and a random observation (by probability).
const EXPLORE: (f64, f64) = (0.25, 0.05);

/// A trial whose root bounds moved by at most this share of the root gap,
/// without a new belief, counts as idle for exploration (γ = 1).
const CREEP: f64 = 1e-3;

/// Idle trials in a row (γ = 1) after which trials start from the frontier
/// ([`Sarsop::frontier_trial`]).
const FRONTIER_IDLE: u32 = 16;

/// Frontier beliefs taken from one computation, and the least score (a
/// share of the root gap) worth a trial.
const FRONTIER_COUNT: usize = 16;
const FRONTIER_CUT: f64 = 1e-6;

/// Trials in a row that change nothing before the solver reports
/// [`StopReason::Stalled`] (γ < 1, γ = 1).
const IDLE_LIMIT: (u32, u32) = (1000, 100_000);

impl Sarsop {
    /// Checks the problem, computes the initial bounds (FIB after MDP values,
    /// blind policies) and puts `b0` at the root.
    pub fn new(
        pomdp: Arc<Pomdp>,
        bounds: StateBounds,
        config: SolverConfig,
    ) -> Result<Sarsop, SolverError> {
        let prep = problem::prepare(pomdp, bounds, config, InitConfig { fib: true })?;
        let pomdp = prep.pomdp.clone();
        let mut store = BeliefStore::new(prep.config.belief_tolerance);
        store.intern(&pomdp.initial);
        let upper = UpperBound::new(prep.corners.clone(), prep.fib.clone(), prep.mags);
        let lower = prep.lower.clone();
        let n_o = pomdp.n_observations();
        let n_a = pomdp.n_actions();
        let guide = (pomdp.discount >= 1.0).then(|| {
            let config = GuideConfig {
                max_sweeps: GUIDE.max_sweeps.min(WorkCaps::of(&pomdp).guide_sweeps),
                ..GUIDE
            };
            Guide::new(&pomdp, config)
        });
        let pending_memoryless = guide
            .as_ref()
            .and_then(|g| start_memoryless(&pomdp, &prep, g, &lower));
        let n_states = pomdp.n_states();
        let mut s = Sarsop {
            store,
            nodes: vec![Node::fresh()],
            alpha_after_prune: lower.len(),
            lower,
            upper,
            splitter: Splitter::new(&pomdp),
            scratch: vec![0.0; pomdp.n_states()],
            choice: vec![0; n_o],
            q_low: vec![0.0; n_a],
            q_up: vec![0.0; n_a],
            fresh: vec![false; n_a],
            order: Vec::with_capacity(n_a),
            path: Vec::new(),
            on_path: vec![false],
            active: vec![true],
            n_active: 1,
            n_expanded: 0,
            backups: 0,
            trials: 0,
            depth_cap: if pomdp.discount < 1.0 { 100_000 } else { 64 },
            stall_check: (0, f64::INFINITY),
            backups_at_node_prune: 0,
            last_sweep: 0,
            sweep_next: None,
            idle_trials: 0,
            guide,
            ranked: Vec::with_capacity(n_a),
            rng: StdRng::seed_from_u64(prep.config.seed),
            explore: false,
            prune_pass: None,
            fixpoint: Fixpoint::new(&pomdp),
            next_graph_plan: GRAPH_PLAN_FIRST,
            graph_plan: None,
            corners: Corners {
                node: Vec::new(),
                gap: Vec::new(),
                weight: Vec::new(),
                occupancy: vec![0.0; n_states],
                values: Vec::new(),
                backups: 0,
                next_apply: CORNER_APPLY_FIRST,
            },
            children: 0,
            root_plan: None,
            wrapping: false,
            final_pass: false,
            frontier: Vec::new(),
            frontier_dry: false,
            pending_memoryless,
            prep,
        };
        s.refresh(0);
        Ok(s)
    }

    fn gamma(&self) -> f64 {
        self.prep.pomdp.discount
    }

    /// Bytes held by what grows (an upper estimate, in O(1)): the belief
    /// store, the nodes and their edges, both bounds, the fixpoint caches.
    pub fn memory(&self) -> Bytes {
        let nodes = self.nodes.capacity() * (std::mem::size_of::<Node>() + 2)
            + self.n_expanded * self.prep.pomdp.n_actions() * std::mem::size_of::<Edge>()
            + self.children * std::mem::size_of::<Child>();
        Bytes {
            beliefs: self.store.bytes() + nodes,
            lower: self.lower.bytes(),
            upper: self.upper.bytes(),
            fixpoint: self.fixpoint.bytes(),
        }
    }

    /// Brings a node's cached bounds up to date with the α set and the
    /// sawtooth log.
    fn refresh(&mut self, n: u32) {
        self.refresh_lower(n);
        self.refresh_upper(n);
    }

    /// Brings a node's upper value up to date with the sawtooth log.
    fn refresh_upper(&mut self, n: u32) {
        let node = &mut self.nodes[n as usize];
        let b = self.store.get(BeliefId(n));
        if node.upper_stamp < self.upper.stamp() || !node.upper.is_finite() {
            node.upper = self
                .upper
                .value_since(&self.store, b, node.upper_stamp, node.upper);
            node.upper_stamp = self.upper.stamp();
        }
    }

    /// Brings a node's best α up to date.
    fn refresh_lower(&mut self, n: u32) {
        let node = &mut self.nodes[n as usize];
        // A cached vector may have been pruned since (a node that was
        // inactive then witnessed nothing): rescan then.
        let gone = node
            .alpha
            .is_none_or(|(id, _)| self.lower.get(id).is_none());
        if node.alpha_stamp < self.lower.stamp() || gone {
            let b = self.store.get(BeliefId(n));
            let best = self.lower.best_since(b, node.alpha_stamp, node.alpha);
            node.alpha = Some(best);
            node.lower = best.1;
            node.alpha_stamp = self.lower.stamp();
        }
    }

    /// Creates the children of `n` under every action.
    fn expand(&mut self, n: u32) {
        let pomdp = self.prep.pomdp.clone();
        let mut edges = Vec::with_capacity(pomdp.n_actions());
        for a in 0..pomdp.n_actions() as u32 {
            let b = self.store.get(BeliefId(n)).to_vec();
            let (reward, _) = dot_with_error(&b, &pomdp.rewards[a as usize]);
            let count = self.splitter.split(&pomdp, &b, a).len();
            let mut children = Vec::with_capacity(count);
            for k in 0..count {
                let out = self.splitter.outcomes()[k];
                let post = self.splitter.posterior(&out);
                let (id, new) = self.store.intern(post);
                let slack = if new {
                    0.0
                } else {
                    let stored = self.store.get(id);
                    l1_distance(stored, post)
                };
                if new {
                    let upper = self.upper.base(post);
                    self.push_node(upper);
                }
                children.push(Child {
                    observation: out.observation,
                    probability: out.probability,
                    node: id.0,
                    slack,
                });
            }
            edges.push(Edge { reward, children });
        }
        self.children += edges.iter().map(|e| e.children.len()).sum::<usize>();
        self.nodes[n as usize].edges = Some(edges);
        self.n_expanded += 1;
        for &(s, p) in self.store.get(BeliefId(n)) {
            self.corners.occupancy[s as usize] += p;
        }
    }

    /// Fills `q_low` (children's lower bounds refreshed) and `q_up`, where
    /// only the children of the leading actions are refreshed: cached upper
    /// values are never below fresh ones, so once the best action's children
    /// are fresh its value is the exact maximum (a lazy max). The other
    /// entries of `q_up` stay valid upper bounds.
    fn q_values(&mut self, n: u32) {
        self.q_upper(n);
        self.q_lower(n);
    }

    /// The upper half of [`Sarsop::q_values`]: `q_up`, exact for the
    /// leading action (a lazy max), valid upper bounds for the others.
    fn q_upper(&mut self, n: u32) {
        let edges = self.nodes[n as usize].edges.take().expect("expanded");
        let gamma = self.gamma();
        let value = self.prep.mags.value;
        for (a, e) in edges.iter().enumerate() {
            let hi: f64 = e
                .children
                .iter()
                .map(|c| c.probability * (self.nodes[c.node as usize].upper + value * c.slack))
                .sum();
            self.q_up[a] = e.reward + gamma * hi;
            self.fresh[a] = false;
        }
        loop {
            let a = argmax(&self.q_up);
            if self.fresh[a] {
                break;
            }
            let e = &edges[a];
            let mut hi = 0.0;
            for c in &e.children {
                self.refresh_upper(c.node);
                hi += c.probability * (self.nodes[c.node as usize].upper + value * c.slack);
            }
            self.q_up[a] = e.reward + gamma * hi;
            self.fresh[a] = true;
        }
        self.nodes[n as usize].edges = Some(edges);
    }

    /// The lower half of [`Sarsop::q_values`] (after [`Sarsop::q_upper`]):
    /// `q_low` with the children's lower bounds refreshed.
    fn q_lower(&mut self, n: u32) {
        let edges = self.nodes[n as usize].edges.take().expect("expanded");
        let gamma = self.gamma();
        // Lower values, in decreasing order of the upper ones: an action
        // whose upper value is below the best lower value found cannot be
        // the lower argmax, so its children are not refreshed (its entry is
        // −∞, never a stale value that could name a pruned α).
        self.order.clear();
        self.order.extend(0..edges.len());
        let q_up = &self.q_up;
        self.order.sort_by(|&x, &y| q_up[y].total_cmp(&q_up[x]));
        let mut best = f64::NEG_INFINITY;
        for i in 0..self.order.len() {
            let a = self.order[i];
            if self.q_up[a] < best {
                self.q_low[a] = f64::NEG_INFINITY;
                continue;
            }
            let e = &edges[a];
            let mut lo = 0.0;
            for c in &e.children {
                self.refresh_lower(c.node);
                lo += c.probability * self.nodes[c.node as usize].lower;
            }
            self.q_low[a] = e.reward + gamma * lo;
            best = best.max(self.q_low[a]);
        }
        self.nodes[n as usize].edges = Some(edges);
    }

    /// The point-based backup of both bounds at `n`.
    fn backup(&mut self, n: u32) {
        if self.nodes[n as usize].edges.is_none() {
            self.expand(n);
        }
        self.refresh(n);
        self.q_values(n);
        self.backups += 1;
        let pomdp = self.prep.pomdp.clone();
        let a_star = argmax(&self.q_low);
        // Lower bound: one α-vector for the best lower action, when it gains
        // enough (see `MIN_GAIN`).
        let node = &self.nodes[n as usize];
        let min_gain = if self.gamma() < 1.0 {
            0.0
        } else {
            MIN_GAIN * (node.upper - node.lower).max(0.0)
        };
        if self.q_low[a_star] > node.lower + 1e-12 * (1.0 + node.lower.abs()) + min_gain {
            let own = node.alpha.expect("refreshed").0;
            // A class vector once the α set is large (see
            // `Sarsop::compact_lower`), else dense.
            let b = self.store.get(BeliefId(n));
            let hint = self.lower.layout().class_of_belief(b);
            let class = hint.filter(|_| self.lower.is_sparse());
            // The anchors after the observations the backup does not
            // choose for (at γ = 1, see `LowerBound::set_anchors`), else
            // the node's own vector.
            let default = if class.is_some() && self.lower.has_anchors() {
                self.lower.anchor_choice(&mut self.choice);
                None
            } else {
                let d = self.position(own);
                self.choice.fill(d);
                Some(d)
            };
            let edges = node.edges.as_ref().expect("expanded");
            for c in &edges[a_star].children {
                let id = self.nodes[c.node as usize].alpha.expect("refreshed").0;
                self.choice[c.observation as usize] = self.position(id);
            }
            let b = self.store.get(BeliefId(n));
            let (values, err) = self.lower.backup(
                &pomdp,
                &self.prep.mags,
                a_star as u32,
                &self.choice,
                class,
                &mut self.scratch,
            );
            let id = self
                .lower
                .push_backup(a_star as u32, values, err, &self.choice, default);
            self.lower.set_origin(id, n, hint);
            let i = self.lower.len() - 1;
            let v: f64 = b.iter().map(|&(s, p)| p * self.lower.entry(i, s)).sum();
            let node = &mut self.nodes[n as usize];
            if v > node.lower {
                node.lower = v;
                node.alpha = Some((id, v));
            }
            node.alpha_stamp = self.lower.stamp();
        }
        // Upper bound: a sawtooth point with the backed-up value.
        let b = self.store.get(BeliefId(n));
        let best = self.q_up.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let v = best + self.upper.margin(l1_up(b));
        if v < self.nodes[n as usize].upper {
            self.upper.set(&self.store, BeliefId(n), v);
            self.nodes[n as usize].upper = v;
        }
    }

    fn position(&self, id: u64) -> usize {
        self.lower
            .vectors()
            .binary_search_by_key(&id, |v| v.id)
            .expect("cached α-vectors are refreshed before use")
    }

    /// The certified root bounds now.
    /// The lower one is that of [`Sarsop::root_plan`], the best plan seen at
    /// the root, which is the one exported.
    fn root_bounds(&mut self) -> (f64, f64) {
        self.refresh(0);
        let root = &self.nodes[0];
        if let Some((id, _)) = root.alpha {
            self.offer_root_plan(id);
        }
        (
            self.root_plan.map_or(f64::NEG_INFINITY, |p| p.1),
            self.nodes[0].upper,
        )
    }

    /// Makes vector `id` the root's plan if its certified value at `b0` is
    /// above the current plan's (ties keep the current one).
    fn offer_root_plan(&mut self, id: u64) {
        let l = self.lower.certified(id, self.store.get(BeliefId(0)));
        if self.root_plan.is_none_or(|p| l > p.1) {
            self.root_plan = Some((id, l));
        }
    }

    /// One trial from the root, then backups along its path.
    fn trial(&mut self) {
        self.trials += 1;
        self.trial_from(0);
    }

    /// A trial from `root` (the belief graph's root, or a corner belief),
    /// then backups along its path; only the root's trials decide whether
    /// the next one explores.
    fn trial_from(&mut self, root: u32) {
        let gamma = self.gamma();
        let test_gamma = if gamma < 1.0 { gamma } else { PSEUDO_DISCOUNT };
        let root_lower = self.nodes[root as usize].lower;
        let root_upper = self.nodes[root as usize].upper;
        let root_gap = root_upper - root_lower;
        let eps = 0.5 * root_gap;
        let (mut lt, mut ut) = (root_lower, root_lower + eps);
        let mut n = root;
        let mut scale = 1.0;
        let mut reach = 1.0;
        self.path.clear();
        let nodes_before = self.nodes.len();
        loop {
            self.path.push(n);
            self.on_path[n as usize] = true;
            if self.nodes[n as usize].edges.is_none() {
                self.expand(n);
            }
            self.refresh(n);
            let node = &self.nodes[n as usize];
            if node.upper <= ut.max(node.lower + eps * scale) || self.path.len() > self.depth_cap {
                break;
            }
            if gamma >= 1.0 && reach * (node.upper - node.lower) <= REACH_CUT * root_gap {
                break;
            }
            self.q_values(n);
            let Some(a) = self.trial_action(n) else { break };
            let l_best = self.q_low.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let lp = lt.max(l_best);
            let up = ut.max(l_best + eps * scale);
            let next_scale = scale / test_gamma;
            let node = &self.nodes[n as usize];
            let edge = &node.edges.as_ref().expect("expanded")[a];
            let mut pick: Option<(usize, f64)> = None;
            for (k, c) in edge.children.iter().enumerate() {
                if self.on_path[c.node as usize] {
                    continue;
                }
                let child = &self.nodes[c.node as usize];
                let gap = child.upper - child.lower;
                if gap <= 0.0 {
                    continue;
                }
                let score = c.probability * (gap - eps * next_scale);
                if pick.is_none_or(|(_, s)| score > s) {
                    pick = Some((k, score));
                }
            }
            let Some((mut k, _)) = pick else { break };
            if self.explore {
                k = random_child(&self.nodes, &self.on_path, &mut self.rng, edge);
            }
            let c = edge.children[k];
            let (mut rest_l, mut rest_u) = (0.0, 0.0);
            for (j, o) in edge.children.iter().enumerate() {
                if j != k {
                    let child = &self.nodes[o.node as usize];
                    rest_l += o.probability * child.lower;
                    rest_u += o.probability * child.upper;
                }
            }
            lt = ((lp - edge.reward) / gamma - rest_l) / c.probability;
            ut = ((up - edge.reward) / gamma - rest_u) / c.probability;
            n = c.node;
            scale = next_scale;
            reach *= c.probability;
        }
        for &m in &self.path {
            self.on_path[m as usize] = false;
        }
        let (l0, u0) = (self.nodes[0].lower, self.nodes[0].upper);
        let path = std::mem::take(&mut self.path);
        for &m in path.iter().rev() {
            self.backup(m);
        }
        self.path = path;
        if root != 0 {
            return;
        }
        self.refresh(0);
        let (l1, u1) = (self.nodes[0].lower, self.nodes[0].upper);
        let changed = self.nodes.len() > nodes_before || l1 != l0 || u1 != u0;
        self.idle_trials = if changed { 0 } else { self.idle_trials + 1 };
        if changed {
            self.frontier_dry = false;
        }
        // At γ = 1 a trial that only crept along a loop of the graph (the
        // root moved by less than a thousandth of its gap, no new belief)
        // makes the next one explore: otherwise trials repeat the same
        // path, each backup adding a sliver of value (refuel-06).
        let crept = self.nodes.len() == nodes_before
            && (l1 - l0).abs() + (u0 - u1).abs() <= CREEP * (u0 - l0).abs();
        self.explore = self.guide.is_some() && (!changed || crept);
    }

    /// The action a trial takes at `n` (after [`Sarsop::q_values`]): the
    /// upper-bound argmax; at discount 1, among the actions whose fresh upper
    /// value ties with the best, the one the guidance ranks highest that has
    /// a child the trial may enter (off the path, with a gap). `None` when no
    /// action has such a child.
    fn trial_action(&mut self, n: u32) -> Option<usize> {
        if self.guide.is_none() {
            return Some(argmax(&self.q_up));
        }
        let edges = self.nodes[n as usize].edges.take().expect("expanded");
        let gamma = self.gamma();
        let value = self.prep.mags.value;
        // Make every action that may tie fresh (stale values only fall).
        loop {
            let best = self.q_up.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let tol = TIE * (1.0 + best.abs());
            let stale = (0..edges.len()).find(|&a| !self.fresh[a] && self.q_up[a] >= best - tol);
            let Some(a) = stale else { break };
            let mut hi = 0.0;
            for c in &edges[a].children {
                self.refresh_upper(c.node);
                hi += c.probability * (self.nodes[c.node as usize].upper + value * c.slack);
            }
            self.q_up[a] = edges[a].reward + gamma * hi;
            self.fresh[a] = true;
        }
        let best = self.q_up.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let tol = TIE * (1.0 + best.abs());
        let b = self.store.get(BeliefId(n));
        let guide = self.guide.as_ref().expect("discount 1");
        self.ranked.clear();
        for (a, e) in edges.iter().enumerate() {
            let enterable = e.children.iter().any(|c| {
                let child = &self.nodes[c.node as usize];
                !self.on_path[c.node as usize] && child.upper - child.lower > 0.0
            });
            if !enterable {
                continue;
            }
            // Tied actions first, by lower value then guidance; then the
            // rest by upper value.
            let tied = self.q_up[a] >= best - tol;
            let key = if tied {
                (self.q_low[a], guide.score(b, a))
            } else {
                (self.q_up[a], 0.0)
            };
            self.ranked.push((a, tied, key));
        }
        self.nodes[n as usize].edges = Some(edges);
        if self.explore && !self.ranked.is_empty() {
            let x: f64 = self.rng.random();
            let tied = self.ranked.iter().filter(|r| r.1).count();
            if x < EXPLORE.0 && tied > 0 {
                let i = self.rng.random_range(0..tied);
                return self.ranked.iter().filter(|r| r.1).nth(i).map(|r| r.0);
            }
            if x < EXPLORE.0 + EXPLORE.1 {
                let i = self.rng.random_range(0..self.ranked.len());
                return Some(self.ranked[i].0);
            }
        }
        self.ranked
            .iter()
            .copied()
            .max_by(|x, y| {
                x.1.cmp(&y.1)
                    .then(x.2 .0.total_cmp(&y.2 .0))
                    .then(x.2 .1.total_cmp(&y.2 .1))
                    .then(y.0.cmp(&x.0))
            })
            .map(|(a, _, _)| a)
    }

    /// At discount 1: deepen trials when the root gap stalls, run the
    /// certified fixpoint pass over the graph when it is due
    /// ([`super::fixpoint`]), and sweep upper-bound backups over the graph
    /// when the trials have done [`SWEEP_EVERY`]'s share of its size in
    /// backups (the whole sweep: it used to be cut by the clock, which made
    /// runs depend on the machine).
    fn discount_one_upkeep(&mut self) {
        let gap = self.nodes[0].upper - self.nodes[0].lower;
        if self.trials >= self.stall_check.0 + 16 {
            if gap > 0.99 * self.stall_check.1 {
                self.depth_cap = (self.depth_cap * 2).min(MAX_DEPTH);
            }
            self.stall_check = (self.trials, gap);
        }
        if self.fixpoint.due(self.trials, self.backups) {
            self.fixpoint_pass();
        }
        if !self.corners.values.is_empty() && self.backups >= self.corners.next_apply {
            self.corners.next_apply = 2 * self.backups;
            self.upper.lower_corners(&self.store, &self.corners.values);
        }
        if self.graph_plan.is_some() || self.backups >= self.next_graph_plan {
            if self.graph_plan.is_none() {
                self.next_graph_plan = 2 * self.backups;
            }
            self.graph_plan_step();
        }
        let due = self.backups >= self.last_sweep + self.n_expanded as u64 / SWEEP_EVERY;
        if self.sweep_next.is_none() && due {
            self.last_sweep = self.backups;
            self.sweep_next = Some(self.nodes.len() as u32);
        }
        if let Some(mut next) = self.sweep_next.take() {
            let mut taken = 0;
            while next > 0 && taken < SWEEP_CHUNK {
                next -= 1;
                if self.active[next as usize] && self.nodes[next as usize].edges.is_some() {
                    self.upper_backup(next);
                    taken += 1;
                }
            }
            if next > 0 {
                self.sweep_next = Some(next);
            }
        }
    }

    /// Runs one fixpoint pass and lowers the sawtooth where it certified a
    /// smaller value.
    fn fixpoint_pass(&mut self) {
        let mut fixpoint = std::mem::take(&mut self.fixpoint);
        let pomdp = self.prep.pomdp.clone();
        let result = fixpoint.pass(&pomdp, &self.prep.mags, &*self);
        fixpoint.record(self.trials, self.backups, &result);
        self.fixpoint = fixpoint;
        for &(n, v) in &result.improved {
            if v < self.nodes[n as usize].upper {
                self.upper.set(&self.store, BeliefId(n), v);
                self.nodes[n as usize].upper = v;
            }
        }
    }

    /// Reads the graph as a controller, evaluates it on the model and adds
    /// it to the lower bound when it raises some member's value
    /// ([`super::graph_plan`]). Members are the expanded nodes reached from
    /// the root along the controller's actions, in breadth-first order, up
    /// to [`graph_plan::MAX_ENTRIES`] dense entries; further children are
    /// leaves. The walk goes on over units of work, [`GRAPH_PLAN_CHUNK`]
    /// refreshed nodes at a time (choosing each member's action refreshes
    /// the lower value of every child, and on `gridworld:3` one whole walk
    /// at 130,000 backups took 6 s); the evaluation runs in the unit that
    /// ends the walk.
    fn graph_plan_step(&mut self) {
        let n_states = self.prep.pomdp.n_states();
        // Members' entries at most: a dense member stores every state, a
        // class member its class (see `lower::Layout`).
        let limit = (graph_plan::MAX_ENTRIES / n_states.max(1)).max(1) * n_states;
        let weight = |lower: &LowerBound, b: &[(u32, f64)]| match lower.layout().class_of_belief(b)
        {
            Some(c) => lower.layout().class(c).len(),
            None => n_states,
        };
        let mut pass = self.graph_plan.take().unwrap_or_else(|| GraphPlanPass {
            order: vec![0],
            member_of: vec![0],
            members: Vec::new(),
            entries: weight(&self.lower, self.store.get(BeliefId(0))),
            evaluation: None,
        });
        if pass.evaluation.is_some() || pass.members.len() == pass.order.len() {
            self.evaluate_graph_plan(pass);
            return;
        }
        pass.member_of.resize(self.nodes.len(), u32::MAX);
        // Whether this is the wrap-up's pass (see the leaf links below).
        let compact = self.final_pass;
        let mut work = 0u64;
        while pass.members.len() < pass.order.len() {
            if work >= GRAPH_PLAN_CHUNK {
                self.graph_plan = Some(pass);
                return;
            }
            let n = pass.order[pass.members.len()];
            self.refresh_lower(n);
            work += 1;
            let own = self.nodes[n as usize].alpha.expect("refreshed").0;
            let edges = self.nodes[n as usize]
                .edges
                .take()
                .expect("members are expanded");
            let mut best = (0usize, f64::NEG_INFINITY);
            for (a, e) in edges.iter().enumerate() {
                let mut lo = e.reward;
                for c in &e.children {
                    self.refresh_lower(c.node);
                    work += 1;
                    lo += c.probability * self.nodes[c.node as usize].lower;
                }
                if lo > best.1 {
                    best = (a, lo);
                }
            }
            let mut links = Vec::with_capacity(edges[best.0].children.len());
            for c in &edges[best.0].children {
                let child = c.node as usize;
                let expanded = self.nodes[child].edges.is_some();
                if pass.member_of[child] == u32::MAX && expanded && pass.entries < limit {
                    pass.member_of[child] = pass.order.len() as u32;
                    pass.order.push(c.node);
                    pass.entries += weight(&self.lower, self.store.get(BeliefId(c.node)));
                }
                // In the wrap-up's pass, a leaf goes on with the plan of
                // the node that made its best vector, as a member: the
                // family then names no vector with a history of its own
                // (see `set_anchors`), so the exported plan is compact.
                // Elsewhere a leaf keeps its own best vector: the remap
                // costs value (drone \[5,5\] `GF b & FG !det` at 3,000
                // backups: root lower 0.893 with it in every pass, 0.987
                // with it in the wrap-up only).
                let leaf = self.nodes[child].alpha.expect("refreshed").0;
                let origin = if compact {
                    self.lower.get(leaf).map_or(u32::MAX, |v| v.origin)
                } else {
                    u32::MAX
                };
                let mut target = pass.member_of[child];
                if target == u32::MAX && origin != u32::MAX {
                    let m = origin as usize;
                    if pass.member_of[m] == u32::MAX && pass.entries < limit {
                        pass.member_of[m] = pass.order.len() as u32;
                        pass.order.push(origin);
                        pass.entries += weight(&self.lower, self.store.get(BeliefId(origin)));
                    }
                    target = pass.member_of[m];
                }
                let link = if target != u32::MAX {
                    Link::Member(target)
                } else if origin != u32::MAX && self.lower.has_anchors() {
                    Link::Anchor
                } else {
                    Link::Vector(leaf)
                };
                links.push((c.observation, link));
            }
            self.nodes[n as usize].edges = Some(edges);
            pass.members.push(graph_plan::Member {
                support: Vec::new(),
                action: best.0 as u32,
                default: if compact && self.lower.has_anchors() {
                    Link::Anchor
                } else {
                    Link::Vector(own)
                },
                links,
            });
        }
        self.evaluate_graph_plan(pass);
    }

    /// The evaluation of a graph-plan pass whose walk is done: started at
    /// the first call, then [`GRAPH_PLAN_EVAL_CHUNK`] terms a unit of work;
    /// at its end the family is added where it raises a member's value.
    /// (No vector it links to is pruned meanwhile: [`Sarsop::prune`] waits
    /// for the pass.)
    fn evaluate_graph_plan(&mut self, mut pass: GraphPlanPass) {
        let pomdp = self.prep.pomdp.clone();
        if pass.evaluation.is_none() {
            self.start_evaluation(&mut pass);
        }
        let e = pass.evaluation.as_mut().expect("started");
        if e.run(
            &pomdp,
            &self.prep.mags,
            &self.lower,
            &pass.members,
            GRAPH_PLAN_EVAL_CHUNK,
        ) {
            self.finish_graph_plan(pass);
        } else {
            self.graph_plan = Some(pass);
        }
    }

    /// The supports of a walked graph plan and the start of its evaluation.
    fn start_evaluation(&mut self, pass: &mut GraphPlanPass) {
        let GraphPlanPass { order, members, .. } = pass;
        // Entries where the controller can be: each member's own belief, and
        // every (member, state) reachable from the root's.
        let starts: Vec<(u32, u32)> = order
            .iter()
            .enumerate()
            .flat_map(|(k, &n)| {
                self.store
                    .get(BeliefId(n))
                    .iter()
                    .map(move |&(s, _)| (k as u32, s))
            })
            .collect();
        let pomdp = self.prep.pomdp.clone();
        graph_plan::fill_supports(&pomdp, members, &starts);
        // Tighter than the initial plans (`problem::init_tolerance`): the
        // controller loops, where Jacobi's last changes are small long before
        // it is near its limit; `GRAPH_PLAN_WORK` bounds the cost.
        let tolerance = (self.prep.config.precision * 1e-6).max(1e-13);
        // Sweeps only: valued exactly, the passes' families steered the
        // trials of refuel-08 into a stall at a gap of 0.33 after 3 s (with
        // sweeps in the passes it converges, in 5 s).
        pass.evaluation = Some(
            graph_plan::Evaluation::new(&pomdp, &self.lower, members, tolerance, GRAPH_PLAN_WORK)
                .sweeps_only(),
        );
    }

    /// The end of a graph-plan pass: the family is added where it raises a
    /// member's value.
    fn finish_graph_plan(&mut self, pass: GraphPlanPass) {
        let GraphPlanPass {
            order,
            members,
            evaluation,
            ..
        } = pass;
        let pomdp = self.prep.pomdp.clone();
        let (values, err) = evaluation.expect("evaluated").finish();
        // Added only where it raises a member's value (by the backups'
        // threshold, `MIN_GAIN`).
        let gains: Vec<Option<f64>> = order
            .iter()
            .zip(&values)
            .zip(&members)
            .map(|((&n, x), m)| {
                let node = &self.nodes[n as usize];
                let b = self.store.get(BeliefId(n));
                let v: f64 = b
                    .iter()
                    .map(|&(s, p)| p * graph_plan::value_at(m, x, s))
                    .sum();
                let min_gain = MIN_GAIN * (node.upper - node.lower).max(0.0);
                (v > node.lower + 1e-12 * (1.0 + node.lower.abs()) + min_gain).then_some(v)
            })
            .collect();
        let last = std::mem::take(&mut self.final_pass);
        if gains.iter().all(Option::is_none) && !last {
            return;
        }
        let actions: Vec<u32> = members.iter().map(|m| m.action).collect();
        let n = pomdp.n_states();
        let entries = members
            .iter()
            .zip(&values)
            .map(|(m, x)| self.lower.entries_on(&m.support, x, n))
            .collect();
        let links: Vec<(Link, Vec<(u32, Link)>)> =
            members.into_iter().map(|m| (m.default, m.links)).collect();
        let ids = self.lower.push_family(&actions, entries, err, &links);
        for (&n, &id) in order.iter().zip(&ids) {
            let hint = self
                .lower
                .layout()
                .class_of_belief(self.store.get(BeliefId(n)));
            self.lower.set_origin(id, n, hint);
        }
        if last {
            // The wrap-up: the family's root member is the exported plan
            // unless the current one is certified higher.
            let l = self.lower.certified(ids[0], self.store.get(BeliefId(0)));
            if self.root_plan.is_none_or(|p| l >= p.1) {
                self.root_plan = Some((ids[0], l));
            }
        }
        for ((&n, id), gain) in order.iter().zip(ids).zip(gains) {
            if let Some(v) = gain {
                let node = &mut self.nodes[n as usize];
                node.lower = v;
                node.alpha = Some((id, v));
            }
        }
    }

    /// At γ = 1, once the α set holds [`DENSE_SHARE`] of the memory budget,
    /// turns its dense vectors into class vectors and makes class vectors
    /// from then on ([`LowerBound::compact`]); every node's cached best
    /// vector is rescanned. Dense vectors generalise further (a plan's value
    /// at the states of other observations: drone \[5,5\] `G !det & F b`
    /// at 3,000 backups, lower 0.9952 dense against 0.9749 in classes from
    /// the start), class vectors are smaller and faster to scan (drone-5-3,
    /// 5,044 states in 1,849 classes: 40 KB a dense vector, 2.7 states a
    /// class; 0.9838 against 0.9816 after 20 s).
    fn compact_lower(&mut self) {
        if self.lower.is_sparse() || self.guide.is_none() {
            return;
        }
        let budget = self.prep.config.memory.unwrap_or(super::DEFAULT_MEMORY);
        if (self.lower.bytes() as f64) < DENSE_SHARE * budget as f64 {
            return;
        }
        self.lower.compact();
        for node in &mut self.nodes {
            node.alpha = None;
            node.alpha_stamp = 0;
        }
    }

    /// Puts the evaluated memoryless family into the set (before any trial,
    /// so the run's units are the same as if it had been evaluated at
    /// creation).
    fn finish_memoryless(&mut self) {
        if let Some(pending) = self.pending_memoryless.take() {
            pending.install(&self.prep.pomdp, &mut self.lower);
            self.alpha_after_prune = self.lower.len();
            self.refresh(0);
        }
    }

    /// After [`FRONTIER_IDLE`] idle trials (γ = 1): one trial from the next
    /// belief of the frontier ([`super::frontier`]), computed afresh when
    /// the last one is used up. Returns `false` when the frontier is empty
    /// (every belief the upper bound's optimal actions reach is expanded or
    /// has no gap): then the usual trials go on, and after
    /// [`IDLE_LIMIT`] of them the run reports itself stalled.
    fn frontier_trial(&mut self) -> bool {
        if self.frontier.is_empty() {
            if self.frontier_dry {
                return false;
            }
            let root_gap = (self.nodes[0].upper - self.nodes[0].lower).max(0.0);
            self.frontier = frontier::frontier(&*self, 0, FRONTIER_COUNT, FRONTIER_CUT * root_gap)
                .into_iter()
                .rev()
                .map(|x| x.0)
                .collect();
            if self.frontier.is_empty() {
                self.frontier_dry = true;
                return false;
            }
        }
        let r = self.frontier.pop().expect("not empty");
        let before = self.nodes.len();
        self.trials += 1;
        self.refresh(r);
        self.trial_from(r);
        self.refresh(0);
        if self.nodes.len() > before {
            self.idle_trials = 0;
        }
        true
    }

    /// Whether the corner trials are behind their share of the backups
    /// ([`CORNER_SHARE`], γ = 1).
    fn corner_trial_due(&self) -> bool {
        self.guide.is_some() && (self.corners.backups as f64) < CORNER_SHARE * self.backups as f64
    }

    /// One trial from the corner belief of the highest priority; its node's
    /// upper value becomes a corner value candidate. Returns `false` when
    /// no corner's priority is worth a trial.
    fn corner_trial(&mut self) -> bool {
        let n_states = self.prep.pomdp.n_states();
        if self.corners.gap.is_empty() {
            self.corners.node = vec![u32::MAX; n_states];
            self.corners.values = self.upper.corners().to_vec();
            self.corners.gap = (0..n_states)
                .map(|s| self.upper.corners()[s] - self.lower.best_at_state(s as u32))
                .collect();
            self.corners.weight = vec![1.0; n_states];
        }
        // A corner's priority: its weighted gap times the share of the
        // graph's belief mass on its state. Worth a trial while the best
        // one exceeds `CORNER_CUT` of the root gap.
        let root_gap = (self.nodes[0].upper - self.nodes[0].lower).max(0.0);
        let total = self.n_expanded.max(1) as f64;
        let c = &self.corners;
        let priority = |s: usize| c.gap[s] * c.weight[s] * c.occupancy[s] / total;
        let Some(s) = (0..n_states)
            .filter(|&s| priority(s) > CORNER_CUT * root_gap)
            .max_by(|&x, &y| priority(x).total_cmp(&priority(y)).then(y.cmp(&x)))
        else {
            return false;
        };
        if self.corners.node[s] == u32::MAX {
            self.corners.node[s] = self.node_for(&[(s as u32, 1.0)]);
        }
        let r = self.corners.node[s];
        let before = self.backups;
        self.refresh(r);
        self.trial_from(r);
        self.refresh(r);
        self.corners.backups += self.backups - before;
        // The node's value bounds `V*` at its stored belief; the store may
        // have merged `e_s` with a belief within its tolerance.
        let node = &self.nodes[r as usize];
        let slack = l1_distance(self.store.get(BeliefId(r)), &[(s as u32, 1.0)]);
        let value = up(node.upper + self.prep.mags.value * slack);
        let old = self.corners.values[s];
        if value >= old - 1e-3 * self.corners.gap[s] {
            self.corners.weight[s] *= 0.5;
        }
        self.corners.values[s] = old.min(value);
        self.corners.gap[s] = self.corners.values[s] - node.lower;
        true
    }

    /// The node of belief `b`, created (unexpanded) if new.
    fn node_for(&mut self, b: &[(u32, f64)]) -> u32 {
        let (id, new) = self.store.intern(b);
        if new {
            let upper = self.upper.base(b);
            self.push_node(upper);
        }
        id.0
    }

    /// Adds the node of the belief just interned, unexpanded and active,
    /// with `upper` (its corner and FIB value): a valid upper value at once,
    /// so the lazy max can rank it before its sawtooth scan.
    fn push_node(&mut self, upper: f64) {
        let mut node = Node::fresh();
        node.upper = upper;
        self.nodes.push(node);
        self.on_path.push(false);
        self.active.push(true);
        self.n_active += 1;
    }

    fn upper_backup(&mut self, n: u32) {
        self.refresh_upper(n);
        self.q_upper(n);
        let b = self.store.get(BeliefId(n));
        let best = self.q_up.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let v = best + self.upper.margin(l1_up(b));
        if v < self.nodes[n as usize].upper {
            self.upper.set(&self.store, BeliefId(n), v);
            self.nodes[n as usize].upper = v;
        }
    }

    /// Every max(50, expanded / 4) backups (so the graph walk costs a
    /// bounded share of the work), marks the beliefs reachable from the root
    /// through actions the bounds do not rule out; when the α set grew by
    /// `PRUNE_GROWTH`, keeps only the vectors that are best at some active
    /// belief (or newer than the pass). The witness pass is resumable: it
    /// takes at most [`PRUNE_CHUNK`] nodes per call (a count, not a time, so
    /// the result never depends on the machine) and goes on at the next
    /// call; it removes nothing while a graph-plan walk is under way.
    fn prune(&mut self) {
        if self.prune_pass.is_none() {
            let growth = if self.gamma() < 1.0 {
                PRUNE_GROWTH.0
            } else {
                PRUNE_GROWTH.1
            };
            let grow_alpha = self.lower.len() as f64 > growth * self.alpha_after_prune as f64 + 8.0;
            let nodes_due =
                self.backups >= self.backups_at_node_prune + 50.max(self.n_expanded as u64 / 4);
            if !grow_alpha && !nodes_due {
                return;
            }
            self.backups_at_node_prune = self.backups;
            self.mark_active();
            if !grow_alpha {
                return;
            }
            self.prune_pass = Some(PrunePass {
                next: 0,
                witnesses: Vec::new(),
                stamp: self.lower.stamp(),
            });
        }
        let mut pass = self.prune_pass.take().expect("a pass");
        let mut taken = 0;
        while (pass.next as usize) < self.nodes.len() {
            if taken == PRUNE_CHUNK {
                self.prune_pass = Some(pass);
                return;
            }
            taken += 1;
            let n = pass.next;
            pass.next += 1;
            if self.active[n as usize] {
                self.refresh_lower(n);
                pass.witnesses
                    .push(self.nodes[n as usize].alpha.expect("refreshed").0);
            }
        }
        if self.graph_plan.is_some() {
            // The graph-plan walk links to vectors by id: none may go
            // before it is evaluated (a unit or a few later).
            self.prune_pass = Some(pass);
            return;
        }
        pass.witnesses.sort_unstable();
        pass.witnesses.dedup();
        let root_plan = self.root_plan.map_or(u64::MAX, |p| p.0);
        let witnessed = |id: u64| {
            id >= pass.stamp || id == root_plan || pass.witnesses.binary_search(&id).is_ok()
        };
        if self.gamma() < 1.0 {
            // Greedy acting is the policy at γ < 1: no plan closure.
            self.lower.retain_values(witnessed);
        } else {
            self.lower.retain(witnessed);
        }
        self.alpha_after_prune = self.lower.len();
    }

    /// Marks the beliefs reachable from the root through actions the bounds
    /// do not rule out (cached child values: stale uppers are larger, so
    /// this never rules out an action that fresh values would keep).
    fn mark_active(&mut self) {
        self.active.iter_mut().for_each(|x| *x = false);
        let mut stack = vec![0u32];
        self.active[0] = true;
        for &r in &self.corners.node {
            if r != u32::MAX && !self.active[r as usize] {
                self.active[r as usize] = true;
                stack.push(r);
            }
        }
        let gamma = self.gamma();
        let value = self.prep.mags.value;
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            let Some(edges) = &node.edges else { continue };
            let l = node.lower;
            for e in edges {
                let hi: f64 = e
                    .children
                    .iter()
                    .map(|c| c.probability * (self.nodes[c.node as usize].upper + value * c.slack))
                    .sum();
                if e.reward + gamma * hi < l {
                    continue;
                }
                for c in &e.children {
                    if !self.active[c.node as usize] {
                        self.active[c.node as usize] = true;
                        stack.push(c.node);
                    }
                }
            }
        }
        self.n_active = self.active.iter().filter(|&&x| x).count();
        self.n_expanded = (0..self.nodes.len())
            .filter(|&n| self.active[n] && self.nodes[n].edges.is_some())
            .count();
    }
}

/// A graph-plan pass in progress ([`Sarsop::graph_plan_step`]): the nodes
/// reached so far in breadth-first order (the first `members.len()` of them
/// are done) and each node's index there (`u32::MAX` if none).
#[derive(Clone, Debug)]
struct GraphPlanPass {
    order: Vec<u32>,
    member_of: Vec<u32>,
    members: Vec<graph_plan::Member>,
    /// The members' entries (see [`Sarsop::graph_plan_step`]).
    entries: usize,
    /// The evaluation, once the walk is done.
    evaluation: Option<graph_plan::Evaluation>,
}

/// An α-vector pruning pass in progress: the next node to take a witness
/// from, the witnesses so far, and the α stamp when the pass began (newer
/// vectors are kept).
#[derive(Clone, Debug)]
struct PrunePass {
    next: u32,
    witnesses: Vec<u64>,
    stamp: u64,
}

/// A child of `edge` a trial may enter (off the path, with a gap), drawn by
/// probability; the caller has checked that one exists.
fn random_child(nodes: &[Node], on_path: &[bool], rng: &mut StdRng, edge: &Edge) -> usize {
    let ok = |c: &Child| {
        let child = &nodes[c.node as usize];
        !on_path[c.node as usize] && child.upper - child.lower > 0.0
    };
    let total: f64 = edge
        .children
        .iter()
        .filter(|c| ok(c))
        .map(|c| c.probability)
        .sum();
    let mut x = rng.random::<f64>() * total;
    let mut last = 0;
    for (k, c) in edge.children.iter().enumerate() {
        if ok(c) {
            last = k;
            x -= c.probability;
            if x <= 0.0 {
                return k;
            }
        }
    }
    last
}

fn argmax(x: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in x.iter().enumerate() {
        if v > x[best] {
            best = i;
        }
    }
    best
}

fn l1_distance(x: &[(u32, f64)], y: &[(u32, f64)]) -> f64 {
    // Same support (the store only merges such beliefs); round up.
    let d: f64 = x.iter().zip(y).map(|(a, b)| (a.1 - b.1).abs()).sum();
    super::rounding::up(d * (1.0 + super::rounding::gamma(x.len() + 1)))
}

impl View for Sarsop {
    fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    fn edges(&self, n: u32) -> Option<&[Edge]> {
        self.nodes[n as usize].edges.as_deref()
    }

    fn upper(&self, n: u32) -> f64 {
        self.nodes[n as usize].upper
    }

    fn lower(&self, n: u32) -> f64 {
        self.nodes[n as usize].lower
    }

    fn belief(&self, n: u32) -> &[(u32, f64)] {
        self.store.get(BeliefId(n))
    }
}

/// Entries of the memoryless family at most (`|O| · |S|` where vectors
/// are dense, far fewer where observations are classes), and its work.
const MEMORYLESS_ENTRIES: usize = 4_000_000;
const MEMORYLESS_WORK: u64 = 200_000_000;

/// At γ = 1, starts the plan of the memoryless observation policy that the
/// guidance prefers (after observation `z`, the action with the highest
/// mean `Q_h` over the states where `z` can be seen): a plan of unbounded
/// depth, which backups then build on (see [`super::memoryless`]). Its
/// evaluation goes on in the first units of work (`Method::work`). `None` when its entries would exceed
/// [`MEMORYLESS_ENTRIES`] or its links do not close.
fn start_memoryless(
    pomdp: &Pomdp,
    prep: &Prepared,
    guide: &Guide,
    lower: &LowerBound,
) -> Option<memoryless::Pending> {
    let policy: Vec<Option<u32>> = memoryless::observable_states(pomdp)
        .iter()
        .map(|states| {
            if states.is_empty() {
                return None;
            }
            let states: Vec<(u32, f64)> = states.iter().map(|&s| (s, 1.0)).collect();
            (0..pomdp.n_actions())
                .map(|a| (a, guide.score(&states, a)))
                .max_by(|x, y| x.1.total_cmp(&y.1).then(y.0.cmp(&x.0)))
                .map(|(a, _)| a as u32)
        })
        .collect();
    if memoryless::entries(pomdp, lower, &policy) > MEMORYLESS_ENTRIES {
        return None;
    }
    let tolerance = problem::init_tolerance(prep.config.precision);
    memoryless::Pending::start(pomdp, lower, &policy, tolerance, MEMORYLESS_WORK)
}

impl Method for Sarsop {
    fn prepared(&self) -> &Prepared {
        &self.prep
    }

    fn root(&mut self) -> (f64, f64) {
        self.root_bounds()
    }

    /// At γ = 1, first a chunk of the memoryless plan's evaluation while it
    /// is under way; then one trial with its backups, then the upkeep
    /// (deeper trials, the fixpoint pass and the upper sweep at γ = 1;
    /// pruning).
    fn work(&mut self) -> Work {
        if let Some(pending) = self.pending_memoryless.as_mut() {
            let pomdp = self.prep.pomdp.clone();
            if pending.run(&pomdp, &self.prep.mags, &self.lower, GRAPH_PLAN_EVAL_CHUNK) {
                self.finish_memoryless();
            }
            return Work::Continue;
        }
        let idle_limit = if self.gamma() < 1.0 {
            IDLE_LIMIT.0
        } else {
            IDLE_LIMIT.1
        };
        if self.guide.is_some() && self.idle_trials >= FRONTIER_IDLE && self.frontier_trial() {
            self.discount_one_upkeep();
            self.prune();
            self.compact_lower();
            return Work::Continue;
        }
        if self.idle_trials >= idle_limit {
            return Work::Stalled;
        }
        if !(self.corner_trial_due() && self.corner_trial()) {
            self.trial();
        }
        if self.gamma() >= 1.0 {
            self.discount_one_upkeep();
        }
        self.prune();
        self.compact_lower();
        Work::Continue
    }

    fn counters(&self) -> Counters {
        Counters {
            alpha_vectors: self.lower.len(),
            belief_points: self.n_expanded,
            backups: self.backups,
        }
    }

    /// At γ = 1 the plan behind the root's lower bound (its vector and
    /// those its plan continues with): the vectors no plan from `b0` uses
    /// are not exported (on drone-5-3 the whole set, dense, was 2 GB); at
    /// γ < 1, where the policy is greedy, every vector.
    fn policy(&self) -> AlphaPolicy {
        match self.root_plan {
            Some((id, _)) if self.gamma() >= 1.0 => self.lower.plan_of(id),
            _ => self.lower.policy(),
        }
    }

    /// At γ = 1, one last graph-plan pass (a fresh one: a pass under way
    /// is dropped), one chunk a call, whose family becomes the root's plan
    /// when its certified value at `b0` is not below the current plan's.
    /// The family links only to its members, the anchors and vectors
    /// without a history (`graph_plan_step`), so the exported plan has at
    /// most one vector per explored belief (drone-5-3 after 20 s: 4,500
    /// vectors with the anchors, against 42,000 in the root vector's plan).
    fn wrap_up(&mut self) -> bool {
        if self.guide.is_none() || self.nodes[0].edges.is_none() {
            return true;
        }
        if !self.wrapping {
            self.wrapping = true;
            self.graph_plan = None;
            self.final_pass = true;
        }
        self.graph_plan_step();
        self.graph_plan.is_none()
    }

    fn bytes(&self) -> usize {
        self.memory().total()
    }

    /// Drops the fixpoint's caches (rebuilt on the next pass) and asks for
    /// an α pruning pass.
    fn shrink(&mut self) {
        self.fixpoint.shrink();
        self.alpha_after_prune = 0;
    }

    fn upper_at(&self, b: &[(u32, f64)]) -> f64 {
        self.upper.value_since(&self.store, b, 0, f64::INFINITY)
    }

    fn lower_at(&self, b: &[(u32, f64)]) -> f64 {
        self.lower
            .vectors()
            .iter()
            .map(|v| self.lower.certified(v.id, b))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}
