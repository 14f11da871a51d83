//! Belief-state policies: α-vector policies, belief updates, simulation and
//! Monte Carlo estimates with confidence intervals.
