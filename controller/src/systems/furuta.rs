//! The rotary (Furuta) pendulum on QUBE-Servo 2 parameters (`model/furuta.json`,
//! docs/math/furuta.md). The same items as [`super::uips`]; the `params = [...]` list asserts the
//! JSON's parameters.

/// The model file, for tools that read its metadata (units, domains, residuals).
pub const MODEL_JSON: &[u8] = include_bytes!("../../model/furuta.json");

/// The model in `f64`.
pub mod f64 {
    idapbc_derive::model!(
        "model/furuta.json",
        float = f64,
        params = [Rm, kt, km, Mr, Lr, Mp, Lp, Dr, Dp, g, g_g, A, a, P, K_v, K_v_hat, c1, c2, c3],
    );
    crate::impl_law!();
}

/// The model in `f32` (hoisted values computed in `f64` by `Model::new`, then rounded).
pub mod f32 {
    idapbc_derive::model!(
        "model/furuta.json",
        float = f32,
        params = [Rm, kt, km, Mr, Lr, Mp, Lp, Dr, Dp, g, g_g, A, a, P, K_v, K_v_hat, c1, c2, c3],
    );
    crate::impl_law!();
}
