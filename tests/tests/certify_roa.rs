//! The region of attraction of `idapbc verify --certify` (docs/certificate.md) in simulation:
//! for every registered system whose certificate gives one (as the model is, or with
//! `--damping none`, whose friction parameters are then 0 in the simulated plant too), plain
//! IDA-PBC started from rest with the guarded input at ±0.95 × `rest_bound` comes to rest at q*.

use std::time::Duration;

use idapbc_experiment::{load_scenario, run_variant_case, shipped_names, Prepared, SYSTEMS};
use idapbc_verify::certify::{Certificate, Damping, Options};

/// The closed-loop checks in full; the residual bounds, which the region does not use, short.
fn certificate(model: &idapbc_codegen::ir::Model, damping: Damping) -> Certificate {
    let o = Options {
        max_boxes: 200_000,
        residual_boxes: 100,
        time: Duration::from_secs(120),
        damping,
        ..Options::default()
    };
    idapbc_verify::certify(model, &model.default_params(), &o).unwrap()
}

#[test]
fn from_rest_at_95_percent_of_the_rest_bound_plain_ida_pbc_settles() {
    let mut simulated = Vec::new();
    for system in SYSTEMS.iter() {
        let model = system.graphs();
        let cert = [Damping::Model, Damping::None]
            .into_iter()
            .map(|d| certificate(model, d))
            .find(|c| c.rest_bound.is_some());
        let Some(cert) = cert else {
            println!(
                "{}: no region of attraction certified, nothing to simulate",
                system.name
            );
            continue;
        };
        let rest = cert.rest_bound.as_ref().unwrap();
        // A shipped scenario of the system with a plain IDA-PBC case: its plant, actuator and
        // integrator; the start, the disturbance and the duration are replaced.
        let (base, case) = shipped_names()
            .into_iter()
            .filter_map(|n| load_scenario(n).ok())
            .filter(|s| s.system == system.name)
            .find_map(|s| {
                let c = s
                    .cases
                    .iter()
                    .find(|c| c.is_plain_ida_pbc(system))
                    .cloned()?;
                Some((s, c))
            })
            .expect("a shipped plain IDA-PBC case");
        let g = system.state.iter().position(|n| *n == rest.input).unwrap();
        for sign in [1.0, -1.0] {
            let mut sc = base.clone();
            sc.name = format!("roa-{}", system.name);
            sc.duration = 60.0;
            sc.disturbance = plant::Disturbance::None;
            let mut x0 = [0.0; 4];
            for (i, (_, v)) in cert.q_star.0.iter().enumerate() {
                x0[i] = *v;
            }
            x0[g] += sign * 0.95 * rest.value;
            sc.initial_state = x0;
            for p in &cert.zeroed_parameters {
                sc.plant.overrides.insert(p.clone(), 0.0);
            }
            sc.cases = vec![case.clone()];
            let v = Prepared::new(&sc.name.clone(), sc, None).unwrap();
            let traj =
                run_variant_case(&v, &case).unwrap_or_else(|e| panic!("{}: {e:#}", system.name));
            let last = traj.state(traj.len() - 1).unwrap();
            let what = format!(
                "{} ({:?} damping, {} from rest at {:+.4}): final state {last:?}",
                system.name, cert.damping, rest.input, x0[g]
            );
            println!("{what}");
            for (i, (name, q)) in cert.q_star.0.iter().enumerate() {
                let [lo, hi] = model
                    .inputs
                    .iter()
                    .find(|d| &d.name == name)
                    .unwrap()
                    .domain;
                assert!((last[i] - q).abs() < 1e-2 * (hi - lo), "{what}");
            }
            for r in &last[2..] {
                assert!(r.abs() < 1e-2, "{what}");
            }
        }
        simulated.push(system.name);
    }
    assert!(
        !simulated.is_empty(),
        "no system has a certified region of attraction"
    );
}

/// Proposition 2 (`--law iida`, docs/math/certificate.md §7): for every registered system,
/// with K̂_v ≠ K_v (the largest of 1.5, 1.25, 1.1 × K_v whose condition is proved) and the
/// frictionless plant, iIDA-PBC started from rest (ζ = ζ* = 0) with the guarded input at
/// ±0.95 × the region's bound from rest comes to rest at (q*, 0, ζ*).
#[test]
fn from_rest_at_95_percent_of_the_rest_bound_iida_pbc_with_a_mismatched_gain_settles() {
    use idapbc_verify::certify::Law;
    let mut simulated = Vec::new();
    for system in SYSTEMS.iter() {
        let model = system.graphs();
        let kv_at = |name: &str| model.params.iter().position(|p| p.name == name).unwrap();
        let (kv, kv_hat) = (kv_at("K_v"), kv_at("K_v_hat"));
        let certified = [1.5, 1.25, 1.1].into_iter().find_map(|factor| {
            let mut params = model.default_params();
            params[kv_hat] = factor * params[kv];
            let o = Options {
                max_boxes: 200_000,
                residual_boxes: 100,
                time: Duration::from_secs(120),
                damping: Damping::None,
                law: Law::Iida,
            };
            let c = idapbc_verify::certify(model, &params, &o).unwrap();
            let lambda = c.check("mismatch_bound").and_then(|k| k.margin).unwrap();
            assert!(
                lambda > 0.0,
                "{}: K̂_v ≠ K_v gives λ = {lambda}",
                system.name
            );
            c.rest_bound.is_some().then_some((c, params))
        });
        let Some((cert, params)) = certified else {
            println!(
                "{}: Proposition 2 not proved for K̂_v = 1.1 K_v, nothing to simulate",
                system.name
            );
            continue;
        };
        let rest = cert.rest_bound.as_ref().unwrap();
        let (base, mut case) = shipped_names()
            .into_iter()
            .filter_map(|n| load_scenario(n).ok())
            .filter(|s| s.system == system.name)
            .find_map(|s| {
                let c = s
                    .cases
                    .iter()
                    .find(|c| !c.is_plain_ida_pbc(system))
                    .cloned()?;
                Some((s, c))
            })
            .expect("a shipped iIDA-PBC case");
        // The certified gains, all of them (the case's own would change M_d or the law).
        case.gains.clear();
        for (p, v) in model.params.iter().zip(&params) {
            if p.kind != idapbc_codegen::ir::ParamKind::Physical {
                case.gains.insert(p.name.clone(), *v);
            }
        }
        let g = system.state.iter().position(|n| *n == rest.input).unwrap();
        for sign in [1.0, -1.0] {
            let mut sc = base.clone();
            sc.name = format!("roa-iida-{}", system.name);
            sc.duration = 60.0;
            sc.disturbance = plant::Disturbance::None;
            let mut x0 = [0.0; 4];
            for (i, (_, v)) in cert.q_star.0.iter().enumerate() {
                x0[i] = *v;
            }
            x0[g] += sign * 0.95 * rest.value;
            sc.initial_state = x0;
            for p in &cert.zeroed_parameters {
                sc.plant.overrides.insert(p.clone(), 0.0);
            }
            sc.cases = vec![case.clone()];
            let v = Prepared::new(&sc.name.clone(), sc, None).unwrap();
            let traj =
                run_variant_case(&v, &case).unwrap_or_else(|e| panic!("{}: {e:#}", system.name));
            let last = traj.state(traj.len() - 1).unwrap();
            let what = format!(
                "{} (iIDA-PBC, K̂_v = {} K_v, from rest at {} = {:+.4}): final state {last:?}",
                system.name,
                params[kv_hat] / params[kv],
                rest.input,
                x0[g]
            );
            println!("{what}");
            for (i, (name, q)) in cert.q_star.0.iter().enumerate() {
                let [lo, hi] = model
                    .inputs
                    .iter()
                    .find(|d| &d.name == name)
                    .unwrap()
                    .domain;
                assert!((last[i] - q).abs() < 1e-2 * (hi - lo), "{what}");
            }
            for r in &last[2..] {
                assert!(r.abs() < 1e-2, "{what}");
            }
        }
        simulated.push(system.name);
    }
    assert!(
        simulated.len() == SYSTEMS.len(),
        "Proposition 2 simulated for {simulated:?} only"
    );
}
