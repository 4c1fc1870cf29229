use idapbc_kernel_tests::{f32 as k, Worst};
fn main() {
    let stride: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(97);
    for e in -14i32..=13 {
        let lo = ((127 + e) as u32) << 23;
        let hi = lo + (1 << 23) - 1;
        let mut w = [Worst::default(); 2];
        let mut b = lo;
        while b <= hi {
            let x = f32::from_bits(b);
            let (s, c) = k::sincos(x);
            w[0].add(x, s, f64::from(x).sin());
            w[1].add(x, c, f64::from(x).cos());
            b += stride;
        }
        println!(
            "2^{e}: sin {:.3} ({} nn) cos {:.3} ({} nn)",
            w[0].ulp, w[0].not_nearest, w[1].ulp, w[1].not_nearest
        );
    }
}
