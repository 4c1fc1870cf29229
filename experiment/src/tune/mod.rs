//! Gain tuning: a derivative-free global search (CMA-ES with increasing-population restarts,
//! the `cmaes` crate) over some of a case's gains, each evaluation a closed-loop simulation of
//! the scenario. Deterministic for a given seed: the search samples with its own seeded RNG
//! and every evaluation is a deterministic simulation, whatever order rayon runs them in.
//!
//! The objective ([`Objective`]) scores the response against the design's equilibrium q*, in
//! units of each coordinate's initial error, plus penalties that dominate any feasible score:
//! leaving the domain (or any failed run), not settling, exceeding the voltage limit. The
//! paper's NMAE/NRMSE are not optimised: they divide by the response's own range, so a worse
//! response can score better; they are reported beside it.

//!
//! * [`objective`]: what a response scores ([`Objective`], [`Score`], [`score_run`]);
//! * [`space`]: which gains are searched, where and on which scale ([`Dimension`],
//!   [`dimensions`], [`default_gains`]);
//! * [`search`]: the CMA-ES driver with restarts ([`TuneSpec`], [`tune`]) and a robust
//!   tune's fresh check ([`fresh_check`]);
//! * [`session`]: what `idapbc tune` runs, as one call ([`session()`](session::session)).

pub mod objective;
pub mod search;
pub mod session;
pub mod space;

pub use objective::{score, score_run, Criterion, Objective, Score};
pub use search::{
    default_max_steps, fresh_check, tune, tune_with, HistoryPoint, Progress, RobustOutcome,
    TuneResult, TuneSpec,
};
pub use space::{default_gains, dimensions, with_gains, Dimension};
