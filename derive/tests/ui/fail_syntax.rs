// Malformed macro input: each is a compile error at the offending token, never a panic.

mod two_paths {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json" "other.json");
}

mod no_equals {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", float f32);
}

mod no_value {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", float = );
}

mod value_not_an_ident {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", float = 64);
}

mod unknown_math {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", math = fast);
}

mod unknown_identities {
    idapbc_derive::model!(
        "../codegen/tests/fixtures/tiny.json",
        identities = aggressive
    );
}

mod list_without_brackets {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", functions = scale);
}

mod list_of_numbers {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json", params = [1, 2]);
}

mod path_not_a_string {
    idapbc_derive::model!(b"tiny.json");
}

mod no_comma {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json" float = f32);
}

fn main() {}
