//! The wire format of the host ↔ firmware sample exchange (processor in the loop): one sample
//! of encoder counts in, one command out, per control period. `no_std`, no heap; shared by the
//! board crate (`examples/board-mps2`, the firmware side) and the host transport
//! (`tools/pil`, which spawns QEMU). The protocol is described in `docs/firmware.md`.
//!
//! Every frame is little-endian and ends with a 32-bit FNV-1a check of the bytes before it:
//!
//! | frame | direction | layout (bytes) |
//! |---|---|---|
//! | [`Hello`] | firmware → host, once at start | `"IDPH"`, version u8, channels u8, systems S u8, 0 u8, S × (name \[u8; 16\], params u8, 0 u8 × 3), check u32 |
//! | [`Setup`] | host → firmware, once | `"IDPC"`, system name \[u8; 16\], params P u8, dead zone u8 (0 none, 1 centred at 0, 2 centred on the integral action), swing-up u8 (0 none, 1 a [`SwingUpFrame`] follows), 0 u8, params f32 × P, config f64 × 10, check u32 |
//! | [`SwingUpFrame`] | host → firmware, right after a [`Setup`] that announces it | `"IDPU"`, x* f64 × 5, P f64 × 25 (row-major), c f64, handover f64, recover u8, wrap coordinate u8 (255 none), free coordinate u8 (255 none), 0 u8, wrap counts per revolution u32, check u32 |
//! | [`Sample`] | host → firmware, per period | `"IDPS"`, seq u32, counts i32 × N, check u32 |
//! | [`Reply`] | firmware → host, per period (and once after `Setup`) | `"IDPR"`, seq u32, volts f32, duty f32, zeta f32, u1 f32, status u8, 0 u8 × 3, ticks u32, check u32 |
//! | end | host → firmware | `"IDPE"`, 0 u32 × 2, padded with zeros to the frame the firmware waits for: it exits with status 0 |
//!
//! One firmware image may hold several systems; [`Hello`] lists them with their number of
//! parameters P, and [`Setup`] names the one to run. N (the encoder channels) is fixed by the
//! firmware and announced in [`Hello`]. A frame with a wrong magic or check decodes to
//! [`Decoded::Corrupt`]; the firmware then reports a sensor fault for that period (the reading
//! cannot be trusted) rather than guessing.

#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use idapbc_firmware::{Config, SwingUpConfig};

/// The protocol version in [`Hello`].
pub const VERSION: u8 = 3;

/// Magic of [`Hello`].
pub const MAGIC_HELLO: [u8; 4] = *b"IDPH";
/// Magic of [`Setup`].
pub const MAGIC_SETUP: [u8; 4] = *b"IDPC";
/// Magic of [`Sample`].
pub const MAGIC_SAMPLE: [u8; 4] = *b"IDPS";
/// Magic of [`Reply`].
pub const MAGIC_REPLY: [u8; 4] = *b"IDPR";
/// Magic of [`SwingUpFrame`].
pub const MAGIC_SWINGUP: [u8; 4] = *b"IDPU";
/// Magic of the end frame.
pub const MAGIC_END: [u8; 4] = *b"IDPE";

/// The bytes of a system's name in [`Hello`] and [`Setup`] (NUL-padded).
pub const NAME_LEN: usize = 16;
/// The most systems one [`Hello`] can list.
pub const MAX_SYSTEMS: usize = 8;

/// The [`Reply`] status to a [`Setup`] that was accepted.
pub const SETUP_ACCEPTED: u8 = 0;
/// The [`Reply`] status to a [`Setup`] of a system the image does not hold.
pub const SETUP_UNKNOWN_SYSTEM: u8 = 254;
/// The [`Reply`] status to a [`Setup`] whose parameters or configuration are invalid.
pub const SETUP_REFUSED: u8 = 255;

/// 32-bit FNV-1a of `bytes` (the frame check).
pub fn check(bytes: &[u8]) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for &b in bytes {
        h ^= u32::from(b);
        h = h.wrapping_mul(0x0100_0193);
    }
    h
}

/// A system's name as the frames carry it: its bytes, NUL-padded; `None` if it is empty, longer
/// than [`NAME_LEN`] or holds a NUL.
pub fn name_bytes(name: &str) -> Option<[u8; NAME_LEN]> {
    let b = name.as_bytes();
    if b.is_empty() || b.len() > NAME_LEN || b.contains(&0) {
        return None;
    }
    let mut out = [0u8; NAME_LEN];
    out.get_mut(..b.len())?.copy_from_slice(b);
    Some(out)
}

/// The name in NUL-padded bytes (up to the first NUL); `None` if it is not UTF-8.
pub fn name_str(bytes: &[u8; NAME_LEN]) -> Option<&str> {
    let n = bytes.iter().position(|&b| b == 0).unwrap_or(NAME_LEN);
    core::str::from_utf8(bytes.get(..n)?).ok()
}

/// A little-endian writer over a fixed buffer; writes past the end are dropped and remembered.
struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
    overflow: bool,
}

impl<'a> Writer<'a> {
    fn new(buf: &'a mut [u8]) -> Self {
        Writer {
            buf,
            at: 0,
            overflow: false,
        }
    }

    fn bytes(&mut self, b: &[u8]) {
        match self.buf.get_mut(self.at..self.at + b.len()) {
            Some(dst) => {
                dst.copy_from_slice(b);
                self.at += b.len();
            }
            None => self.overflow = true,
        }
    }

    /// Appends the check of everything written; the frame's length, or `None` if it did not
    /// fit.
    fn finish(mut self) -> Option<usize> {
        let c = check(self.buf.get(..self.at).unwrap_or(&[]));
        self.bytes(&c.to_le_bytes());
        (!self.overflow).then_some(self.at)
    }
}

/// A little-endian reader; reads past the end give `None`.
struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const K: usize>(&mut self) -> Option<[u8; K]> {
        let s = self.buf.get(self.at..self.at + K)?;
        self.at += K;
        let mut a = [0u8; K];
        a.copy_from_slice(s);
        Some(a)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take::<1>().map(|[b]| b)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take::<4>().map(u32::from_le_bytes)
    }
    fn i32(&mut self) -> Option<i32> {
        self.take::<4>().map(i32::from_le_bytes)
    }
    fn f32(&mut self) -> Option<f32> {
        self.take::<4>().map(f32::from_le_bytes)
    }
    fn f64(&mut self) -> Option<f64> {
        self.take::<8>().map(f64::from_le_bytes)
    }
    fn f64s<const K: usize>(&mut self) -> Option<[f64; K]> {
        let mut a = [0.0; K];
        for v in &mut a {
            *v = self.f64()?;
        }
        Some(a)
    }
}

/// Whether `frame` ends with the check of the rest and starts with `magic`.
fn checked(frame: &[u8], magic: [u8; 4]) -> bool {
    let n = frame.len();
    n >= 8
        && frame.get(..4) == Some(&magic[..])
        && frame
            .get(..n - 4)
            .zip(frame.get(n - 4..))
            .is_some_and(|(body, c)| c == check(body).to_le_bytes())
}

/// Whether `frame` starts with an end frame.
fn is_end(frame: &[u8]) -> bool {
    frame.get(..12).is_some_and(|f| checked(f, MAGIC_END))
}

/// What a received frame turned out to be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decoded<T> {
    /// A well-formed frame.
    Frame(T),
    /// The end frame: stop.
    End,
    /// A wrong magic, length or check: the bytes cannot be trusted.
    Corrupt,
}

/// One system of a firmware image, as [`Hello`] lists it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SystemInfo {
    /// Its name ([`name_bytes`]), the controller crate's (`uips`, `furuta`, …).
    pub name: [u8; NAME_LEN],
    /// Its number of model parameters P.
    pub params: u8,
}

/// The firmware's greeting: protocol version, encoder channels, and the systems it can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hello {
    /// [`VERSION`].
    pub version: u8,
    /// Encoder channels N.
    pub channels: u8,
    /// How many entries of `systems` are used.
    pub count: u8,
    /// The systems, the first `count` of them.
    pub systems: [SystemInfo; MAX_SYSTEMS],
}

impl Hello {
    /// The size of the frame's head, which says how many systems follow.
    pub const HEAD_LEN: usize = 8;

    /// The frame's size with `systems` systems.
    pub const fn len(systems: usize) -> usize {
        Self::HEAD_LEN + 20 * systems + 4
    }

    /// A greeting listing `systems` (at most [`MAX_SYSTEMS`]; `None` beyond).
    pub fn new(channels: u8, systems: &[SystemInfo]) -> Option<Hello> {
        if systems.len() > MAX_SYSTEMS {
            return None;
        }
        let mut all = [SystemInfo {
            name: [0; NAME_LEN],
            params: 0,
        }; MAX_SYSTEMS];
        all.get_mut(..systems.len())?.copy_from_slice(systems);
        Some(Hello {
            version: VERSION,
            channels,
            count: systems.len() as u8,
            systems: all,
        })
    }

    /// The systems listed.
    pub fn systems(&self) -> &[SystemInfo] {
        self.systems
            .get(..usize::from(self.count))
            .unwrap_or(&self.systems)
    }

    /// The system of that name, if the image holds it.
    pub fn system(&self, name: &str) -> Option<SystemInfo> {
        let want = name_bytes(name)?;
        self.systems().iter().copied().find(|s| s.name == want)
    }

    /// Writes the frame; its length.
    pub fn encode(&self, buf: &mut [u8]) -> Option<usize> {
        let mut w = Writer::new(buf);
        w.bytes(&MAGIC_HELLO);
        w.bytes(&[self.version, self.channels, self.count, 0]);
        for s in self.systems() {
            w.bytes(&s.name);
            w.bytes(&[s.params, 0, 0, 0]);
        }
        w.finish()
    }

    /// The number of systems a frame's head announces (`None` if it is not a hello's head).
    pub fn count_in_head(head: &[u8]) -> Option<usize> {
        match head {
            [m0, m1, m2, m3, _, _, n, _, ..] if [*m0, *m1, *m2, *m3] == MAGIC_HELLO => {
                let n = usize::from(*n);
                (n <= MAX_SYSTEMS).then_some(n)
            }
            _ => None,
        }
    }

    /// Reads a whole frame (head and systems).
    pub fn decode(frame: &[u8]) -> Decoded<Hello> {
        let Some(n) = Self::count_in_head(frame) else {
            return Decoded::Corrupt;
        };
        if frame.len() != Self::len(n) || !checked(frame, MAGIC_HELLO) {
            return Decoded::Corrupt;
        }
        let mut r = Reader { buf: frame, at: 4 };
        let (Some(version), Some(channels)) = (r.u8(), r.u8()) else {
            return Decoded::Corrupt;
        };
        r.at = Self::HEAD_LEN;
        let mut systems = [SystemInfo {
            name: [0; NAME_LEN],
            params: 0,
        }; MAX_SYSTEMS];
        for s in systems.iter_mut().take(n) {
            match (r.take::<NAME_LEN>(), r.take::<4>()) {
                (Some(name), Some([params, ..])) => *s = SystemInfo { name, params },
                _ => return Decoded::Corrupt,
            }
        }
        Decoded::Frame(Hello {
            version,
            channels,
            count: n as u8,
            systems,
        })
    }
}

/// The head of a [`Setup`] frame: which system, and how long the rest is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SetupHead {
    /// The system to run ([`name_bytes`]).
    pub system: [u8; NAME_LEN],
    /// Its number of parameters P.
    pub params: u8,
}

impl SetupHead {
    /// The head's size.
    pub const LEN: usize = 4 + NAME_LEN + 4;

    /// Reads the head of a set-up frame (not checked: the check is at the end of the whole
    /// frame, [`Setup::decode`]). An end frame is [`Decoded::End`].
    pub fn decode(head: &[u8]) -> Decoded<SetupHead> {
        if is_end(head) {
            return Decoded::End;
        }
        if head.len() != Self::LEN || head.get(..4) != Some(&MAGIC_SETUP[..]) {
            return Decoded::Corrupt;
        }
        let mut r = Reader { buf: head, at: 4 };
        match (r.take::<NAME_LEN>(), r.u8()) {
            (Some(system), Some(params)) => Decoded::Frame(SetupHead { system, params }),
            _ => Decoded::Corrupt,
        }
    }
}

/// The loop's set-up, sent once by the host: the system, its model's parameters (in the order
/// of the generated `Params::NAMES`), and the loop's [`Config`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup<const P: usize> {
    /// The system to run ([`name_bytes`]).
    pub system: [u8; NAME_LEN],
    /// The model's parameters.
    pub params: [f32; P],
    /// The loop's configuration.
    pub config: Config,
    /// Whether a [`SwingUpFrame`] follows: the loop starts in the swing-up.
    pub swingup: bool,
}

impl<const P: usize> Setup<P> {
    /// The frame's size.
    pub const LEN: usize = SetupHead::LEN + 4 * P + 8 * 10 + 4;

    /// Writes the frame; its length (`None` if it does not fit or P > 255).
    pub fn encode(&self, buf: &mut [u8]) -> Option<usize> {
        let p = u8::try_from(P).ok()?;
        let c = &self.config;
        let (dz_on, dz) = match c.dead_zone {
            Some(d) => (
                match d.centre {
                    controller::Centre::Zero => 1,
                    controller::Centre::Integral => 2,
                },
                [d.v_dz, d.band],
            ),
            None => (0, [0.0, 0.0]),
        };
        let mut w = Writer::new(buf);
        w.bytes(&MAGIC_SETUP);
        w.bytes(&self.system);
        w.bytes(&[p, dz_on, u8::from(self.swingup), 0]);
        for v in self.params {
            w.bytes(&v.to_le_bytes());
        }
        for v in [
            c.rate_hz,
            c.per_count[0],
            c.per_count[1],
            c.velocity_cutoff_hz,
            c.v_max,
            c.v_supply,
            dz[0],
            dz[1],
            c.max_rate[0],
            c.max_rate[1],
        ] {
            w.bytes(&v.to_le_bytes());
        }
        w.finish()
    }

    /// Reads a whole frame of [`Setup::LEN`] bytes (head included).
    pub fn decode(frame: &[u8]) -> Decoded<Self> {
        if is_end(frame) {
            return Decoded::End;
        }
        if frame.len() != Self::LEN || !checked(frame, MAGIC_SETUP) {
            return Decoded::Corrupt;
        }
        let mut r = Reader { buf: frame, at: 4 };
        let (Some(system), Some([p, dz_on, swingup, _])) = (r.take::<NAME_LEN>(), r.take::<4>())
        else {
            return Decoded::Corrupt;
        };
        let swingup = match swingup {
            0 => false,
            1 => true,
            _ => return Decoded::Corrupt,
        };
        let centre = match dz_on {
            0 => None,
            1 => Some(controller::Centre::Zero),
            2 => Some(controller::Centre::Integral),
            _ => return Decoded::Corrupt,
        };
        if usize::from(p) != P {
            return Decoded::Corrupt;
        }
        let mut params = [0.0f32; P];
        for v in &mut params {
            match r.f32() {
                Some(x) => *v = x,
                None => return Decoded::Corrupt,
            }
        }
        let Some(c) = r.f64s::<10>() else {
            return Decoded::Corrupt;
        };
        let [rate_hz, pc0, pc1, velocity_cutoff_hz, v_max, v_supply, v_dz, band, mr0, mr1] = c;
        Decoded::Frame(Setup {
            system,
            params,
            config: Config {
                rate_hz,
                per_count: [pc0, pc1],
                velocity_cutoff_hz,
                v_max,
                v_supply,
                dead_zone: centre.map(|centre| controller::DeadZone { v_dz, band, centre }),
                max_rate: [mr0, mr1],
            },
            swingup,
        })
    }
}

/// The swing-up's settings (`idapbc_firmware::SwingUpConfig`: the certified region, the
/// hand-over level, how the angle wraps), sent right after a [`Setup`] whose `swingup` is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingUpFrame {
    /// The settings.
    pub config: SwingUpConfig,
}

/// "None" for a coordinate byte.
const NO_COORDINATE: u8 = 255;

impl SwingUpFrame {
    /// The frame's size.
    pub const LEN: usize = 4 + 8 * 32 + 4 + 4 + 4;

    /// Writes the frame; its length (`None` if it does not fit, or a coordinate is ≥ 255).
    pub fn encode(&self, buf: &mut [u8]) -> Option<usize> {
        let c = &self.config;
        let coord = |i: Option<usize>| match i {
            None => Some(NO_COORDINATE),
            Some(i) => u8::try_from(i).ok().filter(|&b| b != NO_COORDINATE),
        };
        let wrap = coord(c.wrap.map(|w| w.0))?;
        let free = coord(c.free)?;
        let mut w = Writer::new(buf);
        w.bytes(&MAGIC_SWINGUP);
        for v in c.x_star.iter().chain(c.p.iter().flatten()) {
            w.bytes(&v.to_le_bytes());
        }
        w.bytes(&c.c.to_le_bytes());
        w.bytes(&c.handover.to_le_bytes());
        w.bytes(&[u8::from(c.recover), wrap, free, 0]);
        w.bytes(&c.wrap.map_or(0, |w| w.1).to_le_bytes());
        w.finish()
    }

    /// Reads a whole frame of [`SwingUpFrame::LEN`] bytes.
    pub fn decode(frame: &[u8]) -> Decoded<Self> {
        if is_end(frame) {
            return Decoded::End;
        }
        if frame.len() != Self::LEN || !checked(frame, MAGIC_SWINGUP) {
            return Decoded::Corrupt;
        }
        let mut r = Reader { buf: frame, at: 4 };
        let Some(v) = r.f64s::<32>() else {
            return Decoded::Corrupt;
        };
        let (Some([recover, wrap, free, _]), Some(cpr)) = (r.take::<4>(), r.u32()) else {
            return Decoded::Corrupt;
        };
        let recover = match recover {
            0 => false,
            1 => true,
            _ => return Decoded::Corrupt,
        };
        let coord = |b: u8| (b != NO_COORDINATE).then_some(usize::from(b));
        let x_star = core::array::from_fn(|i| v[i]);
        let p = core::array::from_fn(|i| core::array::from_fn(|j| v[5 + 5 * i + j]));
        Decoded::Frame(SwingUpFrame {
            config: SwingUpConfig {
                x_star,
                p,
                c: v[30],
                handover: v[31],
                recover,
                wrap: coord(wrap).map(|i| (i, cpr)),
                free: coord(free),
            },
        })
    }
}

/// One period's encoder sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sample<const N: usize> {
    /// The sample's sequence number: +1 (wrapping) per period. A gap is a missed sample.
    pub seq: u32,
    /// The counts, per channel.
    pub counts: [i32; N],
}

impl<const N: usize> Sample<N> {
    /// The frame's size (also that of the end frame when N = 1; see [`Sample::decode`]).
    pub const LEN: usize = 4 + 4 + 4 * N + 4;

    /// Writes the frame; its length.
    pub fn encode(&self, buf: &mut [u8]) -> Option<usize> {
        let mut w = Writer::new(buf);
        w.bytes(&MAGIC_SAMPLE);
        w.bytes(&self.seq.to_le_bytes());
        for c in self.counts {
            w.bytes(&c.to_le_bytes());
        }
        w.finish()
    }

    /// Reads a frame of [`Sample::LEN`] bytes. The end frame is recognised by its first 12
    /// bytes (it is padded with zeros to [`Sample::LEN`]).
    pub fn decode(frame: &[u8]) -> Decoded<Self> {
        if is_end(frame) {
            return Decoded::End;
        }
        if frame.len() != Self::LEN || !checked(frame, MAGIC_SAMPLE) {
            return Decoded::Corrupt;
        }
        let mut r = Reader { buf: frame, at: 4 };
        let Some(seq) = r.u32() else {
            return Decoded::Corrupt;
        };
        let mut counts = [0i32; N];
        for c in &mut counts {
            match r.i32() {
                Some(v) => *c = v,
                None => return Decoded::Corrupt,
            }
        }
        Decoded::Frame(Sample { seq, counts })
    }
}

/// The end frame, padded with zeros to `len` bytes (the size of the frame the firmware is
/// waiting for, at least 12). Returns its length.
pub fn encode_end(buf: &mut [u8], len: usize) -> Option<usize> {
    let mut w = Writer::new(buf);
    w.bytes(&MAGIC_END);
    w.bytes(&[0; 4]);
    let n = w.finish()?;
    let pad = buf.get_mut(n..len)?;
    pad.fill(0);
    Some(len)
}

/// One period's command, as the firmware applied it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reply {
    /// The sequence number of the sample it answers (of the last good one after a corrupt
    /// frame; 0 for the reply to [`Setup`]).
    pub seq: u32,
    /// The voltage applied (V); 0 after a fault.
    pub volts: f32,
    /// The duty applied, `volts / v_supply`.
    pub duty: f32,
    /// The ζ the law used at this period (that of the last successful step after a fault).
    pub zeta: f32,
    /// The law's u1 (37) at this period (that of the last successful step after a fault).
    pub u1: f32,
    /// [`idapbc_firmware::Status::code`]; after [`Setup`]: [`SETUP_ACCEPTED`], [`SETUP_UNKNOWN_SYSTEM`]
    /// or [`SETUP_REFUSED`].
    pub status: u8,
    /// SysTick ticks the period took on the firmware (read, step, apply), 0 if not measured.
    pub ticks: u32,
}

impl Reply {
    /// The frame's size.
    pub const LEN: usize = 4 + 4 * 5 + 4 + 4 + 4;

    /// The answer to a set-up.
    pub fn to_setup(status: u8) -> Reply {
        Reply {
            seq: 0,
            volts: 0.0,
            duty: 0.0,
            zeta: 0.0,
            u1: 0.0,
            status,
            ticks: 0,
        }
    }

    /// Writes the frame; its length.
    pub fn encode(&self, buf: &mut [u8]) -> Option<usize> {
        let mut w = Writer::new(buf);
        w.bytes(&MAGIC_REPLY);
        w.bytes(&self.seq.to_le_bytes());
        for v in [self.volts, self.duty, self.zeta, self.u1] {
            w.bytes(&v.to_le_bytes());
        }
        w.bytes(&[self.status, 0, 0, 0]);
        w.bytes(&self.ticks.to_le_bytes());
        w.finish()
    }

    /// Reads a frame of [`Reply::LEN`] bytes.
    pub fn decode(frame: &[u8]) -> Decoded<Reply> {
        if frame.len() != Self::LEN || !checked(frame, MAGIC_REPLY) {
            return Decoded::Corrupt;
        }
        let mut r = Reader { buf: frame, at: 4 };
        let (Some(seq), Some(volts), Some(duty), Some(zeta), Some(u1), Some(st), Some(ticks)) = (
            r.u32(),
            r.f32(),
            r.f32(),
            r.f32(),
            r.f32(),
            r.take::<4>(),
            r.u32(),
        ) else {
            return Decoded::Corrupt;
        };
        Decoded::Frame(Reply {
            seq,
            volts,
            duty,
            zeta,
            u1,
            status: st[0],
            ticks,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> Config {
        Config::from_encoders(1000.0, [4096, 2048], [0.12, core::f64::consts::TAU], 12.0)
            .with_max_rate([10.0, 50.0])
    }

    #[test]
    fn every_frame_round_trips() {
        let sys = [
            SystemInfo {
                name: name_bytes("uips").unwrap(),
                params: 18,
            },
            SystemInfo {
                name: name_bytes("furuta").unwrap(),
                params: 19,
            },
        ];
        let h = Hello::new(2, &sys).unwrap();
        let mut buf = [0u8; 256];
        let n = h.encode(&mut buf).unwrap();
        assert_eq!(n, Hello::len(2));
        assert_eq!(Hello::count_in_head(&buf[..Hello::HEAD_LEN]), Some(2));
        assert_eq!(Hello::decode(&buf[..n]), Decoded::Frame(h));
        assert_eq!(h.system("furuta").map(|s| s.params), Some(19));
        assert_eq!(h.system("iwp"), None);
        assert_eq!(name_str(&h.systems()[0].name), Some("uips"));

        for dead_zone in [
            None,
            Some(controller::DeadZone {
                v_dz: 2.0,
                band: 0.2,
                centre: controller::Centre::Zero,
            }),
            Some(controller::DeadZone {
                v_dz: 1.5,
                band: 0.1,
                centre: controller::Centre::Integral,
            }),
        ] {
            let s = Setup::<3> {
                system: name_bytes("uips").unwrap(),
                params: [1.5, -2.0, 1e-3],
                config: Config {
                    dead_zone,
                    ..config()
                },
                swingup: dead_zone.is_some(),
            };
            let n = s.encode(&mut buf).unwrap();
            assert_eq!(n, Setup::<3>::LEN);
            let head = SetupHead::decode(&buf[..SetupHead::LEN]);
            assert_eq!(
                head,
                Decoded::Frame(SetupHead {
                    system: s.system,
                    params: 3
                })
            );
            assert_eq!(Setup::<3>::decode(&buf[..n]), Decoded::Frame(s));
            // The wrong P is not this frame.
            assert_eq!(Setup::<4>::decode(&buf[..n]), Decoded::Corrupt);
        }

        for (wrap, free, recover) in [(Some((0, 4096)), Some(1), true), (None, None, false)] {
            let f = SwingUpFrame {
                config: SwingUpConfig {
                    x_star: [0.0, 0.1, 0.0, 0.0, -0.5],
                    p: core::array::from_fn(|i| core::array::from_fn(|j| (i * 5 + j) as f64)),
                    c: 2.5e-2,
                    handover: 0.5,
                    recover,
                    wrap,
                    free,
                },
            };
            let mut big = [0u8; 512];
            let n = f.encode(&mut big).unwrap();
            assert_eq!(n, SwingUpFrame::LEN);
            assert_eq!(SwingUpFrame::decode(&big[..n]), Decoded::Frame(f));
            big[100] ^= 1;
            assert_eq!(SwingUpFrame::decode(&big[..n]), Decoded::Corrupt);
        }

        let s = Sample {
            seq: 7,
            counts: [-3, 1 << 20],
        };
        let n = s.encode(&mut buf).unwrap();
        assert_eq!(Sample::<2>::decode(&buf[..n]), Decoded::Frame(s));

        let r = Reply {
            seq: 9,
            volts: -12.0,
            duty: -1.0,
            zeta: 0.25,
            u1: 3.5,
            status: 1,
            ticks: 1234,
        };
        let n = r.encode(&mut buf).unwrap();
        assert_eq!(n, Reply::LEN);
        assert_eq!(Reply::decode(&buf[..n]), Decoded::Frame(r));
    }

    #[test]
    fn a_flipped_bit_or_a_short_buffer_is_corrupt_and_the_end_frame_is_seen_everywhere() {
        let mut buf = [0u8; Sample::<2>::LEN];
        Sample {
            seq: 1,
            counts: [5, 6],
        }
        .encode(&mut buf)
        .unwrap();
        for bit in 0..8 * buf.len() {
            let mut b = buf;
            b[bit / 8] ^= 1 << (bit % 8);
            assert_eq!(Sample::<2>::decode(&b), Decoded::Corrupt, "bit {bit}");
        }
        assert_eq!(Sample::<2>::decode(&buf[..buf.len() - 1]), Decoded::Corrupt);
        let mut small = [0u8; 8];
        assert_eq!(
            Sample {
                seq: 1,
                counts: [5, 6]
            }
            .encode(&mut small),
            None
        );
        let mut end = [0u8; 128];
        for len in [Sample::<2>::LEN, SetupHead::LEN, Setup::<3>::LEN] {
            encode_end(&mut end, len).unwrap();
            assert_eq!(Sample::<2>::decode(&end[..Sample::<2>::LEN]), Decoded::End);
            assert_eq!(SetupHead::decode(&end[..SetupHead::LEN]), Decoded::End);
            assert_eq!(Setup::<3>::decode(&end[..Setup::<3>::LEN]), Decoded::End);
        }
        assert_eq!(encode_end(&mut end, 8), None);
    }

    #[test]
    fn names_are_checked() {
        assert_eq!(name_bytes(""), None);
        assert_eq!(name_bytes("a-name-longer-than-16"), None);
        assert_eq!(name_bytes("nul\0"), None);
        assert!(name_bytes("sixteen-bytes-ok").is_some());
        assert_eq!(
            name_str(&name_bytes("sixteen-bytes-ok").unwrap()),
            Some("sixteen-bytes-ok")
        );
        let mut bad = [0u8; NAME_LEN];
        bad[0] = 0xff;
        assert_eq!(name_str(&bad), None);
        assert_eq!(
            Hello::new(
                2,
                &[SystemInfo {
                    name: bad,
                    params: 1
                }; 9]
            ),
            None
        );
    }
}
