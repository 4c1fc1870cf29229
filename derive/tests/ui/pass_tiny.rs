//! The default expansion: f64, libm, every function.

mod tiny {
    idapbc_derive::model!("../codegen/tests/fixtures/tiny.json");
}

use tiny::{Model, Params};

fn main() {
    let p = Params::DEFAULT;
    assert_eq!(Params::NAMES, ["k", "l", "K_v"]);
    assert_eq!(Params::from_array(p.to_array()), p);
    assert_eq!(Params::default(), p);
    let m = Model::new(&p);
    assert_eq!(m.params(), &p);
    assert_eq!(m.scale(0.0), 5.0);
    let v: [f64; 2] = m.vec(3.0, 0.25);
    assert_eq!(v, [9.0, 0.5 * 5.0 / 1.0]);
    let mm: [[f64; 2]; 2] = m.M(0.0, 0.0);
    assert_eq!(mm[0][1], mm[1][0]);
    let pair: tiny::pairOut = m.pair(-0.0);
    assert!(pair.a.is_sign_negative() && !pair.b.is_sign_negative());
    let g: [[f64; 3]; 1] = m.gains();
    assert_eq!(g[0][0], 2.5);
    // Parameters by name.
    let mut q = p;
    assert_eq!(q.get("K_v"), Some(0.1));
    assert_eq!(q.get("k_v"), None, "names are case-sensitive");
    assert_eq!(q.set("l", 2.0), Ok(()));
    assert_eq!(q.l, 2.0);
    let e: Result<(), tiny::UnknownParam> = q.set("theta", 1.0);
    assert_eq!(e, Err(tiny::UnknownParam));
    assert_eq!(q, Params { l: 2.0, ..p }, "a refused set changes nothing");
    assert_eq!(tiny::UnknownParam.to_string(), "no parameter of that name");
    let mut m2 = Model::default();
    m2.set_params(&Params { k: 1.0, ..p });
    assert_eq!(m2.scale(0.0), 1.0);
}
