//! The firmware's [`ControlLoop`] on its own: the same numbers as the `controller` crate's f32
//! law, the rate filters, saturation, faults and validation.

use std::f64::consts::TAU;

use idapbc_firmware::systems::uips::{Model, Params};
use idapbc_firmware::velocity::VelocityFilter;
use idapbc_firmware::{
    Actuator, ActuatorFault, Command, Config, ControlLoop, Counts, Fault, SensorFault, Sensors,
    Status, StepError,
};

type ControlLoopF32 = ControlLoop<Model>;

/// The cart-pole rig: 4096 counts/rev on θ and on the motor shaft behind the r = 0.019099 m
/// pulley, 12 V, and plausible rates of 10 m/s for the cart and 50 rad/s for the pendulum (well
/// above what the rig reaches: a jump beyond them is a glitch).
fn rig(rate_hz: f64) -> Config {
    Config::from_encoders(rate_hz, [4096, 4096], [TAU * 0.019099, TAU], 12.0)
        .with_max_rate([10.0, 50.0])
}

fn cfg() -> Config {
    rig(1000.0)
}

fn counts_at(c: &Config, x: f64, theta: f64) -> Counts {
    [
        (x / c.per_count[0]).round() as i32,
        (theta / c.per_count[1]).round() as i32,
    ]
}

/// A swing through the domain, fast enough to saturate at the start.
fn path(c: &Config, n: usize) -> Vec<Counts> {
    (0..n)
        .map(|k| {
            let t = k as f64 * c.dt();
            counts_at(
                c,
                0.2 * (3.0 * t).cos(),
                0.5 * (-t).exp() * (20.0 * t).cos(),
            )
        })
        .collect()
}

#[test]
fn same_numbers_as_the_controller_crates_f32_law() {
    // The checked-in standalone file (through impl_law!) and the f32 model that `controller`
    // expands at compile time come from the same JSON and codegen: bit for bit the same steps.
    let c = cfg();
    let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &c).unwrap();
    let p = controller::systems::uips::f32::Params::from_array(Params::DEFAULT.to_array());
    let cc = controller::Config {
        v_max: Some(c.v_max as f32),
        dead_zone: None,
    };
    let mut reference =
        controller::IIdaPbc::<controller::systems::uips::f32::Model>::new(&p, cc).unwrap();
    let (mut saturated, mut held) = (0, 0);
    for counts in path(&c, 3000) {
        let zeta_before = ctl.zeta();
        let cmd = ctl.step(counts);
        let s = ctl.state();
        let r = reference.step(&s, 1e-3).unwrap();
        assert_eq!(ctl.last_step(), Some(r));
        assert_eq!(cmd.volts, r.v);
        assert_eq!(ctl.zeta(), reference.zeta());
        assert_eq!(cmd.duty, r.v * (1.0f64 / 12.0) as f32);
        assert_eq!(cmd.status == Status::Saturated, r.saturated);
        if r.saturated {
            saturated += 1;
            assert_eq!(cmd.volts.abs(), 12.0);
            held += usize::from(ctl.zeta() == zeta_before);
        }
    }
    assert!(
        saturated > 0 && held > 0,
        "saturated {saturated}, zeta held {held}"
    );
    // x and θ are exactly the counts times the resolution.
    let last = *path(&c, 3000).last().unwrap();
    assert_eq!(ctl.state()[1], last[1] as f32 * c.per_count[1] as f32);
}

#[test]
fn filtered_difference_estimates_a_constant_rate_without_bias() {
    let (q, dt, fc) = (2.0 * std::f64::consts::PI / 4096.0, 1e-3, 50.0);
    let mut f = VelocityFilter::<f32>::new(q, dt, fc);
    assert_eq!(f.update(7), 0.0, "the first sample only initialises");
    let rate = 3.0 * q / dt; // 3 counts per sample
    let mut est = 0.0;
    for k in 1..400 {
        est = f.update(7 + 3 * k);
    }
    assert!(
        (f64::from(est) - rate).abs() < 1e-5 * rate,
        "{est} vs {rate}"
    );
    // One count step: the estimate jumps by (1 − a) q/T, then decays by the pole a per sample.
    let a = (-2.0 * std::f64::consts::PI * fc * dt).exp();
    assert!((f64::from(f.pole()) - a).abs() < 1e-7);
    let mut g = VelocityFilter::<f64>::new(q, dt, fc);
    g.update(0);
    let first = g.update(1);
    let second = g.update(1);
    assert!((first - (1.0 - a) * q / dt).abs() < 1e-12);
    assert!((second - a * first).abs() < 1e-12);
    g.reset();
    assert_eq!(g.rate(), 0.0);
    assert_eq!(g.update(100), 0.0);
}

#[test]
fn a_wrapping_hardware_counter_gives_the_right_rate() {
    let (q, dt) = (1e-4, 1e-3);
    let mut wrapped = VelocityFilter::<f64>::new(q, dt, 50.0);
    let mut plain = VelocityFilter::<f64>::new(q, dt, 50.0);
    for k in 0..100i64 {
        let n = i64::from(i32::MAX) - 250 + 5 * k; // crosses i32::MAX at k = 50
        let w = wrapped.update(n as i32 /* wraps */);
        let p = plain.update((n - i64::from(i32::MAX)) as i32);
        assert_eq!(w, p, "k = {k}");
    }
}

#[test]
fn out_of_domain_latches_zero_volts_until_reset() {
    // θ jumps from 0.1 to 1.6 rad in one period here, which the count-jump check would catch
    // first (`count_jumps_and_missed_samples_latch`): off, to test the domain guard alone.
    let c = Config {
        max_rate: [f64::INFINITY; 2],
        ..cfg()
    };
    let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &c).unwrap();
    let ok = ctl.step(counts_at(&c, 0.0, 0.1));
    assert!(!ok.status.is_fault());
    let zeta = ctl.zeta();
    let out = ctl.step(counts_at(&c, 0.0, 1.6));
    assert_eq!(
        out,
        Command {
            volts: 0.0,
            duty: 0.0,
            status: Status::Fault(Fault::OutOfDomain)
        }
    );
    assert_eq!(out.status.code(), 2);
    assert!(matches!(
        ctl.last_error(),
        Some(StepError::OutOfDomain { .. })
    ));
    assert_eq!(ctl.zeta(), zeta, "a failed step changes nothing");
    // Back in the domain: still latched, the rate filters keep tracking.
    let again = ctl.step(counts_at(&c, 0.0, 0.1));
    assert_eq!(again.status, Status::Fault(Fault::OutOfDomain));
    assert_eq!(again.volts, 0.0);
    assert!(ctl.state()[3] < 0.0);
    ctl.reset();
    assert_eq!(ctl.fault(), None);
    assert!(!ctl.step(counts_at(&c, 0.0, 0.1)).status.is_fault());
}

struct Failing;
impl Sensors for Failing {
    fn read(&mut self) -> Result<Counts, SensorFault> {
        Err(SensorFault)
    }
}
struct Fixed(Counts);
impl Sensors for Fixed {
    fn read(&mut self) -> Result<Counts, SensorFault> {
        Ok(self.0)
    }
}
struct Recorder(Vec<Command<f32>>);
impl Actuator<f32> for Recorder {
    fn apply(&mut self, c: &Command<f32>) -> Result<(), ActuatorFault> {
        self.0.push(*c);
        Ok(())
    }
}

#[test]
fn tick_reads_steps_and_applies_every_period_even_on_a_fault() {
    let c = cfg();
    let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &c).unwrap();
    let mut drive = Recorder(Vec::new());
    let st = ctl.tick(&mut Fixed(counts_at(&c, 0.05, 0.2)), &mut drive);
    assert!(!st.is_fault());
    assert_eq!(drive.0.len(), 1);
    assert_ne!(drive.0[0].volts, 0.0);
    let st = ctl.tick(&mut Failing, &mut drive);
    assert_eq!(st, Status::Fault(Fault::Sensor));
    assert_eq!(st.code(), 5);
    assert_eq!(drive.0.len(), 2);
    assert_eq!((drive.0[1].volts, drive.0[1].duty), (0.0, 0.0));
    // Latched: good readings do not restart the motor.
    assert!(ctl
        .tick(&mut Fixed(counts_at(&c, 0.05, 0.2)), &mut drive)
        .is_fault());
    assert_eq!(drive.0[2].volts, 0.0);
}

#[test]
fn a_sensor_failure_after_a_latched_fault_keeps_the_first_cause() {
    let c = cfg();
    let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &c).unwrap();
    let mut drive = Recorder(Vec::new());
    // The pendulum falls out of the domain: OutOfDomain latches.
    let st = ctl.tick(&mut Fixed(counts_at(&c, 0.0, 1.6)), &mut drive);
    assert_eq!(st, Status::Fault(Fault::OutOfDomain));
    // Then the encoder read fails: the loop stays off and still names the first cause.
    let st = ctl.tick(&mut Failing, &mut drive);
    assert_eq!(st, Status::Fault(Fault::OutOfDomain));
    assert_eq!(ctl.fault(), Some(Fault::OutOfDomain));
    assert_eq!((drive.0[1].volts, drive.0[1].duty), (0.0, 0.0));
    // A sensor failure with nothing latched before is itself the cause.
    ctl.reset();
    let st = ctl.tick(&mut Failing, &mut drive);
    assert_eq!(st, Status::Fault(Fault::Sensor));
    assert_eq!(ctl.fault(), Some(Fault::Sensor));
}

#[test]
fn configuration_and_parameters_are_validated_with_names() {
    let name = |c: Config| ControlLoopF32::new(&Params::DEFAULT, &c).unwrap_err().name;
    let c = cfg();
    assert_eq!(
        name(Config {
            velocity_cutoff_hz: 500.0,
            ..c
        }),
        "velocity_cutoff_hz"
    );
    assert_eq!(
        name(Config {
            velocity_cutoff_hz: 0.0,
            ..c
        }),
        "velocity_cutoff_hz"
    );
    assert_eq!(
        name(Config {
            rate_hz: f64::NAN,
            ..c
        }),
        "rate_hz"
    );
    assert_eq!(
        name(Config {
            per_count: [1e-4, -1.0],
            ..c
        }),
        "per_count[1]"
    );
    assert_eq!(name(Config { v_max: 13.0, ..c }), "v_max");
    let e = ControlLoopF32::new(
        &Params {
            k: 0.0,
            ..Params::DEFAULT
        },
        &c,
    )
    .unwrap_err();
    assert_eq!((e.name, e.requirement), ("k", "finite and > 0"));
    // The defaults: 50 Hz, and never above 0.4 f_s.
    assert_eq!(
        rig(1000.0).velocity_cutoff_hz,
        Config::DEFAULT_VELOCITY_CUTOFF_HZ
    );
    assert_eq!(rig(100.0).velocity_cutoff_hz, 40.0);
    assert!((rig(1000.0).per_count[0] - TAU * 0.019099 / 4096.0).abs() < 1e-15);
    // The guard is the model's certified domain: |θ| ≤ 1.5 (no loop setting widens it).
    let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &c).unwrap();
    assert!(!ctl.step(counts_at(&c, 0.0, 1.49)).status.is_fault());
    assert_eq!(
        ctl.step(counts_at(&c, 0.0, 1.51)).status,
        Status::Fault(Fault::OutOfDomain)
    );
}

#[test]
fn extreme_counts_never_panic_and_never_give_a_bad_voltage() {
    let c = cfg();
    let extremes = [
        0,
        1,
        -1,
        100,
        -100,
        1 << 20,
        -(1 << 20),
        i32::MAX,
        i32::MIN,
        i32::MAX / 2,
        37,
    ];
    for &a in &extremes {
        for &b in &extremes {
            for &d in &extremes {
                let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &c).unwrap();
                for counts in [[a, b], [a.wrapping_add(d), b.wrapping_sub(d)]] {
                    let cmd = ctl.step(counts);
                    assert!(
                        cmd.volts.is_finite() && cmd.volts.abs() <= 12.0,
                        "{counts:?}: {cmd:?}"
                    );
                    assert!(cmd.duty.abs() <= 1.0);
                    if cmd.status.is_fault() {
                        assert_eq!(cmd.volts, 0.0);
                    }
                }
            }
        }
    }
}

#[test]
fn the_state_is_what_the_law_saw() {
    let c = cfg();
    let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &c).unwrap();
    ctl.step(counts_at(&c, 0.01, 0.02));
    let s: [f32; 4] = ctl.state();
    assert_eq!((s[2], s[3]), (0.0, 0.0), "at rest on the first sample");
    assert!(
        (f64::from(s[0]) - 0.01).abs() <= c.per_count[0]
            && (f64::from(s[1]) - 0.02).abs() <= c.per_count[1]
    );
    assert_eq!(ctl.dt(), 1e-3);
    assert!(ctl.law().diagnostics(&s).is_ok());
}

#[test]
fn count_jumps_and_missed_samples_latch() {
    let c = cfg();
    // At 1 kHz, 4096 counts/rev and 50 rad/s: at most ⌈50 / (1.534e-3 · 1000)⌉ = 33 counts.
    assert_eq!(c.count_limit(c.max_rate[1], c.per_count[1]), 33);
    // The cart: ⌈10 / (29.3e-6 · 1000)⌉ = 342 counts.
    assert_eq!(c.count_limit(c.max_rate[0], c.per_count[0]), 342);
    let start = counts_at(&c, 0.0, 0.1);
    let run = |jump: Counts, seqs: [Option<u32>; 3]| {
        let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &c).unwrap();
        let a = ctl.step_sample(start, seqs[0]);
        let b = ctl.step_sample(jump, seqs[1]);
        let after = ctl.step_sample(start, seqs[2]);
        (a, b, after, ctl.fault())
    };
    // A jump of exactly the limit is accepted, one count more is a glitch; on either channel.
    for ok in [
        [start[0], start[1] + 33],
        [start[0], start[1] - 33],
        [start[0] + 342, start[1]],
    ] {
        let (_, b, _, _) = run(ok, [None; 3]);
        assert!(!b.status.is_fault(), "{ok:?}: {:?}", b.status);
    }
    for jump in [
        [start[0], start[1] + 34],
        [start[0], start[1] - 34],
        [start[0] + 343, start[1]],
        // A reading whose bytes were overwritten by an f32 NaN (0x7fc0_0000).
        [start[0], 0x7fc0_0000],
    ] {
        let (a, b, after, fault) = run(jump, [None; 3]);
        assert!(!a.status.is_fault());
        assert_eq!(
            b,
            Command {
                volts: 0.0,
                duty: 0.0,
                status: Status::Fault(Fault::CountJump)
            }
        );
        assert_eq!(b.status.code(), 6);
        // Latched: the good sample after it still gives 0 V.
        assert_eq!(after.status, Status::Fault(Fault::CountJump));
        assert_eq!(after.volts, 0.0);
        assert_eq!(fault, Some(Fault::CountJump));
    }
    // A sequence gap or a repeat is a missed sample; consecutive numbers (wrapping) are fine.
    let (_, ok, after, _) = run(start, [Some(u32::MAX), Some(0), Some(1)]);
    assert!(!ok.status.is_fault() && !after.status.is_fault());
    for seqs in [[Some(7), Some(9), Some(10)], [Some(7), Some(7), Some(8)]] {
        let (_, b, after, _) = run(start, seqs);
        assert_eq!(b.status, Status::Fault(Fault::MissedSample));
        assert_eq!(b.status.code(), 7);
        assert_eq!(
            (after.status, after.volts),
            (Status::Fault(Fault::MissedSample), 0.0)
        );
    }
    // After reset the first sample is not compared with anything.
    let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &c).unwrap();
    ctl.step_sample(start, Some(1));
    assert!(ctl.step_sample(start, Some(5)).status.is_fault());
    ctl.reset();
    assert!(!ctl
        .step_sample([start[0], start[1] + 500], Some(100))
        .status
        .is_fault());
    // The default of from_encoders: 2^15 - 1 counts per period, whatever the resolution.
    // (θ: 2^20 counts/rev, so that 32767 counts stay inside the domain, 0.196 rad.)
    let d = Config::from_encoders(200.0, [2048, 1 << 20], [TAU * 0.019099, TAU], 10.0);
    for i in 0..2 {
        assert_eq!(d.count_limit(d.max_rate[i], d.per_count[i]), 32767);
    }
    let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &d).unwrap();
    assert!(!ctl.step([0, 0]).status.is_fault());
    assert!(!ctl.step([0, 32767]).status.is_fault());
    assert_eq!(ctl.step([0, -1]).status, Status::Fault(Fault::CountJump));
    // max_rate is validated by name; infinity is "no check".
    for (bad, name) in [
        ([0.0, 50.0], "max_rate[0]"),
        ([1.0, f64::NAN], "max_rate[1]"),
    ] {
        let e = ControlLoopF32::new(&Params::DEFAULT, &c.with_max_rate(bad)).unwrap_err();
        assert_eq!(e.name, name);
    }
    let off = c.with_max_rate([f64::INFINITY; 2]);
    assert_eq!(off.count_limit(off.max_rate[0], off.per_count[0]), i32::MAX);
}
