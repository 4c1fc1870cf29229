// A model file that is JSON but not a valid model: the codegen error, with its JSON path,
// becomes the compile error (one case per kind the issue names; the full list of kinds is
// docs/errors.md).

mod version {
    idapbc_derive::model!("tests/fixtures/version1.json");
}

mod nan {
    // Python's `json` writes a NaN float as the bare token `NaN`.
    idapbc_derive::model!("tests/fixtures/nan_const.json");
}

mod duplicate {
    idapbc_derive::model!("tests/fixtures/duplicate_name.json");
}

mod unknown_op {
    idapbc_derive::model!("tests/fixtures/unknown_op.json", float = f32);
}

fn main() {}
