//! The controllers under hostile measurements (issue "Robustness"): a million random states,
//! drawn to include NaN, ±inf, |θ| ≥ π/2 (and θ just inside a θ_max a hair below π/2, where
//! M_d is nearly singular), huge and subnormal momenta, signed zeros, hostile ζ and time
//! steps. Every step must give either a finite voltage, within ±v_max when saturation is
//! configured, with every other output finite too, or an explicit `StepError` of the kind
//! the input calls for, and a failed step must change nothing. Zero NaN outputs.
//!
//! States come from a tiny seeded generator (splitmix64), so the run is deterministic and
//! cheap: the million states (six million steps) take a few seconds in the dev profile.
//!
//! One output may be infinite without being an error: H_d (17), which the step returns for
//! logging, is a positive definite energy and overflows to +inf for absurd states
//! (|x| ~ 1e154); it is never NaN, and the voltage is finite then.

use controller::model::{f32 as m32, f64 as m64};
use controller::{f32 as c32, f64 as c64, Config, Quantity, State, Step, StepError};

/// The number of random states (each is run through six controller configurations).
const CASES: u64 = 1_000_000;

/// splitmix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn sym(&mut self, scale: f64) -> f64 {
        (2.0 * self.unit() - 1.0) * scale
    }
}

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

const SPECIAL: [f64; 16] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    0.0,
    -0.0,
    1e308,
    -1e300,
    1e154,
    3.4e38,
    -3.5e38,
    1e-40,
];

/// A value for a position-like or momentum-like channel.
fn channel(rng: &mut Rng, typical: f64) -> f64 {
    match rng.below(16) {
        0 => SPECIAL[rng.below(SPECIAL.len() as u64) as usize],
        // Huge: 1e3 .. 1e308, either sign.
        1 | 2 => {
            let e = 3.0 + 305.0 * rng.unit();
            rng.sym(1.0).signum() * 10f64.powf(e)
        }
        // Tiny, down to subnormals.
        3 => rng.sym(1.0) * 10f64.powf(-320.0 * rng.unit()),
        _ => rng.sym(typical),
    }
}

/// θ: ordinary, near or past ±π/2, exactly at limits, or special.
fn theta(rng: &mut Rng) -> f64 {
    let s = if rng.below(2) == 0 { 1.0 } else { -1.0 };
    match rng.below(12) {
        0 => SPECIAL[rng.below(SPECIAL.len() as u64) as usize],
        // Just inside π/2 (inside the near-singular controller's θ_max, outside the others').
        1 => s * (HALF_PI - 10f64.powf(-3.0 - 12.0 * rng.unit())),
        2 => s * HALF_PI,
        // Beyond: up to a few turns, or huge.
        3 => s * (HALF_PI + 10.0 * rng.unit()),
        4 => s * 10f64.powf(300.0 * rng.unit()),
        5 => s * [1.5, 1.2, 1.5707, 1.5706999999999998][rng.below(4) as usize],
        _ => rng.sym(1.6),
    }
}

fn dt(rng: &mut Rng) -> f64 {
    match rng.below(32) {
        0 => SPECIAL[rng.below(SPECIAL.len() as u64) as usize],
        1 => -1e-3,
        2 => 1e3,
        _ => 1e-3,
    }
}

fn zeta(rng: &mut Rng) -> Option<f64> {
    match rng.below(64) {
        0 => Some(SPECIAL[rng.below(SPECIAL.len() as u64) as usize]),
        1 => Some(rng.sym(1e6)),
        2 => Some(rng.sym(1.0)),
        _ => None,
    }
}

#[derive(Default, Debug)]
struct Tally {
    ok: u64,
    saturated: u64,
    non_finite_input: u64,
    out_of_domain: u64,
    bad_time_step: u64,
    non_finite_output: u64,
    nan_outputs: u64,
    h_d_overflow: u64,
}

impl Tally {
    fn add(&mut self, other: &Tally) {
        self.ok += other.ok;
        self.saturated += other.saturated;
        self.non_finite_input += other.non_finite_input;
        self.out_of_domain += other.out_of_domain;
        self.bad_time_step += other.bad_time_step;
        self.non_finite_output += other.non_finite_output;
        self.nan_outputs += other.nan_outputs;
        self.h_d_overflow += other.h_d_overflow;
    }
}

/// What the inputs call for, before the law is evaluated (in the order the controller checks).
fn expected_refusal(
    s: [f64; 4],
    zeta: f64,
    dt: Option<f64>,
    theta_max: f64,
) -> Option<&'static str> {
    if let Some(dt) = dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Some("BadTimeStep");
        }
    }
    if s.iter().chain([&zeta]).any(|v| !v.is_finite()) {
        return Some("NonFiniteInput");
    }
    if !(s[1].abs() < theta_max) {
        return Some("OutOfDomain");
    }
    None
}

/// Checks one step's result; `inputs` are the f64 values the controller saw.
#[allow(clippy::too_many_arguments)]
fn check(
    tally: &mut Tally,
    what: &str,
    r: Result<Step<f64>, StepError>,
    s: [f64; 4],
    zeta: f64,
    dt: Option<f64>,
    theta_max: f64,
    v_max: Option<f64>,
) {
    let expected = expected_refusal(s, zeta, dt, theta_max);
    match r {
        Ok(step) => {
            assert!(
                expected.is_none(),
                "{what}: {s:?} zeta {zeta} dt {dt:?} should be refused ({expected:?})"
            );
            tally.ok += 1;
            tally.saturated += u64::from(step.saturated);
            let outs = [step.v, step.v_unsaturated, step.zeta, step.u1, step.h_d];
            if outs.iter().any(|v| v.is_nan()) {
                tally.nan_outputs += 1;
            }
            // The voltage, ζ and u1 are finite. H_d (17), logged, is a positive definite
            // energy: for absurd states (|x| ~ 1e154) it overflows to +inf, never to NaN.
            assert!(
                outs[..4].iter().all(|v| v.is_finite())
                    && (step.h_d.is_finite() || step.h_d == f64::INFINITY),
                "{what}: non-finite output {step:?} at {s:?} zeta {zeta} dt {dt:?}"
            );
            tally.h_d_overflow += u64::from(step.h_d.is_infinite());
            if let Some(m) = v_max {
                assert!(
                    step.v.abs() <= m,
                    "{what}: |v| = {} > v_max {m}",
                    step.v.abs()
                );
                assert_eq!(
                    step.saturated,
                    step.v_unsaturated.abs() > m,
                    "{what}: {step:?}"
                );
            } else {
                assert!(
                    !step.saturated && step.v == step.v_unsaturated,
                    "{what}: {step:?}"
                );
            }
        }
        Err(e) => {
            // Every error displays, and names its quantity.
            assert!(!e.to_string().is_empty());
            match (e, expected) {
                (StepError::BadTimeStep { .. }, Some("BadTimeStep")) => tally.bad_time_step += 1,
                (StepError::NonFiniteInput { quantity, value }, Some("NonFiniteInput")) => {
                    assert!(!value.is_finite(), "{what}: {e}");
                    let named = match quantity {
                        Quantity::X => s[0],
                        Quantity::Theta => s[1],
                        Quantity::XDot => s[2],
                        Quantity::ThetaDot => s[3],
                        Quantity::Zeta => zeta,
                        q => panic!("{what}: NonFiniteInput of {q:?}"),
                    };
                    assert!(!named.is_finite(), "{what}: {e} but {quantity:?} = {named}");
                    tally.non_finite_input += 1;
                }
                (StepError::OutOfDomain { theta, theta_max: tm }, Some("OutOfDomain")) => {
                    assert_eq!(theta.to_bits(), s[1].to_bits());
                    assert_eq!(tm, theta_max);
                    tally.out_of_domain += 1;
                }
                (StepError::NonFiniteOutput { value, .. }, None) => {
                    assert!(!value.is_finite(), "{what}: {e}");
                    tally.non_finite_output += 1;
                }
                (e, expected) => panic!("{what}: {e} ({e:?}) where {expected:?} was due, at {s:?} zeta {zeta} dt {dt:?}"),
            }
        }
    }
}

fn widen(s: &State<f32>) -> [f64; 4] {
    [
        s.x as f64,
        s.theta as f64,
        s.x_dot as f64,
        s.theta_dot as f64,
    ]
}

fn step32(s: Step<f32>) -> Step<f64> {
    Step {
        v: s.v as f64,
        v_unsaturated: s.v_unsaturated as f64,
        saturated: s.saturated,
        zeta: s.zeta as f64,
        u1: s.u1 as f64,
        h_d: s.h_d as f64,
    }
}

#[test]
fn a_million_hostile_states_give_a_bounded_finite_voltage_or_a_named_error() {
    let p64 = m64::Params::DEFAULT;
    let p32 = m32::Params::DEFAULT;
    let sat = Config {
        theta_max: 1.5,
        v_max: Some(12.0),
    };
    let near_singular = Config {
        theta_max: 1.5707,
        v_max: Some(6.0),
    };
    let free = Config {
        theta_max: 1.5,
        v_max: None,
    };
    let sat32 = Config {
        theta_max: 1.5f32,
        v_max: Some(12.0f32),
    };
    let mut iida_sat = c64::IIdaPbc::new(&p64, sat).unwrap();
    let mut iida_free = c64::IIdaPbc::new(&p64, free).unwrap();
    let mut iida_edge = c64::IIdaPbc::new(&p64, near_singular).unwrap();
    let ida_sat = c64::IdaPbc::new(&p64, sat).unwrap();
    let ida_free = c64::IdaPbc::new(&p64, free).unwrap();
    let mut iida32 = c32::IIdaPbc::new(&p32, sat32).unwrap();

    let mut rng = Rng(0x1DA_9BC0_2026);
    let mut tally = Tally::default();
    let mut per = [(); 6].map(|()| Tally::default());
    for _ in 0..CASES {
        let s = [
            channel(&mut rng, 2.0),
            theta(&mut rng),
            channel(&mut rng, 3.0),
            channel(&mut rng, 8.0),
        ];
        let st = State::new(s[0], s[1], s[2], s[3]);
        let h = dt(&mut rng);
        if let Some(z) = zeta(&mut rng) {
            iida_sat.reset(z);
            iida_free.reset(z);
            iida_edge.reset(z);
            iida32.reset(z as f32);
        }

        for (k, (c, cfg)) in [
            (&mut iida_sat, sat),
            (&mut iida_free, free),
            (&mut iida_edge, near_singular),
        ]
        .into_iter()
        .enumerate()
        {
            let z0 = c.zeta();
            let r = c.step(&st, h);
            if r.is_err() {
                assert_eq!(c.zeta().to_bits(), z0.to_bits(), "a failed step moved zeta");
            } else {
                assert!(c.zeta().is_finite(), "zeta became {}", c.zeta());
            }
            check(
                &mut per[k],
                "IIdaPbc<f64>",
                r,
                s,
                z0,
                Some(h),
                cfg.theta_max,
                cfg.v_max,
            );
            // Keep ζ from drifting off over a million steps: reset it when it is large.
            if c.zeta().abs() > 1e6 {
                c.reset(0.0);
            }
        }
        check(
            &mut per[3],
            "IdaPbc<f64> saturated",
            ida_sat.step(&st),
            s,
            0.0,
            None,
            sat.theta_max,
            sat.v_max,
        );
        check(
            &mut per[4],
            "IdaPbc<f64>",
            ida_free.step(&st),
            s,
            0.0,
            None,
            free.theta_max,
            free.v_max,
        );

        // The f32 twin, on the same state rounded to f32 (huge values become ±inf).
        let st32 = State::new(s[0] as f32, s[1] as f32, s[2] as f32, s[3] as f32);
        let z0 = iida32.zeta();
        let r = iida32.step(&st32, h as f32).map(step32);
        if r.is_err() {
            assert_eq!(
                iida32.zeta().to_bits(),
                z0.to_bits(),
                "a failed f32 step moved zeta"
            );
        }
        check(
            &mut per[5],
            "IIdaPbc<f32>",
            r,
            widen(&st32),
            z0 as f64,
            Some(h as f32 as f64),
            1.5f32 as f64,
            Some(12.0),
        );
        if iida32.zeta().abs() > 1e6 {
            iida32.reset(0.0);
        }
    }
    for t in &per {
        tally.add(t);
    }
    eprintln!("{CASES} states x 6 configurations: {tally:?}");
    for (k, t) in per.iter().enumerate() {
        eprintln!("  configuration {k}: {t:?}");
    }
    assert_eq!(tally.nan_outputs, 0);
    // The draw reaches every branch: accepted, saturated, and each kind of refusal.
    assert!(tally.ok > CASES, "{tally:?}");
    assert!(tally.saturated > 1000, "{tally:?}");
    assert!(tally.non_finite_input > 1000, "{tally:?}");
    assert!(tally.out_of_domain > 1000, "{tally:?}");
    assert!(tally.bad_time_step > 1000, "{tally:?}");
    assert!(tally.non_finite_output > 100, "{tally:?}");
}

#[test]
fn eval_and_diagnostics_of_hostile_states_are_errors_or_finite() {
    // The continuous-time interface (what the simulation calls) and the diagnostics.
    let c = c64::IIdaPbc::new(&m64::Params::DEFAULT, Config::default()).unwrap();
    let mut rng = Rng(7);
    for _ in 0..50_000 {
        let s = State::new(
            channel(&mut rng, 2.0),
            theta(&mut rng),
            channel(&mut rng, 3.0),
            channel(&mut rng, 8.0),
        );
        let z = zeta(&mut rng).unwrap_or(0.0);
        match c.eval(&s, z) {
            Ok(o) => assert!(
                o.v.is_finite() && o.zeta_dot.is_finite() && o.u1.is_finite() && !o.h_d.is_nan(),
                "{o:?} at {s:?}"
            ),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
        if let Ok(d) = c.diagnostics(&s) {
            // Diagnostics are for logging: they may overflow to ±inf for huge momenta, but a
            // state the law accepts never gives a NaN term.
            if c.eval(&s, c.zeta()).is_ok() {
                for v in [d.u_es, d.u_di, d.u_c, d.h_d, d.eps] {
                    assert!(!v.is_nan(), "{d:?} at {s:?}");
                }
            }
        }
    }
}
