//! Settling: every member is integrated until its verdict is decided, not for
//! a fixed transient. A member is a track of parameter points (one point for
//! a bifurcation value or basin cell; a sweep's frequencies in order, each
//! starting where the previous ended). At stated check times its last
//! Poincaré points are tested ([`super::verdict`]): a candidate period gets
//! its integration error measured by re-integrating k periods at dt/2, and
//! is settled when the member's returns are within that error; members with
//! no period get their Lyapunov exponent, and are chaotic or quasi-periodic
//! once its sign is decided; the rest run on, in doubling (or, for a
//! converging orbit, predicted) lengths, until the period budget says
//! "unsettled". All members of a batch of tracks run as one ensemble per
//! call, so the engine (CPU lanes or GPU) sees them together.
//!
//! Three parts: [`policy`] (how members settle: the budget, the window, when
//! exponents are computed), [`member`] (one member's way through its track's
//! points: what it holds, its tests, its verdicts) and [`driver`] (the
//! batches of members run as ensembles on an engine, journalled).
//!
//! **Invariant.** A member's verdict depends only on its own track: batching,
//! calls and the number of engines never change one, and a trajectory cut
//! between calls goes on with the same bits on the CPU (tested: streamed and
//! whole bifurcations agree).

pub mod driver;
pub mod member;
pub mod policy;

pub use driver::{settle, settle_after, settle_parallel, settle_with, MIN_CALL};
pub use member::{Start, Track, Verdict};
pub use policy::{
    Exponents, Policy, ALIGN, CALL_BYTES, CHAOS_MIN_PERIODS, CHECK_GROWTH, DEFAULT_WINDOW,
    PREDICT_REL, TRACK_BYTES,
};
