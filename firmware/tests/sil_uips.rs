//! Software in the loop, what only the cart-pole checks (its CS2 run is in `sil.rs`, with
//! every system's): the f32 and f64 loops without quantisation, and EXP with the rig
//! actuator's dead zone. The firmware's [`ControlLoop`] (f32, the checked-in generated file)
//! on the independent plant (see `common/mod.rs` for the harness), with the rig of the model
//! file (`System::rig`: 4096-count encoders on θ and on the motor shaft for x, through the
//! r = 0.019099 m pulley: 29.3 µm per count; 12 V). Run with `-- --nocapture
//! --test-threads=1` to see the figures that docs/firmware.md reports.
//!
//! [`ControlLoop`]: idapbc_firmware::ControlLoop

mod common;

use common::*;
use controller::systems::uips::f64 as m64;
use idapbc_firmware::systems::uips as m32;
use idapbc_firmware::Config;

/// The cart-pole rig's encoders and supply (its model file's).
fn rig() -> ([u32; 2], f64) {
    let r = variant("cs2")
        .system
        .rig()
        .expect("the cart-pole declares its rig");
    (r.counts_per_rev, r.v_supply)
}

/// With encoders so fine that quantisation vanishes (1 nm, 1 nrad per count), the f32 and f64
/// loops differ only by their arithmetic.
#[test]
fn f32_and_f64_loops_differ_by_arithmetic_only_without_quantisation() {
    let v = variant("cs2");
    let (counts, supply) = rig();
    println!("CS2 SIL without quantisation (1e-9 per count): f32 against f64");
    println!("  fs    case  gap x(m)   gap th(rad)  gap v(V)   gap zeta");
    for fs in [1000.0, 200.0] {
        for n in [2, 6] {
            let mut cfg = sil_config(&v, fs, counts);
            cfg.sensor = plant::Sensor::ideal();
            let fw = Config {
                per_count: [1e-9, 1e-9],
                ..firmware_config(&sil_config(&v, fs, counts), fs, supply)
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
    let (counts, supply) = rig();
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
            let cfg = sil_config(&v, fs, counts);
            let fw = firmware_config(&cfg, fs, supply);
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
