idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", functions = [scale, M_d, scale]);

fn main() {}
