//! Every function of the checked-in f32 file against its f64 twin (the same JSON through the
//! same codegen, in f64: `controller::systems::uips::f64`), over the design domain of the JSON.
//! (`law_accuracy.rs` checks the law's outputs for every system; this checks every function of
//! the cart-pole's file.)
//!
//! Both are evaluated at the same points and with the same parameters: the inputs and the
//! parameters are rounded to f32 first and the f64 twin gets those values exactly, so the
//! figures measure the f32 arithmetic (and f32 libm) alone, not the rounding of the inputs.
//!
//! The error of an output entry at a point is `|y32 − y64| / s`, with the scale
//!
//! * for a residual (`role: residual`, outputs `residual` and `scale`): the f64 `scale` at
//!   that point, the sum of the magnitudes of the terms that cancel (docs/graph-format.md):
//!   exactly the design script's relative residual, now in f32;
//! * for every other output: `max(|y64|, FLOOR · typ)`, where `typ` is the median of `|y64|`
//!   of that entry over the points with the same θ (its typical magnitude there; the functions
//!   scale like powers of 1/cos θ, so one typical size for the whole domain would not do).
//!   Pure relative error where the value is not small; near a zero crossing (u_di at p = 0,
//!   the voltage where its terms balance, …) the relative error of any finite-precision
//!   evaluation is unbounded, since large terms cancel, so there the error is measured
//!   against 1 % of the entry's typical size instead.
//!
//! The sample: θ on a 61-point grid over [−1.5, 1.5] (both ends: where cos θ = 0.07 and
//! M_d⁻¹ ∝ 1/cos⁴θ is largest), times 300 Halton points over the domains of x, ẋ, θ̇, ζ (and d);
//! for the paper's parameters with CS2 gains and the rig's with EXP case 4 gains.

use std::collections::BTreeMap;

use controller::systems::uips::f64 as m64;
use idapbc_firmware::systems::uips as m32;

/// Relative floor of the scale, as a fraction of the entry's median magnitude.
const FLOOR: f64 = 1e-2;
/// The bound the test enforces on every entry of every function.
const BOUND: f64 = 1e-3;

/// Flattens an output into its entries, in row-major order.
trait Flat {
    fn flat(&self, out: &mut Vec<f64>);
}
impl Flat for f32 {
    fn flat(&self, out: &mut Vec<f64>) {
        out.push(f64::from(*self));
    }
}
impl Flat for f64 {
    fn flat(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
}
impl<T: Flat, const N: usize> Flat for [T; N] {
    fn flat(&self, out: &mut Vec<f64>) {
        self.iter().for_each(|v| v.flat(out));
    }
}
macro_rules! flat_struct {
    ($name:ident: $($field:ident),+) => {
        impl Flat for m32::$name {
            fn flat(&self, out: &mut Vec<f64>) {
                $(self.$field.flat(out);)+
            }
        }
        impl Flat for m64::$name {
            fn flat(&self, out: &mut Vec<f64>) {
                $(self.$field.flat(out);)+
            }
        }
    };
}
flat_struct!(iida_stepOut: v, zeta_dot, u1, H_d);
flat_struct!(iida_diagOut: u_es, u_di, u_c, H_d, eps);
flat_struct!(swingupOut: v, a, E, E_star, E_hang);
flat_struct!(predictionsOut: x_ida, x_iida, zeta_star, u_star, v_star);
flat_struct!(plantOut: f, g, g_dist);
flat_struct!(res_kineticOut: residual, scale);
flat_struct!(res_potentialOut: residual, scale);
flat_struct!(res_inertiaOut: residual, scale);
flat_struct!(res_matchingOut: residual, scale);
flat_struct!(res_closed_loopOut: residual, scale);
flat_struct!(res_closed_loop_iidaOut: residual, scale);
flat_struct!(equilibrium_checkOut: grad, hessian);
flat_struct!(R_dOut: damping_gain, G, friction, G_perp_D);

/// A sample point: (x, θ, ẋ, θ̇, ζ, d), f32 values.
type Point = [f32; 6];

/// Every function, by JSON name, with its outputs flattened at `p`, in (f32, f64).
fn evaluate(a: &m32::Model, b: &m64::Model, p: &Point) -> Vec<(&'static str, Vec<f64>, Vec<f64>)> {
    let [x, th, xd, thd, z, d] = *p;
    let [x6, th6, xd6, thd6, z6, d6] = p.map(f64::from);
    let mut rows = Vec::with_capacity(26);
    macro_rules! f {
        ($name:ident ( $($a:ident),* ; $($b:ident),* )) => {{
            let (mut u, mut v) = (Vec::new(), Vec::new());
            a.$name($($a),*).flat(&mut u);
            b.$name($($b),*).flat(&mut v);
            rows.push((stringify!($name), u, v));
        }};
    }
    f!(f1(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(g1(x, th; x6, th6));
    f!(f2(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(g2(x, th; x6, th6));
    f!(plant(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(g_d(x, th; x6, th6));
    f!(M(x, th; x6, th6));
    f!(V(x, th; x6, th6));
    f!(G(x, th; x6, th6));
    f!(G_perp(x, th; x6, th6));
    f!(D(x, th; x6, th6));
    f!(M_d(x, th; x6, th6));
    f!(M_d_inv(x, th; x6, th6));
    f!(V_d(x, th; x6, th6));
    f!(H_d(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(grad_H_d(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(J2(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(u_es(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(u_di(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(u_c(x, th, xd, thd, z; x6, th6, xd6, thd6, z6));
    f!(zeta_dot(x, th, xd, thd, z; x6, th6, xd6, thd6, z6));
    f!(u1(x, th, xd, thd, z; x6, th6, xd6, thd6, z6));
    f!(voltage(x, th, xd, thd, z; x6, th6, xd6, thd6, z6));
    f!(iida_step(x, th, xd, thd, z; x6, th6, xd6, thd6, z6));
    f!(iida_diag(x, th, xd, thd, z; x6, th6, xd6, thd6, z6));
    f!(swingup(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(dv_dzeta(;));
    f!(predictions(d; d6));
    f!(res_kinetic(x, th; x6, th6));
    f!(res_potential(x, th; x6, th6));
    f!(res_inertia(x, th; x6, th6));
    f!(res_matching(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(res_closed_loop(x, th, xd, thd; x6, th6, xd6, thd6));
    f!(res_closed_loop_iida(x, th, xd, thd, z; x6, th6, xd6, thd6, z6));
    f!(equilibrium_check(;));
    f!(R_d(x, th; x6, th6));
    rows
}

/// The radical inverse of `i` in base `b` (Halton), in [0, 1).
fn halton(mut i: u64, b: u64) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// The model as parsed by codegen: input domains, function names and roles.
fn json_model() -> idapbc_codegen::Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../controller/model/uips.json");
    idapbc_codegen::parse(&std::fs::read(path).expect("uips.json")).expect("parses")
}

/// θ on a grid over its domain, the other inputs on Halton points over theirs (the JSON's).
fn points(model: &idapbc_codegen::Model) -> Vec<Point> {
    let names = ["x", "theta", "x_dot", "theta_dot", "zeta", "d"];
    let dom: Vec<(f64, f64)> = names
        .iter()
        .map(|n| {
            let d = model
                .inputs
                .iter()
                .find(|i| i.name == *n)
                .expect("input")
                .domain;
            (d[0], d[1])
        })
        .collect();
    let lerp = |(lo, hi): (f64, f64), u: f64| (lo + (hi - lo) * u) as f32;
    let mut pts = Vec::new();
    for i in 0..=60 {
        let th = lerp(dom[1], f64::from(i) / 60.0);
        for k in 1..=PER_THETA as u64 {
            pts.push([
                lerp(dom[0], halton(k, 2)),
                th,
                lerp(dom[2], halton(k, 3)),
                lerp(dom[3], halton(k, 5)),
                lerp(dom[4], halton(k, 7)),
                lerp(dom[5], halton(k, 11)),
            ]);
        }
    }
    pts
}

/// One output entry of one function: its samples `(y32, y64, residual scale)`.
type Samples = Vec<(f64, f64, Option<f64>)>;

/// The figures of one function (its worst entry).
#[derive(Default, Clone, Copy)]
struct Figures {
    /// max |y32 − y64| / max(|y64|, FLOOR · typ), or / scale for a residual.
    rel: f64,
    /// max |y32 − y64|, in the output's own unit.
    abs: f64,
}

/// Samples per θ value (θ-major order, see [`points`]).
const PER_THETA: usize = 300;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn figures(s: &Samples) -> Figures {
    let mut f = Figures::default();
    for slice in s.chunks(PER_THETA) {
        // The entry's typical magnitude at this θ: the functions scale like powers of
        // 1/cos θ, so a typical size over the whole domain would be too small near ±1.5 and
        // too large near 0.
        let typ = median(slice.iter().map(|&(_, y, _)| y.abs()).collect());
        for &(y32, y64, scale) in slice {
            let err = (y32 - y64).abs();
            let den = scale.unwrap_or_else(|| y64.abs().max(FLOOR * typ));
            if den == 0.0 {
                // A structural zero (an entry with no terms at this point).
                assert_eq!(y32, y64, "exact zero expected");
                continue;
            }
            f.rel = f.rel.max(err / den);
            f.abs = f.abs.max(err);
        }
    }
    f
}

#[test]
fn every_f32_function_matches_its_f64_twin_over_the_domain() {
    let model = json_model();
    let residuals: Vec<&str> = model
        .functions
        .iter()
        .filter(|f| f.role == idapbc_codegen::ir::Role::Residual)
        .map(|f| f.name.as_str())
        .collect();
    let sets: [(&str, m32::Params); 2] = [
        (
            "paper parameters, CS2 case 5 gains (the JSON defaults)",
            m32::Params::DEFAULT,
        ),
        (
            "rig parameters, EXP case 4 gains",
            m32::Params {
                M: 0.1293,
                J: 3.8704e-5,
                kt: 0.065,
                R: 0.7878,
                k: 10.0,
                P: 10.0,
                c1: 0.1,
                c2: 0.2,
                c3: 0.2,
                ..m32::Params::DEFAULT
            },
        ),
    ];
    let pts = points(&model);
    // Every function of the JSON is covered, and nothing else.
    let covered: Vec<&str> = evaluate(&m32::Model::default(), &m64::Model::default(), &pts[0])
        .iter()
        .map(|r| r.0)
        .collect();
    let declared: Vec<&str> = model.functions.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        covered, declared,
        "tests/accuracy.rs must evaluate every JSON function"
    );

    let mut worst = (0.0f64, "", "");
    for (label, p32) in sets {
        let a = m32::Model::new(&p32);
        let b = m64::Model::new(&m64::Params::from_array(p32.to_array().map(f64::from)));
        let mut samples: BTreeMap<(&'static str, usize), Samples> = BTreeMap::new();
        for p in &pts {
            for (name, u, v) in evaluate(&a, &b, p) {
                assert_eq!(u.len(), v.len(), "{name}");
                let half = u.len() / 2;
                let residual = residuals.contains(&name);
                for (j, (&y32, &y64)) in u.iter().zip(&v).enumerate() {
                    assert!(
                        y32.is_finite() && y64.is_finite(),
                        "{name}[{j}] at {p:?}: {y32} vs {y64}"
                    );
                    let scale = (residual && j < half).then(|| v[j + half]);
                    samples
                        .entry((name, j))
                        .or_default()
                        .push((y32, y64, scale));
                }
            }
        }
        // What a firmware engineer sees: the voltage error where the command is within the
        // rig's ±12 V.
        let v_err = samples[&("voltage", 0)]
            .iter()
            .filter(|s| s.1.abs() <= 12.0)
            .map(|s| (s.0 - s.1).abs())
            .fold(0.0, f64::max);
        assert!(v_err < 1e-2, "voltage error {v_err} V within ±12 V");
        let mut per_fn: BTreeMap<&str, Figures> = BTreeMap::new();
        for ((name, _), s) in &samples {
            let f = figures(s);
            let e = per_fn.entry(name).or_default();
            e.rel = e.rel.max(f.rel);
            e.abs = e.abs.max(f.abs);
        }
        println!("{label}, {} points:", pts.len());
        println!("  {:18} {:>10} {:>10}", "function", "rel", "abs");
        for name in &declared {
            let f = per_fn[name];
            println!("  {name:18} {:>10.2e} {:>10.2e}", f.rel, f.abs);
            if f.rel > worst.0 {
                worst = (f.rel, name, label);
            }
        }
        println!("  voltage error where |v| <= 12 V: {:.2e} V", v_err);
    }
    println!(
        "max relative error over every function, entry, point and parameter set: {:.2e} ({} with the {}; bound {BOUND:e})",
        worst.0, worst.1, worst.2
    );
    assert!(
        worst.0 < BOUND,
        "f32 relative error {:e} of {} above {BOUND:e}",
        worst.0,
        worst.1
    );
}
