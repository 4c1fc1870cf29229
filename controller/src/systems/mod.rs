//! The generated models, one module per system: `f64` and `f32` twins expanded at compile time
//! from `controller/model/<name>.json` by `idapbc_derive::model!`, each a [`Law`](crate::Law)
//! through [`impl_law!`](crate::impl_law), and the JSON's bytes (`MODEL_JSON`) for tools that
//! read its metadata.
//!
//! Each `<name>::f64` / `<name>::f32` holds `Params` (one field per JSON parameter, same names,
//! `Params::DEFAULT` the JSON defaults), `Model` (built from `&Params`; it computes the
//! parameter-only values once), one `Model` method per JSON function, and the standard
//! interface (`STATE`, `GUARD`, `law_step`, …; see `idapbc_codegen`). In `f32`, parameters,
//! constants and per-step arithmetic are `f32`; the hoisted (parameter-only) values are
//! computed in `f64` by `Model::new` and then rounded. Editing a JSON rebuilds this crate.
//!
//! The list below is the Rust side's registry of systems: adding a system adds one entry, its
//! name. Its parameters are the JSON's, stated nowhere else (a change of them shows in the
//! codegen snapshots and the firmware's drift test, not in a list restated here).
//! [`with_systems!`](crate::with_systems) hands the names to other crates (the experiment
//! layer's registry, the tests that run for every system).

macro_rules! systems {
    ($d:tt $($(#[$doc:meta])* $name:ident,)*) => {
        $(
            $(#[$doc])*
            #[doc = concat!("\n\nGenerated from `model/", stringify!($name), ".json`.")]
            pub mod $name {
                /// The model file, for tools that read its metadata (units, domains, residuals).
                pub const MODEL_JSON: &[u8] =
                    include_bytes!(concat!("../../model/", stringify!($name), ".json"));

                /// The model in `f64`.
                pub mod f64 {
                    idapbc_derive::model!($name, float = f64);
                    crate::impl_law!();
                }

                /// The model in `f32` (hoisted values computed in `f64` by `Model::new`, then
                /// rounded).
                pub mod f32 {
                    idapbc_derive::model!($name, float = f32);
                    crate::impl_law!();
                }
            }
        )*

        /// Calls `m!(uips, …)` with the name of every system, in the registry's order.
        #[macro_export]
        macro_rules! with_systems {
            ($d m:ident) => {
                $d m!($($name),*);
            };
        }
    };
}

systems! {$
    /// The paper's cart-pole (docs/math/uips.md).
    uips,
    /// The inertia-wheel pendulum with a DC motor on the wheel (docs/math/iwp.md).
    iwp,
    /// The rotary (Furuta) pendulum on QUBE-Servo 2 parameters (docs/math/furuta.md).
    furuta,
    /// The two-wheeled self-balancing robot LEGO NXTway-GS (docs/math/nxt.md).
    nxt,
}
