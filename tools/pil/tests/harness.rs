//! The processor-in-the-loop harness (`idapbc_pil::harness`): what it makes of a scenario (the
//! loop's settings, the rig, the firmware's `Config`), the named errors of bad input, and a
//! run with the firmware in QEMU that the firmware stops with a latched fault; a model file's
//! scenario refused by name without its rig or without its law built in.
//!
//! The runs that must match the host bit for bit are `scripts/pil.sh`'s, in `scripts/test.sh`.
//! The QEMU test here prints `skipped: <why>` without the image or QEMU, unless
//! `IDAPBC_PIL_REQUIRED=1` (set by `scripts/test.sh` after a successful cross build).

use std::f64::consts::TAU;
use std::path::PathBuf;

use idapbc_experiment::{ControlMode, SHIPPED};
use idapbc_pil::harness::{
    fresh_f32_law, prepare, run, ModelFileError, Options, DEFAULT_RATE_HZ, PLANT_STEP,
};
use idapbc_pil::Firmware;
use plant::Method;

fn opts(scenario: &str, case: u32) -> Options {
    Options {
        scenario: scenario.into(),
        case,
        duration: None,
        actuator: None,
        rate_hz: None,
        elf: Firmware::default_elf(),
    }
}

fn err(o: &Options) -> String {
    format!("{:#}", prepare(o).expect_err("must fail"))
}

#[test]
fn a_scenario_becomes_the_sampled_loop_of_its_rig() {
    // CS2 is continuous: sampled at the default rate, RK4 at 0.1 ms, the cart-pole rig.
    let p = prepare(&opts("cs2", 5)).unwrap();
    assert_eq!(p.variant.system.name, "uips");
    assert_eq!(
        p.sim.mode,
        ControlMode::Sampled {
            fs: DEFAULT_RATE_HZ
        }
    );
    assert_eq!(
        (p.sim.integrator.method, p.sim.integrator.h),
        (Method::Rk4, PLANT_STEP)
    );
    assert_eq!(p.sim.sensor.counts_per_rev, [Some(4096), Some(4096)]);
    assert_eq!(p.sim.duration, 30.0);
    let r = 0.019099;
    assert!((p.config.per_count[0] - TAU * r / 4096.0).abs() < 1e-9 * p.config.per_count[0]);
    assert_eq!(p.config.per_count[1], TAU / 4096.0);
    assert_eq!((p.config.v_max, p.config.v_supply), (12.0, 12.0));
    assert_eq!(p.config.max_rate, [10.0, 50.0]);
    assert_eq!(p.config.dead_zone, None);
    // The case's gains, on the nominal plant.
    let gain = |n: &str| {
        p.params
            .iter()
            .find(|(_, d, _)| d.name == n)
            .map(|(_, _, v)| v)
    };
    assert_eq!(
        (gain("c1"), gain("c3"), gain("k")),
        (Some(0.2), Some(0.2), Some(5.0))
    );

    // EXP is sampled at 1 kHz with the rig actuator; --duration and --rate override.
    let mut o = opts("exp", 2);
    o.duration = Some(2.0);
    let p = prepare(&o).unwrap();
    assert_eq!(p.sim.mode, ControlMode::Sampled { fs: 1000.0 });
    assert_eq!(p.sim.duration, 2.0);
    assert_eq!(p.variant.actuator, "rig");
    o.rate_hz = Some(200.0);
    o.actuator = Some("ideal".into());
    let p = prepare(&o).unwrap();
    assert_eq!(p.sim.mode, ControlMode::Sampled { fs: 200.0 });
    assert_eq!(p.config.rate_hz, 200.0);
    assert_eq!(p.variant.actuator, "ideal");

    // The Furuta pendulum on the QUBE-Servo 2: 2048 counts/rev on both angles, 10 V.
    let p = prepare(&opts("furuta-cs2", 4)).unwrap();
    assert_eq!(p.variant.system.name, "furuta");
    assert_eq!(p.sim.sensor.counts_per_rev, [Some(2048), Some(2048)]);
    assert_eq!(p.config.per_count, [TAU / 2048.0; 2]);
    assert_eq!(p.config.v_max, 10.0);
    assert_eq!(p.variant.csv_name(p.case), "furuta-cs2-case4.csv");
}

/// A scenario file: a shipped one's text, edited.
fn scenario_file(name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let (rel, text) = SHIPPED
        .iter()
        .find(|(p, _)| p.ends_with(&format!("/{name}.toml")))
        .unwrap();
    // Outside `scenarios/<system>/`, a file states its system (and here keeps its name).
    let system = rel.split('/').next().unwrap();
    let text = &format!("system = \"{system}\"\nname = \"{name}\"\n{text}");
    let dir = std::env::temp_dir().join(format!("idapbc-pil-harness-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}-edited-{}.toml", text.len() % 997));
    let edited = edit(text);
    assert_ne!(&edited, text, "the edit changed nothing");
    std::fs::write(&path, edited).unwrap();
    path
}

/// EXP with the scenario's dead-zone compensation, centred on the integral action.
fn exp_compensated() -> PathBuf {
    scenario_file("exp", |t| {
        t.replace(
            "[actuator]",
            "[controller]\ndead_zone = { v_dz = 2.0, band = 0.2, centre = \"integral\" }\n\n[actuator]",
        )
    })
}

#[test]
fn the_scenarios_controller_table_reaches_the_firmware() {
    let p = prepare(&opts(exp_compensated().to_str().unwrap(), 2)).unwrap();
    assert_eq!(
        p.config.dead_zone,
        Some(controller::DeadZone {
            v_dz: 2.0,
            band: 0.2,
            centre: controller::Centre::Integral
        })
    );
    assert_eq!(p.config.v_max, 12.0);
}

#[test]
fn bad_input_is_a_named_error() {
    assert!(err(&opts("nosuch", 1)).contains("no scenario named `nosuch`"));
    assert!(
        err(&opts("cs2", 9)).contains("scenario cs2 has no case 9; its cases are 1, 2, 3, 4, 5, 6")
    );
    let mut o = opts("cs2", 5);
    o.duration = Some(0.0005);
    assert!(err(&o).contains("is not a whole number of output steps"));
    o.duration = Some(-1.0);
    assert!(err(&o).contains("duration must be > 0"));
    let mut o = opts("cs2", 5);
    o.rate_hz = Some(-3.0);
    assert!(err(&o).contains("sample rate fs must be > 0"));
    let mut o = opts("cs2", 5);
    o.actuator = Some("turbo".into());
    assert!(err(&o).contains("turbo"), "{}", err(&o));

    // A saturation above the rig's supply: the firmware's configuration names v_max.
    let f = scenario_file("cs2", |t| {
        t.replace("[actuator]", "[controller]\nv_max = 20.0\n\n[actuator]")
    });
    let e = err(&opts(f.to_str().unwrap(), 5));
    assert!(
        e.contains("the firmware's configuration") && e.contains("v_max"),
        "{e}"
    );
    // The firmware starts at ζ = 0.
    let f = scenario_file("cs2", |t| t.replace("zeta0 = 0.0", "zeta0 = 0.5"));
    let e = err(&opts(f.to_str().unwrap(), 5));
    assert!(e.contains("zeta0 = 0.5"), "{e}");

    // No image: the run says where it looked.
    let mut o = opts("cs2", 5);
    o.elf = PathBuf::from("/nonexistent/board");
    let e = format!("{:#}", run(&o).unwrap_err());
    assert!(e.contains("no firmware image at /nonexistent/board"), "{e}");
}

#[test]
fn a_fault_latched_by_the_firmware_stops_the_run_with_its_name() {
    let required = std::env::var_os("IDAPBC_PIL_REQUIRED").is_some_and(|v| v == "1");
    if let Err(e) = Firmware::spawn(&Firmware::default_elf()) {
        assert!(!required, "IDAPBC_PIL_REQUIRED=1 but: {e}");
        println!("skipped: {e}");
        return;
    }
    // CS2 case 5 sampled at 20 Hz: far too slow for the pendulum, which falls out of the
    // law's domain; the firmware latches OutOfDomain and the harness reports it.
    let mut o = opts("cs2", 5);
    o.rate_hz = Some(20.0);
    o.duration = Some(5.0);
    let e = format!("{:#}", run(&o).unwrap_err());
    assert!(
        e.contains("the firmware stopped: out of domain (status 2)"),
        "{e}"
    );
}

#[test]
fn the_dead_zone_compensation_runs_on_the_target_with_the_hosts_bits() {
    let required = std::env::var_os("IDAPBC_PIL_REQUIRED").is_some_and(|v| v == "1");
    if let Err(e) = Firmware::spawn(&Firmware::default_elf()) {
        assert!(!required, "IDAPBC_PIL_REQUIRED=1 but: {e}");
        println!("skipped: {e}");
        return;
    }
    // 3 s of EXP case 2 with the rig's dead zone compensated (the centre moves with ζ).
    let mut o = opts(exp_compensated().to_str().unwrap(), 2);
    o.duration = Some(3.0);
    let r = run(&o).unwrap();
    assert_eq!(r.periods, 3001);
    assert!(r.saturated > 0, "the start saturates at 12 V");
    assert_eq!((r.max_dv, r.identical, r.first_mismatch), (0.0, true, None));
    // The compensation acted: without it (the shipped EXP), the same 3 s command other voltages.
    let mut plain = opts("exp", 2);
    plain.duration = Some(3.0);
    let p = run(&plain).unwrap();
    assert_eq!((p.max_dv, p.identical), (0.0, true));
    let gap = r
        .pil
        .column("v")
        .unwrap()
        .iter()
        .zip(p.pil.column("v").unwrap())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap > 1.0, "compensated and plain differ by only {gap} V");
}

/// A model file's scenario: a shipped system's own model file, loaded as a file
/// (`idapbc_experiment::load_file`), whose system then is the file's and not the registry's.
fn model_file_scenario() -> (PathBuf, PathBuf) {
    let json = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../controller/model/uips.json")
        .canonicalize()
        .unwrap();
    let dir = std::env::temp_dir().join(format!("idapbc-pil-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("file-uips.toml");
    let text = format!(
        "model = {:?}\ndescription = \"the cart-pole's model file\"\nduration = 1.0\n\
         output_dt = 0.001\ninitial_state = [0.05, 0.2, 0.0, 0.0]\n\n\
         [control]\nmode = \"sampled\"\nfs = 500.0\n\n\
         [[cases]]\nnumber = 1\nlabel = \"the model's gains\"\n",
        json.to_str().unwrap()
    );
    std::fs::write(&path, text).unwrap();
    (path, json)
}

#[test]
fn a_model_files_scenario_needs_its_rig_and_its_law_built_in() {
    let (path, json) = model_file_scenario();
    let o = opts(path.to_str().unwrap(), 1);
    let system = idapbc_experiment::load_file(&json).unwrap();
    assert_eq!(system.file(), Some(json.as_path()));
    if system.rig().is_none() {
        let e = prepare(&o).expect_err("a model file without a rig cannot run in the loop");
        assert_eq!(
            e.downcast_ref::<ModelFileError>(),
            Some(&ModelFileError::NoRig { file: json.clone() }),
            "{e:#}"
        );
        assert!(
            format!("{e:#}").starts_with("the model file declares no rig: "),
            "{e:#}"
        );
        println!("the model file declares no rig: checked the error (not the run without the law)");
    } else if cfg!(model_law) {
        println!("skipped: this build holds a model file's law (IDAPBC_FIRMWARE_LAW is set)");
    } else {
        // `cargo test` builds no model file's law in (scripts/pil.sh does, with
        // IDAPBC_FIRMWARE_LAW): the run says so before it starts QEMU.
        assert!(prepare(&o).is_ok());
        let e = run(&o).expect_err("no model file's law in this build");
        assert_eq!(
            e.downcast_ref::<ModelFileError>(),
            Some(&ModelFileError::NoLaw {
                file: json.clone(),
                built: None,
            }),
            "{e:#}"
        );
    }
}

#[test]
fn the_law_check_compares_with_what_idapbc_codegen_writes() {
    // `fresh_f32_law` is what `idapbc codegen --float f32` writes: the checked-in files are.
    macro_rules! files {
        ($($name:ident),*) => {
            [$((stringify!($name), include_str!(concat!("../../../firmware/src/systems/", stringify!($name), ".rs")))),*]
        };
    }
    for (name, checked_in) in controller::with_systems!(files) {
        let json = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("../../controller/model/{name}.json"));
        let fresh = fresh_f32_law(&json).unwrap();
        assert!(
            fresh == checked_in,
            "{name}: fresh_f32_law differs from firmware/src/systems/{name}.rs"
        );
    }
}
