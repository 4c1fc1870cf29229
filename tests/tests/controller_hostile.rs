//! The controllers of every system under hostile measurements (issue "Robustness"): a million
//! random states per system, drawn to include NaN, ±inf, guarded coordinates at, just inside
//! and beyond their certified domain (the cart-pole's θ also at and past ±π/2, where M_d is
//! singular), huge and subnormal momenta, signed zeros, hostile ζ and time steps. Every step must give either a finite voltage, within ±v_max when saturation is
//! configured, with every other output finite too, or an explicit `StepError` of the kind
//! the input calls for, and a failed step must change nothing. Zero NaN outputs.
//!
//! States come from a tiny seeded generator (splitmix64), so the run is deterministic and
//! cheap: the million states (six million steps) take a few seconds in the dev profile.
//!
//! One output may be infinite without being an error: H_d (17), which the step returns for
//! logging, is a positive definite energy and overflows to +inf for absurd states
//! (|x| ~ 1e154); it is never NaN, and the voltage is finite then.

use controller::{Config, IIdaPbc, IdaPbc, Law, Step, StepError};

/// The number of random states (each is run through six controller configurations).
const CASES: u64 = 1_000_000;

/// splitmix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(idapbc_rng::GAMMA);
        idapbc_rng::mix(self.0)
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

use controller::Real as _;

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

/// A guarded coordinate with certified domain [lo, hi]: ordinary, at or just inside an edge,
/// just or far beyond it, past ±π/2, or special.
fn guarded(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    let edge = if rng.below(2) == 0 { lo } else { hi };
    let out = edge.signum();
    match rng.below(12) {
        0 => SPECIAL[rng.below(SPECIAL.len() as u64) as usize],
        1 => edge - out * 10f64.powf(-3.0 - 12.0 * rng.unit()),
        2 => edge,
        3 => edge + out * 10f64.powf(-15.0 + 14.0 * rng.unit()),
        4 => out * (HALF_PI + 10.0 * rng.unit()),
        5 => out * 10f64.powf(300.0 * rng.unit()),
        _ => lo + (hi - lo) * (1.1 * rng.unit() - 0.05),
    }
}

/// A state for a model: guarded inputs by [`guarded`], the others by [`channel`] on their
/// design domain's scale.
fn state<M: Law>(rng: &mut Rng, domain: &[[f64; 2]]) -> [f64; 4] {
    let mut s = [0.0; 4];
    for (i, v) in s.iter_mut().enumerate() {
        let [lo, hi] = M::GUARD[i].map(|b| b.to_f64());
        *v = if lo.is_finite() {
            guarded(rng, lo, hi)
        } else {
            channel(rng, domain[i][1].abs().max(domain[i][0].abs()))
        };
    }
    s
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
    guard: &[[f64; 2]],
) -> Option<&'static str> {
    if let Some(dt) = dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Some("BadTimeStep");
        }
    }
    // The state in order: an input is checked for finiteness, then against its guard.
    for (v, [lo, hi]) in s.iter().zip(guard) {
        if !v.is_finite() {
            return Some("NonFiniteInput");
        }
        if !(*lo <= *v && *v <= *hi) {
            return Some("OutOfDomain");
        }
    }
    if !zeta.is_finite() {
        return Some("NonFiniteInput");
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
    names: &[&str],
    guard: &[[f64; 2]],
    v_max: Option<f64>,
) {
    let expected = expected_refusal(s, zeta, dt, guard);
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
                (StepError::NonFiniteInput { name, value }, Some("NonFiniteInput")) => {
                    assert!(!value.is_finite(), "{what}: {e}");
                    let named = match names.iter().position(|n| *n == name) {
                        Some(i) => s[i],
                        None if name == controller::names::ZETA => zeta,
                        None => panic!("{what}: NonFiniteInput of {name}"),
                    };
                    assert!(!named.is_finite(), "{what}: {e} but {name} = {named}");
                    tally.non_finite_input += 1;
                }
                (StepError::OutOfDomain { name, value, lo, hi }, Some("OutOfDomain")) => {
                    let i = names.iter().position(|n| *n == name).expect("a state input");
                    assert_eq!(value.to_bits(), s[i].to_bits());
                    assert_eq!([lo, hi], guard[i]);
                    assert!(!(lo <= value && value <= hi));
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

/// The guard of a model in f64.
fn guard64<M: Law>() -> Vec<[f64; 2]> {
    M::GUARD.iter().map(|g| g.map(|b| b.to_f64())).collect()
}

/// The design domain of every state input, from the model file.
fn domains(json: &[u8], names: &[&str]) -> Vec<[f64; 2]> {
    let m = idapbc_codegen::parse(json).unwrap();
    names
        .iter()
        .map(|n| m.inputs.iter().find(|i| i.name == *n).unwrap().domain)
        .collect()
}

fn hostile_states<M64, M32>(json: &[u8], seed: u64)
where
    M64: Law<T = f64, State = [f64; 4]>,
    M32: Law<T = f32, State = [f32; 4]>,
{
    let (p64, p32) = (M64::default_params(), M32::default_params());
    let dom = domains(json, M64::STATE);
    let (g64, g32) = (guard64::<M64>(), guard64::<M32>());
    let sat = Config {
        v_max: Some(12.0),
        dead_zone: None,
    };
    let tight = Config {
        v_max: Some(6.0),
        dead_zone: None,
    };
    let free = Config {
        v_max: None,
        dead_zone: None,
    };
    let sat32 = Config {
        v_max: Some(12.0f32),
        dead_zone: None,
    };
    let mut iida_sat = IIdaPbc::<M64>::new(&p64, sat).unwrap();
    let mut iida_free = IIdaPbc::<M64>::new(&p64, free).unwrap();
    let mut iida_tight = IIdaPbc::<M64>::new(&p64, tight).unwrap();
    let ida_sat = IdaPbc::<M64>::new(&p64, sat).unwrap();
    let ida_free = IdaPbc::<M64>::new(&p64, free).unwrap();
    let mut iida32 = IIdaPbc::<M32>::new(&p32, sat32).unwrap();

    let mut rng = Rng(seed);
    let mut tally = Tally::default();
    let mut per = [(); 6].map(|()| Tally::default());
    for _ in 0..CASES {
        let s = state::<M64>(&mut rng, &dom);
        let h = dt(&mut rng);
        if let Some(z) = zeta(&mut rng) {
            iida_sat.reset(z);
            iida_free.reset(z);
            iida_tight.reset(z);
            iida32.reset(z as f32);
        }
        for (k, (c, cfg)) in [
            (&mut iida_sat, sat),
            (&mut iida_free, free),
            (&mut iida_tight, tight),
        ]
        .into_iter()
        .enumerate()
        {
            let z0 = c.zeta();
            let r = c.step(&s, h);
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
                M64::STATE,
                &g64,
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
            ida_sat.step(&s),
            s,
            0.0,
            None,
            M64::STATE,
            &g64,
            sat.v_max,
        );
        check(
            &mut per[4],
            "IdaPbc<f64>",
            ida_free.step(&s),
            s,
            0.0,
            None,
            M64::STATE,
            &g64,
            free.v_max,
        );

        // The f32 twin, on the same state rounded to f32 (huge values become ±inf).
        let s32 = s.map(|v| v as f32);
        let z0 = iida32.zeta();
        let r = iida32.step(&s32, h as f32).map(step32);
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
            s32.map(f64::from),
            z0 as f64,
            Some(h as f32 as f64),
            M32::STATE,
            &g32,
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

/// The continuous-time interface (what the simulation calls) and the diagnostics.
fn hostile_eval<M: Law<T = f64, State = [f64; 4]>>(json: &[u8]) {
    let c = IIdaPbc::<M>::new(&M::default_params(), Config::default()).unwrap();
    let dom = domains(json, M::STATE);
    let mut rng = Rng(7);
    for _ in 0..50_000 {
        let s = state::<M>(&mut rng, &dom);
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

macro_rules! per_system {
    ($($name:ident),*) => {$(
        mod $name {
            use controller::systems::$name::{f32, f64, MODEL_JSON};

            #[test]
            fn a_million_hostile_states_give_a_bounded_finite_voltage_or_a_named_error() {
                super::hostile_states::<f64::Model, f32::Model>(MODEL_JSON, 0x1DA_9BC0_2026);
            }

            #[test]
            fn eval_and_diagnostics_of_hostile_states_are_errors_or_finite() {
                super::hostile_eval::<f64::Model>(MODEL_JSON);
            }
        }
    )*};
}

controller::with_systems!(per_system);
