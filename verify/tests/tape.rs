//! The interval evaluation of whole graphs against codegen's f64 interpreter: on random boxes
//! of every function of every shipped model, the value at points of the box lies in the
//! box's enclosure (plain and centered), and finite differences of the value lie in the
//! gradient's enclosure. (The operations' own soundness is checked against exact and mpmath
//! oracles by verify/oracle/enclosures.py.)

use idapbc_codegen::ir::{Function, Model};
use idapbc_verify::interval::Interval;
use idapbc_verify::tape::{center_box, Slot, Tape};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn models() -> Vec<(String, Model)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../controller/model");
    let mut v: Vec<(String, Model)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| {
            let m = idapbc_codegen::parse(&std::fs::read(&p).unwrap()).unwrap();
            (p.file_stem().unwrap().to_string_lossy().into_owned(), m)
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

/// A slack for the f64 interpreter's own rounding.
fn slack(x: Interval) -> f64 {
    1e-9 * x.mag().min(f64::MAX) + 1e-200
}

fn within(v: f64, x: Interval) -> bool {
    x.lo - slack(x) <= v && v <= x.hi + slack(x)
}

fn check_function<const N: usize>(name: &str, m: &Model, f: &Function, rng: &mut Rng) -> usize {
    let p = m.default_params();
    let t = Tape::new(m, f, &p).unwrap();
    let dom: Vec<[f64; 2]> = f.inputs.iter().map(|&i| m.input(i).domain).collect();
    let mut checked = 0;
    for _ in 0..12 {
        // A box of relative width 10⁻³…10⁻¹ somewhere in the domain.
        let rel = 10f64.powf(-3.0 + 2.0 * rng.next());
        let b: Vec<Interval> = dom
            .iter()
            .map(|d| {
                let w = (d[1] - d[0]) * rel;
                let lo = d[0] + (d[1] - d[0] - w) * rng.next();
                Interval::new(lo, lo + w)
            })
            .collect();
        let c: Vec<f64> = b.iter().map(|x| x.mid()).collect();
        let (mut plain, mut at_c, mut cent) = (
            Vec::<Slot<N>>::new(),
            Vec::<Slot<N>>::new(),
            Vec::<Slot<N>>::new(),
        );
        t.eval::<N>(&b, &mut plain);
        t.eval::<N>(&center_box(&b, &c, N), &mut at_c);
        t.eval_centered::<N>(&b, &c, &at_c, &mut cent);
        for _ in 0..8 {
            let x: Vec<f64> = b
                .iter()
                .map(|i| i.lo + (i.hi - i.lo) * rng.next())
                .collect();
            let Ok(out) = idapbc_codegen::interp::eval(f, &x, &p) else {
                continue;
            };
            for (o, vals) in f.outputs.iter().zip(&out) {
                for (id, &v) in o.nodes.iter().zip(vals) {
                    for s in [&plain[id.index()], &cent[id.index()]] {
                        if s.ok {
                            assert!(
                                v.is_finite(),
                                "{name}.{}: defined on the box, {v} at {x:?}",
                                f.name
                            );
                            assert!(
                                within(v, s.j.v),
                                "{name}.{}.{}: {v} at {x:?} outside {:?} of {b:?}",
                                f.name,
                                o.name,
                                s.j.v
                            );
                            checked += 1;
                        }
                    }
                    // The gradient: a central difference inside the box.
                    let s = &cent[id.index()];
                    if s.ok && s.smooth {
                        for k in 0..N {
                            let h = 1e-6 * (b[k].hi - b[k].lo);
                            let (mut xp, mut xm) = (x.clone(), x.clone());
                            xp[k] = (x[k] + h).min(b[k].hi);
                            xm[k] = (x[k] - h).max(b[k].lo);
                            let (Ok(yp), Ok(ym)) = (
                                idapbc_codegen::interp::eval(f, &xp, &p),
                                idapbc_codegen::interp::eval(f, &xm, &p),
                            ) else {
                                continue;
                            };
                            let oi = f.outputs.iter().position(|q| q.name == o.name).unwrap();
                            let j = o.nodes.iter().position(|q| q == id).unwrap();
                            let fd = (yp[oi][j] - ym[oi][j]) / (xp[k] - xm[k]);
                            let g = s.j.g[k];
                            // The difference quotient's own error: rounding of the values over h,
                            // and the curvature over h.
                            let err = 1e-8 * (v.abs() + 1.0) / (xp[k] - xm[k])
                                + s.j.h[k][k].mag().min(1e300) * (xp[k] - xm[k]);
                            assert!(
                                g.lo - err - slack(g) <= fd && fd <= g.hi + err + slack(g),
                                "{name}.{}.{} ∂/∂x{k}: {fd} outside {g:?} at {x:?}",
                                f.name,
                                o.name
                            );
                        }
                    }
                }
            }
        }
    }
    checked
}

#[test]
fn every_function_of_every_shipped_model_is_enclosed_on_random_boxes() {
    let mut rng = Rng(7);
    let mut checked = 0;
    for (name, m) in models() {
        for f in &m.functions {
            checked += match f.inputs.len() {
                0 => check_function::<0>(&name, &m, f, &mut rng),
                1 => check_function::<1>(&name, &m, f, &mut rng),
                2 => check_function::<2>(&name, &m, f, &mut rng),
                3 => check_function::<3>(&name, &m, f, &mut rng),
                4 => check_function::<4>(&name, &m, f, &mut rng),
                _ => check_function::<5>(&name, &m, f, &mut rng),
            };
        }
    }
    assert!(checked > 10_000, "{checked} values checked");
}

/// A hand-made model of every op of the extended vocabulary: x in [−0.9, 0.9], y in [0.5, 3];
/// its outputs asinh x, acosh(1 + y), atanh x, log1p x, expm1 x, erf x, hypot(x, y) and
/// asinh(x y) + hypot(x, y)² (a V_d-like composition).
const VOCAB: &str = r#"{
  "format": "idapbc-graph", "version": 2, "model": "vocab", "options": {},
  "spec": "verify/tests/tape.rs (hand-written)",
  "generator": {"name": "hand", "version": "0.0.0", "casadi": "none",
    "script_sha256": "0000000000000000000000000000000000000000000000000000000000000000"},
  "inputs": [
    {"name": "x", "unit": "1", "doc": "x", "domain": [-0.9, 0.9]},
    {"name": "y", "unit": "1", "doc": "y", "domain": [0.5, 3.0]}
  ],
  "parameters": [{"name": "k", "unit": "1", "doc": "k", "default": 1.0, "kind": "gain"}],
  "functions": [{
    "name": "vocab", "doc": "the extended vocabulary", "equation": "(none)", "role": "check",
    "inputs": ["x", "y"],
    "outputs": [{"name": "f", "shape": [8, 1], "nodes": [3, 5, 6, 7, 8, 9, 10, 15]}],
    "nodes": [
      {"op": "input", "name": "x"},
      {"op": "input", "name": "y"},
      {"op": "param", "name": "k"},
      {"op": "asinh", "args": [0]},
      {"op": "add", "args": [2, 1]},
      {"op": "acosh", "args": [4]},
      {"op": "atanh", "args": [0]},
      {"op": "log1p", "args": [0]},
      {"op": "expm1", "args": [0]},
      {"op": "erf", "args": [0]},
      {"op": "hypot", "args": [0, 1]},
      {"op": "mul", "args": [0, 1]},
      {"op": "asinh", "args": [11]},
      {"op": "sq", "args": [10]},
      {"op": "mul", "args": [2, 13]},
      {"op": "add", "args": [12, 14]}
    ]
  }]
}"#;

#[test]
fn the_extended_vocabulary_is_enclosed_and_its_domains_are_checked() {
    let m = idapbc_codegen::parse(VOCAB.as_bytes()).unwrap();
    let f = &m.functions[0];
    let mut rng = Rng(11);
    let mut checked = 0;
    for _ in 0..20 {
        checked += check_function::<2>("vocab", &m, f, &mut rng);
    }
    assert!(checked > 10_000, "{checked} values checked");
    // Outside the domains: acosh(1 + y) for y < 0, atanh and log1p for x ≤ −1, hypot at the
    // origin (defined, not smooth).
    let t = Tape::new(&m, f, &[1.0]).unwrap();
    let mut s = Vec::<Slot<2>>::new();
    t.eval::<2>(
        &[Interval::new(-1.5, -1.0), Interval::new(-0.5, 0.5)],
        &mut s,
    );
    let out = |s: &[Slot<2>], k: usize| s[f.outputs[0].nodes[k].index()];
    assert!(out(&s, 0).ok, "asinh is defined everywhere");
    assert!(!out(&s, 1).ok, "acosh(1 + y) with 1 + y < 1");
    assert!(!out(&s, 2).ok && !out(&s, 3).ok, "atanh, log1p at x ≤ −1");
    assert!(out(&s, 4).ok && out(&s, 5).ok && out(&s, 6).ok);
    t.eval::<2>(
        &[Interval::new(-0.1, 0.1), Interval::new(-0.1, 0.1)],
        &mut s,
    );
    let h = out(&s, 6);
    assert!(h.ok && !h.smooth && h.j.v.lo == 0.0 && h.j.v.hi >= 0.1414);
    t.eval::<2>(&[Interval::new(0.2, 0.3), Interval::new(0.0, 0.0)], &mut s);
    assert!(
        out(&s, 1).ok && !out(&s, 1).smooth,
        "acosh at 1: defined, not smooth"
    );
    assert!(
        out(&s, 6).ok && out(&s, 6).smooth,
        "hypot away from the origin"
    );
}

#[test]
fn seeded_centred_gradients_enclose_the_gradients_at_points_of_the_box() {
    // The real loop's evaluation: inputs seeded as x = x₀ + T y over a box of y, every node's
    // value and gradient tightened around the box's centre (the gradient by its mean-value
    // form). At points of the box, the jets seeded at the point (an independent evaluation)
    // must lie inside the box's enclosures, value and gradient.
    use idapbc_verify::jet::Jet;
    let mut rng = Rng(23);
    let mut checked = 0;
    for (name, m) in models() {
        let p = m.default_params();
        for f in m.functions.iter().filter(|f| f.inputs.len() == 5) {
            let t = Tape::new(&m, f, &p).unwrap();
            let dom: Vec<[f64; 2]> = f.inputs.iter().map(|&i| m.input(i).domain).collect();
            for _ in 0..6 {
                // T: the domain's half-widths, mixed.
                let tm: [[f64; 5]; 5] = core::array::from_fn(|k| {
                    let w = 0.5 * (dom[k][1] - dom[k][0]);
                    core::array::from_fn(|j| {
                        w * (if j == k { 1.0 } else { 0.0 } + 0.4 * (rng.next() - 0.5))
                    })
                });
                let x0: [f64; 5] = core::array::from_fn(|k| 0.5 * (dom[k][0] + dom[k][1]));
                let rel = 10f64.powf(-3.0 + 2.0 * rng.next());
                let yb: [Interval; 5] = core::array::from_fn(|_| {
                    let lo = -0.4 + (0.8 - rel) * rng.next();
                    Interval::new(lo, lo + rel)
                });
                let yc: [f64; 5] = core::array::from_fn(|i| yb[i].mid());
                let seeds = |y: &[Interval; 5]| -> Vec<Jet<5>> {
                    (0..5)
                        .map(|k| {
                            let mut j = Jet::<5>::constant(Interval::point(x0[k]));
                            for (i, yi) in y.iter().enumerate() {
                                j.v = j.v.add(Interval::point(tm[k][i]).mul(*yi));
                                j.g[i] = Interval::point(tm[k][i]);
                            }
                            j
                        })
                        .collect()
                };
                let (mut at_c, mut over, mut at_y) = (Vec::new(), Vec::new(), Vec::new());
                t.eval_seeded::<5>(&seeds(&yc.map(Interval::point)), None, &mut at_c);
                t.eval_seeded::<5>(&seeds(&yb), Some((&yb, &yc, &at_c)), &mut over);
                for _ in 0..6 {
                    let y: [Interval; 5] = core::array::from_fn(|i| {
                        Interval::point(yb[i].lo + yb[i].width() * rng.next())
                    });
                    t.eval_seeded::<5>(&seeds(&y), None, &mut at_y);
                    for (s, q) in over.iter().zip(&at_y) {
                        if !(s.ok && s.smooth && q.ok) {
                            continue;
                        }
                        let meets = |a: Interval, b: Interval| {
                            a.lo - slack(a) <= b.hi + slack(b) && b.lo - slack(b) <= a.hi + slack(a)
                        };
                        assert!(
                            meets(s.j.v, q.j.v),
                            "{name}.{}: value {:?} vs {:?}",
                            f.name,
                            q.j.v,
                            s.j.v
                        );
                        for k in 0..5 {
                            assert!(
                                meets(s.j.g[k], q.j.g[k]),
                                "{name}.{}: ∂/∂y{k} {:?} at a point outside the box's {:?}",
                                f.name,
                                q.j.g[k],
                                s.j.g[k]
                            );
                        }
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 1000, "{checked} nodes checked");
}
