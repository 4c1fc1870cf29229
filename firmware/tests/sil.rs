//! Software in the loop on the cart-pole: the firmware's [`ControlLoop`] (f32, the checked-in
//! generated file) on the independent plant (see `common/mod.rs` for the harness).
//!
//! Encoders: 4096 counts/rev on θ and 4096 counts/rev on the motor shaft for x (through the
//! r = 0.019099 m pulley: 29.3 µm per count). Run with `-- --nocapture --test-threads=1` to
//! see the figures that docs/firmware.md reports.

mod common;

use common::*;
use controller::systems::uips::f64 as m64;
use idapbc_firmware::systems::uips as m32;
use idapbc_firmware::Config;

const COUNTS: [u32; 2] = [4096, 4096];
/// The rig's supply (docs/math/uips.md section 5).
const SUPPLY: f64 = 12.0;

/// CS2 (d = 0.1 from 15 s), every iIDA-PBC case, at 1 kHz and 200 Hz, in f32 and in f64.
#[test]
fn cs2_disturbance_is_rejected_at_1khz_and_200hz_in_f32() {
    let v = variant("cs2");
    let t_step = v.config.disturbance.onset().unwrap();
    let b = [5e-3, 0.01];
    let per = firmware_config(&sil_config(&v, 1000.0, COUNTS), 1000.0, SUPPLY).per_count;
    println!("CS2 SIL: encoders {COUNTS:?} counts/rev (x: {:.1} um/count), RK4 h = 0.1 ms, default cut-off {} Hz",
             1e6 * per[0], Config::DEFAULT_VELOCITY_CUTOFF_HZ);
    let cases: Vec<u32> = v
        .scenario
        .cases
        .iter()
        .filter(|c| !c.is_plain_ida_pbc(v.system))
        .map(|c| c.number)
        .collect();
    let design: Vec<_> = cases.iter().map(|&c| run_continuous(&v, c)).collect();
    println!("  fs    case  settle(s)  peak|x|(mm)  |x|max(mm)  |th|max(mrad)  zeta/zeta*  gap x(mm)  gap th(mrad)  gap v(V)  vs design x(mm)");
    for fs in [1000.0, 200.0] {
        for (&case, design) in cases.iter().zip(&design) {
            let cfg = sil_config(&v, fs, COUNTS);
            let fw = firmware_config(&cfg, fs, SUPPLY);
            let a = run::<m32::Model>(&cfg, &params::<m32::Model>(&v, case), &fw);
            let bb = run::<m64::Model>(&cfg, &params::<m64::Model>(&v, case), &fw);
            let tr = &a.traj;
            let after = t_step + 10.0;
            let mx = max_abs_after(&tr.t, col(tr, "x"), after);
            let mth = max_abs_after(&tr.t, col(tr, "theta"), after);
            let settle = settling_after(tr, t_step, b);
            let peak = max_abs_after(&tr.t, col(tr, "x"), t_step);
            let zeta_ratio = mean_after(&tr.t, col(tr, "zeta"), tr.t.last().unwrap() - 1.0)
                / zeta_star(&v, case, tr);
            let (gx, gth, gv) = (
                max_gap(col(tr, "x"), col(&bb.traj, "x")),
                max_gap(col(tr, "theta"), col(&bb.traj, "theta")),
                max_gap(col(tr, "v"), col(&bb.traj, "v")),
            );
            let dx = max_gap(col(tr, "x"), col(design, "x"));
            println!(
                "  {fs:<5} {case:>4}  {settle:>9.2}  {:>11.1}  {:>10.2}  {:>13.2}  {zeta_ratio:>10.3}  {:>9.2}  {:>12.2}  {gv:>8.3}  {:>15.2}",
                1e3 * peak, 1e3 * mx, 1e3 * mth, 1e3 * gx, 1e3 * gth, 1e3 * dx
            );
            let what = format!("CS2 case {case} at {fs} Hz");
            assert!(
                mx <= b[0] && mth <= b[1],
                "{what}: |x| {mx} m, |theta| {mth} rad after {after} s"
            );
            assert!(settle < 10.0, "{what}: settles {settle} s after the step");
            // It follows the design's continuous-time trajectory: sampling, the rate filters'
            // lag and quantisation move it by millimetres (of a 0.1 m initial offset).
            assert!(dx < 0.025, "{what}: {dx} m from the continuous-time design");
            // The integral state carries the disturbance: zeta -> zeta* (Remark 6).
            assert!(
                (zeta_ratio - 1.0).abs() < 0.05,
                "{what}: zeta / zeta* = {zeta_ratio}"
            );
            // f64 twin: the same bounds; the gap is the phase of the quantisation limit cycle.
            let bmx = max_abs_after(&bb.traj.t, col(&bb.traj, "x"), after);
            let bmth = max_abs_after(&bb.traj.t, col(&bb.traj, "theta"), after);
            assert!(
                bmx <= b[0] && bmth <= b[1],
                "{what} in f64: |x| {bmx}, |theta| {bmth}"
            );
            assert!(
                gx < b[0] && gth < b[1],
                "{what}: f32-f64 gap x {gx} m, theta {gth} rad"
            );
            assert!(a.max_duty <= 1.0);
        }
    }
}

/// With encoders so fine that quantisation vanishes (1 nm, 1 nrad per count), the f32 and f64
/// loops differ only by their arithmetic.
#[test]
fn f32_and_f64_loops_differ_by_arithmetic_only_without_quantisation() {
    let v = variant("cs2");
    println!("CS2 SIL without quantisation (1e-9 per count): f32 against f64");
    println!("  fs    case  gap x(m)   gap th(rad)  gap v(V)   gap zeta");
    for fs in [1000.0, 200.0] {
        for n in [2, 6] {
            let mut cfg = sil_config(&v, fs, COUNTS);
            cfg.sensor = plant::Sensor::ideal();
            let fw = Config {
                per_count: [1e-9, 1e-9],
                ..firmware_config(&sil_config(&v, fs, COUNTS), fs, SUPPLY)
            };
            let a = run::<m32::Model>(&cfg, &params::<m32::Model>(&v, n), &fw).traj;
            let b = run::<m64::Model>(&cfg, &params::<m64::Model>(&v, n), &fw).traj;
            let g = |c| max_gap(col(&a, c), col(&b, c));
            let (gx, gth, gv, gz) = (g("x"), g("theta"), g("v"), g("zeta"));
            println!("  {fs:<5} {n:>4}  {gx:<9.2e}  {gth:<11.2e}  {gv:<9.2e}  {gz:.2e}");
            assert!(
                gx < 2e-5 && gth < 2e-5,
                "case {n} at {fs} Hz: gap x {gx}, theta {gth}"
            );
        }
    }
}

/// EXP (rig parameters, v_d = −2 V from 15 s) with the rig actuator (12 V, 2 V dead zone):
/// the loop neither diverges nor faults, and the cart and pendulum keep oscillating around
/// the equilibrium, as on the paper's rig; with an ideal actuator they do not.
#[test]
fn exp_rig_actuator_leaves_a_bounded_oscillation_around_the_equilibrium() {
    let v = variant("exp");
    assert_eq!(v.config.actuator, plant::systems::uips::RIG_ACTUATOR);
    let window = v.scenario.metrics.oscillation_window.unwrap();
    let end = v.config.duration;
    let amp = |t: &idapbc_experiment::Trajectory, c| {
        idapbc_experiment::metrics::oscillation_amplitude(&t.t, col(t, c), window).unwrap()
    };
    println!("EXP SIL, rig actuator (12 V, 2 V dead zone), last {window} s of {end} s:");
    println!("  fs    case  amp x(mm)  amp th(mrad)  mean x(mm)  mean th(mrad)  max|th|(mrad)  saturated  last sat.(s)  | ideal amp x(mm)  f64 amp x(mm)");
    for fs in [1000.0, 200.0] {
        for n in [2, 4] {
            let cfg = sil_config(&v, fs, COUNTS);
            let fw = firmware_config(&cfg, fs, SUPPLY);
            let p32 = params::<m32::Model>(&v, n);
            let a = run::<m32::Model>(&cfg, &p32, &fw);
            let tr = &a.traj;
            let from = end - window;
            let (ax, ath) = (amp(tr, "x"), amp(tr, "theta"));
            let (mx, mth) = (
                mean_after(&tr.t, col(tr, "x"), from),
                mean_after(&tr.t, col(tr, "theta"), from),
            );
            let pth = max_abs_after(&tr.t, col(tr, "theta"), from);
            let mut ideal_cfg = cfg.clone();
            ideal_cfg.actuator = plant::Actuator::ideal();
            let ideal = run::<m32::Model>(&ideal_cfg, &p32, &fw).traj;
            let ax_ideal = amp(&ideal, "x");
            let b = run::<m64::Model>(&cfg, &params::<m64::Model>(&v, n), &fw).traj;
            let ax64 = amp(&b, "x");
            println!(
                "  {fs:<5} {n:>4}  {:>9.1}  {:>12.1}  {:>10.2}  {:>13.2}  {:>13.1}  {:>9}  {:>12.3}  | {:>15.2}  {:>13.1}",
                1e3 * ax, 1e3 * ath, 1e3 * mx, 1e3 * mth, 1e3 * pth, a.saturated,
                a.last_saturated.unwrap_or(f64::NAN), 1e3 * ax_ideal, 1e3 * ax64
            );
            let what = format!("EXP case {n} at {fs} Hz");
            // Bounded, and a real oscillation (not quantisation noise).
            assert!(ax > 5e-3 && ax < 0.1, "{what}: x amplitude {ax} m");
            assert!(
                ath < 0.15 && pth < 0.3,
                "{what}: theta amplitude {ath}, max {pth} rad"
            );
            // Around the equilibrium x = theta = 0 of iIDA-PBC.
            assert!(
                mx.abs() < 0.01 && mth.abs() < 0.01,
                "{what}: mean x {mx} m, theta {mth} rad"
            );
            // The 12 V saturation (and with it the anti-windup) was active.
            assert!(
                a.saturated > 0 && a.max_duty <= 1.0,
                "{what}: saturated {} samples",
                a.saturated
            );
            // The dead zone is the cause: the ideal actuator leaves only the quantisation limit cycle.
            assert!(
                ax_ideal < 3e-3 && ax > 5.0 * ax_ideal,
                "{what}: ideal amplitude {ax_ideal} m"
            );
            // f32 and f64 see the same oscillation (its phase differs: the dead zone makes it chaotic).
            assert!(
                (ax - ax64).abs() < 0.25 * ax64,
                "{what}: amplitude f32 {ax} vs f64 {ax64}"
            );
        }
    }
}
