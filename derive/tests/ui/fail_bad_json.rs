mod bad {
    idapbc_derive::model!("../codegen/tests/fixtures/bad_forward_ref.json");
}

mod truncated {
    idapbc_derive::model!("../codegen/tests/fixtures/truncated.json");
}

fn main() {}
