//! `meta!`: a model file's metadata as Rust values, equal to what parsing the file gives.

use idapbc_codegen::meta::Meta;

fn main() {
    let by_path: Meta = idapbc_derive::meta!("../codegen/tests/fixtures/tiny.json");
    let bytes = std::fs::read(concat!(
        env!("IDAPBC_DERIVE_MANIFEST_DIR"),
        "/../codegen/tests/fixtures/tiny.json"
    ))
    .unwrap();
    let parsed = idapbc_codegen::parse(&bytes).unwrap();
    assert_eq!(by_path, Meta::of(&parsed));
    assert_eq!(by_path.params[0].name, "k");

    let by_name: Meta = idapbc_derive::meta!(uips, dir = "../controller/model");
    assert_eq!(by_name.name, "uips");
    assert!(by_name.rig.is_some(), "a shipped model declares its rig");
    let plant = by_name.function("plant").unwrap();
    let x = by_name.input_id("x").unwrap();
    assert!(plant.depends_on(by_name.input_id("theta").unwrap()));
    let _ = plant.depends_on(x);
}
