//! The host side of the processor-in-the-loop exchange (`docs/firmware.md`): spawns the board
//! firmware (`examples/board-mps2`) in `qemu-system-arm -machine mps2-an386`, and trades one
//! encoder [`Sample`] for one [`Reply`] (voltage, duty, status, ticks) per control period over
//! the firmware's semihosting standard input and output.
//!
//! ```no_run
//! use idapbc_pil_protocol::{name_bytes, Sample, Setup};
//! use idapbc_firmware::systems::uips::Params;
//! use idapbc_firmware::Config;
//! use idapbc_pil::Firmware;
//! let config = Config::from_encoders(1000.0, [4096, 4096], [0.12, std::f64::consts::TAU], 12.0);
//! let setup = Setup {
//!     system: name_bytes("uips").unwrap(),
//!     params: Params::DEFAULT.to_array(),
//!     config,
//!     swingup: false,
//! };
//! let mut fw = Firmware::spawn(&Firmware::default_elf()).unwrap();
//! fw.setup(&setup).unwrap();
//! let r = fw.exchange(&Sample { seq: 0, counts: [0, 65] }).unwrap();
//! println!("{} V, status {}", r.volts, r.status);
//! fw.finish().unwrap();
//! ```
//!
//! The crate root is only the transport. [`harness`] runs a scenario's plant with the firmware
//! in the loop (and the same loop on the host, for comparison), [`rig`] holds each system's
//! encoders, supply and plausible rates, and the `pil` binary (`scripts/pil.sh`) is the command.

#![forbid(unsafe_code)]

pub mod harness;
pub mod rig;

/// The f32 law of a model file, when the build names one (`IDAPBC_FIRMWARE_LAW`, set by
/// `scripts/pil.sh`; `build.rs`): the standalone file that `scripts/cross.sh --model` generated
/// for the firmware image, compiled here too, so that the software in the loop is the same law.
/// [`harness::run`] runs a scenario of that model file on it, once it has checked that
/// [`model_law::SOURCE`] is what codegen makes of the scenario's model file now.
#[cfg(model_law)]
#[rustfmt::skip]
#[allow(dead_code, unused, missing_docs, clippy::all, clippy::pedantic)]
pub mod model_law {
    include!(env!("IDAPBC_FIRMWARE_LAW"));

    /// The system's name: the model's, the generated file's stem.
    pub const NAME: &str = env!("IDAPBC_FIRMWARE_LAW_NAME");
    /// The generated file this module was compiled from.
    pub const SOURCE: &str = include_str!(env!("IDAPBC_FIRMWARE_LAW"));

    mod law {
        use super::*;
        controller::impl_law!();
    }
}

use std::fmt;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::Duration;

use idapbc_pil_protocol::{
    encode_end, name_str, Decoded, Hello, Reply, Sample, Setup, SetupHead, SwingUpFrame,
    SETUP_ACCEPTED, SETUP_UNKNOWN_SYSTEM, VERSION,
};

/// What can go wrong on the host side of the exchange.
#[derive(Debug)]
pub enum PilError {
    /// QEMU could not be started (not installed: `scripts/setup-cross.sh`).
    Spawn {
        /// The program.
        program: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The firmware image does not exist (build it: `scripts/cross.sh`).
    NoFirmware {
        /// The path looked at.
        path: PathBuf,
    },
    /// Writing to QEMU failed (it exited).
    Io {
        /// What was being done.
        doing: &'static str,
        /// The operating system's reason.
        message: String,
    },
    /// The firmware sent nothing within the time-out, or closed its output.
    NoAnswer {
        /// What was expected.
        waiting_for: &'static str,
        /// QEMU's standard error so far.
        stderr: String,
    },
    /// The firmware's frame was malformed, or of another protocol version or size.
    Protocol {
        /// What was wrong.
        what: String,
    },
    /// The firmware refused the set-up (invalid parameters or configuration).
    SetupRefused,
    /// The firmware image does not hold the system asked for (or with another number of
    /// parameters).
    UnknownSystem {
        /// The system asked for.
        name: String,
        /// What the image holds: `name (P parameters)`.
        available: Vec<String>,
    },
}

impl fmt::Display for PilError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PilError::Spawn { program, message } => {
                write!(
                    f,
                    "cannot start {}: {message} (run scripts/setup-cross.sh)",
                    program.display()
                )
            }
            PilError::NoFirmware { path } => {
                write!(
                    f,
                    "no firmware image at {} (run scripts/cross.sh)",
                    path.display()
                )
            }
            PilError::Io { doing, message } => write!(f, "{doing}: {message}"),
            PilError::NoAnswer {
                waiting_for,
                stderr,
            } => {
                write!(
                    f,
                    "the firmware did not send {waiting_for}; QEMU's stderr: {stderr:?}"
                )
            }
            PilError::Protocol { what } => write!(f, "protocol error: {what}"),
            PilError::SetupRefused => {
                f.write_str("the firmware refused the set-up (invalid parameters)")
            }
            PilError::UnknownSystem { name, available } => write!(
                f,
                "the firmware image has no system `{name}`; it holds {}",
                available.join(", ")
            ),
        }
    }
}

impl std::error::Error for PilError {}

/// How long to wait for one frame (QEMU starts in well under a second; a period takes
/// microseconds of host time).
const TIMEOUT: Duration = Duration::from_secs(20);

/// The firmware running in QEMU, after its [`Hello`].
pub struct Firmware {
    child: Child,
    stdin: Option<ChildStdin>,
    bytes: Receiver<Vec<u8>>,
    pending: Vec<u8>,
    stderr: Receiver<Vec<u8>>,
    stderr_text: Vec<u8>,
    hello: Hello,
    /// The size of the frame the firmware waits for (the end frame is padded to it).
    waiting_len: usize,
}

/// The QEMU command line that runs `elf` (everything but the pipes): the mps2-an386 machine
/// (Cortex-M4 with FPU), semihosting on the process's standard input and output, and
/// `-icount shift=0` (one instruction per nanosecond of virtual time: deterministic SysTick
/// counts).
pub fn qemu_command(elf: &Path) -> Command {
    let mut c = Command::new(qemu_program());
    c.args([
        "-machine",
        "mps2-an386",
        "-cpu",
        "cortex-m4",
        "-nodefaults",
        "-display",
        "none",
        "-nic",
        "none",
        "-semihosting-config",
        "enable=on,target=native",
        "-icount",
        "shift=0",
        "-kernel",
    ]);
    c.arg(elf);
    c
}

/// `$IDAPBC_QEMU`, else `qemu-system-arm` on the `PATH`.
pub fn qemu_program() -> PathBuf {
    std::env::var_os("IDAPBC_QEMU").map_or_else(|| PathBuf::from("qemu-system-arm"), PathBuf::from)
}

fn pump(mut r: impl Read + Send + 'static) -> Receiver<Vec<u8>> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        loop {
            match r.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    if tx.send(buf[..n].to_vec()).is_err() {
                        break;
                    }
                }
            }
        }
    });
    rx
}

impl Firmware {
    /// The image that `scripts/cross.sh` builds: `$IDAPBC_BOARD_ELF`, else
    /// `target/cross/thumbv7em-none-eabihf/release/board` of this workspace.
    pub fn default_elf() -> PathBuf {
        std::env::var_os("IDAPBC_BOARD_ELF").map_or_else(
            || {
                Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("../../target/cross/thumbv7em-none-eabihf/release/board")
            },
            PathBuf::from,
        )
    }

    /// Starts `elf` in QEMU and reads its [`Hello`].
    pub fn spawn(elf: &Path) -> Result<Firmware, PilError> {
        if !elf.is_file() {
            return Err(PilError::NoFirmware {
                path: elf.to_path_buf(),
            });
        }
        let mut child = qemu_command(elf)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| PilError::Spawn {
                program: qemu_program(),
                message: e.to_string(),
            })?;
        let stdin = child.stdin.take();
        let out = child.stdout.take().ok_or(PilError::Io {
            doing: "opening QEMU's standard output",
            message: "no pipe".into(),
        })?;
        let err = child.stderr.take().ok_or(PilError::Io {
            doing: "opening QEMU's standard error",
            message: "no pipe".into(),
        })?;
        let mut fw = Firmware {
            child,
            stdin,
            bytes: pump(out),
            pending: Vec::new(),
            stderr: pump(err),
            stderr_text: Vec::new(),
            hello: Hello {
                version: 0,
                channels: 0,
                count: 0,
                systems: [idapbc_pil_protocol::SystemInfo {
                    name: [0; idapbc_pil_protocol::NAME_LEN],
                    params: 0,
                }; idapbc_pil_protocol::MAX_SYSTEMS],
            },
            waiting_len: SetupHead::LEN,
        };
        let mut frame = fw.read_frame(Hello::HEAD_LEN, "its hello")?;
        let Some(n) = Hello::count_in_head(&frame) else {
            return Err(PilError::Protocol {
                what: format!("bad hello {frame:02x?}"),
            });
        };
        frame.extend(fw.read_frame(Hello::len(n) - Hello::HEAD_LEN, "its hello")?);
        fw.hello = match Hello::decode(&frame) {
            Decoded::Frame(h) => h,
            _ => {
                return Err(PilError::Protocol {
                    what: format!("bad hello {frame:02x?}"),
                })
            }
        };
        if fw.hello.version != VERSION {
            return Err(PilError::Protocol {
                what: format!(
                    "firmware speaks version {}, this host {VERSION}",
                    fw.hello.version
                ),
            });
        }
        Ok(fw)
    }

    /// The firmware's [`Hello`].
    pub fn hello(&self) -> Hello {
        self.hello
    }

    /// The systems the image holds, as `name (P parameters)`.
    pub fn systems(&self) -> Vec<String> {
        self.hello
            .systems()
            .iter()
            .map(|s| {
                format!(
                    "{} ({} parameters)",
                    name_str(&s.name).unwrap_or("?"),
                    s.params
                )
            })
            .collect()
    }

    /// Sends the set-up; the firmware's answer must be "accepted". The system must be one the
    /// image holds, with P parameters.
    pub fn setup<const P: usize>(&mut self, s: &Setup<P>) -> Result<(), PilError> {
        self.setup_with(s, None)
    }

    /// [`Firmware::setup`], with the swing-up's frame after it when `swingup` is given (then
    /// `s.swingup` must say so, and the loop starts in the swing-up).
    pub fn setup_with<const P: usize>(
        &mut self,
        s: &Setup<P>,
        swingup: Option<&SwingUpFrame>,
    ) -> Result<(), PilError> {
        if s.swingup != swingup.is_some() {
            return Err(PilError::Protocol {
                what: "the set-up's swing-up flag and the swing-up frame disagree".into(),
            });
        }
        let name = name_str(&s.system).unwrap_or("?").to_string();
        let known = self
            .hello
            .systems()
            .iter()
            .any(|i| i.name == s.system && usize::from(i.params) == P);
        if !known {
            return Err(PilError::UnknownSystem {
                name,
                available: self.systems(),
            });
        }
        let mut buf = vec![0u8; Setup::<P>::LEN];
        s.encode(&mut buf).ok_or(PilError::Protocol {
            what: "set-up does not fit".into(),
        })?;
        if let Some(f) = swingup {
            let at = buf.len();
            buf.resize(at + SwingUpFrame::LEN, 0);
            f.encode(&mut buf[at..]).ok_or(PilError::Protocol {
                what: "the swing-up frame does not fit (a coordinate ≥ 255?)".into(),
            })?;
        }
        self.write(&buf, "sending the set-up")?;
        self.waiting_len = Sample::<2>::LEN;
        let r = self.read_reply("the set-up's answer")?;
        match r.status {
            SETUP_ACCEPTED => Ok(()),
            SETUP_UNKNOWN_SYSTEM => Err(PilError::UnknownSystem {
                name,
                available: self.systems(),
            }),
            _ => Err(PilError::SetupRefused),
        }
    }

    /// One period: sends `sample`, returns the firmware's reply.
    pub fn exchange(&mut self, sample: &Sample<2>) -> Result<Reply, PilError> {
        let mut buf = [0u8; Sample::<2>::LEN];
        sample.encode(&mut buf).ok_or(PilError::Protocol {
            what: "sample does not fit".into(),
        })?;
        self.exchange_raw(&buf)
    }

    /// One period with the frame's bytes as given (to inject corrupted frames); `frame` must
    /// have the length of a sample frame.
    pub fn exchange_raw(&mut self, frame: &[u8]) -> Result<Reply, PilError> {
        if frame.len() != Sample::<2>::LEN || self.waiting_len != Sample::<2>::LEN {
            return Err(PilError::Protocol {
                what: format!(
                    "a sample frame is {} bytes (after the set-up), not {}",
                    Sample::<2>::LEN,
                    frame.len()
                ),
            });
        }
        self.write(frame, "sending a sample")?;
        self.read_reply("a reply")
    }

    /// Sends the end frame and waits for QEMU to exit; its exit status (success when the
    /// firmware stopped normally).
    pub fn finish(mut self) -> Result<ExitStatus, PilError> {
        let mut buf = vec![0u8; self.waiting_len];
        let n = buf.len();
        encode_end(&mut buf, n).ok_or(PilError::Protocol {
            what: "end frame".into(),
        })?;
        // QEMU may already have exited after a refused set-up; then the write fails.
        let _ = self.write(&buf, "sending the end frame");
        drop(self.stdin.take());
        self.child.wait().map_err(|e| PilError::Io {
            doing: "waiting for QEMU",
            message: e.to_string(),
        })
    }

    fn write(&mut self, bytes: &[u8], doing: &'static str) -> Result<(), PilError> {
        let stdin = self.stdin.as_mut().ok_or(PilError::Io {
            doing,
            message: "closed".into(),
        })?;
        stdin
            .write_all(bytes)
            .and_then(|()| stdin.flush())
            .map_err(|e| PilError::Io {
                doing,
                message: e.to_string(),
            })
    }

    fn read_reply(&mut self, waiting_for: &'static str) -> Result<Reply, PilError> {
        let frame = self.read_frame(Reply::LEN, waiting_for)?;
        match Reply::decode(&frame) {
            Decoded::Frame(r) => Ok(r),
            _ => Err(PilError::Protocol {
                what: format!("bad reply {frame:02x?}"),
            }),
        }
    }

    fn read_frame(&mut self, len: usize, waiting_for: &'static str) -> Result<Vec<u8>, PilError> {
        while self.pending.len() < len {
            match self.bytes.recv_timeout(TIMEOUT) {
                Ok(b) => self.pending.extend_from_slice(&b),
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => {
                    while let Ok(e) = self.stderr.try_recv() {
                        self.stderr_text.extend_from_slice(&e);
                    }
                    return Err(PilError::NoAnswer {
                        waiting_for,
                        stderr: String::from_utf8_lossy(&self.stderr_text).into_owned(),
                    });
                }
            }
        }
        Ok(self.pending.drain(..len).collect())
    }
}

impl Drop for Firmware {
    fn drop(&mut self) {
        // A firmware that is still running (a failed test) is stopped; QEMU is our child.
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
