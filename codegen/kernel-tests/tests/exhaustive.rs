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

// The kernels of the extended vocabulary (`docs/kernels.md`): log1p and the inverse
// hyperbolic functions, compositions of `log` and `log1p`, on every f32 of their domains; hypot
// on a large sample of pairs (2^64 pairs cannot be swept); and libm's float-only `expm1f`
// and `erff`, which f32 code calls for expm1 and erf, measured the same way. References:
// glibc's f64 `log1p`, `expm1`, `hypot` (std's `ln_1p`, `exp_m1`, `hypot`) and libm's f64
// `asinh`, `acosh`, `atanh` and `erf` (musl, within a few f64 ulps: far below half an f32 ulp).

const LOG1P_ULP: f64 = 2.47;
const ASINH_ULP: f64 = 2.96;
const ACOSH_ULP: f64 = 3.13;
const ATANH_ULP: f64 = 2.85;
const HYPOT_ULP: f64 = 0.76;
const EXPM1_ULP: f64 = 0.82;
const ERF_ULP: f64 = 0.97;

/// `f(−x) = −f(x)` bit for bit on every 61st negative finite f32 (the odd kernels compute on
/// |x| and put the sign back last).
fn odd_on_negatives(f: impl Fn(f32) -> f32) -> u64 {
    let mut bad = 0u64;
    let mut bits = 0x8000_0000u32;
    while bits <= 0xff7f_ffff {
        let x = f32::from_bits(bits);
        let (a, b) = (f(x), f(-x));
        if a.to_bits() != (b.to_bits() ^ 0x8000_0000) && !(a.is_nan() && b.is_nan()) {
            bad += 1;
        }
        bits += 61;
    }
    bad
}

#[test]
fn log1p_every_f32_above_minus_one() {
    let t = Instant::now();
    let mut w = Worst::default();
    // (−1, −0] and [+0, MAX].
    for (lo, hi) in [(0x8000_0000, 0xbf7f_ffff), (0, f32::MAX.to_bits())] {
        let [r] = sweep::<1>(lo, hi, |x, w| {
            w[0].add(x, k::log1p(x), f64::from(x).ln_1p());
        });
        w = w.merge(r);
    }
    report("log1p", &w, t.elapsed().as_secs_f64());
    assert_eq!(w.bad, 0);
    assert!(w.ulp <= LOG1P_ULP, "max {} ulp at {:e}", w.ulp, w.at);
    assert_eq!(k::log1p(-1.0), f32::NEG_INFINITY);
    assert_eq!(k::log1p(f32::INFINITY), f32::INFINITY);
    assert_eq!(k::log1p(-0.0).to_bits(), (-0.0f32).to_bits());
    for x in [-1.0 - f32::EPSILON, -2.0, f32::NEG_INFINITY, f32::NAN] {
        assert!(k::log1p(x).is_nan(), "log1p({x})");
    }
}

#[test]
fn asinh_every_f32() {
    let t = Instant::now();
    let [w] = sweep::<1>(0, f32::MAX.to_bits(), |x, w| {
        w[0].add(x, k::asinh(x), libm::asinh(f64::from(x)));
    });
    report("asinh", &w, t.elapsed().as_secs_f64());
    assert_eq!(w.bad, 0);
    assert!(w.ulp <= ASINH_ULP, "max {} ulp at {:e}", w.ulp, w.at);
    assert_eq!(odd_on_negatives(k::asinh), 0, "asinh(-x) != -asinh(x)");
    assert_eq!(k::asinh(f32::INFINITY), f32::INFINITY);
    assert_eq!(k::asinh(f32::NEG_INFINITY), f32::NEG_INFINITY);
    assert!(k::asinh(f32::NAN).is_nan());
}

#[test]
fn acosh_every_f32_from_one() {
    let t = Instant::now();
    let [w] = sweep::<1>(1.0f32.to_bits(), f32::MAX.to_bits(), |x, w| {
        w[0].add(x, k::acosh(x), libm::acosh(f64::from(x)));
    });
    report("acosh", &w, t.elapsed().as_secs_f64());
    assert_eq!(w.bad, 0);
    assert!(w.ulp <= ACOSH_ULP, "max {} ulp at {:e}", w.ulp, w.at);
    assert_eq!(k::acosh(1.0).to_bits(), 0);
    assert_eq!(k::acosh(f32::INFINITY), f32::INFINITY);
    // Below 1 (every 61st f32 of both signs), −∞ and NaN: NaN.
    let mut bits = 0u32;
    let mut bad = 0u64;
    while bits < 0xff80_0000 {
        let x = f32::from_bits(bits);
        if (x < 1.0 || x.is_nan()) && !k::acosh(x).is_nan() {
            bad += 1;
        }
        bits += 61;
    }
    assert_eq!(bad, 0);
    assert!(k::acosh(f32::NEG_INFINITY).is_nan() && k::acosh(f32::NAN).is_nan());
}

#[test]
fn atanh_every_f32_below_one() {
    let t = Instant::now();
    let [w] = sweep::<1>(0, 1.0f32.to_bits() - 1, |x, w| {
        w[0].add(x, k::atanh(x), libm::atanh(f64::from(x)));
    });
    report("atanh", &w, t.elapsed().as_secs_f64());
    assert_eq!(w.bad, 0);
    assert!(w.ulp <= ATANH_ULP, "max {} ulp at {:e}", w.ulp, w.at);
    assert_eq!(odd_on_negatives(k::atanh), 0, "atanh(-x) != -atanh(x)");
    assert_eq!(k::atanh(1.0), f32::INFINITY);
    assert_eq!(k::atanh(-1.0), f32::NEG_INFINITY);
    for x in [1.0 + f32::EPSILON, -2.0, 1e30, f32::INFINITY, f32::NAN] {
        assert!(k::atanh(x).is_nan(), "atanh({x})");
    }
}

/// splitmix64 (the workspace's generator, restated: this crate has no workspace dependency).
fn splitmix(s: &mut u64) -> u64 {
    *s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// hypot on 2^26 pairs of finite f32s whose exponents differ by at most 27 (where both
/// matter), 2^24 pairs of any two finite f32s, and every f32 of [1, 2) against 1 and against
/// itself; signs random. Plus symmetry and the IEEE values.
#[test]
fn hypot_on_a_sample_of_pairs() {
    let t = Instant::now();
    let mut w = Worst::default();
    let mut asym = 0u64;
    let mut seed = 0x1d4_a9bcu64;
    let mut check = |x: f32, y: f32, w: &mut Worst| {
        let h = k::hypot(x, y);
        if h.to_bits() != k::hypot(y, x).to_bits() {
            asym += 1;
        }
        w.add(x, h, f64::from(x).hypot(f64::from(y)));
    };
    for n in 0..(1u64 << 26) + (1 << 24) {
        let r = splitmix(&mut seed);
        let xb = (r as u32) % 0x7f80_0000;
        let yb = if n < 1 << 26 {
            let d = ((r >> 32) % 55) as i64 - 27;
            let e = (i64::from(xb >> 23) + d).clamp(0, 254) as u32;
            (e << 23) | ((r >> 40) as u32 & 0x007f_ffff)
        } else {
            ((r >> 32) as u32) % 0x7f80_0000
        };
        let (sx, sy) = (((r >> 62) & 1) as u32, ((r >> 63) & 1) as u32);
        check(
            f32::from_bits(xb | sx << 31),
            f32::from_bits(yb | sy << 31),
            &mut w,
        );
    }
    let mut bits = 1.0f32.to_bits();
    while bits < 2.0f32.to_bits() {
        let x = f32::from_bits(bits);
        check(x, 1.0, &mut w);
        check(x, x, &mut w);
        bits += 1;
    }
    report("hypot", &w, t.elapsed().as_secs_f64());
    assert_eq!(w.bad, 0);
    assert_eq!(asym, 0, "hypot(x, y) != hypot(y, x)");
    assert!(w.ulp <= HYPOT_ULP, "max {} ulp at {:e}", w.ulp, w.at);
    let (inf, nan) = (f32::INFINITY, f32::NAN);
    for (x, y, want) in [
        (3.0, 4.0, 5.0),
        (0.0, -0.0, 0.0),
        (-2.0, 0.0, 2.0),
        (f32::MAX, f32::MAX, inf),
        (f32::MAX, 1.0, f32::MAX),
        (1e-45, 1e-45, 1e-45),
        (inf, nan, inf),
        (nan, -inf, inf),
    ] {
        assert_eq!(k::hypot(x, y), want, "hypot({x}, {y})");
    }
    assert!(k::hypot(nan, 1.0).is_nan() && k::hypot(0.0, nan).is_nan());
}

/// libm's `expm1f` (float-only), every f32 with |x| ≤ 128: beyond, it is −1 or +∞.
#[test]
fn libm_expm1f_every_f32_up_to_128() {
    let t = Instant::now();
    let mut w = Worst::default();
    for (lo, hi) in both_signs(128.0) {
        let [r] = sweep::<1>(lo, hi, |x, w| {
            w[0].add(x, libm::expm1f(x), f64::from(x).exp_m1());
        });
        w = w.merge(r);
    }
    report("libm expm1f", &w, t.elapsed().as_secs_f64());
    assert_eq!(w.bad, 0);
    assert!(w.ulp <= EXPM1_ULP, "max {} ulp at {:e}", w.ulp, w.at);
}

/// libm's `erff` (float-only), every f32 with |x| ≤ 4: beyond, erf rounds to ±1.
#[test]
fn libm_erff_every_f32_up_to_4() {
    let t = Instant::now();
    let mut w = Worst::default();
    for (lo, hi) in both_signs(4.0) {
        let [r] = sweep::<1>(lo, hi, |x, w| {
            w[0].add(x, libm::erff(x), libm::erf(f64::from(x)));
        });
        w = w.merge(r);
    }
    report("libm erff", &w, t.elapsed().as_secs_f64());
    assert_eq!(w.bad, 0);
    assert!(w.ulp <= ERF_ULP, "max {} ulp at {:e}", w.ulp, w.at);
    for x in [4.0f32, 10.0, f32::MAX, f32::INFINITY] {
        assert_eq!((libm::erff(x), libm::erff(-x)), (1.0, -1.0), "erff(±{x})");
    }
}
