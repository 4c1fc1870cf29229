//! The rig each system runs on in the processor-in-the-loop harness (its model file's, which
//! the design module declares: `System::rig()`): what the firmware's [`Config`] needs besides
//! the sample rate and the plant's geometry. The encoders are the
//! ones the software-in-the-loop tests use (`firmware/tests/sil.rs`); a scenario's
//! `[sensor] counts_per_rev` overrides them per coordinate.

use idapbc_firmware::Config;

/// A system's rig: its model file's (`idapbc_experiment::Rig`).
pub use idapbc_experiment::Rig;

/// The rig of `system`, if it is a registered (shipped) system.
pub fn rig(system: &str) -> Option<&'static Rig> {
    idapbc_experiment::lookup(system).ok().and_then(|s| s.rig())
}

/// The firmware's configuration at `rate_hz` with these encoders (`counts_per_rev`, which may
/// be a scenario's) on a plant whose coordinates measure `per_rev` per revolution.
pub fn config(rig: &Rig, rate_hz: f64, counts_per_rev: [u32; 2], per_rev: [f64; 2]) -> Config {
    Config::from_encoders(rate_hz, counts_per_rev, per_rev, rig.v_supply)
        .with_max_rate(rig.max_rate)
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_system_has_a_rig() {
        macro_rules! names {
            ($($name:ident),*) => { [$(stringify!($name)),*] };
        }
        for name in controller::with_systems!(names) {
            let r = super::rig(name).unwrap_or_else(|| panic!("no rig for {name}"));
            assert!(r.v_supply > 0.0 && r.max_rate.iter().all(|&m| m > 0.0));
        }
        assert!(super::rig("segway").is_none());
    }
}
