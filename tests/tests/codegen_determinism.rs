//! Determinism: two codegen runs on the same JSON give byte-identical output, in one process
//! and across threads (no hash-map order, no address, no time leaks into the output).

use idapbc_codegen::{generate, EmitOptions, Float, Math, Options};

fn uips() -> Vec<u8> {
    std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../controller/model/uips.json"
    ))
    .unwrap()
}

#[test]
fn two_runs_are_byte_identical() {
    let json = uips();
    for float in [Float::F64, Float::F32] {
        for math in [Math::Libm, Math::Std] {
            let opts = Options {
                emit: EmitOptions { float, math },
                ..Options::default()
            };
            let a = generate(&json, &opts).unwrap();
            let b = generate(&json, &opts).unwrap();
            assert_eq!(a, b, "{float:?} {math:?}");
            let json2 = json.clone();
            let c = std::thread::spawn(move || generate(&json2, &opts).unwrap())
                .join()
                .unwrap();
            assert_eq!(a, c, "{float:?} {math:?} (other thread)");
        }
    }
}
