//! The systems: each shipped system's plant family, its generated f64 law and its model
//! file's metadata, paired by name (the list is the controller crate's,
//! `controller::with_systems!`; a system's plant family is `plant::systems::<name>::FAMILY`),
//! and the systems of model files loaded at run time ([`load_file`]), whose law and plant
//! run on `idapbc-runtime`'s tapes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use controller::{Config, IIdaPbc, Law};
use idapbc_codegen::ir::{Model, ParamDecl, ParamKind, ParamRole};
use idapbc_codegen::meta::Meta;
use idapbc_runtime::{LoadError, Runtime, RuntimeLaw, RuntimePlant};
use plant::{Actuator, PlantError, PlantModel, PlantSpec};

use crate::law::{build_law, GeneratedLaw};
use crate::params::ControllerParams;

/// Why a system's controller cannot be built for a case.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LawError {
    #[error("no system named {name:?}; systems: {known}")]
    UnknownSystem { name: String, known: String },
    /// A model file that cannot be run (unreadable, not a model file, no standard
    /// interface, not 2-DOF).
    #[error("model file {path}: {source}")]
    Load { path: String, source: LoadError },
    #[error("{system}: unknown gain {name:?}; the model's gains are {known}")]
    UnknownGain {
        system: &'static str,
        name: String,
        known: String,
    },
    #[error("{system}: {name} is a physical parameter of the model, not a gain: set it through the plant ([plant.overrides])")]
    PhysicalAsGain { system: &'static str, name: String },
    #[error("{system}: the plant gives no value for the controller's physical parameter {name}")]
    MissingPhysical { system: &'static str, name: String },
    #[error("{system}: parameter `{name}` = {value} must be {requirement} ({doc})")]
    BadValue {
        system: &'static str,
        name: String,
        value: f64,
        requirement: &'static str,
        doc: String,
    },
    #[error("{system}: {source}")]
    Param {
        system: &'static str,
        source: controller::ParamError,
    },
}

/// A system's rig as the firmware's configuration needs it (encoders, supply, plausible rates,
/// dead zone): the model file's `rig`, which the design module declares, for a shipped system
/// as for a model file. The hand-written plants hold physics only.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// What it is, in words.
    pub what: String,
    /// Encoder counts per revolution on the two configuration coordinates, in state order.
    pub counts_per_rev: [u32; 2],
    /// The H-bridge supply (V), also the firmware's saturation.
    pub v_supply: f64,
    /// The largest plausible rate of each coordinate (SI units per second).
    pub max_rate: [f64; 2],
    /// The motor's dead zone (V), if it has one.
    pub v_dz: Option<f64>,
}

impl Rig {
    /// A 2-DOF model file's rig (`None` for another number of coordinates: the experiment
    /// layer runs 2-DOF systems only, and a model file is checked to be one when it loads).
    fn of(r: &idapbc_codegen::ir::Rig) -> Option<Rig> {
        Some(Rig {
            what: r.what.clone(),
            counts_per_rev: r.counts_per_rev.as_slice().try_into().ok()?,
            v_supply: r.supply,
            max_rate: r.max_rate.as_slice().try_into().ok()?,
            v_dz: r.dead_zone,
        })
    }
}

/// Where a system's plant comes from.
#[derive(Clone)]
pub enum Plants {
    /// A shipped system's hand-written plant family (its presets and actuators).
    Shipped(plant::Family),
    /// The `plant` function of a model file (q̈ = f + g v + g_dist d, from the module's M, V,
    /// D and actuator map): one preset, `default` (the file's defaults), overrides by the
    /// names of its physical parameters; the `ideal` actuator, and `supply` (the rig's supply
    /// and dead zone) when the file declares its rig.
    File {
        /// The system's name (the model file's `model`).
        name: &'static str,
        runtime: Runtime,
        /// The file's `rig`, if it declares one.
        rig: Option<Rig>,
    },
}

/// The one preset of a model file's plant: the file's defaults.
pub const FILE_PRESET: &str = "default";

/// A model file's actuator of its rig: the supply's saturation and the motor's dead zone.
pub const SUPPLY: &str = "supply";

impl Plants {
    /// Builds (and validates) the plant of `spec`.
    pub fn build(&self, spec: &PlantSpec) -> Result<Box<dyn PlantModel>, PlantError> {
        match self {
            Plants::Shipped(f) => (f.build)(spec),
            Plants::File { name, runtime, .. } => Ok(Box::new(file_plant(name, runtime, spec)?)),
        }
    }

    /// The presets; the first is the default.
    pub fn presets(&self) -> &[&'static str] {
        match self {
            Plants::Shipped(f) => f.presets,
            Plants::File { .. } => &[FILE_PRESET],
        }
    }

    /// The actuator of that name: `ideal`, or one of a shipped family's.
    pub fn actuator(&self, name: &str) -> Option<Actuator> {
        match self {
            Plants::Shipped(f) => f.actuator(name),
            Plants::File { rig, .. } => match name {
                "ideal" => Some(Actuator::ideal()),
                SUPPLY => rig.as_ref().map(|r| Actuator {
                    v_max: Some(r.v_supply),
                    v_dz: r.v_dz,
                }),
                _ => None,
            },
        }
    }

    /// The names [`Plants::actuator`] accepts.
    pub fn actuator_names(&self) -> Vec<&'static str> {
        match self {
            Plants::Shipped(f) => f.actuator_names(),
            Plants::File { rig, .. } => {
                let mut v = vec!["ideal"];
                v.extend(rig.as_ref().map(|_| SUPPLY));
                v
            }
        }
    }
}

/// A model file's plant for `spec`: the file's defaults with the spec's overrides, each a
/// physical parameter of the file, checked against the file's constraint.
fn file_plant(
    system: &'static str,
    rt: &Runtime,
    spec: &PlantSpec,
) -> Result<RuntimePlant, PlantError> {
    if let Some(preset) = spec.preset.as_deref().filter(|p| *p != FILE_PRESET) {
        return Err(PlantError::UnknownPreset {
            system,
            preset: preset.to_string(),
            known: FILE_PRESET.to_string(),
        });
    }
    if let Some((key, value)) = spec.options.iter().next() {
        return Err(PlantError::BadOption {
            system,
            key: key.clone(),
            value: value.to_string(),
            known: "none".to_string(),
        });
    }
    let model = rt.model();
    let physical = || {
        model
            .params
            .iter()
            .filter(|p| p.kind == ParamKind::Physical)
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut params = rt.default_params();
    for (name, &v) in &spec.overrides {
        match rt.param_id(name) {
            Some(id) if model.param(id).kind == ParamKind::Physical => params.set_id(id, v),
            _ => {
                return Err(PlantError::UnknownParam {
                    system,
                    name: name.clone(),
                    known: physical(),
                })
            }
        }
    }
    for ((decl, &value), &name) in model
        .params
        .iter()
        .zip(params.values())
        .zip(rt.param_names())
    {
        if decl.kind == ParamKind::Physical && !decl.constraint.holds(value) {
            return Err(PlantError::Constraint {
                name,
                value,
                requirement: decl.constraint.requirement(),
            });
        }
    }
    // A 2-DOF plant: `load_file` built one when it loaded the file.
    Ok(RuntimePlant::new(&params).expect("load_file checked that the model is 2-DOF"))
}

/// One system: shipped (compiled law, hand-written plant) or from a model file.
pub struct System {
    /// Its name, the design script's (`uips`).
    pub name: &'static str,
    /// Its plant.
    pub plant: Plants,
    /// The law's state names (`Law::STATE`), which the plant's must equal.
    pub state: &'static [&'static str],
    /// The law's guard (`Law::GUARD`).
    pub guard: &'static [[f64; 2]],
    source: Source,
    /// [`System::rig`], read from the model file once.
    rig: OnceLock<Option<Rig>>,
}

/// Where a system's law comes from.
enum Source {
    /// Compiled into the workspace from its model file's bytes.
    Compiled {
        json: &'static [u8],
        /// The file's metadata, written as Rust by `idapbc_derive::meta!` at compile time.
        table: fn() -> Meta,
        meta: OnceLock<Meta>,
        /// The file's graphs, parsed on first use: only a certificate, or a check of the law
        /// against its graph, needs them.
        graphs: OnceLock<Model>,
        law: LawBuilder,
        predictions: PredictionsFn,
    },
    /// A model file loaded at run time.
    File {
        path: PathBuf,
        runtime: Runtime,
        meta: Meta,
    },
}

/// A registry entry's constructor of its f64 law (`build_law::<Model>`).
type LawBuilder = fn(&[f64], Config<f64>) -> Result<GeneratedLaw, controller::ParamError>;

/// A registry entry's compiled `predictions(d)` at parameter values in the model's order.
type PredictionsFn = fn(&[f64], f64) -> Predicted;

/// What a model's `predictions(d)` gives (codegen::interface::prediction): the equilibria of
/// plain IDA-PBC and of iIDA-PBC at a constant matched disturbance d, with ζ*, u* and v*.
#[derive(Clone, Debug, PartialEq)]
pub struct Predicted {
    /// Plain IDA-PBC's equilibrium (q, q̇).
    pub x_ida: Vec<f64>,
    /// iIDA-PBC's equilibrium (q*, 0).
    pub x_iida: Vec<f64>,
    /// iIDA-PBC's ζ*.
    pub zeta_star: f64,
    /// The generalised input at rest.
    pub u_star: f64,
    /// The voltage at rest.
    pub v_star: f64,
}

/// Why a model's predictions cannot be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PredictionsError {
    #[error("{system}: the model has no function `predictions`")]
    Missing { system: &'static str },
    #[error("{system}: `predictions` has no output {output}, or not of {len} value(s)")]
    Output {
        system: &'static str,
        output: &'static str,
        len: usize,
    },
    #[error("{system}: predictions: {source}")]
    Eval {
        system: &'static str,
        source: idapbc_codegen::Error,
    },
}

/// The compiled `predictions` of the model `M` (a registry entry's [`PredictionsFn`]): the
/// generated function's output struct, field by field (its names are the interface's).
macro_rules! predictions_of {
    ($m:ty) => {
        |values: &[f64], d: f64| -> Predicted {
            let p = controller::params_by_name::<$m>(
                <$m as Law>::PARAMS
                    .iter()
                    .copied()
                    .zip(values.iter().copied()),
            )
            .unwrap_or_else(|name| panic!("{name} is a name of PARAMS, so of the model"));
            let o = <$m as Law>::build(&p).predictions(d);
            Predicted {
                x_ida: o.x_ida.to_vec(),
                x_iida: o.x_iida.to_vec(),
                zeta_star: o.zeta_star,
                u_star: o.u_star,
                v_star: o.v_star,
            }
        }
    };
}

impl std::fmt::Debug for System {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("System")
            .field("name", &self.name)
            .field("file", &self.file())
            .finish_non_exhaustive()
    }
}

macro_rules! system {
    ($name:ident) => {
        System {
            name: stringify!($name),
            plant: Plants::Shipped(plant::systems::$name::FAMILY),
            state: <controller::systems::$name::f64::Model as Law>::STATE,
            guard: <controller::systems::$name::f64::Model as Law>::GUARD,
            source: Source::Compiled {
                json: controller::systems::$name::MODEL_JSON,
                table: || idapbc_derive::meta!($name, dir = "../controller/model"),
                meta: OnceLock::new(),
                graphs: OnceLock::new(),
                law: build_law::<controller::systems::$name::f64::Model>,
                predictions: predictions_of!(controller::systems::$name::f64::Model),
            },
            rig: OnceLock::new(),
        }
    };
}

macro_rules! registry {
    ($($name:ident),*) => {
        /// Every registered system, in the report's order (the controller crate's list).
        pub static SYSTEMS: [System; [$(stringify!($name)),*].len()] = [$(system!($name)),*];
    };
}

controller::with_systems!(registry);

/// The system of that name.
pub fn lookup(name: &str) -> Result<&'static System, LawError> {
    SYSTEMS
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| LawError::UnknownSystem {
            name: name.to_string(),
            known: names().join(", "),
        })
}

/// The registered names.
pub fn names() -> Vec<&'static str> {
    SYSTEMS.iter().map(|s| s.name).collect()
}

/// How a reader writes a state or column name (`theta` → `θ`): the `symbol` a registered
/// model file gives the input of that name, else the name itself. A name means the same
/// quantity in every system (a test checks that the models agree), so a plant's observable
/// named like another system's input (the robot's wheel angle `theta`) is written alike.
pub fn symbol(name: &str) -> &str {
    SYSTEMS.iter().find_map(|s| s.symbol(name)).unwrap_or(name)
}

/// The system of the model file at `path`: loaded, compiled into tapes and checked once per
/// file (by its canonical path), then kept for the life of the process, as the registry's
/// entries are (`&'static`, so that a scenario holds either kind alike).
///
/// Refused, with the file's path, when it cannot be read or parsed, has no standard
/// interface (roles, `iida_step`, `iida_diag`, `dv_dzeta`, `plant`), or is not 2-DOF.
pub fn load_file(path: &Path) -> Result<&'static System, LawError> {
    static LOADED: Mutex<Vec<(PathBuf, &'static System)>> = Mutex::new(Vec::new());
    let mut loaded = LOADED.lock().unwrap_or_else(|e| e.into_inner());
    // A scenario holds the canonical path: found without a file system call.
    if let Some((_, s)) = loaded.iter().find(|(p, _)| p == path) {
        return Ok(s);
    }
    let shown = path.display().to_string();
    let err = |source| LawError::Load {
        path: shown.clone(),
        source,
    };
    let key = std::fs::canonicalize(path).map_err(|e| {
        err(LoadError::Io {
            path: shown.clone(),
            message: e.to_string(),
        })
    })?;
    if let Some((_, s)) = loaded.iter().find(|(p, _)| *p == key) {
        return Ok(s);
    }
    let runtime = Runtime::load(&key, &idapbc_runtime::Options::default()).map_err(err)?;
    // The experiment layer's state is 2-DOF (plant::State): a plant at the defaults is the
    // check, once.
    RuntimePlant::new(&runtime.default_params()).map_err(err)?;
    let name = leak_str(&runtime.model().name);
    let system: &'static System = Box::leak(Box::new(System {
        name,
        plant: Plants::File {
            name,
            rig: runtime.model().rig.as_ref().and_then(Rig::of),
            runtime: runtime.clone(),
        },
        state: leak_slice(runtime.state().to_vec()),
        guard: leak_slice(runtime.guard().to_vec()),
        source: Source::File {
            path: key.clone(),
            meta: Meta::of(runtime.model()),
            runtime,
        },
        rig: OnceLock::new(),
    }));
    loaded.push((key, system));
    Ok(system)
}

fn leak_slice<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

fn leak_str(s: &str) -> &'static str {
    Box::leak(s.to_owned().into_boxed_str())
}

impl System {
    /// The rig the firmware runs on (software and processor in the loop): the model file's,
    /// if its design module declares one (every shipped one does).
    pub fn rig(&self) -> Option<&Rig> {
        self.rig
            .get_or_init(|| self.meta().rig.as_ref().and_then(Rig::of))
            .as_ref()
    }

    /// The model file's metadata: units, docs, domains, parameters, the rig, and each
    /// function's outputs. A shipped system's was written as Rust at compile time
    /// (`idapbc_derive::meta!`), so running one never parses its file.
    pub fn meta(&self) -> &Meta {
        match &self.source {
            Source::Compiled { table, meta, .. } => meta.get_or_init(table),
            Source::File { meta, .. } => meta,
        }
    }

    /// The model file's graphs, for a certificate (`idapbc_verify`) and for checks of a law
    /// against its graph. A shipped system's are parsed on first use (the bytes `model!`
    /// validated at compile time, so this cannot fail); nothing that runs, summarises or
    /// tunes a case needs them.
    pub fn graphs(&self) -> &Model {
        match &self.source {
            Source::Compiled { json, graphs, .. } => graphs.get_or_init(|| {
                idapbc_codegen::parse(json)
                    .expect("the model file was validated by model! at compile time")
            }),
            Source::File { runtime, .. } => runtime.model(),
        }
    }

    /// Whether [`System::graphs`] has been asked for (always, for a model file's system):
    /// what a test checks to show that running a shipped system parses nothing.
    pub fn graphs_parsed(&self) -> bool {
        match &self.source {
            Source::Compiled { graphs, .. } => graphs.get().is_some(),
            Source::File { .. } => true,
        }
    }

    /// The model's `predictions(d)` at these parameters: the compiled function for a shipped
    /// system, the interpreter on the file's graph for a model file's.
    pub fn predictions(
        &self,
        params: &ControllerParams,
        d: f64,
    ) -> Result<Predicted, PredictionsError> {
        use idapbc_codegen::interface::{prediction, PREDICTIONS};
        let system = self.name;
        match &self.source {
            Source::Compiled { predictions, .. } => Ok(predictions(params.values(), d)),
            Source::File { runtime, meta, .. } => {
                let f = meta
                    .function(PREDICTIONS)
                    .ok_or(PredictionsError::Missing { system })?;
                let out = runtime
                    .model()
                    .eval(PREDICTIONS, &[d], params.values())
                    .map_err(|source| PredictionsError::Eval { system, source })?;
                let get = |output: &'static str, len: usize| {
                    f.output(output)
                        .and_then(|i| out.get(i))
                        .filter(|v| v.len() == len)
                        .ok_or(PredictionsError::Output {
                            system,
                            output,
                            len,
                        })
                };
                let n = self.state.len();
                Ok(Predicted {
                    x_ida: get(prediction::X_IDA, n)?.clone(),
                    x_iida: get(prediction::X_IIDA, n)?.clone(),
                    zeta_star: get(prediction::ZETA_STAR, 1)?[0],
                    u_star: get(prediction::U_STAR, 1)?[0],
                    v_star: get(prediction::V_STAR, 1)?[0],
                })
            }
        }
    }

    /// A shipped system's model file, as compiled in; `None` for a system of a model file.
    pub fn shipped_json(&self) -> Option<&'static [u8]> {
        match &self.source {
            Source::Compiled { json, .. } => Some(json),
            Source::File { .. } => None,
        }
    }

    /// The model file it was loaded from (canonical), for a system of a model file; `None`
    /// for a shipped one.
    pub fn file(&self) -> Option<&Path> {
        match &self.source {
            Source::Compiled { .. } => None,
            Source::File { path, .. } => Some(path),
        }
    }

    /// The unit of an input (`x` → `m`), or of the standard output `u1`/`v`, as the model
    /// file states it ("" if it states none).
    pub fn unit(&self, name: &str) -> &str {
        let m = self.meta();
        if let Some(i) = m.inputs.iter().find(|i| i.name == name) {
            return &i.unit;
        }
        m.function(idapbc_codegen::interface::STEP)
            .and_then(|f| f.outputs.iter().find(|o| o.name == name))
            .and_then(|o| o.unit.as_deref())
            .unwrap_or("")
    }

    /// The display symbol the model file gives its input `name`, if it gives one.
    pub fn symbol(&self, name: &str) -> Option<&str> {
        self.meta()
            .inputs
            .iter()
            .find(|i| i.name == name)
            .and_then(|i| i.symbol.as_deref())
    }

    /// The declarations of the integral gains (c1, c2, c3), in the model's order.
    pub fn integral_decls(&self) -> impl Iterator<Item = &ParamDecl> {
        self.meta()
            .params
            .iter()
            .filter(|p| p.role == Some(ParamRole::Integral))
    }

    /// The names of the integral gains (c1, c2, c3).
    pub fn integral_gains(&self) -> Vec<&str> {
        self.integral_decls().map(|p| p.name.as_str()).collect()
    }

    /// The declarations of the model's gains, in the model's order.
    pub fn gain_decls(&self) -> impl Iterator<Item = &ParamDecl> {
        self.meta()
            .params
            .iter()
            .filter(|p| p.kind == ParamKind::Gain)
    }

    /// The names of the model's gains.
    pub fn gains(&self) -> Vec<&str> {
        self.gain_decls().map(|p| p.name.as_str()).collect()
    }

    /// Every parameter of the controller for a case, in the model's order: each physical one
    /// from the nominal plant (matched by name: the hand-written plant's names are checked
    /// against the model's by a generic test), each gain from `gains` or else the model's
    /// default; every value checked against the model file's constraint. This is where a
    /// case's names are resolved, once.
    pub fn controller_params(
        &'static self,
        nominal: &[(&str, f64)],
        gains: &BTreeMap<String, f64>,
    ) -> Result<ControllerParams, LawError> {
        let m = self.meta();
        for name in gains.keys() {
            match m.param_id(name).map(|id| m.param(id)) {
                Some(p) if p.kind == ParamKind::Gain => {}
                Some(_) => {
                    return Err(LawError::PhysicalAsGain {
                        system: self.name,
                        name: name.clone(),
                    })
                }
                None => {
                    return Err(LawError::UnknownGain {
                        system: self.name,
                        name: name.clone(),
                        known: self.gains().join(", "),
                    })
                }
            }
        }
        let values = m
            .params
            .iter()
            .map(|p| match p.kind {
                ParamKind::Gain => Ok(gains.get(&p.name).copied().unwrap_or(p.default)),
                ParamKind::Physical => nominal
                    .iter()
                    .find(|(n, _)| *n == p.name)
                    .map(|(_, v)| *v)
                    .ok_or_else(|| LawError::MissingPhysical {
                        system: self.name,
                        name: p.name.clone(),
                    }),
            })
            .collect::<Result<Vec<f64>, LawError>>()?;
        ControllerParams::checked(self, values)
    }

    /// The model's own defaults, physical parameters included: the design's nominal law.
    pub fn default_params(&'static self) -> Result<ControllerParams, LawError> {
        let values = self.meta().params.iter().map(|p| p.default).collect();
        ControllerParams::checked(self, values)
    }

    /// The generated iIDA-PBC (IDA-PBC when the integral gains are 0) on these parameters.
    pub fn law(
        &self,
        params: &ControllerParams,
        config: Config<f64>,
    ) -> Result<GeneratedLaw, LawError> {
        debug_assert!(
            std::ptr::eq(params.system(), self),
            "another system's parameters"
        );
        let err = |source| LawError::Param {
            system: self.name,
            source,
        };
        match &self.source {
            Source::Compiled { law, .. } => law(params.values(), config).map_err(err),
            Source::File { runtime, .. } => {
                let mut p = runtime.default_params();
                for (id, _, v) in params.iter() {
                    p.set_id(id, v);
                }
                p.validate().map_err(err)?;
                let law = IIdaPbc::with_kernel(RuntimeLaw::build(&p), config).map_err(err)?;
                Ok(GeneratedLaw::new(law))
            }
        }
    }

    /// Evaluates a function of the model file with the interpreter on its graph
    /// ([`System::graphs`]), at these parameters: for checks of a law against its graph.
    pub fn eval(
        &self,
        function: &str,
        inputs: &[f64],
        params: &ControllerParams,
    ) -> Result<Vec<Vec<f64>>, idapbc_codegen::Error> {
        self.graphs().eval(function, inputs, params.values())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A shipped system's metadata table is its model file's: `meta!` wrote it from the same
    /// bytes the law was generated from, and this reads those bytes again to check it.
    #[test]
    fn every_compiled_metadata_table_is_its_model_files() {
        for s in &SYSTEMS {
            assert_eq!(s.meta(), &Meta::of(s.graphs()), "{}", s.name);
        }
    }

    /// The compiled `predictions` computes the interpreter's bits, on every shipped
    /// scenario's cases and at d = 0 and at each scenario's constant d.
    #[test]
    fn compiled_predictions_are_the_interpreters_bit_for_bit() {
        use idapbc_codegen::interface::{prediction, PREDICTIONS};
        let mut checked = 0;
        for name in crate::shipped_names() {
            let sc = crate::load_scenario(name).unwrap();
            let v = crate::Prepared::new(&sc.name.clone(), sc, None).unwrap();
            let f = v.system.graphs().function(PREDICTIONS).unwrap();
            let at = |o: &str| f.outputs.iter().position(|x| x.name == o).unwrap();
            for c in &v.scenario.cases {
                let p = v.params(c).unwrap();
                for d in [0.0, crate::summary::constant_d(&v).unwrap_or(0.25)] {
                    let got = v.system.predictions(&p, d).unwrap();
                    let want = v.system.eval(PREDICTIONS, &[d], &p).unwrap();
                    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    let what = format!("{name} case {} d {d}", c.number);
                    assert_eq!(
                        bits(&got.x_ida),
                        bits(&want[at(prediction::X_IDA)]),
                        "{what}"
                    );
                    assert_eq!(
                        bits(&got.x_iida),
                        bits(&want[at(prediction::X_IIDA)]),
                        "{what}"
                    );
                    for (g, o) in [
                        (got.zeta_star, prediction::ZETA_STAR),
                        (got.u_star, prediction::U_STAR),
                        (got.v_star, prediction::V_STAR),
                    ] {
                        assert_eq!(g.to_bits(), want[at(o)][0].to_bits(), "{what}: {o}");
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 20, "{checked} cases checked");
    }

    /// `build_law` hands a compiled law its values by position: that is right only if the
    /// compiled `PARAMS` are the model file's parameters, in its order.
    #[test]
    fn every_compiled_laws_parameters_are_its_model_files_in_order() {
        macro_rules! check {
            ($($name:ident),*) => {$(
                let s = lookup(stringify!($name)).unwrap();
                let names: Vec<&str> = s.meta().params.iter().map(|p| p.name.as_str()).collect();
                assert_eq!(
                    names,
                    <controller::systems::$name::f64::Model as Law>::PARAMS,
                    "{}",
                    s.name
                );
            )*};
        }
        controller::with_systems!(check);
    }

    #[test]
    fn every_input_has_a_symbol_and_a_name_has_one_symbol_in_every_system() {
        let mut seen: BTreeMap<&str, (&str, &str)> = BTreeMap::new();
        for s in &SYSTEMS {
            for i in &s.meta().inputs {
                let sym = i.symbol.as_deref().unwrap_or_else(|| {
                    panic!(
                        "{}: input {} has no symbol in its model file",
                        s.name, i.name
                    )
                });
                assert!(
                    !sym.is_empty(),
                    "{}: input {}: empty symbol",
                    s.name,
                    i.name
                );
                if let Some((other, first)) = seen.insert(&i.name, (s.name, sym)) {
                    assert_eq!(
                        first, sym,
                        "{} is {first} in {other} but {sym} in {}",
                        i.name, s.name
                    );
                }
            }
        }
        assert_eq!(symbol("theta_dot"), "θ\u{307}");
        assert_eq!(symbol("psi"), "ψ");
        assert_eq!(
            symbol("u1"),
            "u1",
            "a name no model declares stays as it is"
        );
    }
}
