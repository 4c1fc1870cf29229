//! Every op of graph-format.md, emitted per step (of inputs) and hoisted (of parameters), in
//! f64/f32 and libm/std, against codegen's interpreter: bit for bit in f64 with libm.

use idapbc_codegen::interp::{apply_binary, apply_unary};
use idapbc_codegen::ir::{BinOp, UnOp};

mod f64_libm {
    idapbc_derive::model!("../codegen/tests/fixtures/all_ops.json");
}
mod f64_std {
    idapbc_derive::model!("../codegen/tests/fixtures/all_ops.json", math = std);
}
mod f32_libm {
    idapbc_derive::model!("../codegen/tests/fixtures/all_ops.json", float = f32);
}
mod f32_std {
    idapbc_derive::model!(
        "../codegen/tests/fixtures/all_ops.json",
        float = f32,
        math = std
    );
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    same(a, b) || (a - b).abs() <= tol * b.abs().max(1e-30) || (a.is_infinite() && a == b)
}

fn expected(x: f64, y: f64) -> (Vec<f64>, Vec<f64>) {
    let u = UnOp::ALL.iter().map(|&op| apply_unary(op, x)).collect();
    let b = BinOp::ALL
        .iter()
        .map(|&op| apply_binary(op, x, if op == BinOp::ConstPow { 3.0 } else { y }))
        .collect();
    (u, b)
}

fn main() {
    for (x, y) in [
        (0.3, -0.7),
        (-0.0, 0.0),
        (2.5, 1.5),
        (0.0, -2.0),
        (-0.45, 0.45),
    ] {
        let (eu, eb) = expected(x, y);
        let p = f64_libm::Params { p: x, q: y };
        let m = f64_libm::Model::new(&p);
        let (gu, gb) = (m.unary(x), m.binary(x, y));
        let (hu, hb) = (m.unary_p(), m.binary_p());
        for k in 0..UnOp::ALL.len() {
            assert!(
                same(gu[k], eu[k]),
                "{:?}({x}): {} vs {}",
                UnOp::ALL[k],
                gu[k],
                eu[k]
            );
            assert!(same(hu[k], eu[k]), "hoisted {:?}({x})", UnOp::ALL[k]);
        }
        for k in 0..BinOp::ALL.len() {
            assert!(
                same(gb[k], eb[k]),
                "{:?}({x}, {y}): {} vs {}",
                BinOp::ALL[k],
                gb[k],
                eb[k]
            );
            assert!(same(hb[k], eb[k]), "hoisted {:?}({x}, {y})", BinOp::ALL[k]);
        }

        let m = f64_std::Model::new(&f64_std::Params { p: x, q: y });
        let (gu, gb) = (m.unary(x), m.binary(x, y));
        for k in 0..UnOp::ALL.len() {
            assert!(close(gu[k], eu[k], 1e-15), "std {:?}({x})", UnOp::ALL[k]);
        }
        for k in 0..BinOp::ALL.len() {
            assert!(
                close(gb[k], eb[k], 1e-15),
                "std {:?}({x}, {y})",
                BinOp::ALL[k]
            );
        }

        let (xf, yf) = (x as f32, y as f32);
        let m = f32_libm::Model::new(&f32_libm::Params { p: xf, q: yf });
        let m2 = f32_std::Model::new(&f32_std::Params { p: xf, q: yf });
        for (gu, gb) in [
            (m.unary(xf), m.binary(xf, yf)),
            (m2.unary(xf), m2.binary(xf, yf)),
        ] {
            for k in 0..UnOp::ALL.len() {
                let g = f64::from(gu[k]);
                assert!(
                    close(g, eu[k], 1e-6),
                    "f32 {:?}({x}): {g} vs {}",
                    UnOp::ALL[k],
                    eu[k]
                );
            }
            for k in 0..BinOp::ALL.len() {
                let g = f64::from(gb[k]);
                assert!(
                    close(g, eb[k], 1e-6),
                    "f32 {:?}({x}, {y}): {g}",
                    BinOp::ALL[k]
                );
            }
        }
        // Hoisted in f64, then rounded: exactly the f64 value rounded to f32.
        let (hu, hb) = (m.unary_p(), m.binary_p());
        for k in 0..UnOp::ALL.len() {
            let want = apply_unary(UnOp::ALL[k], f64::from(xf)) as f32;
            assert!(
                same(f64::from(hu[k]), f64::from(want)),
                "f32 hoisted {:?}",
                UnOp::ALL[k]
            );
        }
        for k in 0..BinOp::ALL.len() {
            let op = BinOp::ALL[k];
            let b = if op == BinOp::ConstPow {
                3.0
            } else {
                f64::from(yf)
            };
            let want = apply_binary(op, f64::from(xf), b) as f32;
            assert!(
                same(f64::from(hb[k]), f64::from(want)),
                "f32 hoisted {op:?}"
            );
        }
    }
}
