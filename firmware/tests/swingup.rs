//! The swing-up on the board ([`ControlLoop::with_swingup`]): the region's f32 test says
//! "inside" only where the certificate's f64 `V < c` holds; the wrapped angle is exact in
//! counts; and in the loop (software in the loop: the f32 file on the independent plant at
//! 1 kHz with 4096-count encoders) the hand-over is the first sample inside the region, the
//! law then balances, and leaving the region latches `LeftRegion` or, with `recover`, hands
//! the loop back. The regions here are the tests' own (the certified one is the PIL run's,
//! `scripts/pil.sh iwp-swingup`): these tests are about when the loop is handed over.

mod common;

use idapbc_experiment::{ControlError, DiscreteController, SampleOutput};
use idapbc_firmware::systems::iwp::Model as Iwp;
use idapbc_firmware::systems::nxt::Model as Nxt;
use idapbc_firmware::{Config, ControlLoop, Fault, Law, Mode, Region, Status, SwingUpConfig};
use idapbc_rng::SplitMix64;

fn exact_v(x_star: &[f64; 5], p: &[[f64; 5]; 5], x: &[f32; 5]) -> f64 {
    let e: [f64; 5] = std::array::from_fn(|i| f64::from(x[i]) - x_star[i]);
    (0..5)
        .map(|i| e[i] * (0..5).map(|j| p[i][j] * e[j]).sum::<f64>())
        .sum()
}

/// A symmetric positive definite P = A Aᵀ + δ I with a spread of scales (condition up to
/// about 10⁶, as the certificates' P are), and an x* off the origin.
fn random_region(rng: &mut SplitMix64) -> ([f64; 5], [[f64; 5]; 5]) {
    let scale: [f64; 5] = std::array::from_fn(|_| 10f64.powf(3.0 * rng.next_f64() - 1.5));
    let a: [[f64; 5]; 5] =
        std::array::from_fn(|i| std::array::from_fn(|_| (2.0 * rng.next_f64() - 1.0) * scale[i]));
    let mut p = [[0.0; 5]; 5];
    for i in 0..5 {
        for j in 0..5 {
            p[i][j] = (0..5).map(|k| a[i][k] * a[j][k]).sum::<f64>();
        }
        p[i][i] += 1e-6;
    }
    for i in 0..5 {
        for j in 0..i {
            p[i][j] = p[j][i];
        }
    }
    let x_star = std::array::from_fn(|_| 2.0 * rng.next_f64() - 1.0);
    (x_star, p)
}

#[test]
fn the_f32_test_says_inside_only_where_the_certificate_s_v_is_below_c() {
    let mut rng = SplitMix64::new(7);
    let (mut inside, mut near, mut accepted_near) = (0u64, 0u64, 0u64);
    for _ in 0..200 {
        let (x_star, p) = random_region(&mut rng);
        let c = 10f64.powf(4.0 * rng.next_f64() - 3.0);
        let r = Region::<f32>::new(x_star, p, c).unwrap();
        for _ in 0..2_000 {
            // A point near {V = c}: a random direction scaled to V = c·s, s in [0.99, 1.01].
            let d: [f64; 5] = std::array::from_fn(|_| 2.0 * rng.next_f64() - 1.0);
            let vd: f64 = (0..5)
                .map(|i| d[i] * (0..5).map(|j| p[i][j] * d[j]).sum::<f64>())
                .sum();
            let s = 0.99 + 0.02 * rng.next_f64();
            let k = (c * s / vd).sqrt();
            let x: [f32; 5] = std::array::from_fn(|i| (x_star[i] + k * d[i]) as f32);
            let v = exact_v(&x_star, &p, &x);
            if r.contains(&x) {
                inside += 1;
                assert!(v < c, "said inside at V = {v:e} ≥ c = {c:e}");
            }
            if v < c * (1.0 - 1e-3) {
                near += 1;
                accepted_near += u64::from(r.contains(&x));
            }
        }
    }
    assert!(
        inside > 100_000,
        "{inside} points inside: the test shows nothing"
    );
    // Not vacuous: below 0.999 c the rounding margin refuses (almost) nothing.
    assert!(
        accepted_near as f64 >= 0.999 * near as f64,
        "{accepted_near} of {near} points below 0.999 c accepted"
    );
}

#[test]
fn a_region_refuses_bad_certificates_by_name() {
    let mut p = [[0.0; 5]; 5];
    for (i, row) in p.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    assert!(Region::<f32>::new([0.0; 5], p, 1.0).is_ok());
    assert_eq!(
        Region::<f32>::new([0.0; 5], p, 0.0).unwrap_err().name,
        "region.c"
    );
    let mut q = p;
    q[0][1] = 0.5;
    assert_eq!(
        Region::<f32>::new([0.0; 5], q, 1.0).unwrap_err().name,
        "region.p"
    );
    let mut x = [0.0; 5];
    x[2] = f64::NAN;
    assert_eq!(
        Region::<f32>::new(x, p, 1.0).unwrap_err().name,
        "region.x_star"
    );
    // NaN is never inside.
    let r = Region::<f32>::new([0.0; 5], p, 1.0).unwrap();
    assert!(!r.contains(&[f32::NAN, 0.0, 0.0, 0.0, 0.0]));
    assert!(r.contains(&[0.5, 0.0, 0.0, 0.0, 0.0]));
}

const CPR: u32 = 4096;

fn iwp_config() -> Config {
    let c = Config::from_encoders(
        1000.0,
        [CPR, CPR],
        [std::f64::consts::TAU, std::f64::consts::TAU],
        24.0,
    );
    c
}

/// `Σ diag_i x_i² < c` about the upright; θ wrapped, φ free.
fn swingup(diag: [f64; 5], c: f64, recover: bool) -> SwingUpConfig {
    let mut p = [[0.0; 5]; 5];
    for i in 0..5 {
        p[i][i] = diag[i];
    }
    SwingUpConfig {
        x_star: [0.0; 5],
        p,
        c,
        handover: 1.0,
        recover,
        wrap: Some((0, CPR)),
        free: Some(1),
    }
}

fn iwp_params() -> <Iwp as Law>::Params {
    let v = common::variant("iwp-swingup");
    common::params::<Iwp>(&v, 1)
}

#[test]
fn the_wrapped_angle_is_exact_in_counts_and_the_rates_follow_the_raw_counts() {
    let sw = swingup([1.0; 5], 1e-9, false);
    let mut ctl = ControlLoop::<Iwp>::with_swingup(&iwp_params(), &iwp_config(), &sw).unwrap();
    let pc = (std::f64::consts::TAU / f64::from(CPR)) as f32;
    let half = (CPR / 2) as i32;
    // Half a revolution either side: (−N/2, N/2] counts.
    for (raw, seen) in [
        (half, half),
        (half + 1, -half + 1),
        (-half, half),
        (-half + 1, -half + 1),
        (3 * half, half),
        (5 * half + 7, -half + 7),
    ] {
        ctl.reset();
        let c = ctl.step([raw, 0]);
        assert_eq!(c.status, Status::SwingUp);
        assert_eq!(ctl.state()[0], seen as f32 * pc, "raw count {raw}");
    }
    // Through the wrap point, the rate estimate stays that of the raw counts: small.
    ctl.reset();
    ctl.step([half - 2, 0]);
    ctl.step([half + 2, 0]);
    assert!(ctl.state()[0] < 0.0, "wrapped to the other side");
    assert!(
        ctl.state()[2].abs() < 50.0,
        "rate {} from the wrap",
        ctl.state()[2]
    );
}

/// The simulated board with the supervisor, logging the mode and the hand-over.
struct Board {
    ctl: ControlLoop<Iwp>,
    per_count: [f64; 2],
    region: Region<f64>,
    modes: Vec<(f64, Mode)>,
    /// V of the loop's state (ζ = ζ*, φ at x*) at every sample before the hand-over.
    before: Vec<f64>,
    /// V of the loop's state (its ζ) at every sample after it.
    after: Vec<f64>,
}

impl DiscreteController for Board {
    fn reset(&mut self, _zeta0: f64) {
        self.ctl.reset();
    }

    fn step(&mut self, t: f64, meas: plant::State, _dt: f64) -> Result<SampleOutput, ControlError> {
        let counts = [0, 1].map(|i| (meas[i] / self.per_count[i]).round() as i32);
        let c = self.ctl.step(counts);
        let mode = self.ctl.mode().unwrap();
        if mode == Mode::SwingUp {
            let s = self.ctl.state();
            self.before.push(self.region.value(&[
                f64::from(s[0]),
                0.0,
                f64::from(s[2]),
                f64::from(s[3]),
                0.0,
            ]));
        }
        if mode == Mode::Balance {
            let s = self.ctl.state();
            let z = self.ctl.last_step().map_or(0.0, |s| f64::from(s.zeta));
            let x = std::array::from_fn(|i| if i < 4 { f64::from(s[i]) } else { z });
            self.after.push(self.region.value(&x));
        }
        self.modes.push((t, mode));
        if let Status::Fault(f) = c.status {
            return Err(ControlError::Other(format!("t = {t}: {f}")));
        }
        Ok(SampleOutput {
            v: f64::from(c.volts),
            zeta: self.ctl.last_step().map_or(0.0, |s| f64::from(s.zeta)),
            u1: 0.0,
        })
    }
}

fn board(sw: &SwingUpConfig) -> Board {
    Board {
        ctl: ControlLoop::<Iwp>::with_swingup(&iwp_params(), &iwp_config(), sw).unwrap(),
        per_count: iwp_config().per_count,
        region: Region::new(sw.x_star, sw.p, sw.c).unwrap(),
        modes: Vec::new(),
        before: Vec::new(),
        after: Vec::new(),
    }
}

fn sil(b: &mut Board) -> Result<idapbc_experiment::Trajectory, String> {
    let v = common::variant("iwp-swingup");
    let cfg = common::sil_config(&v, 1000.0, [CPR, CPR]);
    idapbc_experiment::simulate_sampled(&cfg, b).map_err(|e| format!("{e}"))
}

/// The region `idapbc verify --model iwp --certify --loop real` proves for the scenario's
/// gains, at the first level of its ladder that it proves (no bisection after it: about 10 s).
fn certified(v: &idapbc_experiment::Prepared) -> SwingUpConfig {
    let params = v.params(v.case(1).unwrap()).unwrap();
    let opts = idapbc_verify::RealLoopOptions {
        max_boxes: 60_000,
        refine: 0,
        ..Default::default()
    };
    let cert = idapbc_verify::certify_real_loop(v.system.graphs(), params.values(), &opts).unwrap();
    assert_eq!(
        cert.status,
        idapbc_verify::Status::Proved,
        "{}",
        cert.message
    );
    let mut sw = swingup([0.0; 5], cert.c, false);
    // Half the level: the board's state is estimated (docs/firmware.md, "The swing-up").
    sw.handover = 0.5;
    sw.x_star = std::array::from_fn(|i| cert.x_star[i]);
    sw.p = std::array::from_fn(|i| std::array::from_fn(|j| cert.p[i][j]));
    sw
}

#[test]
fn from_hanging_the_hand_over_is_inside_the_certified_region_and_the_law_balances() {
    let sw = certified(&common::variant("iwp-swingup"));
    let mut b = board(&sw);
    let traj = sil(&mut b).expect("the run balances without leaving the region");
    let first = b
        .modes
        .iter()
        .position(|(_, m)| *m == Mode::Balance)
        .expect("a hand-over");
    let t_hand = b.modes[first].0;
    assert!(
        t_hand > 0.3,
        "it starts hanging: no hand-over at t = {t_hand}"
    );
    // Every sample before it was outside the hand-over level (as the f64 V of the same state
    // says).
    assert!(b.before[..first]
        .iter()
        .all(|&v| v >= sw.handover * sw.c * (1.0 - 1e-6)));
    // Never back: recover is off, and the law holds it inside the region.
    assert!(b.modes[first..].iter().all(|(_, m)| *m == Mode::Balance));
    let theta = traj.column("theta").unwrap();
    let theta_end = theta[theta.len() - 1];
    assert!(theta_end.abs() < 0.02, "θ(T) = {theta_end}");
    assert!(t_hand < 10.0);
    let worst = b.after.iter().fold(0.0f64, |m, &v| m.max(v)) / sw.c;
    assert!(worst < 1.0);
    println!(
        "certified c = {:.4e}, hand-over below {} c: at t = {t_hand} s; after it V ≤ {worst:.3} c; θ(T) = {theta_end:.3e} rad",
        sw.c, sw.handover
    );
}

#[test]
fn leaving_the_region_latches_left_region_or_with_recover_swings_up_again() {
    // A region too small for the law's transient: the loop leaves it right after.
    let sw = swingup([25.0, 0.0, 0.1, 1e-4, 1.0], 0.2, false);
    let mut b = board(&sw);
    let e = sil(&mut b).unwrap_err();
    assert!(
        e.contains(&Fault::LeftRegion.to_string()),
        "the run fails by name: {e}"
    );
    assert_eq!(b.ctl.fault(), Some(Fault::LeftRegion));
    let recover = swingup([25.0, 0.0, 0.1, 1e-4, 1.0], 0.2, true);
    let mut b = board(&recover);
    let _ = sil(&mut b);
    let switches = b.modes.windows(2).filter(|w| w[0].1 != w[1].1).count();
    assert!(switches >= 2, "recover hands back: {switches} switches");
    assert_eq!(b.ctl.fault(), None);
}

#[test]
fn with_swingup_refuses_what_it_cannot_run_by_name() {
    let sw = swingup([1.0; 5], 1.0, false);
    let nxt = ControlLoop::<Nxt>::with_swingup(
        &Nxt::default_params(),
        &Config::from_encoders(250.0, [720, 720], [std::f64::consts::TAU; 2], 9.0),
        &sw,
    );
    assert_eq!(nxt.unwrap_err().name, "swingup");
    let p = iwp_params();
    let c = iwp_config();
    let mut bad = sw;
    bad.wrap = Some((0, 4000));
    assert_eq!(
        ControlLoop::<Iwp>::with_swingup(&p, &c, &bad)
            .unwrap_err()
            .name,
        "swingup.wrap"
    );
    bad.wrap = Some((2, CPR));
    assert_eq!(
        ControlLoop::<Iwp>::with_swingup(&p, &c, &bad)
            .unwrap_err()
            .name,
        "swingup.wrap"
    );
    let mut both = sw;
    both.free = Some(0);
    assert_eq!(
        ControlLoop::<Iwp>::with_swingup(&p, &c, &both)
            .unwrap_err()
            .name,
        "swingup.free"
    );
}
