//! The scenario format's behaviour, on a minimal cart-pole file.

use std::path::Path;

use plant::Disturbance;

use super::*;
use crate::sim::ControlMode;
use crate::system::LawError;

const MINIMAL: &str = r#"
name = "t"
system = "uips"
duration = 1.0
initial_state = [0.1, 0.3, 0.0, 0.0]
[plant]
preset = "paper"
[[cases]]
number = 1
label = "a"
k = 1.0
P = 1.0
K_v = 1.0
K_v_hat = 1.0
c1 = 0.0
c2 = 0.0
c3 = 0.0
"#;

#[test]
fn minimal_parses_with_defaults() {
    let s = Scenario::from_toml_str(MINIMAL).unwrap();
    assert_eq!(s.output_dt, 1e-3);
    assert_eq!(s.disturbance, Disturbance::None);
    assert_eq!(s.control, ControlMode::Continuous);
    assert!(s.actuator(None).unwrap().is_ideal());
    let system = s.system().unwrap();
    assert!(s.cases[0].is_plain_ida_pbc(system));
    assert_eq!(s.signals(system), ["x", "theta"]);
    // A gain the case does not set keeps the model's default.
    let short = MINIMAL.replacen("k = 1.0\n", "", 1);
    let s = Scenario::from_toml_str(&short).unwrap();
    assert_eq!(s.cases[0].gain(s.system().unwrap(), "k").unwrap(), 5.0);
}

#[test]
fn name_and_system_come_from_the_path() {
    let body = MINIMAL.replacen("name = \"t\"\nsystem = \"uips\"\n", "", 1);
    assert_ne!(body, MINIMAL);
    let s = Scenario::from_shipped("uips/cs9.toml", &body).unwrap();
    assert_eq!((s.name.as_str(), s.system.as_str()), ("cs9", "uips"));
    // A stated key the path contradicts is refused, naming the key.
    let e = Scenario::from_shipped("iwp/t.toml", MINIMAL).unwrap_err();
    assert!(
        matches!(&e, ScenarioError::PathMismatch { key: "system", stated, from_path, .. }
            if stated == "uips" && from_path == "iwp"),
        "{e}"
    );
    assert_eq!(
        Scenario::from_shipped("uips/other.toml", MINIMAL)
            .unwrap()
            .name,
        "t"
    );
    // Elsewhere (a directory that is not a system's) the file states its system.
    let dir = std::env::temp_dir().join(format!("idapbc-scn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("mine.toml");
    std::fs::write(&f, &body).unwrap();
    let e = Scenario::load(&f).unwrap_err();
    assert!(
        matches!(e, ScenarioError::Unnamed { key: "system", .. }),
        "{e}"
    );
    std::fs::write(&f, format!("system = \"uips\"\n{body}")).unwrap();
    assert_eq!(Scenario::load(&f).unwrap().name, "mine");
    std::fs::write(&f, MINIMAL).unwrap();
    assert_eq!(
        Scenario::load(&f).unwrap().name,
        "t",
        "a stated name is kept"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(matches!(
        err_of(&body),
        ScenarioError::Unnamed { path: None, .. }
    ));
}

#[test]
fn the_shipped_files_state_neither_name_nor_system() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut n = 0;
    for dir in std::fs::read_dir(&root).unwrap().flatten() {
        for f in std::fs::read_dir(dir.path()).unwrap().flatten() {
            let text = std::fs::read_to_string(f.path()).unwrap();
            let v: toml::Table = toml::from_str(&text).unwrap();
            for key in ["name", "system"] {
                assert!(!v.contains_key(key), "{}: states {key}", f.path().display());
            }
            n += 1;
        }
    }
    assert!(n >= 13, "{n} shipped files");
}

fn err_of(text: &str) -> ScenarioError {
    Scenario::from_toml_str(text).unwrap_err()
}

#[test]
fn unknown_keys_are_errors_everywhere() {
    for (from, to) in [
        ("duration = 1.0", "duration = 1.0\ndurration = 2.0"),
        (
            "[plant]",
            "[disturbance]\nkind = \"step\"\nd = 0.1\nt0 = 0.5\nt1 = 3.0\n[plant]",
        ),
        ("[plant]", "[disturbance]\nkind = \"ramp\"\n[plant]"),
        (
            "[plant]",
            "[control]\nmode = \"sampled\"\nfs = 1.0\nx = 1\n[plant]",
        ),
        ("[plant]", "[actuator]\nvmax = 12.0\n[plant]"),
        ("[plant]", "[integrator]\nrtoll = 1e-6\n[plant]"),
        ("[plant]", "[sensor]\ncount_per_rev = {}\n[plant]"),
        ("[plant]", "[controller]\nvmax = 12.0\n[plant]"),
        (
            "[plant]",
            "[controller]\ndead_zone = { v_dz = 2.0, width = 0.1 }\n[plant]",
        ),
        (
            "[plant]",
            "[controller]\ndead_zone = { v_dz = 2.0, band = 0.1, centre = \"middle\" }\n[plant]",
        ),
    ] {
        let text = MINIMAL.replacen(from, to, 1);
        assert!(
            matches!(err_of(&text), ScenarioError::Parse { .. }),
            "accepted: {to}"
        );
    }
    // Names checked against the system: a plant key, an override, a gain.
    let e = err_of(&MINIMAL.replacen("preset = \"paper\"", "preset = \"paper\"\nmass = 1.0", 1));
    assert!(matches!(e, ScenarioError::Plant { .. }), "{e}");
    let e = err_of(&MINIMAL.replacen(
        "preset = \"paper\"",
        "preset = \"paper\"\n[plant.overrides]\nMM = 1.0",
        1,
    ));
    assert!(e.to_string().contains("unknown parameter \"MM\""), "{e}");
    let e = err_of(&MINIMAL.replacen("c3 = 0.0", "c3 = 0.0\nc4 = 0.0", 1));
    assert!(e.to_string().contains("unknown gain \"c4\""), "{e}");
    let e = err_of(&MINIMAL.replacen("c3 = 0.0", "c3 = 0.0\nM = 0.1", 1));
    assert!(e.to_string().contains("M is a physical parameter"), "{e}");
    let e = err_of(&MINIMAL.replacen("system = \"uips\"", "system = \"segway\"", 1));
    assert!(e.to_string().contains("no system named \"segway\""), "{e}");
}

#[test]
fn semantic_errors_are_named() {
    let e = err_of(&MINIMAL.replacen("c1 = 0.0", "c1 = 0.1", 1));
    assert!(matches!(e, ScenarioError::MixedIntegralGains { .. }), "{e}");
    let e = err_of(&MINIMAL.replacen("c3 = 0.0", "c3 = 0.0\ncompare_to = 1", 1));
    assert!(matches!(e, ScenarioError::BadCompareTo { .. }), "{e}");
    let e = err_of(&MINIMAL.replacen("[0.1, 0.3,", "[0.1, 1.6,", 1));
    assert!(
        matches!(e, ScenarioError::InitialOutOfDomain { input: "theta", .. }),
        "{e}"
    );
    let e = err_of(&MINIMAL.replacen("duration = 1.0", "duration = 1.0005", 1));
    assert!(matches!(e, ScenarioError::Sim { .. }), "{e}");
    let e = err_of(&MINIMAL.replacen("[plant]", "[metrics]\nsignals = [\"xx\"]\n[plant]", 1));
    assert!(matches!(e, ScenarioError::BadMetrics { .. }), "{e}");
    let e = err_of(&MINIMAL.replacen(
        "[plant]",
        "[controller]\ndead_zone = { v_dz = 2.0, band = 0.0 }\n[plant]",
        1,
    ));
    assert!(
        matches!(e, ScenarioError::Controller { .. }) && e.to_string().contains("`band`"),
        "{e}"
    );
    let e = err_of(&MINIMAL.replacen(
        "[plant]",
        "[controller]\nv_max = 1.0\ndead_zone = { v_dz = 2.0, band = 0.1 }\n[plant]",
        1,
    ));
    assert!(e.to_string().contains("below v_max"), "{e}");
    let e = err_of(&MINIMAL.replacen("[plant]", "[actuator]\npreset = \"lab\"\n[plant]", 1));
    assert!(matches!(e, ScenarioError::UnknownActuator { .. }), "{e}");
    let e = err_of(&MINIMAL.replacen(
        "[plant]",
        "[sensor]\ncounts_per_rev = { x_dot = 10 }\n[plant]",
        1,
    ));
    assert!(matches!(e, ScenarioError::BadSensor { .. }), "{e}");
    let dup = format!(
        "{MINIMAL}{}",
        &MINIMAL[MINIMAL.find("[[cases]]").unwrap()..]
    );
    assert!(matches!(
        err_of(&dup),
        ScenarioError::BadCaseNumber { number: 1, .. }
    ));
}

#[test]
fn sensors_and_actuators_by_name() {
    let text = MINIMAL.replacen(
        "[plant]",
        "[control]\nmode = \"sampled\"\nfs = 1000.0\n[sensor]\ncounts_per_rev = { theta = 4096, x = 1000 }\nnoise_std = { theta_dot = 0.01 }\n[actuator]\npreset = \"rig\"\nv_dz = 0.0\n[plant]",
        1,
    );
    let s = Scenario::from_toml_str(&text).unwrap();
    let cfg = s.sim_config().unwrap();
    assert_eq!(cfg.sensor.counts_per_rev, [Some(1000), Some(4096)]);
    assert_eq!(cfg.sensor.noise_std, [0.0, 0.0, 0.0, 0.01]);
    assert_eq!(
        (cfg.actuator.v_max, cfg.actuator.v_dz),
        (Some(12.0), Some(0.0))
    );
    let ideal = s.sim_config_with(None, Some("ideal")).unwrap();
    assert!(ideal.actuator.is_ideal());
}

#[test]
fn a_gain_the_model_does_not_have_is_a_named_error_not_nan() {
    let s = Scenario::from_toml_str(MINIMAL).unwrap();
    let system = s.system().unwrap();
    let case = &s.cases[0];
    let e = case.gain(system, "c4").unwrap_err();
    assert!(
        matches!(&e, LawError::UnknownGain { system: "uips", name, .. } if name == "c4"),
        "{e}"
    );
    let text = e.to_string();
    assert!(
        text.contains("\"c4\"") && text.contains("k, P, K_v, K_v_hat, c1, c2, c3"),
        "{text}"
    );
    // A physical parameter is not a case's gain either: the plant sets it.
    let e = case.gain(system, "M").unwrap_err();
    assert!(matches!(e, LawError::PhysicalAsGain { .. }), "{e}");
    // The model's own gains, by declaration, cannot fail.
    for p in system.gain_decls() {
        assert_eq!(case.gain(system, &p.name).unwrap(), case.gain_of(p));
    }
}
