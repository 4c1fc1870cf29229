//! The generated models, one module per system: `f64` and `f32` twins expanded at compile time
//! from `controller/model/<name>.json` by `idapbc_derive::model!`, each a [`Law`](crate::Law)
//! through [`impl_law!`](crate::impl_law), and the JSON's bytes (`MODEL_JSON`) for tools that
//! read its metadata.
//!
//! The list below is the Rust side's registry of systems: adding a system adds its module
//! file and its name here. [`with_systems!`](crate::with_systems) hands the list to other
//! crates (the experiment layer's registry, the tests that run for every system).

macro_rules! systems {
    ($d:tt $($name:ident),*) => {
        $(pub mod $name;)*

        /// Calls `m!(uips, …)` with the name of every system, in the registry's order.
        #[macro_export]
        macro_rules! with_systems {
            ($d m:ident) => {
                $d m!($($name),*);
            };
        }
    };
}

systems!($ uips, iwp, furuta, nxt);
