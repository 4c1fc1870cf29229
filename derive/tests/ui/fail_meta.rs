fn main() {
    let _ = idapbc_derive::meta!("tests/fixtures/missing.json");
    let _ = idapbc_derive::meta!(uips, folder = "../controller/model");
    let _ = idapbc_derive::meta!("../codegen/tests/fixtures/tiny.json", float = f32);
    let _ = idapbc_derive::meta!(3);
}
