//! trybuild: what `model!` accepts (and runs), and each compile error it gives.

#[test]
fn ui() {
    // trybuild compiles the cases in its own crate under target/; let the macro resolve the
    // fixtures' relative paths against this crate (see the crate doc).
    std::env::set_var("IDAPBC_DERIVE_MANIFEST_DIR", env!("CARGO_MANIFEST_DIR"));
    let t = trybuild::TestCases::new();
    t.pass("tests/ui/pass_*.rs");
    t.compile_fail("tests/ui/fail_*.rs");
}
