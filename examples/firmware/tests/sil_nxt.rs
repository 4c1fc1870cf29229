//! Software in the loop on the two-wheeled robot: the firmware's generic `ControlLoop` on the
//! checked-in `src/systems/nxt.rs`, with the NXTway-GS rig of its plant family (the NXT
//! motor's 360-count encoder on φ, ψ quantised to 2π/4096, the 8 V battery as the saturation),
//! on the independent plant in Yamamoto's coordinates (harness: `common/mod.rs`), at 1 kHz
//! and at the NXT's own 250 Hz. Run with `-- --nocapture` for the figures.

mod common;

use common::*;
use controller::systems::nxt::f64 as m64;
use idapbc_experiment::Trajectory;
use idapbc_firmware::systems::nxt as m32;
use plant::systems::nxt::FAMILY;

/// The figures of one SIL run of a case, against the continuous-time design.
struct Figures {
    settle: f64,
    settle_design: f64,
    max_q_after: [f64; 2],
    zeta_ratio: f64,
    vmax: f64,
    vmax_after: f64,
    gap_phi_f64: f64,
    saturated: u64,
}

fn sil(v: &idapbc_experiment::Variant, case: u32, fs: f64, band: [f64; 2]) -> Figures {
    let rig = FAMILY.rig;
    let t_step = v.config.disturbance.onset().unwrap();
    let cfg = sil_config(v, fs, rig.counts_per_rev);
    let fw = firmware_config(&cfg, fs, rig.v_supply).with_max_rate(rig.max_rate);
    let mut b32 = Board::<m32::Model>::new(&params::<m32::Model>(v, case), &fw);
    // A loop that does not balance leaves the certified |ψ| ≤ 1: the firmware faults.
    let tr: Trajectory = idapbc_experiment::simulate_sampled(&cfg, &mut b32)
        .unwrap_or_else(|e| panic!("nxt-cs2 case {case} at {fs} Hz does not balance: {e}"));
    let saturated = b32.saturated;
    let b = run::<m64::Model>(&cfg, &params::<m64::Model>(v, case), &fw);
    let design = run_continuous(v, case);
    let after = t_step + 10.0;
    Figures {
        settle: settling_after(&tr, t_step, band),
        settle_design: settling_after(&design, t_step, band),
        max_q_after: ["phi", "psi"].map(|n| max_abs_after(&tr.t, col(&tr, n), after)),
        zeta_ratio: mean_after(&tr.t, col(&tr, "zeta"), tr.t.last().unwrap() - 1.0)
            / zeta_star(v, case, &tr),
        vmax: max_abs_after(&tr.t, col(&tr, "v"), 0.0),
        vmax_after: max_abs_after(&tr.t, col(&tr, "v"), after),
        gap_phi_f64: max_gap(col(&tr, "phi"), col(&b.traj, "phi")),
        saturated,
    }
}

#[test]
fn nxt_cs2_rejects_the_torque_in_the_loop_at_1khz_and_at_250hz() {
    let v = variant("nxt-cs2");
    let rig = FAMILY.rig;
    assert_eq!((rig.counts_per_rev, rig.v_supply), ([360, 4096], 8.0));
    // φ within 0.05 rad (under 3 counts of the 360-count encoder), ψ within 0.005 rad.
    let band = [0.05, 0.005];
    println!(
        "nxt-cs2 SIL, {:?} counts/rev, {} V, RK4 h = 0.1 ms; settling into |phi| <= {}, |psi| <= {} after the step",
        rig.counts_per_rev, rig.v_supply, band[0], band[1]
    );
    println!("  rate(Hz)  case  settle SIL(s)  settle design(s)  |phi|max(rad)  |psi|max(mrad)  zeta/zeta*  max|v|(V)  after(V)  saturated  gap phi f32-f64(rad)");
    for fs in [1000.0, 250.0] {
        for case in [2, 3, 4] {
            let f = sil(&v, case, fs, band);
            println!(
                "  {fs:>8}  {case:>4}  {:>13.2}  {:>16.2}  {:>13.4}  {:>14.2}  {:>10.3}  {:>9.2}  {:>8.2}  {:>9}  {:>20.4}",
                f.settle,
                f.settle_design,
                f.max_q_after[0],
                1e3 * f.max_q_after[1],
                f.zeta_ratio,
                f.vmax,
                f.vmax_after,
                f.saturated,
                f.gap_phi_f64
            );
            let what = format!("nxt-cs2 case {case} at {fs} Hz");
            if fs == 1000.0 {
                // Settles as the continuous-time design does, within 1.5 s: the motor angle's
                // band is 3 counts of its 360-count encoder, so when the count-level limit cycle
                // lets φ enter it for good moves with the bits of the f32 law (2.66 s with the
                // hand-typed forms, 3.57 s with the engine's, against 2.14 s for the design).
                assert!(
                    f.settle < 12.0 && (f.settle - f.settle_design).abs() < 1.5,
                    "{what}: {} s vs {} s",
                    f.settle,
                    f.settle_design
                );
                assert!(
                    f.max_q_after[0] <= band[0] && f.max_q_after[1] <= band[1],
                    "{what}: |phi|, |psi| after settling {:?}",
                    f.max_q_after
                );
            } else {
                // At 250 Hz it balances and rejects the torque too, but the count-level limit
                // cycle of ψ is wider (up to 7.6 mrad, 5 counts, in case 4): twice the band.
                assert!(
                    f.max_q_after[0] <= band[0] && f.max_q_after[1] <= 2.0 * band[1],
                    "{what}: |phi|, |psi| after the step {:?}",
                    f.max_q_after
                );
            }
            assert!(
                (f.zeta_ratio - 1.0).abs() < 0.05,
                "{what}: zeta / zeta* = {}",
                f.zeta_ratio
            );
            assert!(f.vmax <= rig.v_supply, "{what}: max |v| {}", f.vmax);
            // The f32 and the f64 loop each keep a count-level limit cycle (about ±1.3 counts
            // of φ), in phases of their own: they stay within 4 counts of each other.
            let four_counts = 4.0 * std::f64::consts::TAU / f64::from(rig.counts_per_rev[0]);
            assert!(
                f.gap_phi_f64 < four_counts,
                "{what}: f32-f64 gap phi {} rad, more than 4 counts ({four_counts} rad)",
                f.gap_phi_f64
            );
        }
    }
}
