//! One full iIDA-PBC step (`v`, `ζ̇`, `u1`, `H_d`; parameters fixed, the state changing at
//! every call): the generated Rust (f64/f32, libm/std), a hand-written nalgebra law and
//! CasADi's own C, then the ratios of the medians against CasADi's C, an interleaved timing
//! and the op counts. `benches/step_recip.rs` does the same for the opt-in `reciprocals`
//! variant.
//!
//! `cargo bench -p idapbc-bench --bench step` (see BENCHMARKS.md).

const GROUP: &str = "iida_step";
const RECIP: bool = false;

include!("common/step_body.rs");
