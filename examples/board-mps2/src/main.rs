//! The example firmware on QEMU's mps2-an386 (a Cortex-M4 with FPU): `ControlLoopF32` (the
//! generated f32 iIDA-PBC of `examples/firmware`) fed one encoder sample per control period by
//! the host, over ARM semihosting (`docs/firmware.md`, "Processor in the loop on QEMU").
//!
//! 1. Sends [`Hello`] (protocol version, channels, parameters).
//! 2. Reads [`Setup`] (the model's parameters and the loop's `Config`), builds the loop and
//!    answers with a [`Reply`] of status 0 (accepted) or 255 (refused: invalid parameters).
//! 3. Per period: reads a [`Sample`], runs `ControlLoop::tick` with it (the frame's sequence
//!    number feeds the missed-sample check; a corrupt frame is a sensor fault), and answers
//!    with the command applied, its status and the SysTick ticks of the tick.
//! 4. Exits through semihosting (status 0) on the end frame or when the host closes the link.
//!
//! The board layer is the two traits of `idapbc_firmware`: [`HostSensors`] (the sample the
//! host sent) and [`HostDrive`] (keeps the command for the reply). On a real board these are
//! the timers in encoder mode and the H-bridge's PWM.

#![no_std]
#![no_main]

mod semihost;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use idapbc_firmware::exchange::{Decoded, Hello, Reply, Sample, Setup, VERSION};
use idapbc_firmware::uips_f32::Params;
use idapbc_firmware::{Actuator, Command, ControlLoopF32, Counts, SensorFault, Sensors};

/// Encoder channels (x, θ).
const N: usize = 2;
/// The model's parameters.
const P: usize = Params::NAMES.len();

/// The sample of this period, as the host sent it.
pub struct HostSensors {
    sample: Result<Counts, SensorFault>,
    seq: Option<u32>,
}

impl Sensors for HostSensors {
    fn read(&mut self) -> Result<Counts, SensorFault> {
        self.sample
    }

    fn sequence(&self) -> Option<u32> {
        self.seq
    }
}

/// The "H-bridge": keeps the last command for the reply.
pub struct HostDrive {
    last: Command<f32>,
}

impl Actuator<f32> for HostDrive {
    fn apply(&mut self, c: &Command<f32>) {
        self.last = *c;
    }
}

fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Not reached under QEMU; on a debugger without semihosting exit, stop here.
    loop {
        cortex_m::asm::wfi();
    }
}

fn send(link: &mut semihost::Link, reply: &Reply) {
    let mut buf = [0u8; Reply::LEN];
    if reply.encode(&mut buf).is_none() || link.write(&buf).is_err() {
        exit(false);
    }
}

/// One control period: `ControlLoop::tick`. Its own symbol, so that `scripts/no-f64.py` can
/// check on the disassembly that nothing it reaches is a soft-double routine.
#[no_mangle]
#[inline(never)]
pub fn board_period(
    ctl: &mut ControlLoopF32,
    sensors: &mut HostSensors,
    drive: &mut HostDrive,
) -> idapbc_firmware::Status {
    ctl.tick(sensors, drive)
}

use board_period as period;

#[entry]
fn main() -> ! {
    let Some(mut link) = semihost::Link::open() else {
        exit(false)
    };
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        exit(false)
    };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0x00ff_ffff);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();

    let mut buf = [0u8; Setup::<P, N>::LEN];
    let hello = Hello {
        version: VERSION,
        channels: N as u8,
        params: P as u8,
    };
    let Some(n) = hello.encode(&mut buf) else {
        exit(false)
    };
    if link.write(&buf[..n]).is_err() {
        exit(false);
    }

    // The set-up.
    if !link.read_exact(&mut buf) {
        exit(true);
    }
    let setup = match Setup::<P, N>::decode(&buf) {
        Decoded::Frame(s) => s,
        Decoded::End => exit(true),
        Decoded::Corrupt => exit(false),
    };
    let params = Params::from_array(setup.params);
    let mut ctl = match ControlLoopF32::new(&params, &setup.loop_config()) {
        Ok(c) => c,
        Err(_) => {
            send(
                &mut link,
                &Reply {
                    seq: 0,
                    volts: 0.0,
                    duty: 0.0,
                    status: 255,
                    ticks: 0,
                },
            );
            exit(false)
        }
    };
    send(
        &mut link,
        &Reply {
            seq: 0,
            volts: 0.0,
            duty: 0.0,
            status: 0,
            ticks: 0,
        },
    );

    let mut sensors = HostSensors {
        sample: Err(SensorFault),
        seq: None,
    };
    let mut drive = HostDrive {
        last: Command {
            volts: 0.0,
            duty: 0.0,
            status: idapbc_firmware::Status::Running,
        },
    };
    let mut frame = [0u8; Sample::<N>::LEN];
    let mut last_seq = 0u32;
    loop {
        if !link.read_exact(&mut frame) {
            exit(true);
        }
        match Sample::<N>::decode(&frame) {
            Decoded::Frame(s) => {
                let [x, theta] = s.counts;
                sensors.sample = Ok(Counts { x, theta });
                sensors.seq = Some(s.seq);
                last_seq = s.seq;
            }
            Decoded::End => exit(true),
            Decoded::Corrupt => {
                sensors.sample = Err(SensorFault);
                sensors.seq = None;
            }
        }
        let t0 = cortex_m::peripheral::SYST::get_current();
        let status = period(&mut ctl, &mut sensors, &mut drive);
        let t1 = cortex_m::peripheral::SYST::get_current();
        // SysTick counts down, modulo 2^24.
        let ticks = t0.wrapping_sub(t1) & 0x00ff_ffff;
        send(
            &mut link,
            &Reply {
                seq: last_seq,
                volts: drive.last.volts,
                duty: drive.last.duty,
                status: status.code(),
                ticks,
            },
        );
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // The crate has no panicking path the compiler could not remove; if one is ever
    // reached, the host sees exit status 1.
    exit(false)
}
