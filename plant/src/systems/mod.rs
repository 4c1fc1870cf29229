//! One module per system, each written from its spec under `docs/math/`: its parameters and
//! presets, its plant model, and its [`Family`](crate::Family).
//!
//! A system's parameter table is declared once with `params!` (name, doc, admissible range,
//! default); the struct, its `Default`, `fields`/`fields_mut` (the overrides), `validate` and
//! `NAMES` come from it. The physics stays hand-written in each module.

/// Declares a parameter struct from its table: for each field, its doc, its
/// [`Range`](crate::Range) and its default, in the spec's table order.
///
/// ```ignore
/// params! {
///     /// Parameters of the thing (SI units).
///     pub struct ThingParams {
///         /// Mass (kg).
///         m: Positive = 1.0,
///         /// Friction (N s/m).
///         b: Nonnegative = 0.1,
///     }
/// }
/// ```
macro_rules! params {
    (
        $(#[$sm:meta])*
        pub struct $S:ident {
            $($(#[$fm:meta])* $f:ident: $range:ident = $default:expr,)*
        }
    ) => {
        $(#[$sm])*
        #[allow(non_snake_case)]
        #[derive(Debug, Clone, Copy, PartialEq, ::serde::Serialize, ::serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $S {
            $($(#[$fm])* pub $f: f64,)*
        }

        impl $S {
            /// The defaults of the table.
            pub const DEFAULT: Self = Self { $($f: $default,)* };

            /// The field names, in the spec's table order.
            pub const NAMES: [&'static str; [$(stringify!($f)),*].len()] = [$(stringify!($f)),*];

            /// `(name, value)` for every field, in the spec's table order.
            pub fn fields(&self) -> [(&'static str, f64); [$(stringify!($f)),*].len()] {
                [$((stringify!($f), self.$f)),*]
            }

            /// The fields by name, mutable (for overrides).
            pub fn fields_mut(&mut self) -> [(&'static str, &mut f64); [$(stringify!($f)),*].len()] {
                [$((stringify!($f), &mut self.$f)),*]
            }

            /// Every field finite and in its declared range; names the first that is not.
            pub fn validate(&self) -> Result<(), $crate::PlantError> {
                $crate::model::check_params(&[$((stringify!($f), self.$f, $crate::Range::$range)),*])
            }
        }

        impl Default for $S {
            fn default() -> Self {
                Self::DEFAULT
            }
        }
    };
}

pub mod furuta;
pub mod iwp;
pub mod nxt;
pub mod uips;
