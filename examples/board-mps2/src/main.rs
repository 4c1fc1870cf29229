//! The example firmware on QEMU's mps2-an386 (a Cortex-M4 with FPU): the firmware's
//! `ControlLoop` on a generated f32 file of `firmware/src/systems/`, fed one encoder
//! sample per control period by the host, over ARM semihosting (`docs/firmware.md`, "Processor
//! in the loop on QEMU").
//!
//! The image holds every system of the controller crate's list (`controller::with_systems!`),
//! or with the feature `model-law` a model file's law alone (`model_law`, at the end); the host
//! picks one at set-up. A real board builds only its own system's loop (one `ControlLoop<Model>`).
//!
//! 1. Sends [`Hello`] (protocol version, channels, the systems with their parameter counts).
//! 2. Reads [`Setup`] (the system, its model's parameters and the loop's `Config`; and, if it
//!    announces one, the [`SwingUpFrame`]: the loop then starts in the swing-up), builds the
//!    loop and answers with a [`Reply`] of status [`SETUP_ACCEPTED`], [`SETUP_UNKNOWN_SYSTEM`]
//!    or [`SETUP_REFUSED`] (invalid parameters or configuration).
//! 3. Per period: reads a [`Sample`], runs `ControlLoop::tick` with it (the frame's sequence
//!    number feeds the missed-sample check; a corrupt frame is a sensor fault), and answers
//!    with the command applied, the law's ζ and u1, its status and the SysTick ticks of the tick.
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
use idapbc_firmware::{
    Actuator, ActuatorFault, Command, ControlLoop, Counts, Law, SensorFault, Sensors, Status,
};
use idapbc_pil_protocol::{
    name_bytes, name_str, Decoded, Hello, Reply, Sample, Setup, SetupHead, SwingUpFrame,
    SystemInfo, MAX_SYSTEMS, SETUP_ACCEPTED, SETUP_REFUSED, SETUP_UNKNOWN_SYSTEM,
};

/// Encoder channels (the two configuration coordinates).
const N: usize = 2;
/// The largest set-up frame this board reads (a model of up to 200 parameters).
const SETUP_MAX: usize = 1024;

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
    fn apply(&mut self, c: &Command<f32>) -> Result<(), ActuatorFault> {
        self.last = *c;
        Ok(())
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

/// One control period of each system, `ControlLoop::tick` as `board_period_<system>`, so that
/// `scripts/no-f64.py` can check on the disassembly that it reaches no soft-double routine.
#[cfg_attr(feature = "model-law", allow(unused_macros))]
macro_rules! periods {
    ($($name:ident),*) => {
        $(
            mod $name {
                use super::{HostDrive, HostSensors};
                use idapbc_firmware::{ControlLoop, Status};

                pub type Model = idapbc_firmware::systems::$name::Model;

                #[export_name = concat!("board_period_", stringify!($name))]
                #[inline(never)]
                pub fn period(
                    ctl: &mut ControlLoop<Model>,
                    sensors: &mut HostSensors,
                    drive: &mut HostDrive,
                ) -> Status {
                    ctl.tick(sensors, drive)
                }
            }
        )*

        /// The systems of this image, in the controller's order.
        const SYSTEMS: &[(&str, usize)] = &[
            $((stringify!($name), idapbc_firmware::systems::$name::Params::NAMES.len())),*
        ];

        /// Runs the system the set-up names (its head already read).
        fn dispatch(link: &mut semihost::Link, head: &SetupHead, raw: &[u8]) -> ! {
            let name = name_str(&head.system);
            $(
                if name == Some(stringify!($name)) {
                    const P: usize = idapbc_firmware::systems::$name::Params::NAMES.len();
                    serve::<$name::Model, P>(link, raw, $name::period)
                }
            )*
            send(link, &Reply::to_setup(SETUP_UNKNOWN_SYSTEM));
            exit(false)
        }
    };
}
#[cfg(not(feature = "model-law"))]
controller::with_systems!(periods);

/// The rest of the set-up for the model `L` of `P` parameters, then the periods until the end.
fn serve<L, const P: usize>(
    link: &mut semihost::Link,
    head: &[u8],
    period: impl Fn(&mut ControlLoop<L>, &mut HostSensors, &mut HostDrive) -> Status,
) -> !
where
    L: Law<T = f32>,
{
    let mut buf = [0u8; SETUP_MAX];
    let len = Setup::<P>::LEN;
    let (Some(frame), true) = (buf.get_mut(..len), L::PARAMS.len() == P) else {
        send(link, &Reply::to_setup(SETUP_REFUSED));
        exit(false)
    };
    let Some((h, rest)) = frame.split_at_mut_checked(head.len()) else {
        exit(false)
    };
    h.copy_from_slice(head);
    if !link.read_exact(rest) {
        exit(true);
    }
    let setup = match Setup::<P>::decode(frame) {
        Decoded::Frame(s) => s,
        Decoded::End => exit(true),
        Decoded::Corrupt => exit(false),
    };
    let mut params = L::default_params();
    for (name, &v) in L::PARAMS.iter().zip(&setup.params) {
        L::set_param(&mut params, name, v);
    }
    let built = if setup.swingup {
        // The swing-up's frame follows the set-up (its region, hand-over level and wrap).
        let mut sw = [0u8; SwingUpFrame::LEN];
        if !link.read_exact(&mut sw) {
            exit(true);
        }
        match SwingUpFrame::decode(&sw) {
            Decoded::Frame(f) => ControlLoop::<L>::with_swingup(&params, &setup.config, &f.config),
            Decoded::End => exit(true),
            Decoded::Corrupt => exit(false),
        }
    } else {
        ControlLoop::<L>::new(&params, &setup.config)
    };
    let mut ctl = match built {
        Ok(c) => c,
        Err(_) => {
            send(link, &Reply::to_setup(SETUP_REFUSED));
            exit(false)
        }
    };
    send(link, &Reply::to_setup(SETUP_ACCEPTED));

    let mut sensors = HostSensors {
        sample: Err(SensorFault),
        seq: None,
    };
    let mut drive = HostDrive {
        last: Command {
            volts: 0.0,
            duty: 0.0,
            status: Status::Running,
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
                sensors.sample = Ok(s.counts);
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
        let (zeta, u1) = ctl.last_step().map_or((0.0, 0.0), |s| (s.zeta, s.u1));
        send(
            link,
            &Reply {
                seq: last_seq,
                volts: drive.last.volts,
                duty: drive.last.duty,
                zeta,
                u1,
                status: status.code(),
                ticks,
            },
        );
    }
}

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

    let mut info = [SystemInfo {
        name: [0; 16],
        params: 0,
    }; MAX_SYSTEMS];
    for (slot, &(name, p)) in info.iter_mut().zip(SYSTEMS) {
        let (Some(name), Ok(params)) = (name_bytes(name), u8::try_from(p)) else {
            exit(false)
        };
        *slot = SystemInfo { name, params };
    }
    let Some(hello) = info
        .get(..SYSTEMS.len())
        .and_then(|s| Hello::new(N as u8, s))
    else {
        exit(false)
    };
    let mut buf = [0u8; Hello::len(MAX_SYSTEMS)];
    let Some(n) = hello.encode(&mut buf) else {
        exit(false)
    };
    if buf.get(..n).is_none_or(|b| link.write(b).is_err()) {
        exit(false);
    }

    // The set-up's head names the system, whose loop reads the rest.
    let mut head = [0u8; SetupHead::LEN];
    if !link.read_exact(&mut head) {
        exit(true);
    }
    match SetupHead::decode(&head) {
        Decoded::Frame(h) => dispatch(&mut link, &h, &head),
        Decoded::End => exit(true),
        Decoded::Corrupt => exit(false),
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // The crate has no panicking path the compiler could not remove; if one is ever
    // reached, the host sees exit status 1.
    exit(false)
}

/// With the feature `model-law` (`scripts/cross.sh --model FILE.json`), the image holds the law
/// of one model file in place of the shipped systems: the standalone f32 file that `idapbc
/// codegen --float f32` wrote for it into a build directory, whose absolute path is
/// `IDAPBC_FIRMWARE_LAW` and whose stem, its model's name, `build.rs` passes on as
/// `IDAPBC_FIRMWARE_LAW_NAME`. Its period is `board_period_<name>`. (This is at the end of the
/// file so that the shipped image, debug information included, is the same with or without it.)
#[cfg(feature = "model-law")]
#[rustfmt::skip]
#[allow(dead_code, unused, clippy::all, clippy::pedantic)]
mod model_law {
    include!(env!("IDAPBC_FIRMWARE_LAW"));

    mod law {
        use super::*;
        controller::impl_law!();
    }
}

#[cfg(feature = "model-law")]
mod model_law_period {
    use super::{HostDrive, HostSensors};
    use idapbc_firmware::{ControlLoop, Status};

    pub type Model = super::model_law::Model;

    #[export_name = concat!("board_period_", env!("IDAPBC_FIRMWARE_LAW_NAME"))]
    #[inline(never)]
    pub fn period(
        ctl: &mut ControlLoop<Model>,
        sensors: &mut HostSensors,
        drive: &mut HostDrive,
    ) -> Status {
        ctl.tick(sensors, drive)
    }
}

/// The one system of this image.
#[cfg(feature = "model-law")]
const SYSTEMS: &[(&str, usize)] = &[(
    env!("IDAPBC_FIRMWARE_LAW_NAME"),
    model_law::Params::NAMES.len(),
)];

/// Runs the model file's law if the set-up names it (its head already read).
#[cfg(feature = "model-law")]
fn dispatch(link: &mut semihost::Link, head: &SetupHead, raw: &[u8]) -> ! {
    if name_str(&head.system) == Some(env!("IDAPBC_FIRMWARE_LAW_NAME")) {
        const P: usize = model_law::Params::NAMES.len();
        serve::<model_law_period::Model, P>(link, raw, model_law_period::period)
    }
    send(link, &Reply::to_setup(SETUP_UNKNOWN_SYSTEM));
    exit(false)
}
