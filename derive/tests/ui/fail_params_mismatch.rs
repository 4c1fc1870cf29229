mod unknown {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", params = [k, l, K_v, c9]);
}

mod order {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", params = [k, K_v, l]);
}

mod missing {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", params = [k, l]);
}

fn main() {}
