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

mod e {
    idapbc_derive::model!(tiny);
}

fn main() {}
