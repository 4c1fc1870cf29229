//! The two-wheeled self-balancing robot LEGO NXTway-GS (`model/nxt.json`, docs/math/nxt.md).
//! The same items as [`super::uips`]; the `params = [...]` list asserts the
//! JSON's parameters.

/// The model file, for tools that read its metadata (units, domains, residuals).
pub const MODEL_JSON: &[u8] = include_bytes!("../../model/nxt.json");

/// The model in `f64`.
pub mod f64 {
    idapbc_derive::model!(
        "model/nxt.json",
        float = f64,
        params = [g, m, R, M, H, J_m, R_m, K_b, K_t, n, f_m, f_w, g_g, C, a, P, K_v, K_v_hat, c1, c2, c3],
    );
    crate::impl_law!();
}

/// The model in `f32` (hoisted values computed in `f64` by `Model::new`, then rounded).
pub mod f32 {
    idapbc_derive::model!(
        "model/nxt.json",
        float = f32,
        params = [g, m, R, M, H, J_m, R_m, K_b, K_t, n, f_m, f_w, g_g, C, a, P, K_v, K_v_hat, c1, c2, c3],
    );
    crate::impl_law!();
}
