//! The controllers' contract, on the cart-pole: validation by name, the domain guard (the
//! model's certified domain), no NaN voltage, saturation with anti-windup, and the f32 twin.

use controller::systems::uips::{f32 as m32, f64 as m64};
use controller::{params_by_name, Config, IIdaPbc, Law, ParamError, StepError};

use m64::Params;

mod c64 {
    pub type IIdaPbc = controller::IIdaPbc<super::m64::Model>;
    pub type IdaPbc = controller::IdaPbc<super::m64::Model>;
}

fn state(x: f64, th: f64, xd: f64, thd: f64) -> [f64; 4] {
    [x, th, xd, thd]
}

#[test]
fn each_rule_is_refused_by_the_parameters_name() {
    type Spoil = fn(&mut Params);
    let cases: [(&str, Spoil); 9] = [
        ("k", |p| p.k = 0.0),
        ("k", |p| p.k = -1.0),
        ("P", |p| p.P = 0.0),
        ("K_v", |p| p.K_v = -0.1),
        ("K_v_hat", |p| p.K_v_hat = f64::NAN),
        ("c1", |p| p.c1 = -1e-9),
        ("c3", |p| p.c3 = f64::INFINITY),
        ("l", |p| p.l = 0.0),
        ("m", |p| p.m = -0.04),
    ];
    for (name, spoil) in cases {
        let mut p = Params::DEFAULT;
        spoil(&mut p);
        let e = c64::IIdaPbc::new(&p, Config::default()).unwrap_err();
        assert_eq!(e.name, name, "{e}");
        assert!(e.to_string().contains(name));
    }
}

#[test]
fn plain_ida_pbc_ignores_the_integral_gains() {
    // c1 < 0 would be refused by iIDA-PBC; plain IDA-PBC sets c1 = c2 = c3 = 0 itself.
    let p = Params {
        c1: 0.7,
        c2: 0.3,
        c3: 2.0,
        ..Params::DEFAULT
    };
    let ida = c64::IdaPbc::new(&p, Config::default()).unwrap();
    let zero = Params {
        c1: 0.0,
        c2: 0.0,
        c3: 0.0,
        ..p
    };
    let iida = c64::IIdaPbc::new(&zero, Config::default()).unwrap();
    let s = state(0.1, 0.3, -0.2, 0.5);
    assert_eq!(ida.eval(&s).unwrap().v, iida.eval(&s, 0.0).unwrap().v);
}

#[test]
fn config_is_validated() {
    for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let bad = Config {
            v_max: Some(v),
            dead_zone: None,
        };
        assert_eq!(
            c64::IIdaPbc::new(&Params::DEFAULT, bad).unwrap_err().name,
            "v_max"
        );
    }
}

#[test]
fn parameters_by_name_are_checked_against_the_models_names() {
    let p = params_by_name::<m64::Model>([("k", 2.0), ("c1", 0.5)]).unwrap();
    assert_eq!((p.k, p.c1, p.P), (2.0, 0.5, Params::DEFAULT.P));
    assert_eq!(
        params_by_name::<m64::Model>([("kk", 2.0)]).unwrap_err(),
        "kk"
    );
    assert_eq!(m64::Model::PARAMS, Params::NAMES);
    assert_eq!(<m64::Model as Law>::param(&p, "k"), Some(2.0));
    assert_eq!(<m64::Model as Law>::param(&p, "nope"), None);
    assert_eq!(m64::Model::STATE, ["x", "theta", "x_dot", "theta_dot"]);
}

#[test]
fn out_of_domain_and_non_finite_inputs_are_errors_and_change_nothing() {
    let mut c = c64::IIdaPbc::new(
        &Params::DEFAULT,
        Config {
            v_max: None,
            dead_zone: None,
        },
    )
    .unwrap();
    c.step(&state(0.1, 0.3, 0.0, 0.0), 1e-3).unwrap();
    let zeta = c.zeta();
    // The guard is the certified domain |θ| ≤ 1.5 of the model file, edges included.
    assert_eq!(m64::Model::GUARD[1], [-1.5, 1.5]);
    assert!(c.eval(&state(0.0, 1.5, 0.0, 0.0), 0.0).is_ok());
    let e = c.step(&state(0.0, 1.5000001, 0.0, 0.0), 1e-3).unwrap_err();
    assert!(
        matches!(e, StepError::OutOfDomain { name: "theta", value, lo, hi } if value == 1.5000001 && lo == -1.5 && hi == 1.5)
    );
    assert!(e.to_string().contains("domain"));
    // x is not guarded: the law is defined for any cart position.
    assert!(c.eval(&state(25.0, 0.1, 0.0, 0.0), 0.0).is_ok());
    let e = c.step(&state(0.0, -2.0, 0.0, 0.0), 1e-3).unwrap_err();
    assert!(matches!(e, StepError::OutOfDomain { .. }));
    let e = c.step(&state(0.0, f64::NAN, 0.0, 0.0), 1e-3).unwrap_err();
    assert!(matches!(e, StepError::NonFiniteInput { name: "theta", .. }));
    let e = c
        .step(&state(0.0, 0.1, f64::INFINITY, 0.0), 1e-3)
        .unwrap_err();
    assert!(matches!(e, StepError::NonFiniteInput { name: "x_dot", .. }));
    let e = c.step(&state(0.0, 0.1, 0.0, 0.0), 0.0).unwrap_err();
    assert!(matches!(e, StepError::BadTimeStep { .. }));
    let e = c.step(&state(0.0, 0.1, 0.0, 0.0), f64::NAN).unwrap_err();
    assert!(matches!(e, StepError::BadTimeStep { .. }));
    assert_eq!(c.zeta(), zeta, "a failed step must not move zeta");
}

#[test]
fn huge_momenta_give_an_error_or_a_finite_voltage_never_nan() {
    let c = c64::IIdaPbc::new(&Params::DEFAULT, Config::default()).unwrap();
    for big in [1e10, 1e100, 1e200, 1e300, f64::MAX] {
        for th in [-1.49, -0.3, 0.0, 0.7, 1.49] {
            match c.eval(&state(big, th, -big, big), big) {
                Ok(o) => assert!(o.v.is_finite() && o.zeta_dot.is_finite()),
                Err(e) => assert!(matches!(e, StepError::NonFiniteOutput { .. }), "{e}"),
            }
        }
    }
}

#[test]
fn saturation_clamps_and_anti_windup_holds_zeta() {
    let p = Params::DEFAULT;
    let cfg = Config {
        v_max: Some(1.0),
        dead_zone: None,
    };
    let mut c = c64::IIdaPbc::new(&p, cfg).unwrap();
    let free = c64::IIdaPbc::new(&p, Config::default()).unwrap();
    assert!(c.dv_dzeta() > 0.0);
    // A state far from the origin saturates the voltage.
    let s = state(0.5, 0.4, 0.3, 0.2);
    let raw = free.eval(&s, 0.0).unwrap();
    assert!(
        raw.v.abs() > 1.0,
        "the test state must saturate, v = {}",
        raw.v
    );
    let step = c.step(&s, 1e-3).unwrap();
    assert!(step.saturated);
    assert_eq!(step.v, raw.v.signum());
    assert_eq!(step.v_unsaturated, raw.v);
    // ζ moves only if its motion pulls v back inside the limits.
    let winds_up = (raw.v > 0.0) == (c.dv_dzeta() * raw.zeta_dot > 0.0);
    if winds_up {
        assert_eq!(c.zeta(), 0.0);
    } else {
        assert_eq!(c.zeta(), 1e-3 * raw.zeta_dot);
    }
    // Unsaturated: forward Euler, ζ_{k+1} = ζ_k + dt ζ̇_k.
    let mut c = c64::IIdaPbc::new(&p, Config::default()).unwrap();
    let s = state(0.01, 0.02, 0.0, 0.0);
    let o = c.eval(&s, 0.0).unwrap();
    let step = c.step(&s, 2e-3).unwrap();
    assert!(!step.saturated);
    assert_eq!(step.zeta, 0.0);
    assert_eq!(c.zeta(), 2e-3 * o.zeta_dot);
}

#[test]
fn anti_windup_holds_zeta_when_it_would_push_further() {
    // Find states on both sides; at least one winding case must occur and hold ζ.
    let p = Params::DEFAULT;
    let mut held = 0;
    for i in 0..200 {
        let th = -1.0 + i as f64 * 0.01;
        let s = state(0.3, th, 0.5, -1.0);
        let mut c = c64::IIdaPbc::new(
            &p,
            Config {
                v_max: Some(0.5),
                dead_zone: None,
            },
        )
        .unwrap();
        let o = c.eval(&s, 0.0).unwrap();
        let step = c.step(&s, 1e-3).unwrap();
        if step.saturated && (o.v > 0.0) == (c.dv_dzeta() * o.zeta_dot > 0.0) {
            assert_eq!(c.zeta(), 0.0);
            held += 1;
        }
    }
    assert!(held > 0, "no winding state found");
}

#[test]
fn diagnostics_add_up_to_u1() {
    let p = Params::DEFAULT;
    let c = c64::IIdaPbc::new(&p, Config::default()).unwrap();
    let s = state(0.1, 0.3, 0.2, -0.4);
    let d = c.diagnostics(&s).unwrap();
    let o = c.eval(&s, 0.0).unwrap();
    assert!(
        (d.u_es + d.u_di + d.u_c - o.u1).abs()
            <= 1e-12 * (d.u_es.abs() + d.u_di.abs() + d.u_c.abs())
    );
    assert_eq!(d.h_d, o.h_d);
}

#[test]
fn f32_twin_follows_f64() {
    let c = c64::IIdaPbc::new(&Params::DEFAULT, Config::default()).unwrap();
    let c32 = IIdaPbc::<m32::Model>::new(&m32::Params::DEFAULT, Config::default()).unwrap();
    let o = c.eval(&state(0.1, 0.3, 0.2, -0.4), 0.5).unwrap();
    let o32 = c32.eval(&[0.1f32, 0.3, 0.2, -0.4], 0.5).unwrap();
    assert!(
        ((o32.v as f64) - o.v).abs() <= 1e-4 * o.v.abs(),
        "{} vs {}",
        o32.v,
        o.v
    );
}

#[test]
fn param_error_displays_name_value_and_rule() {
    let e = ParamError {
        name: "k",
        value: -1.0,
        requirement: "finite and > 0",
    };
    assert_eq!(e.to_string(), "parameter `k` = -1 must be finite and > 0");
}

fn with_dead_zone(v_max: Option<f64>, v_dz: f64, band: f64) -> Config<f64> {
    Config {
        v_max,
        dead_zone: Some(controller::DeadZone {
            v_dz,
            band,
            centre: controller::Centre::Zero,
        }),
    }
}

#[test]
fn dead_zone_compensation_is_continuous_increasing_and_past_the_band() {
    let dz = controller::DeadZone::<f64> {
        v_dz: 2.0,
        band: 0.1,
        centre: controller::Centre::Zero,
    };
    // Outside the ramp: v + sign(v) v_dz.
    for v in [0.1, 0.5, 3.0, 11.0, -0.1, -0.7, -9.0] {
        assert_eq!(dz.apply(v, 0.0), v + v.signum() * 2.0, "at {v}");
    }
    // Inside: v (1 + v_dz/band); continuous and increasing with slope ≤ 1 + v_dz/band.
    assert_eq!(dz.apply(0.0, 0.0), 0.0);
    assert!((dz.apply(0.05, 0.0) - 0.05 * 21.0).abs() < 1e-12);
    let slope = 1.0 + 2.0 / 0.1;
    let mut prev = dz.apply(-1.0, 0.0);
    for i in 1..=20_000 {
        let v = -1.0 + 1e-4 * f64::from(i);
        let c = dz.apply(v, 0.0);
        assert!(c > prev, "not increasing at {v}");
        assert!(c - prev <= slope * 1e-4 * (1.0 + 1e-9), "jump at {v}");
        prev = c;
    }
    // The compensated law: every voltage shifted the same way, also in eval.
    let free = c64::IIdaPbc::new(&Params::DEFAULT, Config::default()).unwrap();
    let comp = c64::IIdaPbc::new(&Params::DEFAULT, with_dead_zone(None, 2.0, 0.1)).unwrap();
    let s = state(0.05, 0.1, 0.0, 0.0);
    let (a, b) = (free.eval(&s, 0.3).unwrap(), comp.eval(&s, 0.3).unwrap());
    assert_eq!(b.v, dz.apply(a.v, 0.0));
    assert_eq!((b.u1, b.zeta_dot), (a.u1, a.zeta_dot));
}

#[test]
fn dead_zone_settings_are_refused_by_name() {
    for (cfg, name) in [
        (with_dead_zone(None, -1.0, 0.1), "v_dz"),
        (with_dead_zone(None, f64::NAN, 0.1), "v_dz"),
        (with_dead_zone(None, 2.0, 0.0), "band"),
        (with_dead_zone(None, 2.0, f64::INFINITY), "band"),
        (with_dead_zone(Some(2.0), 2.0, 0.1), "v_dz"),
    ] {
        let e = c64::IIdaPbc::new(&Params::DEFAULT, cfg).unwrap_err();
        assert_eq!(e.name, name, "{e}");
    }
}

#[test]
fn anti_windup_with_the_compensation_reads_the_compensated_voltage() {
    // A law voltage below v_max whose compensated voltage is above it: saturated, and ζ is
    // held exactly when ζ̇ pushes the voltage further out.
    let p = Params::DEFAULT;
    let free = c64::IIdaPbc::new(&p, Config::default()).unwrap();
    let (mut held, mut moved) = (0, 0);
    for i in 0..400 {
        let th = -0.6 + 0.003 * f64::from(i);
        for xd in [-0.5, 0.5] {
            let s = state(0.2, th, xd, -0.5);
            let raw = free.eval(&s, 0.0).unwrap();
            let v_max = raw.v.abs() + 1.0; // the law is inside; law + 2 V is outside
            if raw.v.abs() < 1.1 {
                continue;
            }
            let mut c = c64::IIdaPbc::new(&p, with_dead_zone(Some(v_max), 2.0, 0.1)).unwrap();
            let step = c.step(&s, 1e-3).unwrap();
            assert!(step.saturated, "at θ = {th}");
            assert_eq!(step.v, v_max * raw.v.signum());
            assert_eq!(step.v_unsaturated, raw.v + 2.0 * raw.v.signum());
            let outward = (raw.v > 0.0) == (c.dv_dzeta() * raw.zeta_dot > 0.0);
            if outward {
                assert_eq!(c.zeta(), 0.0, "wound up at θ = {th}");
                held += 1;
            } else {
                assert_eq!(c.zeta(), 1e-3 * raw.zeta_dot);
                moved += 1;
            }
        }
    }
    assert!(held > 0 && moved > 0, "held {held}, moved {moved}");
}

#[test]
fn the_integral_centre_sits_on_the_offset_estimate_and_keeps_dv_dzeta() {
    let p = Params::DEFAULT;
    let dz = controller::DeadZone {
        v_dz: 2.0,
        band: 0.1,
        centre: controller::Centre::Integral,
    };
    let cfg = Config {
        v_max: None,
        dead_zone: Some(dz),
    };
    let free = c64::IIdaPbc::new(&p, Config::default()).unwrap();
    let comp = c64::IIdaPbc::new(&p, cfg).unwrap();
    let k = free.dv_dzeta();
    let mut inside = 0;
    for i in 0..200 {
        let s = state(
            0.01 * f64::from(i % 7),
            0.002 * f64::from(i) - 0.2,
            0.1,
            -0.1,
        );
        let zeta = 0.05 * f64::from(i) - 5.0;
        let v = free.eval(&s, zeta).unwrap().v;
        let vc = comp.eval(&s, zeta).unwrap().v;
        // v + v_dz sat((v − (∂v/∂ζ) ζ)/band).
        assert_eq!(vc, dz.apply(v, k * zeta));
        inside += usize::from((v - k * zeta).abs() < 0.1);
        // ∂v_c/∂ζ = ∂v/∂ζ: the centre moves with ζ exactly as v does.
        let h = 1e-3;
        let dvc = comp.eval(&s, zeta + h).unwrap().v - vc;
        assert!(
            (dvc - k * h).abs() <= 1e-9 * (1.0 + vc.abs()),
            "{dvc} vs {}",
            k * h
        );
    }
    assert!(inside > 0, "no state inside the ramp");
    // With ζ = 0 it is the zero-centred compensation.
    let s = state(0.0, 0.01, 0.0, 0.0);
    let v = free.eval(&s, 0.0).unwrap().v;
    assert_eq!(comp.eval(&s, 0.0).unwrap().v, dz.apply(v, 0.0));
}
