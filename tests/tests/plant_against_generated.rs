//! Every system's hand-written plant (`plant::systems::<name>`) against the model file's
//! `plant` function (from the design script's PCH form and actuator map: q̈ = f + g v +
//! g_dist d), at random states of the design domain, random voltages and disturbances, for
//! every preset of the system. Two derivations that share no code must agree to a relative
//! 1e-10.

use idapbc_experiment::SYSTEMS;
use plant::PlantSpec;

/// splitmix64, seeded.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(idapbc_rng::GAMMA);
        idapbc_rng::unit_f64(idapbc_rng::mix(self.0))
    }
    fn uniform(&mut self, [lo, hi]: [f64; 2]) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

#[test]
fn every_plant_equals_the_generated_plant_function() {
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    for system in SYSTEMS.iter() {
        let model = system.meta();
        let dom = |n: &str| model.inputs.iter().find(|i| i.name == n).unwrap().domain;
        let d_dom = dom("d");
        let mut worst = 0.0f64;
        for preset in system.plant.presets() {
            let spec = PlantSpec {
                preset: Some(preset.to_string()),
                ..PlantSpec::default()
            };
            let plant = system.plant.build(&spec).unwrap();
            let params = system
                .controller_params(&plant.params(), &Default::default())
                .unwrap();
            for _ in 0..2000 {
                let s: [f64; 4] = std::array::from_fn(|i| rng.uniform(dom(system.state[i])));
                let v = rng.uniform([-24.0, 24.0]);
                let d = rng.uniform(d_dom);
                let out = system.eval("plant", &s, &params).unwrap();
                let (f, g, gd) = (&out[0], &out[1], &out[2]);
                let a = plant.accel(&s, v, d);
                for i in 0..2 {
                    let generated = f[i] + g[i] * v + gd[i] * d;
                    let scale = f[i].abs() + (g[i] * v).abs() + (gd[i] * d).abs();
                    let rel = (a[i] - generated).abs() / scale.max(1e-300);
                    assert!(rel.is_finite(), "{}: {s:?}", system.name);
                    worst = worst.max(rel);
                }
            }
        }
        eprintln!(
            "{}: worst relative difference {worst:e} over the presets {:?}",
            system.name,
            system.plant.presets()
        );
        assert!(
            worst < 1e-10,
            "{}: worst relative difference {worst:e}",
            system.name
        );
    }
}

#[test]
fn the_test_can_fail() {
    // The comparison sees a plant that differs by a physical parameter.
    let system = &SYSTEMS[0];
    let plant = system.plant.build(&PlantSpec::default()).unwrap();
    let mut nominal = plant.params();
    nominal[0].1 *= 1.01;
    let params = system
        .controller_params(&nominal, &Default::default())
        .unwrap();
    let s = [0.1, 0.3, 0.2, -0.4];
    let out = system.eval("plant", &s, &params).unwrap();
    let a = plant.accel(&s, 3.0, 0.1);
    let generated = out[0][1] + out[1][1] * 3.0 + out[2][1] * 0.1;
    assert!(
        (a[1] - generated).abs() > 1e-6 * a[1].abs(),
        "{} vs {generated}",
        a[1]
    );
}

/// A shipped system's rig is its model file's (the design module declares it; the hand-written
/// plants hold physics only): the file's `per_rev` must be what the hand-written plant's
/// encoders measure at the file's defaults, and those defaults its first preset.
#[test]
fn every_shipped_rig_is_its_model_files() {
    for system in SYSTEMS.iter() {
        let file = system
            .meta()
            .rig
            .as_ref()
            .unwrap_or_else(|| panic!("{}: the model file declares no rig", system.name));
        let rig = system.rig().expect("a 2-DOF model file's rig");
        assert_eq!(rig.v_supply, file.supply, "{}: supply", system.name);
        assert_eq!(
            rig.counts_per_rev[..],
            file.counts_per_rev[..],
            "{}",
            system.name
        );
        let plant = system.plant.build(&PlantSpec::default()).unwrap();
        let params = system
            .controller_params(&plant.params(), &Default::default())
            .unwrap();
        // The file's defaults are the hand-written plant's first preset.
        for (_, d, v) in params.iter() {
            if d.kind == idapbc_codegen::ir::ParamKind::Physical {
                assert_eq!(
                    v, d.default,
                    "{}: {} of the first preset",
                    system.name, d.name
                );
            }
        }
        for (i, (&f, h)) in file.per_rev.iter().zip(plant.per_rev()).enumerate() {
            assert!(
                (f - h).abs() <= 1e-15 * h.abs(),
                "{}: per_rev[{i}]: file {f}, hand-written {h}",
                system.name
            );
        }
    }
}
