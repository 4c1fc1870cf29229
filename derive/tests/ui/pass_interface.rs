//! The standard interface (graph-format.md), compiled and run: `STATE`, `GUARD`,
//! `INTEGRAL_GAINS`, `Params::{get, set, without_integral}`, and `law_step` / `law_diag`
//! against the methods they call, on the cart-pole (f64 and f32), the hand-made interface
//! fixture and a version of it whose input names clash with law_step's arguments.

mod uips {
    idapbc_derive::model!("../controller/model/uips.json");
}
mod uips32 {
    idapbc_derive::model!("../controller/model/uips.json", float = f32, math = std);
}
mod fixture {
    idapbc_derive::model!("../codegen/tests/fixtures/interface.json");
}
mod names {
    // A q input named `zeta` and one named `state`; the integral state is `z`.
    idapbc_derive::model!("tests/fixtures/interface_names.json");
}
mod step_only {
    idapbc_derive::model!(
        "../codegen/tests/fixtures/interface.json",
        functions = [iida_step]
    );
}

fn main() {
    // uips, f64: the state order and the guard of theta.
    assert_eq!(uips::STATE, ["x", "theta", "x_dot", "theta_dot"]);
    assert_eq!(uips::STATE_LEN, 4);
    let inf = f64::INFINITY;
    assert_eq!(uips::GUARD, [[-inf, inf], [-1.5, 1.5], [-inf, inf], [-inf, inf]]);
    assert_eq!(uips::INTEGRAL_GAINS, ["c1", "c2", "c3"]);
    let x: uips::Scalar = 0.5;
    let p = uips::Params::DEFAULT;
    let m = uips::Model::new(&p);
    for (state, zeta) in [
        ([0.1, -0.3, 0.5, 2.0], 0.25),
        ([-1.0, 1.2, -2.0, -6.0], -1.5),
        ([0.0, 0.0, 0.0, 0.0], 0.0),
        ([x, x, x, x], x),
    ] {
        let [a, b, c, d] = state;
        assert_eq!(m.law_step(&state, zeta), m.iida_step(a, b, c, d, zeta));
        assert_eq!(m.law_diag(&state, zeta), m.iida_diag(a, b, c, d, zeta));
    }
    // Params by name.
    let mut q = p;
    assert_eq!(q.get("g"), Some(p.g));
    assert_eq!(q.get("nope"), None);
    assert_eq!(q.set("K_v", 7.0), Ok(()));
    assert_eq!(q.K_v, 7.0);
    assert_eq!(q.set("nope", 1.0), Err(uips::UnknownParam));
    assert_eq!(format!("{}", uips::UnknownParam), "no parameter of that name");
    for (k, name) in uips::Params::NAMES.iter().enumerate() {
        assert_eq!(q.get(name), Some(q.to_array()[k]), "{name}");
    }
    // without_integral: c1 = c2 = c3 = 0, the rest unchanged; a const fn.
    const PLAIN: uips::Params = uips::Params::DEFAULT.without_integral();
    assert_eq!((PLAIN.c1, PLAIN.c2, PLAIN.c3), (0.0, 0.0, 0.0));
    assert_eq!(PLAIN.g, p.g);
    for g in uips::INTEGRAL_GAINS {
        assert_eq!(PLAIN.get(g), Some(0.0));
        assert_ne!(p.get(g), Some(0.0));
    }
    assert!(PLAIN.validate().is_ok());

    // f32, std math.
    let m32 = uips32::Model::default();
    let s32: [uips32::Scalar; uips32::STATE_LEN] = [0.1, -0.3, 0.5, 2.0];
    assert_eq!(m32.law_step(&s32, 0.25), m32.iida_step(0.1, -0.3, 0.5, 2.0, 0.25));
    assert_eq!(uips32::GUARD[1], [-1.5f32, 1.5]);
    assert_eq!(uips32::GUARD[0], [f32::NEG_INFINITY, f32::INFINITY]);

    // The fixture: law_diag returns a scalar; law_step does not read x.
    let f = fixture::Model::default();
    let out: fixture::iida_stepOut = f.law_step(&[9.0, 0.2, 1.5, -0.5], 2.0);
    assert_eq!(out, f.iida_step(0.2, 1.5, -0.5, 2.0));
    assert_eq!(f.law_step(&[-9.0, 0.2, 1.5, -0.5], 2.0), out);
    let d: f64 = f.law_diag(&[1.0, 0.5, 7.0, 7.0], 4.0);
    assert_eq!(d, 1.0 + 0.5 * 4.0);
    assert_eq!(fixture::GUARD[1], [-1.2, 0.3]);
    assert_eq!(fixture::INTEGRAL_GAINS, ["c1", "c2"]);
    let plain = fixture::Params::DEFAULT.without_integral();
    assert_eq!((plain.c1, plain.c2, plain.k), (0.0, 0.0, 5.0));
    assert_eq!(
        fixture::Model::new(&plain).law_step(&[0.0, 0.0, 0.0, 0.0], 3.0).v,
        0.0,
        "no integral action without the integral gains"
    );

    // Clashing names: the state entry `zeta` is not the argument `zeta`.
    let n = names::Model::default();
    assert_eq!(names::STATE, ["state", "zeta", "x_dot", "theta_dot"]);
    let s = [1.0, 0.2, 1.5, -0.5];
    assert_eq!(n.law_step(&s, 2.0), n.iida_step(0.2, 1.5, -0.5, 2.0));
    assert_eq!(n.law_diag(&s, 4.0), n.iida_diag(1.0, 0.2, 4.0));

    // A selection without iida_diag has law_step only (law_diag would not compile).
    let so = step_only::Model::default();
    assert_eq!(so.law_step(&s, 2.0), so.iida_step(0.2, 1.5, -0.5, 2.0));
}
