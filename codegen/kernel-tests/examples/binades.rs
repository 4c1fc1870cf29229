//! Worst sincos error per binade, every f32 (tuning aid):
//! `cargo run -p idapbc-kernel-tests --example binades -- LO HI` (binade exponents).
use idapbc_kernel_tests::{f32 as k, sweep};
fn main() {
    let a: Vec<i32> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    let (lo, hi) = (
        a.first().copied().unwrap_or(-2),
        a.get(1).copied().unwrap_or(8),
    );
    for e in lo..=hi {
        let b0 = ((127 + e) as u32) << 23;
        let b1 = b0 + (1 << 23) - 1;
        let mut w = [idapbc_kernel_tests::Worst::default(); 2];
        for sgn in [0u32, 0x8000_0000] {
            let r = sweep::<2>(b0 | sgn, b1 | sgn, |x, w| {
                let (s, c) = k::sincos(x);
                w[0].add(x, s, f64::from(x).sin());
                w[1].add(x, c, f64::from(x).cos());
            });
            w[0] = w[0].merge(r[0]);
            w[1] = w[1].merge(r[1]);
        }
        println!(
            "2^{e}: sin {:.3} at {:e}, cos {:.3} at {:e}",
            w[0].ulp, w[0].at, w[1].ulp, w[1].at
        );
    }
}
