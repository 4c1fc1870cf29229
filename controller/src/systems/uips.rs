//! The paper's cart-pole (`model/uips.json`, docs/math/uips.md).
//!
//! Each module holds `Params` (one field per JSON parameter, same names, `Params::DEFAULT`
//! the JSON defaults), `Model` (built from `&Params`; it computes the parameter-only values
//! once), one `Model` method per JSON function, and the standard interface (`STATE`, `GUARD`,
//! `law_step`, …; see `idapbc_codegen`). Editing the JSON rebuilds this crate. The
//! `params = [...]` list is an assertion: if the JSON's parameters change, this file stops
//! compiling, here, instead of `Params` changing silently.

/// The model file, for tools that read its metadata (units, domains, residuals).
pub const MODEL_JSON: &[u8] = include_bytes!("../../model/uips.json");

/// The model in `f64`.
pub mod f64 {
    idapbc_derive::model!(
        "model/uips.json",
        float = f64,
        params = [g, r, R, B, kt, l, b1, b2, J, m, M, k, P, K_v, K_v_hat, c1, c2, c3],
    );
    crate::impl_law!();
}

/// The model in `f32`: parameters, constants and per-step arithmetic in `f32`; the hoisted
/// (parameter-only) values are computed in `f64` by `Model::new` and then rounded to `f32`.
pub mod f32 {
    idapbc_derive::model!(
        "model/uips.json",
        float = f32,
        params = [g, r, R, B, kt, l, b1, b2, J, m, M, k, P, K_v, K_v_hat, c1, c2, c3],
    );
    crate::impl_law!();
}
