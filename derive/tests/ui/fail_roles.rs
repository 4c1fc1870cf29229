// Model files whose roles (the standard interface, graph-format.md) are malformed: one case
// per kind of mistake, each a compile error with the JSON path of the problem.

mod mixed {
    idapbc_derive::model!("tests/fixtures/mixed_roles.json");
}

mod no_zeta {
    idapbc_derive::model!("tests/fixtures/no_zeta.json");
}

mod guarded_zeta {
    idapbc_derive::model!("tests/fixtures/guarded_zeta.json");
}

mod integral_positive {
    idapbc_derive::model!("tests/fixtures/integral_positive.json");
}

mod law_reads_d {
    idapbc_derive::model!("tests/fixtures/law_reads_d.json", float = f32);
}

mod empty_domain {
    idapbc_derive::model!("tests/fixtures/empty_domain.json");
}

fn main() {}
