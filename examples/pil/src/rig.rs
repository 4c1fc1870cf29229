//! The rig each system runs on in the processor-in-the-loop harness: what the firmware's
//! [`Config`] needs besides the sample rate and the plant's geometry. The encoders are the
//! ones the software-in-the-loop tests use (`examples/firmware/tests/sil*.rs`); a scenario's
//! `[sensor] counts_per_rev` overrides them per coordinate.

use idapbc_firmware::Config;

/// A system's rig.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rig {
    /// The system's name (the controller crate's).
    pub system: &'static str,
    /// What it is.
    pub what: &'static str,
    /// Encoder counts per revolution on the two configuration coordinates, in `STATE` order.
    pub counts_per_rev: [u32; 2],
    /// The H-bridge supply (V), also the firmware's saturation unless the scenario's
    /// `[controller] v_max` is lower.
    pub v_supply: f64,
    /// The largest plausible rate of each coordinate ([`Config::max_rate`]): well above what
    /// the rig reaches, so that a count change beyond it is a glitch.
    pub max_rate: [f64; 2],
}

/// Every system's rig.
pub const RIGS: &[Rig] = &[
    Rig {
        system: "uips",
        what: "the cart-pole rig: 4096-count encoders on the pendulum and on the motor shaft \
               (behind the pulley), 12 V; at most 10 m/s and 50 rad/s",
        counts_per_rev: [4096, 4096],
        v_supply: 12.0,
        max_rate: [10.0, 50.0],
    },
    Rig {
        system: "iwp",
        what: "the inertia-wheel pendulum: 4096-count encoders on the pendulum and the wheel, \
               24 V (docs/math/iwp.md); at most 50 rad/s and 200 rad/s (the wheel's no-load \
               speed at 24 V is about 105 rad/s)",
        counts_per_rev: [4096, 4096],
        v_supply: 24.0,
        max_rate: [50.0, 200.0],
    },
    Rig {
        system: "furuta",
        what: "Quanser's QUBE-Servo 2: 2048-count encoders on the arm and the pendulum, its \
               10 V amplifier; at most 300 rad/s on the arm (no-load speed at 10 V about \
               240 rad/s) and 100 rad/s on the pendulum",
        counts_per_rev: [2048, 2048],
        v_supply: 10.0,
        max_rate: [300.0, 100.0],
    },
];

/// The rig of `system`, if there is one.
pub fn rig(system: &str) -> Option<&'static Rig> {
    RIGS.iter().find(|r| r.system == system)
}

impl Rig {
    /// The firmware's configuration at `rate_hz` with these encoders (`counts_per_rev`, which
    /// may be a scenario's) on a plant whose coordinates measure `per_rev` per revolution.
    pub fn config(&self, rate_hz: f64, counts_per_rev: [u32; 2], per_rev: [f64; 2]) -> Config {
        Config::from_encoders(rate_hz, counts_per_rev, per_rev, self.v_supply)
            .with_max_rate(self.max_rate)
    }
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
