//! The domain guard of every shipped system (`controller::with_systems!`), one test for all:
//! the compiled law's `GUARD` is its model file's domain of each guarded input (and no bound on
//! the others), a state on the guard's edge is inside, one unit in the last place beyond it is a
//! named `OutOfDomain` error and never a voltage, and an unguarded coordinate far out is not
//! refused by the guard.

use controller::{Config, IIdaPbc, Law, StepError};

/// Each state input's `(name, domain, guarded)`, in the model's state order, from its file.
fn domains(json: &[u8]) -> Vec<(String, [f64; 2], bool)> {
    let m = idapbc_codegen::parse(json).expect("a shipped model file parses");
    let iface = m.interface.as_ref().expect("roles");
    iface
        .state()
        .map(|i| {
            let d = m.input(i);
            (d.name.clone(), d.domain, d.guarded)
        })
        .collect()
}

fn check<M: Law<T = f64, State = [f64; 4]>>(system: &str, json: &[u8]) {
    let inputs = domains(json);
    let names: Vec<&str> = inputs.iter().map(|(n, _, _)| n.as_str()).collect();
    assert_eq!(M::STATE, names, "{system}: the law's state is its file's");
    for ((name, domain, guarded), guard) in inputs.iter().zip(M::GUARD) {
        let want = if *guarded {
            *domain
        } else {
            [f64::NEG_INFINITY, f64::INFINITY]
        };
        assert_eq!(*guard, want, "{system}: the guard of {name}");
    }
    let mut c = IIdaPbc::<M>::new(&M::default_params(), Config::default()).unwrap();
    // Every other coordinate at 0 (inside every shipped domain), so that only the one under
    // test can be refused.
    let at = |i: usize, x: f64| {
        let mut s = [0.0; 4];
        s[i] = x;
        s
    };
    let mut guarded_seen = 0;
    for (i, (name, [lo, hi], guarded)) in inputs.iter().enumerate() {
        if !guarded {
            // Far outside the file's domain, and still not the guard's to refuse.
            let far = hi + 10.0 * (hi - lo);
            match c.step(&at(i, far), 1e-3) {
                Err(StepError::OutOfDomain { name: n, .. }) => {
                    panic!("{system}: {name} = {far} refused as outside the domain of {n}")
                }
                _ => continue,
            }
        }
        guarded_seen += 1;
        for x in [*lo, *hi, 0.5 * (lo + hi), lo.next_up(), hi.next_down()] {
            let s = c.step(&at(i, x), 1e-3);
            assert!(
                s.as_ref().is_ok_and(|s| s.v.is_finite()),
                "{system}: {name} = {x} is inside [{lo}, {hi}]: {s:?}"
            );
        }
        for x in [lo.next_down(), hi.next_up(), 2.0 * lo - hi, 2.0 * hi - lo] {
            let e = c.step(&at(i, x), 1e-3).unwrap_err();
            assert!(
                matches!(e, StepError::OutOfDomain { name: n, lo: l, hi: h, .. }
                    if n == name && l == *lo && h == *hi),
                "{system}: {name} = {x}: {e}"
            );
        }
    }
    assert!(
        guarded_seen >= 1,
        "{system}: a shipped law guards a coordinate"
    );
}

macro_rules! per_system {
    ($($name:ident),*) => {$(
        #[test]
        #[allow(non_snake_case)]
        fn $name() {
            check::<controller::systems::$name::f64::Model>(
                stringify!($name),
                controller::systems::$name::MODEL_JSON,
            );
        }
    )*};
}

controller::with_systems!(per_system);
