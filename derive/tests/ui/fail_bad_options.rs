mod a {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", flaot = f32);
}

mod b {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", float = f16);
}

mod c {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", math = libm, math = std);
}

mod d {
    idapbc_derive::model!();
}

// A bare name is the registry's `model/<name>.json`: here there is none.
mod e {
    idapbc_derive::model!(tiny);
}

fn main() {}
