//! The sampled checks (`idapbc_verify::verify`) on the shipped models: the `M_d > 0` row
//! reports the smallest eigenvalue actually seen and where, apart from the point of the worst
//! ratio; and a sample of no points is refused.

use std::path::PathBuf;

use idapbc_codegen::ir::Model;
use idapbc_verify::sampled::sample;
use idapbc_verify::{verify, VerifyError};

fn shipped() -> Vec<(String, Model)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../controller/model");
    let mut v: Vec<(String, Model)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            (
                name,
                idapbc_codegen::parse(&std::fs::read(&p).unwrap()).unwrap(),
            )
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(v.len() >= 3);
    v
}

/// (smaller eigenvalue, its ratio to the larger) of a symmetric 2×2, row-major.
fn eigen(m: &[f64]) -> (f64, f64) {
    let (a, b, d) = (m[0], m[1], m[3]);
    let mid = (a + d) / 2.0;
    let r = (((a - d) / 2.0).powi(2) + b * b).sqrt();
    (mid - r, (mid - r) / (mid + r))
}

#[test]
fn the_m_d_row_gives_the_smallest_eigenvalue_seen_and_where() {
    const POINTS: usize = 2000;
    const SEED: u64 = 7;
    let mut apart = 0;
    for (name, model) in shipped() {
        let params = model.default_params();
        let report = verify(&model, &params, POINTS, SEED).unwrap();
        let row = report.rows.iter().find(|r| r.name == "M_d > 0").unwrap();
        let f = model.function("M_d").unwrap();
        // Brute force over the same points: the argmin of the eigenvalue and of the ratio.
        let mut best_eig = (f64::INFINITY, 0);
        let mut best_ratio = (f64::INFINITY, 0);
        for (k, pt) in sample(&model, POINTS, SEED).iter().enumerate() {
            let args: Vec<f64> = f.inputs.iter().map(|&i| pt[i.index()]).collect();
            let m = &idapbc_codegen::interp::eval(f, &args, &params).unwrap()[0];
            let (lo, ratio) = eigen(m);
            if lo < best_eig.0 {
                best_eig = (lo, k);
            }
            if ratio < best_ratio.0 {
                best_ratio = (ratio, k);
            }
        }
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
        assert!(
            rel(row.max_abs, best_eig.0) < 1e-9,
            "{name}: reported {} as the smallest eigenvalue, the smallest seen is {}",
            row.max_abs,
            best_eig.0
        );
        assert!(rel(row.max_rel, best_ratio.0) < 1e-9, "{name}");
        let pts = sample(&model, POINTS, SEED);
        let at = |k: usize| -> Vec<f64> { f.inputs.iter().map(|&i| pts[k][i.index()]).collect() };
        let values = |p: &[(String, f64)]| -> Vec<f64> { p.iter().map(|(_, v)| *v).collect() };
        assert_eq!(values(&row.smallest_at), at(best_eig.1), "{name}");
        assert_eq!(values(&row.worst), at(best_ratio.1), "{name}");
        if best_eig.1 != best_ratio.1 {
            apart += 1;
            let table = report.table();
            assert!(
                table.contains(&format!(
                    "smallest eigenvalue seen, {:.3e}, at",
                    row.max_abs
                )),
                "{table}"
            );
        }
    }
    // The test means something only where the two points differ: on some shipped model.
    assert!(
        apart > 0,
        "the smallest eigenvalue and the worst ratio coincide everywhere"
    );
}

#[test]
fn no_points_is_refused() {
    let (_, model) = shipped().remove(0);
    let e = verify(&model, &model.default_params(), 0, 1).unwrap_err();
    assert_eq!(e, VerifyError::NoPoints);
    assert!(e.to_string().contains("at least 1 point"), "{e}");
}
