//! [`step`](step.rs) for the generated code with the opt-in, inexact `reciprocals` pass
//! (`generated_f64_recip`, `generated_f32_recip`), against CasADi's C: a binary of its own,
//! so that the product's rows in `step` are not changed by a second caller of libm's `log`.
//!
//! `cargo bench -p idapbc-bench --bench step_recip` (see BENCHMARKS.md).

const GROUP: &str = "iida_step_recip";
const RECIP: bool = true;

include!("common/step_body.rs");
