//! Software in the loop on the inertia-wheel pendulum: the firmware's generic `ControlLoop`
//! on the checked-in `src/systems/iwp.rs`, at 1 kHz, with a 4096-count encoder on both angles, on the
//! independent plant (harness: `common/mod.rs`). Run with `-- --nocapture` for the figures.

mod common;

use common::*;
use controller::systems::iwp::f64 as m64;
use idapbc_firmware::systems::iwp as m32;

const COUNTS: [u32; 2] = [4096, 4096];
/// The assumed supply (docs/math/iwp.md, parameter table).
const SUPPLY: f64 = 24.0;

#[test]
fn iwp_cs2_disturbance_is_rejected_at_1khz_with_4096_count_encoders() {
    let v = variant("iwp-cs2");
    let t_step = v.config.disturbance.onset().unwrap();
    let fs = 1000.0;
    // The band: θ within about one count (1.53 mrad) of upright; the wheel angle within
    // 0.1 rad. The continuous design takes φ to 0 (1e-3 rad by 25 s in case 2, far less in
    // the others), but with quantised measurements the wheel wanders by some 0.05-0.08 rad
    // (30-50 counts): its only restoring force is the weak P z²/2 of V_d (P = 5e-5), which a
    // count-level limit cycle of θ pushes around.
    let b = [2e-3, 0.1];
    println!("iwp-cs2 SIL at {fs} Hz, {COUNTS:?} counts/rev, RK4 h = 0.1 ms");
    println!("  case  settle(s)  |th|max(mrad)  |phi|max(rad)  zeta/zeta*  max|v|(V)  f32-f64 gap v(V) th(mrad)  vs design th(mrad)");
    for c in v
        .scenario
        .cases
        .iter()
        .filter(|c| !c.is_plain_ida_pbc(v.system))
    {
        let n = c.number;
        let cfg = sil_config(&v, fs, COUNTS);
        let fw = firmware_config(&cfg, fs, SUPPLY);
        let a = run::<m32::Model>(&cfg, &params::<m32::Model>(&v, n), &fw);
        let bb = run::<m64::Model>(&cfg, &params::<m64::Model>(&v, n), &fw);
        let design = run_continuous(&v, n);
        let tr = &a.traj;
        let after = t_step + 10.0;
        let mth = max_abs_after(&tr.t, col(tr, "theta"), after);
        let mphi = max_abs_after(&tr.t, col(tr, "phi"), after);
        let settle = settling_after(tr, t_step, b);
        let ratio =
            mean_after(&tr.t, col(tr, "zeta"), tr.t.last().unwrap() - 1.0) / zeta_star(&v, n, tr);
        let vmax = max_abs_after(&tr.t, col(tr, "v"), 0.0);
        let gv = max_gap(col(tr, "v"), col(&bb.traj, "v"));
        let dth = max_gap(col(tr, "theta"), col(&design, "theta"));
        let gth = max_gap(col(tr, "theta"), col(&bb.traj, "theta"));
        println!(
            "  {n:>4}  {settle:>9.2}  {:>13.2}  {mphi:>13.4}  {ratio:>10.3}  {vmax:>9.2}  {gv:>9.3} {:>9.2}  {:>18.2}",
            1e3 * mth,
            1e3 * gth,
            1e3 * dth
        );
        let what = format!("iwp-cs2 case {n}");
        assert!(
            mth <= b[0] && mphi <= b[1],
            "{what}: |theta| {mth}, |phi| {mphi} after {after} s"
        );
        assert!(settle < 10.0, "{what}: settles {settle} s after the step");
        assert!((ratio - 1.0).abs() < 0.05, "{what}: zeta / zeta* = {ratio}");
        assert!(a.max_duty <= 1.0 && vmax < SUPPLY, "{what}: max |v| {vmax}");
        // Sampling, the rate filters and quantisation keep it close to the continuous design,
        // and the f32 loop close to its f64 twin (the gap in v is the phase of the count-level
        // chatter of the speed estimate, not a drift).
        assert!(
            dth < 5e-3,
            "{what}: {dth} rad from the continuous-time design"
        );
        assert!(gth < 2e-3, "{what}: f32-f64 gap theta {gth} rad");
    }
}
