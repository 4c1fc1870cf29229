//! The checks of a model file, for `idapbc verify`.
//!
//! * [`sampled`]: the matching residuals, `M_d > 0` and `q*`, at a deterministic sample of
//!   the declared domain (what `idapbc verify` prints by default).
//! * [`certify`]: the same conditions and the closed loop's (the law's domain, `q*` the strict
//!   minimum of `V_d`, the dissipation of (16)) proved over the whole domain box by interval
//!   branch and bound, and a region of attraction (`idapbc verify --certify`;
//!   docs/certificate.md).
//! * [`interval`], [`jet`], [`tape`]: outward-rounded interval arithmetic, second-order jets,
//!   and the evaluation of any function of the graph format over a box; [`bnb`]: the searches.
//!
//! Nothing here knows a system: every name comes from the model file.

pub mod bnb;
pub mod certify;
pub mod error;
pub mod interval;
pub mod jet;
pub mod params;
pub mod sampled;
pub mod tape;

pub use certify::{
    certify, certify_real_loop, Certificate, Check, Damping, Law, Options, RealLoop,
    RealLoopOptions, Status,
};
pub use error::VerifyError;
pub use interval::Interval;
pub use sampled::{verify, Report, Row, REL_TOL};
