//! Every f32 of each kernel's accurate domain against a reference in f64, rounded to f32: the
//! f64 `std` function (glibc) where it matters, and, where glibc's f64 result is no better
//! than a short series (|x| < 2^-10 for sin, cos and atan; |x| > 2^10 for atan), that series
//! in f64, whose truncation error is below 2^-80 relative (both checked against glibc on a
//! sample first). The bounds asserted here are the ones stated in `docs/kernels.md`; each
//! test prints its figures (`cargo test -p idapbc-kernel-tests -- --nocapture`).

use std::time::Instant;

use idapbc_kernel_tests::{f32 as k, sweep, Worst};

/// The largest error, in ulp, that each kernel is allowed on its domain (`docs/kernels.md`).
const SINCOS_ULP: f64 = 1.0;
const LOG_ULP: f64 = 0.96;
const ATAN_ULP: f64 = 1.93;

/// Below this |x| the series references are used.
const SMALL: f64 = 1.0 / 1024.0;

fn sin_series(x: f64) -> f64 {
    if x == 0.0 {
        return x; // sin(±0) = ±0 (the series' sum would turn −0 into +0)
    }
    let z = x * x;
    x + x * z * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0)))
}

fn cos_series(x: f64) -> f64 {
    let z = x * x;
    1.0 + z * (-0.5 + z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40320.0))))
}

fn atan_series(x: f64) -> f64 {
    if x == 0.0 {
        return x; // atan(±0) = ±0
    }
    let z = x * x;
    x + x * z * (-1.0 / 3.0 + z * (1.0 / 5.0 + z * (-1.0 / 7.0 + z * (1.0 / 9.0))))
}

/// atan x for |x| > 2^10: ±π/2 − atan(1/x).
fn atan_large(x: f64) -> f64 {
    let half_pi = if x > 0.0 {
        core::f64::consts::FRAC_PI_2
    } else {
        -core::f64::consts::FRAC_PI_2
    };
    half_pi - atan_series(1.0 / x)
}

fn sin_ref(x: f64) -> f64 {
    if x.abs() < SMALL {
        sin_series(x)
    } else {
        x.sin()
    }
}

fn cos_ref(x: f64) -> f64 {
    if x.abs() < SMALL {
        cos_series(x)
    } else {
        x.cos()
    }
}

fn atan_ref(x: f64) -> f64 {
    if x.abs() < SMALL {
        atan_series(x)
    } else if x.abs() > 1.0 / SMALL {
        atan_large(x)
    } else {
        x.atan()
    }
}

fn report(name: &str, w: &Worst, secs: f64) {
    println!(
        "{name}: {} arguments, max {:.3} ulp at {:e} ({:#010x}), {} not the nearest f32 ({:.4} %), {:.1} s",
        w.count,
        w.ulp.max(0.5),
        w.at,
        w.at.to_bits(),
        w.not_nearest,
        100.0 * w.not_nearest as f64 / w.count.max(1) as f64,
        secs
    );
}

/// The bit patterns of the f32s in [0, max] and in [−max, −0].
fn both_signs(max: f32) -> [(u32, u32); 2] {
    [
        (0, max.to_bits()),
        (0x8000_0000, 0x8000_0000 | max.to_bits()),
    ]
}

#[test]
fn the_series_references_agree_with_glibc() {
    let mut worst = 0.0f64;
    let mut n = 0;
    let mut bits = 0x0080_0000u32; // from the smallest normal f32 up
    while f64::from(f32::from_bits(bits)) < SMALL {
        let x = f64::from(f32::from_bits(bits));
        for (a, b) in [
            (sin_series(x), x.sin()),
            (cos_series(x), x.cos()),
            (atan_series(x), x.atan()),
        ] {
            worst = worst.max(((a - b) / b).abs());
        }
        let big = 1.0 / x;
        worst = worst.max(((atan_large(big) - big.atan()) / big.atan()).abs());
        n += 1;
        bits += 4099;
    }
    assert!(n > 200_000);
    // glibc's results are within an f64 ulp or so; 4e-16 is two f64 ulps.
    assert!(worst < 4e-16, "series vs glibc: {worst:e}");
}

#[test]
fn sincos_every_f32_up_to_sincos_max() {
    let t = Instant::now();
    // (`sin` and `cos` are `sincos(x).0` and `.1` in the source: nothing separate to test.)
    let mut acc = [Worst::default(); 2];
    for (lo, hi) in both_signs(k::SINCOS_MAX) {
        let w = sweep::<2>(lo, hi, |x, w| {
            let (s, c) = k::sincos(x);
            let xd = f64::from(x);
            w[0].add(x, s, sin_ref(xd));
            w[1].add(x, c, cos_ref(xd));
        });
        for i in 0..2 {
            acc[i] = acc[i].merge(w[i]);
        }
    }
    let secs = t.elapsed().as_secs_f64();
    report("sincos.0 (sin)", &acc[0], secs);
    report("sincos.1 (cos)", &acc[1], secs);
    for w in &acc {
        assert_eq!(w.bad, 0);
        assert!(w.ulp <= SINCOS_ULP, "max {} ulp at {:e}", w.ulp, w.at);
    }
}

#[test]
fn log_every_positive_finite_f32() {
    let t = Instant::now();
    let [w] = sweep::<1>(1, f32::MAX.to_bits(), |x, w| {
        w[0].add(x, k::log(x), f64::from(x).ln());
    });
    report("log", &w, t.elapsed().as_secs_f64());
    assert_eq!(w.bad, 0);
    assert!(w.ulp <= LOG_ULP, "max {} ulp at {:e}", w.ulp, w.at);
    // IEEE 754 values outside the domain.
    assert_eq!(k::log(0.0), f32::NEG_INFINITY);
    assert_eq!(k::log(-0.0), f32::NEG_INFINITY);
    assert_eq!(k::log(f32::INFINITY), f32::INFINITY);
    assert_eq!(k::log(1.0).to_bits(), 0);
    for x in [
        -1.0,
        -f32::MIN_POSITIVE,
        f32::NEG_INFINITY,
        f32::NAN,
        -f32::NAN,
    ] {
        assert!(k::log(x).is_nan(), "log({x})");
    }
}

/// Every f32 x ≥ 0; for x < 0 the kernel computes everything from |x| (the sign bit cleared)
/// and puts the sign back last, so atan(−x) is −atan(x) bit for bit by construction: checked
/// on every 61st negative f32 rather than all of them.
#[test]
fn atan_every_f32() {
    let t = Instant::now();
    let [w] = sweep::<1>(0, f32::MAX.to_bits(), |x, w| {
        w[0].add(x, k::atan(x), atan_ref(f64::from(x)));
    });
    report("atan", &w, t.elapsed().as_secs_f64());
    assert_eq!(w.bad, 0);
    assert!(w.ulp <= ATAN_ULP, "max {} ulp at {:e}", w.ulp, w.at);
    let mut odd = 0u64;
    let mut bits = 0x8000_0000u32;
    while bits <= 0xff7f_ffff {
        let x = f32::from_bits(bits);
        if k::atan(x).to_bits() != (k::atan(-x).to_bits() ^ 0x8000_0000) {
            odd += 1;
        }
        bits += 61;
    }
    assert_eq!(odd, 0, "atan(-x) != -atan(x)");
    assert_eq!(k::atan(f32::INFINITY), core::f32::consts::FRAC_PI_2);
    assert_eq!(k::atan(f32::NEG_INFINITY), -core::f32::consts::FRAC_PI_2);
    assert!(k::atan(f32::NAN).is_nan());
}

/// Outside |x| ≤ SINCOS_MAX the values are inaccurate but sane: finite, in [−1, 1], for
/// every 61st finite f32 up to f32::MAX; NaN for NaN and ±∞.
#[test]
fn sincos_outside_the_domain_is_finite_and_bounded() {
    let mut bad = 0u64;
    let mut count = 0u64;
    for sign in [0u32, 0x8000_0000] {
        let mut bits = k::SINCOS_MAX.to_bits() + 1;
        while bits <= f32::MAX.to_bits() {
            let x = f32::from_bits(bits | sign);
            let (s, c) = k::sincos(x);
            if !(s.is_finite() && s.abs() <= 1.0 && c.is_finite() && c.abs() <= 1.0) {
                bad += 1;
            }
            count += 1;
            bits += 61;
        }
    }
    assert!(count > 30_000_000, "{count}");
    assert_eq!(bad, 0);
    for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let (s, c) = k::sincos(x);
        assert!(s.is_nan() && c.is_nan() && k::sin(x).is_nan() && k::cos(x).is_nan());
    }
}
