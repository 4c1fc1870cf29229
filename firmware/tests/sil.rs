//! Software in the loop, for every system of `controller::with_systems!`: the firmware's
//! [`ControlLoop`] on the checked-in f32 file of `src/systems/<name>.rs`, on the system's
//! independent plant (harness: `common/mod.rs`), with the rig its plant family declares
//! (its model file's rig, `System::rig()`: encoders, supply, plausible rates), under its disturbance scenario.
//!
//! What each system runs and the bounds it must meet are data, `tests/sil/<name>.toml`
//! (scenario, cases, rates, bands, tolerances): this file holds no system's numbers. Per case
//! and rate it checks, on the f32 loop and on its f64 twin (the same loop on `controller`'s
//! f64 model), against the continuous-time design:
//!
//! * the configuration stays in the rate's band from the disturbance's onset + `after_s` on,
//!   and (when given) settles into it within `settle_max` s of the onset, and within
//!   `settle_vs_design` s of the design's settling;
//! * ζ's mean over the last second is ζ* (Remark 6) within `zeta_tol`;
//! * |duty| ≤ 1, and with `below_supply` the voltage never reaches the supply;
//! * the f32-f64 gap (`f64_gap`, SI; `f64_gap_counts`, in encoder counts) and the gap from the
//!   design (`design_gap`) of the coordinates named, and with `f64_in_band` the f64 twin in
//!   the band too.
//!
//! Run with `-- --nocapture` for the figures that docs/firmware.md reports. What only one
//! system checks is in `sil_<name>.rs`.
//!
//! [`ControlLoop`]: idapbc_firmware::ControlLoop

mod common;

use std::collections::BTreeMap;

use common::*;
use controller::Law;
use idapbc_experiment::Trajectory;
use idapbc_firmware::Float;
use serde::Deserialize;

/// `tests/sil/<name>.toml`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Check {
    scenario: String,
    cases: Cases,
    after_s: f64,
    zeta_tol: f64,
    #[serde(default)]
    below_supply: bool,
    #[serde(default)]
    f64_in_band: bool,
    #[serde(default)]
    f64_gap: BTreeMap<String, f64>,
    #[serde(default)]
    f64_gap_counts: BTreeMap<String, f64>,
    #[serde(default)]
    design_gap: BTreeMap<String, f64>,
    rate: Vec<Rate>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Cases {
    /// `"iida"`: every iIDA-PBC case of the scenario.
    Every(String),
    List(Vec<u32>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Rate {
    fs: f64,
    band: [f64; 2],
    settle_max: Option<f64>,
    settle_vs_design: Option<f64>,
}

fn check_of(system: &str) -> Check {
    let path = format!("{}/tests/sil/{system}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{path}: {e} (every system declares its SIL check)"));
    toml::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The index of each named coordinate in `STATE` order, and its bound.
fn named(tr: &Trajectory, bounds: &BTreeMap<String, f64>, what: &str) -> Vec<(usize, f64)> {
    let q = tr.q_names();
    bounds
        .iter()
        .map(|(name, &b)| {
            let i = q
                .iter()
                .position(|n| n == name)
                .unwrap_or_else(|| panic!("{what}: {name} is not a coordinate ({q:?})"));
            (i, b)
        })
        .collect()
}

/// The SIL check of one system: its f32 file `F` and the f64 twin `D` of the same JSON.
fn sil<F: Law, D: Law>(system: &str)
where
    F::T: Float,
    D::T: Float,
{
    let check = check_of(system);
    let v = variant(&check.scenario);
    assert_eq!(
        v.system.name, system,
        "{}: another system's scenario",
        check.scenario
    );
    let rig = v.system.rig().expect("a shipped system has a rig");
    let t_step = v
        .config
        .disturbance
        .onset()
        .expect("a disturbance scenario");
    let cases: Vec<u32> = match &check.cases {
        Cases::Every(s) => {
            assert_eq!(s, "iida", "{system}: cases is \"iida\" or a list");
            v.scenario
                .cases
                .iter()
                .filter(|c| !c.is_plain_ida_pbc(v.system))
                .map(|c| c.number)
                .collect()
        }
        Cases::List(l) => l.clone(),
    };
    assert!(!cases.is_empty() && !check.rate.is_empty());
    println!(
        "{} SIL: {}, {:?} counts/rev, {} V, RK4 h = 0.1 ms",
        check.scenario, rig.what, rig.counts_per_rev, rig.v_supply
    );
    println!("  rate(Hz)  case  settle SIL(s)  settle design(s)  |q1|max  |q2|max  zeta/zeta*  max|v|(V)  saturated  gap f32-f64 q1 q2  gap design q1 q2");
    let design: Vec<Trajectory> = cases.iter().map(|&c| run_continuous(&v, c)).collect();
    for r in &check.rate {
        let cfg = sil_config(&v, r.fs, rig.counts_per_rev);
        let fw = firmware_config(&cfg, r.fs, rig.v_supply).with_max_rate(rig.max_rate);
        let per_count = fw.per_count;
        for (&case, design) in cases.iter().zip(&design) {
            let what = format!("{} case {case} at {} Hz", check.scenario, r.fs);
            let a = run::<F>(&cfg, &params::<F>(&v, case), &fw);
            let b = run::<D>(&cfg, &params::<D>(&v, case), &fw);
            let tr = &a.traj;
            let q = tr.q_names();
            let after = t_step + check.after_s;
            let max_after = |t: &Trajectory| q.map(|n| max_abs_after(&t.t, col(t, n), after));
            let m = max_after(tr);
            let settle = settling_after(tr, t_step, r.band);
            let settle_design = settling_after(design, t_step, r.band);
            let ratio = mean_after(&tr.t, col(tr, "zeta"), tr.t.last().unwrap() - 1.0)
                / zeta_star(&v, case, tr);
            let vmax = max_abs_after(&tr.t, col(tr, "v"), 0.0);
            let gap = q.map(|n| max_gap(col(tr, n), col(&b.traj, n)));
            let gap_design = q.map(|n| max_gap(col(tr, n), col(design, n)));
            println!(
                "  {:>8}  {case:>4}  {settle:>13.2}  {settle_design:>16.2}  {:>7.4}  {:>7.4}  {ratio:>10.3}  {vmax:>9.2}  {:>9}  {:>8.4} {:>8.4}  {:>8.4} {:>7.4}",
                r.fs, m[0], m[1], a.saturated, gap[0], gap[1], gap_design[0], gap_design[1]
            );
            assert!(
                m[0] <= r.band[0] && m[1] <= r.band[1],
                "{what}: |{}|, |{}| after {after} s: {m:?}, band {:?}",
                q[0],
                q[1],
                r.band
            );
            if let Some(s) = r.settle_max {
                assert!(settle < s, "{what}: settles {settle} s after the step");
            }
            if let Some(d) = r.settle_vs_design {
                assert!(
                    (settle - settle_design).abs() < d,
                    "{what}: settles in {settle} s, the design in {settle_design} s"
                );
            }
            // The integral state carries the disturbance: zeta -> zeta* (Remark 6).
            assert!(
                (ratio - 1.0).abs() < check.zeta_tol,
                "{what}: zeta / zeta* = {ratio}"
            );
            assert!(a.max_duty <= 1.0, "{what}: max |duty| {}", a.max_duty);
            if check.below_supply {
                assert!(vmax < rig.v_supply, "{what}: max |v| {vmax}");
            }
            if check.f64_in_band {
                let mb = max_after(&b.traj);
                assert!(
                    mb[0] <= r.band[0] && mb[1] <= r.band[1],
                    "{what} in f64: {mb:?} after {after} s"
                );
            }
            for (i, bound) in named(tr, &check.f64_gap, &what) {
                assert!(
                    gap[i] < bound,
                    "{what}: f32-f64 gap {} {} > {bound}",
                    q[i],
                    gap[i]
                );
            }
            for (i, counts) in named(tr, &check.f64_gap_counts, &what) {
                let bound = counts * per_count[i];
                assert!(
                    gap[i] < bound,
                    "{what}: f32-f64 gap {} {}, more than {counts} counts ({bound})",
                    q[i],
                    gap[i]
                );
            }
            for (i, bound) in named(tr, &check.design_gap, &what) {
                assert!(
                    gap_design[i] < bound,
                    "{what}: {} is {} from the continuous-time design (> {bound})",
                    q[i],
                    gap_design[i]
                );
            }
        }
    }
}

/// One test per system, `every_system::<name>`.
macro_rules! sil_tests {
    ($($name:ident),*) => {
        mod every_system {
            $(
                #[test]
                fn $name() {
                    super::sil::<
                        idapbc_firmware::systems::$name::Model,
                        controller::systems::$name::f64::Model,
                    >(stringify!($name));
                }
            )*
        }

        /// Every system has a check, and every check a system.
        #[test]
        fn every_system_declares_its_sil_check() {
            let systems = [$(stringify!($name)),*];
            let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/sil");
            let mut files: Vec<String> = std::fs::read_dir(dir)
                .unwrap()
                .map(|e| e.unwrap().file_name().into_string().unwrap())
                .collect();
            files.sort();
            let mut want: Vec<String> = systems.iter().map(|s| format!("{s}.toml")).collect();
            want.sort();
            assert_eq!(files, want, "{dir}: one <system>.toml per system");
            for s in systems {
                let c = check_of(s);
                assert_eq!(variant(&c.scenario).system.name, s);
            }
        }
    };
}

controller::with_systems!(sil_tests);
