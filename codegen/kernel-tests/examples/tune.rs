//! Sampled accuracy (every STRIDE-th f32) for tuning: `cargo run -p idapbc-kernel-tests
//! --example tune -- STRIDE`.
use idapbc_kernel_tests::{f32 as k, Worst};
fn main() {
    let stride: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(97);
    let mut w = [Worst::default(); 4];
    let mut bits = 0u32;
    while bits <= k::SINCOS_MAX.to_bits() {
        for sgn in [0, 0x8000_0000u32] {
            let x = f32::from_bits(bits | sgn);
            let (s, c) = k::sincos(x);
            w[0].add(x, s, f64::from(x).sin());
            w[1].add(x, c, f64::from(x).cos());
        }
        bits += stride;
    }
    let mut bits = 1u32;
    while bits <= f32::MAX.to_bits() {
        let x = f32::from_bits(bits);
        w[2].add(x, k::log(x), f64::from(x).ln());
        for sgn in [0, 0x8000_0000u32] {
            let x = f32::from_bits(bits | sgn);
            w[3].add(x, k::atan(x), f64::from(x).atan());
        }
        bits += stride;
    }
    for (n, w) in ["sin", "cos", "log", "atan"].iter().zip(w) {
        println!(
            "{n}: max {:.3} ulp at {:e} ({:#x}), not nearest {} of {} ({:.3} %), bad {}",
            w.ulp,
            w.at,
            w.at.to_bits(),
            w.not_nearest,
            w.count,
            100.0 * w.not_nearest as f64 / w.count as f64,
            w.bad
        );
    }
}
