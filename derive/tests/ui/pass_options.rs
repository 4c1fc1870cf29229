//! Every option at once: f32, std math, relaxed identities, a subset of functions in a new
//! order, and the parameter assertion.

mod tiny32 {
    idapbc_derive::model!(
        "../codegen/tests/fixtures/tiny.json",
        float = f32,
        math = std,
        identities = relaxed,
        functions = [M, scale],
        params = [k, l, K_v],
    );
}

fn main() {
    let m = tiny32::Model::new(&tiny32::Params::DEFAULT);
    let s: f32 = m.scale(0.0);
    assert_eq!(s, 5.0);
    let mm: [[f32; 2]; 2] = m.M(0.0, 0.0);
    assert_eq!(mm[0][0], 5.0);
}
