//! The inertia-wheel pendulum with a DC motor on the wheel (`model/iwp.json`,
//! docs/math/iwp.md). The same items as [`super::uips`]; the `params = [...]` list asserts the
//! JSON's parameters.

/// The model file, for tools that read its metadata (units, domains, residuals).
pub const MODEL_JSON: &[u8] = include_bytes!("../../model/iwp.json");

/// The model in `f64`.
pub mod f64 {
    idapbc_derive::model!(
        "model/iwp.json",
        float = f64,
        params = [I1, I2, m3, b1, b2, kt, R, a1, a2, a3, P, K_v, K_v_hat, c1, c2, c3],
    );
    crate::impl_law!();
}

/// The model in `f32` (hoisted values computed in `f64` by `Model::new`, then rounded).
pub mod f32 {
    idapbc_derive::model!(
        "model/iwp.json",
        float = f32,
        params = [I1, I2, m3, b1, b2, kt, R, a1, a2, a3, P, K_v, K_v_hat, c1, c2, c3],
    );
    crate::impl_law!();
}
