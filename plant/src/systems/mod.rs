//! One module per system, each written from its spec under `docs/math/`: its parameters and
//! presets, its plant model, and its [`Family`](crate::Family).

pub mod furuta;
pub mod iwp;
pub mod nxt;
pub mod uips;
