//! Processor in the loop: a scenario's plant, simulated on the host with the experiment
//! crate's sampled closed loop (zero-order hold), with the firmware in QEMU at every sample.
//!
//! * The plant, its disturbance and actuator are the scenario's (`idapbc_experiment`), run
//!   with the software-in-the-loop harness's settings: RK4 at h = 0.1 ms between samples, the
//!   plant's encoder model on both configuration coordinates (the [`Rig`]'s encoders unless the
//!   scenario's `[sensor]` names them), the scenario's noise if it has any.
//! * [`PilController`] is the board seen from the plant: at every sample it turns the
//!   quantised measurement into integer counts, sends them to the firmware ([`Firmware`]), and
//!   returns its voltage (held until the next sample), its ζ and its u1.
//! * [`HostController`] is the same f32 loop, `ControlLoop` on the same generated file, built
//!   for the host: the software in the loop. [`run`] simulates both and compares them.
//!
//! The firmware image holds every shipped system; the scenario's names the one it runs. A
//! scenario whose system is a model file (`model = "rig.json"`) runs on the image of that
//! file's law (`scripts/cross.sh --model`) against the same law compiled into this crate
//! (`crate::model_law`, when the build names it: `scripts/pil.sh` does), with the rig the
//! model file declares ([`ModelFileError`] otherwise).

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use controller::params_by_name;
use idapbc_experiment::{
    load_scenario, simulate_sampled, ControlError, ControlMode, DiscreteController, SampleOutput,
    SimConfig, Trajectory,
};
use idapbc_firmware::{Config, ControlLoop, Counts, Law, Status, SwingUpConfig};
use idapbc_pil_protocol::{name_bytes, Reply, Sample, Setup, SwingUpFrame};
use plant::{IntegratorConfig, Method};

use crate::rig::Rig;
use crate::Firmware;

/// Why a scenario of a model file cannot run in the loop.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ModelFileError {
    /// The model file declares no rig (its `System::rig()` is `None`): the firmware's
    /// configuration needs its encoders, its supply and its plausible rates.
    NoRig {
        /// The model file.
        file: PathBuf,
    },
    /// This build holds no model file's law (`IDAPBC_FIRMWARE_LAW` was unset), or the law of
    /// another model.
    NoLaw {
        /// The scenario's model file.
        file: PathBuf,
        /// The model whose law this build holds, if any.
        built: Option<&'static str>,
    },
    /// The law this build holds is not what codegen makes of the model file now (the file
    /// changed since `scripts/cross.sh --model` generated it).
    StaleLaw {
        /// The scenario's model file.
        file: PathBuf,
    },
}

impl fmt::Display for ModelFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelFileError::NoRig { file } => write!(
                f,
                "the model file declares no rig: {} (the encoders' counts per revolution, the \
                 supply voltage and the plausible rates the firmware's configuration needs)",
                file.display()
            ),
            ModelFileError::NoLaw { file, built } => write!(
                f,
                "this pil binary holds {}, not the law of {}: run it through scripts/pil.sh, \
                 which generates that law (scripts/cross.sh --model) and builds it in \
                 (IDAPBC_FIRMWARE_LAW)",
                built.map_or_else(
                    || "no model file's law".to_string(),
                    |n| format!("the law of the model `{n}`")
                ),
                file.display()
            ),
            ModelFileError::StaleLaw { file } => write!(
                f,
                "the f32 law this pil binary was built with is not what codegen makes of {} now \
                 (the file changed): scripts/pil.sh regenerates and rebuilds both sides",
                file.display()
            ),
        }
    }
}

impl std::error::Error for ModelFileError {}

/// The sample rate when the scenario's control is continuous (Hz).
pub const DEFAULT_RATE_HZ: f64 = 1000.0;
/// The plant's RK4 step between samples (s), as in the software-in-the-loop tests.
pub const PLANT_STEP: f64 = 1e-4;

/// What to run.
#[derive(Clone, Debug)]
pub struct Options {
    /// A shipped scenario's name (as `idapbc simulate` takes it) or a TOML file.
    pub scenario: String,
    /// The case.
    pub case: u32,
    /// Only the first `duration` seconds (the scenario's duration if `None`).
    pub duration: Option<f64>,
    /// Replace the scenario's actuator by a preset of its system.
    pub actuator: Option<String>,
    /// The sample rate (the scenario's if it is sampled, else [`DEFAULT_RATE_HZ`]).
    pub rate_hz: Option<f64>,
    /// The firmware image.
    pub elf: PathBuf,
}

/// A scenario case made ready for the loop: everything but the controller.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The scenario (with its actuator, if replaced).
    pub variant: idapbc_experiment::Prepared,
    /// The case.
    pub case: u32,
    /// The sampled closed loop's settings.
    pub sim: SimConfig,
    /// The firmware's configuration.
    pub config: Config,
    /// The controller's parameters (the nominal plant's and the case's gains).
    pub params: idapbc_experiment::ControllerParams,
    /// The system's rig.
    pub rig: &'static Rig,
    /// A swing-up scenario's (`[swingup]`): the region the real loop's certificate proved for
    /// the case's gains, the hand-over at the scenario's level of it (`handover`), the guarded
    /// angle wrapped.
    pub swingup: Option<SwingUpConfig>,
}

/// The firmware's swing-up settings of a scenario case with `[swingup]`: the real loop's
/// certified region (`idapbc_experiment::swingup::region_of`, an error when none is proved),
/// the guarded angle wrapped (the experiment supervisor's choice: the guarded coordinate in
/// radians), the spec's free coordinate, `recover` and `handover`.
fn swingup_config(
    variant: &idapbc_experiment::Prepared,
    spec: &idapbc_experiment::swingup::SwingUpSpec,
    params: &idapbc_experiment::ControllerParams,
    counts: [u32; 2],
) -> Result<SwingUpConfig> {
    let system = variant.system;
    let region = idapbc_experiment::swingup::region_of(params)?;
    let free = spec
        .free_index(system)
        .map_err(|e| anyhow!("{}: {e}", system.name))?;
    let wrap = (0..2).find(|&i| {
        system.guard[i].iter().all(|b| b.is_finite()) && system.unit(system.state[i]) == "rad"
    });
    Ok(SwingUpConfig {
        x_star: region.x_star,
        p: region.p,
        c: region.c,
        handover: spec
            .handover_level()
            .map_err(|e| anyhow!("{}: {e}", system.name))?,
        recover: spec.recover,
        wrap: wrap.map(|i| (i, counts[i])),
        free,
    })
}

/// The scenario case of `opts`, checked, with the loop's settings.
pub fn prepare(opts: &Options) -> Result<Prepared> {
    let sc = load_scenario(&opts.scenario)?;
    let name = sc.name.clone();
    let variant = idapbc_experiment::Prepared::new(&name, sc, opts.actuator.as_deref())?;
    let case = variant.case(opts.case)?.number;
    let system = variant.system;
    let rig = match (system.rig(), system.file()) {
        (Some(rig), _) => rig,
        (None, Some(file)) => {
            return Err(ModelFileError::NoRig {
                file: file.to_path_buf(),
            }
            .into())
        }
        (None, None) => bail!("no PIL rig for system `{}`", system.name),
    };
    let mut sim = variant.config.clone();
    if sim.zeta0 != 0.0 {
        bail!(
            "scenario {name}: the firmware starts with zeta = 0, the scenario with zeta0 = {}",
            sim.zeta0
        );
    }
    let rate_hz = match (opts.rate_hz, sim.mode) {
        (Some(r), _) => r,
        (None, ControlMode::Sampled { fs }) => fs,
        (None, ControlMode::Continuous) => DEFAULT_RATE_HZ,
    };
    if let Some(d) = opts.duration {
        sim.duration = d;
    }
    sim.mode = ControlMode::Sampled { fs: rate_hz };
    sim.integrator = IntegratorConfig {
        method: Method::Rk4,
        h: PLANT_STEP,
        ..IntegratorConfig::default()
    };
    let counts = [0, 1].map(|i| sim.sensor.counts_per_rev[i].unwrap_or(rig.counts_per_rev[i]));
    sim.sensor.counts_per_rev = counts.map(Some);
    sim.validate()
        .with_context(|| format!("scenario {name} in the loop"))?;
    let mut config = crate::rig::config(rig, rate_hz, counts, sim.plant.per_rev());
    // The scenario's `[controller]` table, as `idapbc simulate` reads it.
    let ctl = variant.scenario.controller.config();
    if let Some(v) = ctl.v_max {
        config.v_max = v;
    }
    config.dead_zone = ctl.dead_zone;
    config
        .validate()
        .map_err(|e| anyhow!("scenario {name}: the firmware's configuration: {e}"))?;
    let params = variant.params(variant.case(case)?)?;
    let swingup = match &variant.scenario.swingup {
        Some(spec) => Some(swingup_config(&variant, spec, &params, counts)?),
        None => None,
    };
    Ok(Prepared {
        variant,
        case,
        sim,
        config,
        params,
        rig,
        swingup,
    })
}

/// The counts of a (quantised) measurement.
fn counts_of(meas: &plant::State, per_count: [f64; 2]) -> Counts {
    [0, 1].map(|i| (meas[i] / per_count[i]).round() as i32)
}

fn check_dt(dt: f64, config: &Config) -> Result<(), ControlError> {
    if (dt - config.dt()).abs() > 1e-9 * config.dt() {
        return Err(ControlError::Other(format!(
            "the plant samples every {dt} s, the firmware runs at {} Hz",
            config.rate_hz
        )));
    }
    Ok(())
}

/// What a status code (`Status::code`) says.
pub fn status_name(code: u8) -> &'static str {
    match code {
        0 => "running",
        1 => "saturated",
        2 => "out of domain",
        3 => "non-finite input",
        4 => "non-finite output",
        5 => "sensor fault",
        6 => "count jump",
        7 => "missed sample",
        8 => "actuator fault",
        9 => "swing-up",
        10 => "left the certified region",
        _ => "unknown status",
    }
}

/// The board as the plant sees it: the firmware in QEMU, one exchange per sample; and, in
/// lock step, the host build of the same loop on the same counts.
pub struct PilController<L: Law<T = f32>> {
    fw: Option<Firmware>,
    host: ControlLoop<L>,
    config: Config,
    seq: u32,
    /// The SysTick ticks of every period.
    pub ticks: Vec<u32>,
    /// The largest |v_QEMU − v_host| on the same counts, and the first period where the bits
    /// differ (seq, QEMU's volts, the host's).
    pub lockstep_max: f64,
    /// The first period whose voltage bits differ: (seq, QEMU's volts, the host's).
    pub first_mismatch: Option<(u32, f32, f32)>,
    /// Periods with status saturated.
    pub saturated: u64,
    /// Every switch between the swing-up and the law, as the firmware's status says:
    /// `(t, true)` to the law, `(t, false)` back.
    pub switches: Vec<(f64, bool)>,
    swinging: bool,
}

/// The loop of `params` and `config`, with the swing-up when there is one.
fn control_loop<L: Law<T = f32>>(
    params: &L::Params,
    config: &Config,
    swingup: Option<&SwingUpConfig>,
) -> Result<ControlLoop<L>> {
    match swingup {
        Some(sw) => ControlLoop::<L>::with_swingup(params, config, sw),
        None => ControlLoop::<L>::new(params, config),
    }
    .map_err(|e| anyhow!("the loop's parameters: {e}"))
}

/// A switch of the mode at `t`, if this period's status changed it.
fn switch(swinging: &mut bool, t: f64, status: Status, switches: &mut Vec<(f64, bool)>) {
    let now = status == Status::SwingUp;
    if now != *swinging {
        switches.push((t, !now));
        *swinging = now;
    }
}

impl<L: Law<T = f32>> PilController<L> {
    /// Starts the firmware, sends the set-up of system `system` with `params` and `config`.
    pub fn start<const P: usize>(
        elf: &Path,
        system: &str,
        params: &L::Params,
        config: &Config,
        swingup: Option<&SwingUpConfig>,
    ) -> Result<Self> {
        let host = control_loop::<L>(params, config, swingup)?;
        if L::PARAMS.len() != P {
            bail!("{system}: {} parameters, not {P}", L::PARAMS.len());
        }
        let mut values = [0.0f32; P];
        for (v, name) in values.iter_mut().zip(L::PARAMS) {
            *v = L::param(params, name).ok_or_else(|| anyhow!("{system}: no parameter {name}"))?;
        }
        let setup = Setup {
            system: name_bytes(system).ok_or_else(|| anyhow!("bad system name {system:?}"))?,
            params: values,
            config: *config,
            swingup: swingup.is_some(),
        };
        let frame = swingup.map(|c| SwingUpFrame { config: *c });
        let mut fw = Firmware::spawn(elf)?;
        fw.setup_with(&setup, frame.as_ref())?;
        Ok(PilController {
            fw: Some(fw),
            host,
            config: *config,
            seq: 0,
            ticks: Vec::new(),
            lockstep_max: 0.0,
            first_mismatch: None,
            saturated: 0,
            switches: Vec::new(),
            swinging: swingup.is_some(),
        })
    }

    /// Ends the exchange: the firmware must exit with status 0.
    pub fn finish(&mut self) -> Result<()> {
        let Some(fw) = self.fw.take() else {
            bail!("the firmware was already stopped");
        };
        let status = fw.finish()?;
        if !status.success() {
            bail!("the firmware exited with {status}");
        }
        Ok(())
    }

    fn exchange(&mut self, t: f64, counts: Counts) -> Result<Reply, ControlError> {
        let fw = self
            .fw
            .as_mut()
            .ok_or_else(|| ControlError::Other("the firmware was stopped".into()))?;
        let r = fw
            .exchange(&Sample {
                seq: self.seq,
                counts,
            })
            .map_err(|e| ControlError::Other(format!("t = {t}: {e}")))?;
        if r.seq != self.seq {
            return Err(ControlError::Other(format!(
                "t = {t}: the firmware answered sample {} with the reply to {}",
                self.seq, r.seq
            )));
        }
        Ok(r)
    }
}

impl<L: Law<T = f32>> DiscreteController for PilController<L> {
    fn reset(&mut self, _zeta0: f64) {
        // The firmware was just set up: at rest, ζ = 0 (`prepare` checked the scenario's).
    }

    fn step(&mut self, t: f64, meas: plant::State, dt: f64) -> Result<SampleOutput, ControlError> {
        check_dt(dt, &self.config)?;
        let counts = counts_of(&meas, self.config.per_count);
        let r = self.exchange(t, counts)?;
        let h = self.host.step_sample(counts, Some(self.seq));
        self.seq = self.seq.wrapping_add(1);
        self.ticks.push(r.ticks);
        let gap = (f64::from(r.volts) - f64::from(h.volts)).abs();
        if gap > self.lockstep_max || gap.is_nan() {
            self.lockstep_max = gap;
        }
        if r.volts.to_bits() != h.volts.to_bits() && self.first_mismatch.is_none() {
            self.first_mismatch = Some((self.seq.wrapping_sub(1), r.volts, h.volts));
        }
        let status = match r.status {
            0 => Status::Running,
            1 => Status::Saturated,
            9 => Status::SwingUp,
            _ => Status::Fault(idapbc_firmware::Fault::Sensor),
        };
        switch(&mut self.swinging, t, status, &mut self.switches);
        match r.status {
            0 | 9 => {}
            1 => self.saturated += 1,
            code => {
                return Err(ControlError::Other(format!(
                    "t = {t}: the firmware stopped: {} (status {code})",
                    status_name(code)
                )))
            }
        }
        Ok(SampleOutput {
            v: f64::from(r.volts),
            zeta: f64::from(r.zeta),
            u1: f64::from(r.u1),
        })
    }
}

/// The same f32 loop on the host: the software in the loop.
pub struct HostController<L: Law<T = f32>> {
    ctl: ControlLoop<L>,
    config: Config,
    seq: u32,
    /// As [`PilController::switches`].
    pub switches: Vec<(f64, bool)>,
    swinging: bool,
}

impl<L: Law<T = f32>> HostController<L> {
    /// The loop with these parameters and configuration, and the swing-up if given.
    pub fn new(
        params: &L::Params,
        config: &Config,
        swingup: Option<&SwingUpConfig>,
    ) -> Result<Self> {
        Ok(HostController {
            ctl: control_loop::<L>(params, config, swingup)?,
            config: *config,
            seq: 0,
            switches: Vec::new(),
            swinging: swingup.is_some(),
        })
    }
}

impl<L: Law<T = f32>> DiscreteController for HostController<L> {
    fn reset(&mut self, _zeta0: f64) {
        self.ctl.reset();
        self.seq = 0;
    }

    fn step(&mut self, t: f64, meas: plant::State, dt: f64) -> Result<SampleOutput, ControlError> {
        check_dt(dt, &self.config)?;
        let c = self
            .ctl
            .step_sample(counts_of(&meas, self.config.per_count), Some(self.seq));
        self.seq = self.seq.wrapping_add(1);
        if let Status::Fault(f) = c.status {
            return Err(ControlError::Other(format!(
                "t = {t}: the loop stopped: {f} ({:?})",
                self.ctl.last_error()
            )));
        }
        switch(&mut self.swinging, t, c.status, &mut self.switches);
        // In the swing-up no law step ran: ζ and u1 are 0, as the board's reply says.
        let (zeta, u1) = self.ctl.last_step().map_or((0.0, 0.0), |s| (s.zeta, s.u1));
        Ok(SampleOutput {
            v: f64::from(c.volts),
            zeta: f64::from(zeta),
            u1: f64::from(u1),
        })
    }
}

/// A finished run: the trajectory with the firmware in the loop, and the same with the host's
/// loop.
#[derive(Debug)]
pub struct PilRun {
    /// The case that ran.
    pub prepared: Prepared,
    /// With the firmware in QEMU.
    pub pil: Trajectory,
    /// With the host build of the same loop.
    pub sil: Trajectory,
    /// max |v_PIL − v_SIL| over the rows of the two trajectories.
    pub max_dv: f64,
    /// Whether every column of the two trajectories is bit-identical.
    pub identical: bool,
    /// The same on the same counts, period by period (lock step).
    pub lockstep_max: f64,
    /// The first period whose voltage bits differ in lock step.
    pub first_mismatch: Option<(u32, f32, f32)>,
    /// Firmware periods run.
    pub periods: usize,
    /// Of which saturated.
    pub saturated: u64,
    /// The SysTick ticks per period, sorted.
    pub ticks: Vec<u32>,
    /// A swing-up run's first hand-over in the SIL run (the PIL run's is the same when the
    /// trajectories are identical).
    pub handover: Option<f64>,
    /// Wall time of the PIL run (QEMU's start included) and of the SIL run.
    pub wall_pil: Duration,
    pub wall_sil: Duration,
}

impl PilRun {
    /// `<scenario>-case<N>.csv`, as `idapbc simulate` names it.
    pub fn csv_name(&self) -> String {
        self.prepared.variant.csv_name(self.prepared.case)
    }
}

/// The largest |a − b| of a column of two trajectories, and whether the column is
/// bit-identical.
fn column_gap(a: &Trajectory, b: &Trajectory, name: &str) -> Result<(f64, bool)> {
    let (Some(x), Some(y)) = (a.column(name), b.column(name)) else {
        bail!("no column {name}");
    };
    if x.len() != y.len() {
        return Ok((f64::INFINITY, false));
    }
    let same = x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
    let gap = x
        .iter()
        .zip(y)
        .map(|(p, q)| (p - q).abs())
        .fold(
            0.0,
            |m: f64, g| if g.is_nan() { f64::NAN } else { m.max(g) },
        );
    Ok((gap, same))
}

fn run_system<L: Law<T = f32>, const P: usize>(prep: Prepared, elf: &Path) -> Result<PilRun> {
    let system = prep.variant.system.name;
    let params = params_by_name::<L>(
        prep.params
            .iter()
            .map(|(_, d, x)| (d.name.as_str(), x as f32)),
    )
    .map_err(|n| anyhow!("{system}: the model has no parameter {n}"))?;
    let what = format!("{} case {}", prep.variant.name, prep.case);

    let t0 = Instant::now();
    let sw = prep.swingup.as_ref();
    let mut pil = PilController::<L>::start::<P>(elf, system, &params, &prep.config, sw)?;
    let traj = simulate_sampled(&prep.sim, &mut pil).with_context(|| format!("{what} in the loop"));
    let finished = pil.finish();
    let mut pil_traj = traj?;
    finished?;
    let wall_pil = t0.elapsed();

    let t1 = Instant::now();
    let mut host = HostController::<L>::new(&params, &prep.config, sw)?;
    let mut sil =
        simulate_sampled(&prep.sim, &mut host).with_context(|| format!("{what}, host loop"))?;
    let wall_sil = t1.elapsed();
    // A swing-up run: the mode column, and the guarded angle as the loop saw it (wrapped).
    if let Some(s) = sw {
        for (traj, switches) in [(&mut pil_traj, &pil.switches), (&mut sil, &host.switches)] {
            traj.set_modes(switches);
            if let Some((i, _)) = s.wrap {
                traj.wrap_column(i, s.x_star[i]);
            }
        }
    }
    let handover = host.switches.iter().find(|s| s.1).map(|s| s.0);

    let (max_dv, _) = column_gap(&pil_traj, &sil, "v")?;
    let mut identical = pil_traj.t == sil.t;
    for name in pil_traj.names() {
        identical &= column_gap(&pil_traj, &sil, name)?.1;
    }
    let mut ticks = std::mem::take(&mut pil.ticks);
    ticks.sort_unstable();
    Ok(PilRun {
        periods: ticks.len(),
        saturated: pil.saturated,
        ticks,
        lockstep_max: pil.lockstep_max,
        first_mismatch: pil.first_mismatch,
        prepared: prep,
        pil: pil_traj,
        sil,
        max_dv,
        identical,
        handover,
        wall_pil,
        wall_sil,
    })
}

/// Runs the case of `opts` with the firmware in the loop, then with the host's loop.
pub fn run(opts: &Options) -> Result<PilRun> {
    let prep = prepare(opts)?;
    if let Some(file) = prep.variant.system.file() {
        let file = file.to_path_buf();
        return run_model_file(prep, &file, &opts.elf);
    }
    macro_rules! dispatch {
        ($($name:ident),*) => {
            match prep.variant.system.name {
                $(
                    stringify!($name) => {
                        const P: usize = idapbc_firmware::systems::$name::Params::NAMES.len();
                        run_system::<idapbc_firmware::systems::$name::Model, P>(prep, &opts.elf)
                    }
                )*
                other => Err(anyhow!("no firmware for system `{other}`")),
            }
        };
    }
    controller::with_systems!(dispatch)
}

/// The case of a model file's scenario, on this build's `crate::model_law` (checked to be
/// that file's law as codegen makes it now) and on the image built with the same law.
fn run_model_file(prep: Prepared, file: &Path, elf: &Path) -> Result<PilRun> {
    #[cfg(model_law)]
    {
        use crate::model_law;
        if prep.variant.system.name != model_law::NAME {
            return Err(ModelFileError::NoLaw {
                file: file.to_path_buf(),
                built: Some(model_law::NAME),
            }
            .into());
        }
        if fresh_f32_law(file)? != model_law::SOURCE {
            return Err(ModelFileError::StaleLaw {
                file: file.to_path_buf(),
            }
            .into());
        }
        const P: usize = model_law::Params::NAMES.len();
        run_system::<model_law::Model, P>(prep, elf)
    }
    #[cfg(not(model_law))]
    {
        let _ = (prep, elf);
        Err(ModelFileError::NoLaw {
            file: file.to_path_buf(),
            built: None,
        }
        .into())
    }
}

/// What `idapbc codegen --model <file> --float f32` writes for `file` (the same library calls,
/// with the default math for f32: the float-only kernels).
pub fn fresh_f32_law(file: &Path) -> Result<String> {
    use idapbc_codegen::{compile, emit_file, parse, CompileOptions, EmitOptions, Float, Math};
    let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
    let model = parse(&bytes).map_err(|e| anyhow!("{}: {e}", file.display()))?;
    let program = compile(&model, &CompileOptions::default())
        .map_err(|e| anyhow!("{}: {e}", file.display()))?;
    emit_file(
        &program,
        &EmitOptions {
            float: Float::F32,
            math: Math::default_for(Float::F32),
        },
    )
    .map_err(|e| anyhow!("{}: {e}", file.display()))
}
