//! The standalone f32 files of `idapbc codegen --float f32` (its default math: the float-only
//! kernels), one per system of the controller crate's list (`<name>.rs`), checked in (and kept
//! equal to a fresh generation by `tests/drift.rs`), each made a [`controller::Law`] by
//! `controller::impl_law!` so that [`crate::ControlLoop`] runs it. Adding a system adds its file
//! here; the list is `controller::with_systems!`.

macro_rules! standalone {
    ($($name:ident),*) => {
        $(
            #[rustfmt::skip]
            // rustdoc reads the generated docs' units (`[m]`, `[1]`) as intra-doc links.
            #[allow(missing_docs, rustdoc::broken_intra_doc_links, clippy::all, clippy::pedantic)]
            pub mod $name;
        )*
        mod laws {
            $(
                mod $name {
                    use crate::systems::$name::*;
                    controller::impl_law!();
                }
            )*
        }
    };
}

controller::with_systems!(standalone);
