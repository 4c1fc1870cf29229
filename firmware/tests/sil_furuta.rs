//! Software in the loop on the rotary pendulum: the firmware's generic `ControlLoop` on the
//! checked-in `src/systems/furuta.rs`, at 1 kHz, with the QUBE-Servo 2's 2048-count encoders on
//! both angles, on the independent Euler-Lagrange plant (harness: `common/mod.rs`).
//! Run with `-- --nocapture` for the figures.

mod common;

use common::*;
use controller::systems::furuta::f64 as m64;
use idapbc_firmware::systems::furuta as m32;

const COUNTS: [u32; 2] = [2048, 2048];
/// The QUBE's amplifier.
const SUPPLY: f64 = 10.0;

#[test]
fn furuta_cs2_case_4_settles_in_the_loop_as_in_floating_point() {
    let v = variant("furuta-cs2");
    let t_step = v.config.disturbance.onset().unwrap();
    let fs = 1000.0;
    // θ within 0.02 rad (6.5 counts), α within 0.005 rad (1.6 counts).
    let b = [0.02, 0.005];
    println!("furuta-cs2 SIL at {fs} Hz, {COUNTS:?} counts/rev, RK4 h = 0.1 ms");
    println!("  case  settle SIL(s)  settle design(s)  |th|max(rad)  |al|max(mrad)  zeta/zeta*  max|v|(V)  gap th f32-f64(rad)");
    for n in [2, 3, 4] {
        let cfg = sil_config(&v, fs, COUNTS);
        let fw = firmware_config(&cfg, fs, SUPPLY);
        let a = run::<m32::Model>(&cfg, &params::<m32::Model>(&v, n), &fw);
        let bb = run::<m64::Model>(&cfg, &params::<m64::Model>(&v, n), &fw);
        let design = run_continuous(&v, n);
        let tr = &a.traj;
        let settle = settling_after(tr, t_step, b);
        let settle_design = settling_after(&design, t_step, b);
        let after = t_step + 8.0;
        let mth = max_abs_after(&tr.t, col(tr, "theta"), after);
        let mal = max_abs_after(&tr.t, col(tr, "alpha"), after);
        let ratio =
            mean_after(&tr.t, col(tr, "zeta"), tr.t.last().unwrap() - 1.0) / zeta_star(&v, n, tr);
        let vmax = max_abs_after(&tr.t, col(tr, "v"), 0.0);
        let gth = max_gap(col(tr, "theta"), col(&bb.traj, "theta"));
        println!(
            "  {n:>4}  {settle:>13.2}  {settle_design:>16.2}  {mth:>12.4}  {:>13.2}  {ratio:>10.3}  {vmax:>9.2}  {gth:>19.4}",
            1e3 * mal
        );
        if n == 4 {
            let what = format!("furuta-cs2 case {n}");
            // Settles as the floating-point, continuous-time design does, within a second.
            assert!(
                settle < 8.0 && (settle - settle_design).abs() < 1.0,
                "{what}: {settle} s vs {settle_design} s"
            );
            assert!(
                mth <= b[0] && mal <= b[1],
                "{what}: |theta| {mth}, |alpha| {mal}"
            );
            assert!((ratio - 1.0).abs() < 0.05, "{what}: zeta / zeta* = {ratio}");
            assert!(a.max_duty <= 1.0 && vmax < SUPPLY, "{what}: max |v| {vmax}");
            assert!(gth < b[0], "{what}: f32-f64 gap theta {gth}");
        }
    }
}
