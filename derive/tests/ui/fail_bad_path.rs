idapbc_derive::model!("tests/fixtures/missing.json");

fn main() {}
