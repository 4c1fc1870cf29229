//! The runtime against the compiled path, for every shipped system (`controller::with_systems!`):
//! the law against the generated code, the JSON plant against the hand-written one.

use controller::{Law, Raw};
use idapbc_rng::SplitMix64;
use idapbc_runtime::{Engine, Options, Runtime, RuntimeLaw, RuntimePlant};
use plant::PlantModel;

const STATES: usize = 10_000;

/// One shipped system: its name, its model file, its compiled law and its plant family.
struct System {
    name: &'static str,
    json: &'static [u8],
    law: fn(&Runtime, &Options) -> Deviation,
    family: plant::Family,
}

macro_rules! systems {
    ($($name:ident),*) => {
        vec![$(System {
            name: stringify!($name),
            json: controller::systems::$name::MODEL_JSON,
            law: law_deviation::<controller::systems::$name::f64::Model>,
            family: plant::systems::$name::FAMILY,
        }),*]
    };
}

fn systems() -> Vec<System> {
    controller::with_systems!(systems)
}

/// The largest relative deviation found, and where (the fields are read through `Debug`, in
/// the messages).
#[allow(dead_code)]
#[derive(Debug, Default, Clone, Copy)]
struct Deviation {
    rel: f64,
    at: [f64; 6],
    what: &'static str,
    runtime: f64,
    reference: f64,
}

impl Deviation {
    /// `|a − b| / max(|a|, |b|)` (0 when both are 0 or bitwise equal).
    fn see(&mut self, what: &'static str, a: f64, b: f64, at: [f64; 6]) {
        self.see_scaled(what, a, b, 0.0, at)
    }

    /// `|a − b| / max(|a|, |b|, scale)`: relative to `scale` where the result is smaller than
    /// the terms that cancel in it (the graph format's `scale` of a residual).
    fn see_scaled(&mut self, what: &'static str, a: f64, b: f64, scale: f64, at: [f64; 6]) {
        let rel = if a.to_bits() == b.to_bits() {
            0.0
        } else {
            (a - b).abs() / a.abs().max(b.abs()).max(scale)
        };
        // NaN compares false: a NaN deviation is recorded as infinite.
        let rel = if rel.is_nan() { f64::INFINITY } else { rel };
        if rel > self.rel {
            *self = Deviation {
                rel,
                at,
                what,
                runtime: a,
                reference: b,
            };
        }
    }
}

/// A uniform number in `[lo, hi]`.
fn uniform(r: &mut SplitMix64, [lo, hi]: [f64; 2]) -> f64 {
    lo + (hi - lo) * r.next_f64()
}

/// `n` states with ζ (the last entry), uniform over the model's domains.
fn states(rt: &Runtime, n: usize, seed: u64) -> Vec<[f64; 5]> {
    let m = rt.model();
    let iface = m.interface.as_ref().expect("roles");
    let mut domains: Vec<[f64; 2]> = iface.state().map(|i| m.input(i).domain).collect();
    domains.push(m.input(iface.zeta).domain);
    assert_eq!(domains.len(), 5, "the shipped systems are 2-DOF");
    let mut r = SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            let mut s = [0.0; 5];
            for (x, &d) in s.iter_mut().zip(&domains) {
                *x = uniform(&mut r, d);
            }
            s
        })
        .collect()
}

fn law_deviation<M: Law<T = f64>>(rt: &Runtime, _opts: &Options) -> Deviation {
    assert_eq!(rt.state(), M::STATE);
    assert_eq!(rt.guard(), M::GUARD);
    assert_eq!(rt.param_names(), M::PARAMS);
    let compiled = M::build(&M::default_params());
    let runtime = RuntimeLaw::build(&rt.default_params());
    assert_eq!(
        runtime.dv_dzeta().to_bits(),
        compiled.dv_dzeta().to_bits(),
        "dv_dzeta"
    );
    let mut dev = Deviation::default();
    for s in states(rt, STATES, 0x5EED) {
        let mut a = M::State::default();
        a.as_mut().copy_from_slice(&s[..4]);
        let want: Raw<f64> = compiled.step(&a, s[4]);
        let got = runtime.step(&s[..4], s[4]);
        for (what, x, y) in [
            ("v", got.v, want.v),
            ("zeta_dot", got.zeta_dot, want.zeta_dot),
            ("u1", got.u1, want.u1),
            ("H_d", got.h_d, want.h_d),
        ] {
            dev.see(what, x, y, [s[0], s[1], s[2], s[3], s[4], 0.0]);
        }
        // The swing-up: present in both or in neither, the same voltage and energy.
        match (compiled.swingup(&a), runtime.swingup(&s[..4])) {
            (Some(w), Some([v, e])) => {
                dev.see("swingup v", v, w.v, [s[0], s[1], s[2], s[3], s[4], 0.0]);
                dev.see("swingup E", e, w.e, [s[0], s[1], s[2], s[3], s[4], 0.0]);
            }
            (None, None) => {}
            (w, g) => panic!("the swing-up: compiled {w:?}, runtime {g:?}"),
        }
        let (want, got) = (compiled.diag(&a, s[4]), runtime.diag(&s[..4], s[4]));
        for (what, x, y) in [
            ("u_es", got.u_es, want.u_es),
            ("u_di", got.u_di, want.u_di),
            ("u_c", got.u_c, want.u_c),
            ("diag H_d", got.h_d, want.h_d),
            ("eps", got.eps, want.eps),
        ] {
            dev.see(what, x, y, [s[0], s[1], s[2], s[3], s[4], 0.0]);
        }
    }
    dev
}

/// Both engines: the native code (the default) and the interpreter it is checked against.
const ENGINES: [Engine; 2] = [Engine::Native, Engine::Interpreter];

#[test]
fn the_runtime_law_is_the_compiled_law_at_10000_states() {
    for sys in systems() {
        for engine in ENGINES {
            let opts = Options {
                engine,
                ..Options::default()
            };
            let rt = Runtime::from_json(sys.json, &opts).unwrap();
            #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
            assert_eq!(rt.is_native(), engine == Engine::Native, "{}", sys.name);
            let dev = (sys.law)(&rt, &opts);
            println!(
                "{} ({engine:?}): largest relative deviation {:e} ({dev:?})",
                sys.name, dev.rel
            );
            assert!(dev.rel <= 1e-14, "{} ({engine:?}): {dev:?}", sys.name);
        }
    }
}

/// The opt-in reciprocals are not exact: a unit or two in the last place per rewritten
/// division, which the law's cancellations amplify where v is small (2.5e-12 on the
/// cart-pole's v at 0.0034 V). Not the 1e-14 of the default: this bounds what the option
/// costs.
#[test]
fn with_reciprocals_the_runtime_law_stays_within_1e_10() {
    for sys in systems() {
        let opts = Options {
            reciprocals: true,
            ..Options::default()
        };
        let rt = Runtime::from_json(sys.json, &opts).unwrap();
        let dev = (sys.law)(&rt, &opts);
        println!(
            "{} (reciprocals): largest relative deviation {:e} ({dev:?})",
            sys.name, dev.rel
        );
        assert!(dev.rel <= 1e-10, "{}: {dev:?}", sys.name);
    }
}

/// The criterion is relative to the terms of `f + g v + g_dist d` that cancel: at the worst
/// states the acceleration is 10⁴ times smaller than its terms (furuta: f = 166, g v = −290,
/// g_dist d = 124 give 0.0112), and both plants are then off their exact value (mpmath, 60
/// digits, on the JSON's graph and on the hand-written equations, which agree to 20 digits)
/// by rounding alone: 2.0e-12 and 1.0e-12 of the result. Relative to the result the largest
/// deviation is printed too.
#[test]
fn the_json_plant_is_the_hand_written_plant_at_10000_states() {
    for sys in systems() {
        for engine in ENGINES {
            let opts = Options {
                engine,
                ..Options::default()
            };
            let rt = Runtime::from_json(sys.json, &opts).unwrap();
            let hand = (sys.family.build)(&plant::PlantSpec::default()).unwrap();
            // The JSON plant at the hand-written plant's physical parameters, by name.
            let mut p = rt.default_params();
            for (name, v) in hand.params() {
                assert!(
                    p.set(name, v),
                    "{}: {name} is not a parameter of the model",
                    sys.name
                );
            }
            let json = RuntimePlant::new(&p).unwrap();
            assert_eq!(json.state_names(), hand.state_names(), "{}", sys.name);
            let k = (json.voltage_to_d(), hand.voltage_to_d());
            assert!(
                (k.0 - k.1).abs() <= 1e-12 * k.1.abs(),
                "{}: voltage_to_d {k:?}",
                sys.name
            );
            let d_domain = {
                let m = rt.model();
                let iface = m.interface.as_ref().unwrap();
                m.input(iface.d.expect("a d input")).domain
            };
            // The rig's supply, as its model file declares it.
            let v_max = rt.model().rig.as_ref().expect("a shipped rig").supply;
            let mut r = SplitMix64::new(0xD1CE);
            let (mut dev, mut plain) = (Deviation::default(), Deviation::default());
            for s in states(&rt, STATES, 0xACCE1) {
                let (v, d) = (uniform(&mut r, [-v_max, v_max]), uniform(&mut r, d_domain));
                let x = [s[0], s[1], s[2], s[3]];
                let (a, b) = (json.accel(&x, v, d), hand.accel(&x, v, d));
                let (f, g, gd) = json.terms(&x);
                let at = [s[0], s[1], s[2], s[3], v, d];
                for (i, what) in ["q1_ddot", "q2_ddot"].into_iter().enumerate() {
                    let scale = f[i].abs() + (g[i] * v).abs() + (gd[i] * d).abs();
                    dev.see_scaled(what, a[i], b[i], scale, at);
                    plain.see(what, a[i], b[i], at);
                }
            }
            println!(
                "{} ({engine:?}): largest deviation relative to the terms {:e} ({dev:?}); to the result {:e} ({plain:?})",
                sys.name, dev.rel, plain.rel
            );
            assert!(dev.rel <= 1e-12, "{}: {dev:?}", sys.name);
        }
    }
}
