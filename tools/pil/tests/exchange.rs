//! The firmware in QEMU (`examples/board-mps2` on the mps2-an386, a Cortex-M4F) against the
//! host build of the same f32 `ControlLoop` on the cart-pole, sample by sample, without a
//! plant: a fixed sequence of encoder counts goes in, and the voltages, duties, ζ, u1 and
//! statuses that come back must be the host's, bit for bit. Then the faults through the
//! exchange: a count jump, a missed sample, a corrupted frame and a reading overwritten by a
//! NaN's bits, each a latched `Status::Fault` with 0 V; and the set-ups the firmware refuses.
//!
//! Needs the cross build (`scripts/cross.sh`) and qemu-system-arm (`scripts/setup-cross.sh`).
//! Without them it prints `skipped: <why>` and passes, unless `IDAPBC_PIL_REQUIRED=1` (set by
//! `scripts/test.sh` after a successful cross build), when it fails.

use std::f64::consts::TAU;

use idapbc_firmware::systems::uips::{Model, Params};
use idapbc_firmware::{Config, ControlLoop, Status};
use idapbc_pil::{Firmware, PilError};
use idapbc_pil_protocol::{name_bytes, Sample, Setup};

type ControlLoopF32 = ControlLoop<Model>;

const P: usize = Params::NAMES.len();

fn firmware() -> Option<Firmware> {
    let required = std::env::var_os("IDAPBC_PIL_REQUIRED").is_some_and(|v| v == "1");
    match Firmware::spawn(&Firmware::default_elf()) {
        Ok(fw) => Some(fw),
        Err(e) if !required => {
            println!("skipped: {e}");
            None
        }
        Err(e) => panic!("IDAPBC_PIL_REQUIRED=1 but: {e}"),
    }
}

/// The cart-pole rig at 1 kHz (`idapbc_pil::rig`).
fn config() -> Config {
    let rig = idapbc_pil::rig::rig("uips").unwrap();
    idapbc_pil::rig::config(rig, 1000.0, [4096, 4096], [TAU * 0.019099, TAU])
}

fn setup() -> Setup<P> {
    Setup {
        system: name_bytes("uips").unwrap(),
        params: Params::DEFAULT.to_array(),
        config: config(),
        swingup: false,
    }
}

/// A swing through the domain, 2 s at 1 kHz: the cart 0.1 m out and back, the pendulum from
/// 0.8 rad in a decaying oscillation, a few counts of noise; it saturates at the start.
fn counts(c: &Config, n: usize) -> Vec<[i32; 2]> {
    (0..n)
        .map(|k| {
            let t = k as f64 * c.dt();
            let x = 0.1 * (2.0 * t).cos();
            let th = 0.8 * (-1.5 * t).exp() * (12.0 * t).cos();
            // A deterministic ±2-count dither.
            let d = ((k * 7919) % 5) as i32 - 2;
            [
                (x / c.per_count[0]).round() as i32 + d,
                (th / c.per_count[1]).round() as i32 - d,
            ]
        })
        .collect()
}

#[test]
fn qemu_firmware_gives_the_host_loops_bits() {
    let Some(mut fw) = firmware() else { return };
    assert_eq!(fw.hello().channels, 2);
    assert_eq!(
        fw.hello().system("uips").map(|s| usize::from(s.params)),
        Some(P)
    );
    let s = setup();
    fw.setup(&s).unwrap();
    let c = s.config;
    let mut host = ControlLoopF32::new(&Params::from_array(s.params), &c).unwrap();
    let seq = counts(&c, 2000);
    let (mut saturated, mut ticks) = (0, Vec::new());
    for (k, n) in seq.iter().enumerate() {
        let r = fw
            .exchange(&Sample {
                seq: k as u32,
                counts: *n,
            })
            .unwrap();
        let h = host.step_sample(*n, Some(k as u32));
        let step = host.last_step().unwrap();
        assert_eq!(r.seq, k as u32);
        assert_eq!(
            (
                r.volts.to_bits(),
                r.duty.to_bits(),
                r.zeta.to_bits(),
                r.u1.to_bits(),
                r.status
            ),
            (
                h.volts.to_bits(),
                h.duty.to_bits(),
                step.zeta.to_bits(),
                step.u1.to_bits(),
                h.status.code()
            ),
            "period {k}: QEMU {} V (status {}), host {} V ({:?})",
            r.volts,
            r.status,
            h.volts,
            h.status
        );
        assert!(!h.status.is_fault(), "period {k}: {:?}", h.status);
        saturated += usize::from(h.status == Status::Saturated);
        ticks.push(r.ticks);
    }
    assert!(
        saturated > 0 && saturated < seq.len(),
        "the run must saturate, then not: {saturated}"
    );
    assert!(fw.finish().unwrap().success());
    ticks.sort_unstable();
    println!(
        "{} periods bit-identical ({} saturated); SysTick ticks per tick(): median {}, max {}",
        seq.len(),
        saturated,
        ticks[ticks.len() / 2],
        ticks[ticks.len() - 1]
    );
}

/// Runs `good` periods of the fixed sequence, then `bad` (the fault), then `after` good
/// periods; returns the statuses and voltages of the replies from the fault on.
fn faulted(
    bad: impl FnOnce(&mut Firmware, u32, [i32; 2]) -> idapbc_pil_protocol::Reply,
) -> Option<Vec<(u8, f32)>> {
    let mut fw = firmware()?;
    fw.setup(&setup()).unwrap();
    let c = config();
    let seq = counts(&c, 400);
    for (k, n) in seq.iter().take(200).enumerate() {
        let r = fw
            .exchange(&Sample {
                seq: k as u32,
                counts: *n,
            })
            .unwrap();
        assert!(r.status <= 1, "period {k}: status {}", r.status);
    }
    let mut out = vec![{
        let r = bad(&mut fw, 200, seq[200]);
        (r.status, r.volts)
    }];
    for (k, n) in seq.iter().enumerate().skip(201) {
        let r = fw
            .exchange(&Sample {
                seq: k as u32,
                counts: *n,
            })
            .unwrap();
        out.push((r.status, r.volts));
    }
    assert!(fw.finish().unwrap().success());
    Some(out)
}

/// Every reply from the fault on: status `code`, exactly 0 V.
fn assert_latched(out: &[(u8, f32)], code: u8, what: &str) {
    for (k, &(st, v)) in out.iter().enumerate() {
        assert_eq!(
            (st, v.to_bits()),
            (code, 0),
            "{what}: period {} after the fault",
            k
        );
    }
    println!(
        "{what}: status {code} and 0 V for all {} periods from the fault on",
        out.len()
    );
}

#[test]
fn a_count_jump_latches_a_fault() {
    // 40 counts on θ in one period (61 mrad in 1 ms: 61 rad/s, above the 50 rad/s limit).
    let Some(out) = faulted(|fw, k, n| {
        fw.exchange(&Sample {
            seq: k,
            counts: [n[0], n[1] + 40],
        })
        .unwrap()
    }) else {
        return;
    };
    assert_latched(&out, 6, "count jump");
}

#[test]
fn a_missed_sample_latches_a_fault() {
    // Sample 200 never arrives: the firmware gets 201 after 199.
    let Some(out) = faulted(|fw, _, _| {
        fw.exchange(&Sample {
            seq: 201,
            counts: counts(&config(), 202)[201],
        })
        .unwrap()
    }) else {
        return;
    };
    assert_latched(&out, 7, "missed sample");
}

#[test]
fn a_corrupted_frame_latches_a_sensor_fault() {
    // One bit of a count flipped in transit: the frame check fails, the reading is not used.
    let Some(out) = faulted(|fw, k, n| {
        let mut buf = [0u8; Sample::<2>::LEN];
        Sample { seq: k, counts: n }.encode(&mut buf).unwrap();
        buf[13] ^= 0x10;
        fw.exchange_raw(&buf).unwrap()
    }) else {
        return;
    };
    assert_latched(&out, 5, "corrupted frame");
}

#[test]
fn a_reading_overwritten_by_a_nan_latches_a_fault() {
    // The θ count's four bytes hold an f32 NaN (0x7fc0_0000), with a valid frame check (the
    // corruption happened before the frame was made): as a count it is a jump of 2^31 - 2^22
    // counts. Counts are integers, so no NaN reaches the law through them.
    let nan_bits = f32::NAN.to_bits() as i32;
    let Some(out) = faulted(|fw, k, n| {
        fw.exchange(&Sample {
            seq: k,
            counts: [n[0], nan_bits],
        })
        .unwrap()
    }) else {
        return;
    };
    assert_latched(&out, 6, "NaN reading");
}

#[test]
fn set_ups_it_cannot_run_are_named_errors() {
    // A system the image does not hold: the host refuses before sending.
    let Some(mut fw) = firmware() else { return };
    let mut s = setup();
    s.system = name_bytes("segway").unwrap();
    match fw.setup(&s) {
        Err(PilError::UnknownSystem { name, available }) => {
            assert_eq!(name, "segway");
            assert!(
                available.iter().any(|a| a.starts_with("uips (")),
                "{available:?}"
            );
            assert!(
                available.iter().any(|a| a.starts_with("furuta (")),
                "{available:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    // Invalid parameters: the firmware itself refuses (ControlLoop::new fails there).
    let mut s = setup();
    s.params[0] = -1.0;
    assert!(matches!(fw.setup(&s), Err(PilError::SetupRefused)));
    assert!(!fw.finish().unwrap().success());
    // The set-up goes to the system it names: the Furuta pendulum's loop runs on this image.
    let Some(mut fw) = firmware() else { return };
    let p = idapbc_firmware::systems::furuta::Params::DEFAULT;
    let furuta = Setup {
        system: name_bytes("furuta").unwrap(),
        params: p.to_array(),
        config: idapbc_pil::rig::config(
            idapbc_pil::rig::rig("furuta").unwrap(),
            1000.0,
            [2048, 2048],
            [TAU, TAU],
        ),
        swingup: false,
    };
    fw.setup(&furuta).unwrap();
    let mut host =
        ControlLoop::<idapbc_firmware::systems::furuta::Model>::new(&p, &furuta.config).unwrap();
    for k in 0..100u32 {
        let n = [0, 60 - (k as i32) / 4];
        let r = fw.exchange(&Sample { seq: k, counts: n }).unwrap();
        let h = host.step_sample(n, Some(k));
        assert_eq!(
            (r.volts.to_bits(), r.status),
            (h.volts.to_bits(), h.status.code()),
            "period {k}"
        );
        assert!(!h.status.is_fault());
    }
    assert!(fw.finish().unwrap().success());
}
