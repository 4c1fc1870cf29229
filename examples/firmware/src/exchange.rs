//! The wire format of the host ↔ firmware sample exchange (processor in the loop): one sample
//! of encoder counts in, one command out, per control period. `no_std`, no heap; shared by the
//! board crate (`examples/board-mps2`, the firmware side) and the host transport
//! (`examples/pil`, which spawns QEMU). The protocol is described in `docs/firmware.md`.
//!
//! Every frame is little-endian and ends with a 32-bit FNV-1a check of the bytes before it:
//!
//! | frame | direction | layout (bytes) |
//! |---|---|---|
//! | [`Hello`] | firmware → host, once at start | `"IDPH"`, version u8, channels u8, params u8, 0 u8, check u32 |
//! | [`Setup`] | host → firmware, once | `"IDPC"`, params f32 × P, config f64 × 7, max rate f64 × N, check u32 |
//! | [`Sample`] | host → firmware, per period | `"IDPS"`, seq u32, counts i32 × N, check u32 |
//! | [`Reply`] | firmware → host, per period (and once after `Setup`) | `"IDPR"`, seq u32, volts f32, duty f32, status u8, 0 u8 × 3, ticks u32, check u32 |
//! | end | host → firmware | `"IDPE"`, 0 u32 × 2: the firmware exits with status 0 |
//!
//! N (the encoder channels) and P (the model's parameters) are fixed by the firmware and
//! announced in [`Hello`]. A frame with a wrong magic or check decodes to
//! [`Decoded::Corrupt`]; the firmware then reports a sensor fault for that period (the reading
//! cannot be trusted) rather than guessing.

/// The protocol version in [`Hello`].
pub const VERSION: u8 = 1;

/// Magic of [`Hello`].
pub const MAGIC_HELLO: [u8; 4] = *b"IDPH";
/// Magic of [`Setup`].
pub const MAGIC_SETUP: [u8; 4] = *b"IDPC";
/// Magic of [`Sample`].
pub const MAGIC_SAMPLE: [u8; 4] = *b"IDPS";
/// Magic of [`Reply`].
pub const MAGIC_REPLY: [u8; 4] = *b"IDPR";
/// Magic of the end frame.
pub const MAGIC_END: [u8; 4] = *b"IDPE";

/// 32-bit FNV-1a of `bytes` (the frame check).
pub fn check(bytes: &[u8]) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for &b in bytes {
        h ^= u32::from(b);
        h = h.wrapping_mul(0x0100_0193);
    }
    h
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

impl<'a> Reader<'a> {
    fn take<const K: usize>(&mut self) -> Option<[u8; K]> {
        let s = self.buf.get(self.at..self.at + K)?;
        self.at += K;
        let mut a = [0u8; K];
        a.copy_from_slice(s);
        Some(a)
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

/// The firmware's greeting: protocol version and the sizes of the other frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hello {
    /// [`VERSION`].
    pub version: u8,
    /// Encoder channels N.
    pub channels: u8,
    /// Model parameters P.
    pub params: u8,
}

impl Hello {
    /// The frame's size.
    pub const LEN: usize = 12;

    /// Writes the frame; its length.
    pub fn encode(&self, buf: &mut [u8]) -> Option<usize> {
        let mut w = Writer::new(buf);
        w.bytes(&MAGIC_HELLO);
        w.bytes(&[self.version, self.channels, self.params, 0]);
        w.finish()
    }

    /// Reads a frame of [`Hello::LEN`] bytes.
    pub fn decode(frame: &[u8]) -> Decoded<Hello> {
        if frame.len() != Self::LEN || !checked(frame, MAGIC_HELLO) {
            return Decoded::Corrupt;
        }
        match frame.get(4..7) {
            Some(&[version, channels, params]) => Decoded::Frame(Hello {
                version,
                channels,
                params,
            }),
            _ => Decoded::Corrupt,
        }
    }
}

/// The loop's set-up, sent once by the host: the model's parameters (in the order of the
/// generated `Params::NAMES`), the seven numbers of [`crate::Config`] in field order, and the
/// per-channel [`crate::Config::max_rate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup<const P: usize, const N: usize> {
    /// The model's parameters.
    pub params: [f32; P],
    /// `rate_hz, x_per_count, theta_per_count, velocity_cutoff_hz, v_max, v_supply,
    /// theta_max` (the fields of [`crate::Config`] in order).
    pub config: [f64; 7],
    /// [`crate::Config::max_rate`], per channel.
    pub max_rate: [f64; N],
}

impl<const P: usize, const N: usize> Setup<P, N> {
    /// The frame's size.
    pub const LEN: usize = 4 + 4 * P + 8 * 7 + 8 * N + 4;

    /// Writes the frame; its length.
    pub fn encode(&self, buf: &mut [u8]) -> Option<usize> {
        let mut w = Writer::new(buf);
        w.bytes(&MAGIC_SETUP);
        for p in self.params {
            w.bytes(&p.to_le_bytes());
        }
        for c in self.config {
            w.bytes(&c.to_le_bytes());
        }
        for m in self.max_rate {
            w.bytes(&m.to_le_bytes());
        }
        w.finish()
    }

    /// Reads a frame of [`Setup::LEN`] bytes.
    pub fn decode(frame: &[u8]) -> Decoded<Self> {
        if frame.get(..12).is_some_and(|f| checked(f, MAGIC_END)) {
            return Decoded::End;
        }
        if frame.len() != Self::LEN || !checked(frame, MAGIC_SETUP) {
            return Decoded::Corrupt;
        }
        let mut r = Reader { buf: frame, at: 4 };
        let mut s = Setup {
            params: [0.0; P],
            config: [0.0; 7],
            max_rate: [0.0; N],
        };
        for p in &mut s.params {
            match r.f32() {
                Some(v) => *p = v,
                None => return Decoded::Corrupt,
            }
        }
        for c in &mut s.config {
            match r.f64() {
                Some(v) => *c = v,
                None => return Decoded::Corrupt,
            }
        }
        for m in &mut s.max_rate {
            match r.f64() {
                Some(v) => *m = v,
                None => return Decoded::Corrupt,
            }
        }
        Decoded::Frame(s)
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
        if frame.get(..12).is_some_and(|f| checked(f, MAGIC_END)) {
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
/// waiting for). Returns its length.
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
    /// [`crate::Status::code`]; after [`Setup`]: 0 accepted, 255 refused.
    pub status: u8,
    /// SysTick ticks the period took on the firmware (read, step, apply), 0 if not measured.
    pub ticks: u32,
}

impl Reply {
    /// The frame's size.
    pub const LEN: usize = 4 + 4 + 4 + 4 + 4 + 4 + 4;

    /// Writes the frame; its length.
    pub fn encode(&self, buf: &mut [u8]) -> Option<usize> {
        let mut w = Writer::new(buf);
        w.bytes(&MAGIC_REPLY);
        w.bytes(&self.seq.to_le_bytes());
        w.bytes(&self.volts.to_le_bytes());
        w.bytes(&self.duty.to_le_bytes());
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
        let (Some(seq), Some(volts), Some(duty), Some(st), Some(ticks)) =
            (r.u32(), r.f32(), r.f32(), r.u32(), r.u32())
        else {
            return Decoded::Corrupt;
        };
        Decoded::Frame(Reply {
            seq,
            volts,
            duty,
            status: (st & 0xff) as u8,
            ticks,
        })
    }
}

impl<const P: usize> Setup<P, 2> {
    /// The set-up of a loop with these parameters (in `Params::NAMES` order) and `config`.
    pub fn new(params: [f32; P], config: &crate::Config) -> Self {
        let c = config;
        Setup {
            params,
            config: [
                c.rate_hz,
                c.x_per_count,
                c.theta_per_count,
                c.velocity_cutoff_hz,
                c.v_max,
                c.v_supply,
                c.theta_max,
            ],
            max_rate: c.max_rate,
        }
    }

    /// The [`crate::Config`] it carries.
    pub fn loop_config(&self) -> crate::Config {
        let [rate_hz, x_per_count, theta_per_count, velocity_cutoff_hz, v_max, v_supply, theta_max] =
            self.config;
        crate::Config {
            rate_hz,
            x_per_count,
            theta_per_count,
            velocity_cutoff_hz,
            v_max,
            v_supply,
            theta_max,
            max_rate: self.max_rate,
        }
    }
}
