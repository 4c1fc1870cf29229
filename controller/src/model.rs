//! The generated model code of `model/uips.json` (written by the design script), expanded at
//! compile time by `idapbc_derive::model!`: [`f64`] and its [`f32`] twin.
//!
//! Each module holds `Params` (one field per JSON parameter, same names, `Params::DEFAULT`
//! the JSON defaults), `Model` (built from `&Params`; it computes the parameter-only values
//! once) and one `Model` method per JSON function (`M_d`, `J2`, `iida_step`, …), with the
//! `<Name>Out` structs of the functions that have several outputs. Editing the JSON rebuilds
//! this crate. The `params = [...]` list is an assertion: if the JSON's parameters change,
//! this file stops compiling, here, instead of `Params` changing silently.

/// The model in `f64`.
pub mod f64 {
    idapbc_derive::model!(
        "model/uips.json",
        float = f64,
        params = [g, r, R, B, kt, l, b1, b2, J, m, M, k, P, K_v, K_v_hat, c1, c2, c3],
    );
}

/// The model in `f32`: parameters, constants and per-step arithmetic in `f32`; the hoisted
/// (parameter-only) values are computed in `f64` by `Model::new` and then rounded to `f32`.
pub mod f32 {
    idapbc_derive::model!(
        "model/uips.json",
        float = f32,
        params = [g, r, R, B, kt, l, b1, b2, J, m, M, k, P, K_v, K_v_hat, c1, c2, c3],
    );
}
