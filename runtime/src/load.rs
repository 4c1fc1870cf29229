//! Loading: a model file parsed by codegen, its standard functions run through codegen's
//! passes and hoisting, and compiled into tapes over one register layout.

use std::collections::HashSet;
use std::path::Path;
use std::sync::{Arc, Mutex};

use idapbc_codegen::interface::{DIAG, DV_DZETA, STEP};
use idapbc_codegen::ir::{Function, InputRole, Model, ParamId, ParamKind};
use idapbc_codegen::{compile, parse, CompileOptions, PassOptions};

use crate::error::{LoadError, UnknownParam};
use crate::regs::Image;
use crate::tape::{Layout, Reg, Tape};

/// The physical plant q̈ = f + g v + g_dist d (a JSON function of every design).
pub const PLANT: &str = "plant";

/// How a model is compiled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Options {
    /// codegen's [`idapbc_codegen::passes::recip`]: shared and parameter-only divisors as
    /// reciprocals. Faster, but not exact (a unit or two in the last place per division), so
    /// off by default: without it a tape returns the generated f64 code's bits.
    pub reciprocals: bool,
}

/// A loaded model: its IR and its compiled tapes, shared (cheap to clone).
#[derive(Clone, Debug)]
pub struct Runtime(pub(crate) Arc<Inner>);

/// The outputs of `iida_step`.
#[derive(Debug)]
pub(crate) struct StepOut {
    pub(crate) v: Reg,
    pub(crate) zeta_dot: Reg,
    pub(crate) u1: Reg,
    pub(crate) h_d: Reg,
}

/// The outputs of `iida_diag`.
#[derive(Debug)]
pub(crate) struct DiagOut {
    pub(crate) u_es: Reg,
    pub(crate) u_di: Reg,
    pub(crate) u_c: Reg,
    pub(crate) h_d: Reg,
    pub(crate) eps: Reg,
}

/// The plant function's registers: `q1, q2, q̇1, q̇2` and the outputs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlantRegs {
    pub(crate) state: [Reg; 4],
    pub(crate) f: [Reg; 2],
    pub(crate) g: [Reg; 2],
    pub(crate) g_dist: [Reg; 2],
}

/// The plant function's tape, for a 2-DOF model.
#[derive(Debug)]
pub(crate) struct PlantTape {
    pub(crate) tape: Tape,
    pub(crate) regs: PlantRegs,
    /// The state names.
    pub(crate) names: [&'static str; 4],
    /// Whether each coordinate is an angle (unit `rad`).
    pub(crate) angle: [bool; 2],
}

#[derive(Debug)]
pub(crate) struct Inner {
    pub(crate) model: Model,
    /// The state inputs (q, then q̇) and their registers.
    pub(crate) state: Vec<&'static str>,
    pub(crate) state_regs: Vec<Reg>,
    pub(crate) zeta: Reg,
    pub(crate) guard: Vec<[f64; 2]>,
    pub(crate) param_names: Vec<&'static str>,
    pub(crate) integral: Vec<ParamId>,
    /// Physical parameters, in JSON order.
    pub(crate) physical: Vec<ParamId>,
    /// Registers: how many, the constants, the parameters.
    len: usize,
    const_values: Vec<(Reg, f64)>,
    param_regs: Vec<Reg>,
    /// The hoisted values, computed when the parameters are set.
    prelude: Tape,
    pub(crate) step: Tape,
    pub(crate) step_out: StepOut,
    pub(crate) diag: Tape,
    pub(crate) diag_out: DiagOut,
    /// ∂v/∂ζ: parameter-only, so a register of the image.
    pub(crate) dv_dzeta: Reg,
    /// `None` for a model that is not 2-DOF.
    pub(crate) plant: Option<PlantTape>,
    /// The swing-up's tape and its `v`, `E` registers; `None` for a model without one.
    pub(crate) swingup: Option<(Tape, Reg, Reg)>,
    /// Instructions and blocks per tape: prelude, iida_step, iida_diag, plant.
    pub(crate) sizes: [(usize, usize); 4],
}

/// Names live as long as the program, as the `&'static str` of the controller's and the
/// plant's interfaces require; each distinct name is stored once, however often it is loaded.
pub(crate) fn intern(s: &str) -> &'static str {
    static NAMES: Mutex<Option<HashSet<&'static str>>> = Mutex::new(None);
    let mut g = NAMES.lock().unwrap_or_else(|e| e.into_inner());
    let set = g.get_or_insert_with(HashSet::new);
    if let Some(&n) = set.get(s) {
        return n;
    }
    let n: &'static str = Box::leak(s.to_owned().into_boxed_str());
    set.insert(n);
    n
}

fn function<'a>(
    model: &'a Model,
    name: &'static str,
    why: &'static str,
) -> Result<&'a Function, LoadError> {
    model
        .function(name)
        .ok_or_else(|| LoadError::MissingFunction {
            model: model.name.clone(),
            function: name,
            why,
        })
}

/// The node ids of output `output` of `f`, checked to be `rows`×`cols`.
fn output<'a>(
    f: &'a Function,
    function: &'static str,
    output: &'static str,
    shape: (u32, u32),
    expected: &'static str,
) -> Result<&'a [idapbc_codegen::Id], LoadError> {
    let o =
        f.outputs
            .iter()
            .find(|o| o.name == output)
            .ok_or_else(|| LoadError::MissingOutput {
                path: f.json_path(),
                function,
                output,
            })?;
    if (o.rows, o.cols) != shape {
        return Err(LoadError::OutputShape {
            path: f.json_path(),
            function,
            output,
            rows: o.rows,
            cols: o.cols,
            expected,
        });
    }
    Ok(&o.nodes)
}

/// The register of the scalar output `name` of `f`.
fn scalar(
    f: &Function,
    regs: &[Reg],
    function: &'static str,
    name: &'static str,
) -> Result<Reg, LoadError> {
    let ids = output(f, function, name, (1, 1), "1x1")?;
    Ok(regs[ids[0].index()])
}

/// The registers of the 2×1 output `name` of `f`.
fn pair(
    f: &Function,
    regs: &[Reg],
    function: &'static str,
    name: &'static str,
) -> Result<[Reg; 2], LoadError> {
    let ids = output(f, function, name, (2, 1), "2x1")?;
    Ok([regs[ids[0].index()], regs[ids[1].index()]])
}

impl Runtime {
    /// Reads and loads the model file at `path`.
    pub fn load(path: &Path, opts: &Options) -> Result<Self, LoadError> {
        let bytes = std::fs::read(path).map_err(|e| LoadError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_json(&bytes, opts)
    }

    /// Loads a model from the bytes of its JSON.
    pub fn from_json(json: &[u8], opts: &Options) -> Result<Self, LoadError> {
        let model = parse(json)?;
        let too_large = || LoadError::TooLarge {
            model: model.name.clone(),
        };
        let Some(iface) = model.interface.clone() else {
            return Err(LoadError::NoRoles {
                model: model.name.clone(),
            });
        };
        // The functions, before the passes: their declared inputs and outputs.
        function(&model, STEP, "the law")?;
        function(&model, DIAG, "the law's diagnostics")?;
        let src_dv = function(&model, DV_DZETA, "anti-windup and dead-zone compensation")?;
        let src_plant = function(&model, PLANT, "the plant")?;
        if let Some(&i) = src_dv.inputs.first() {
            return Err(LoadError::FunctionInput {
                path: src_dv.json_path(),
                function: DV_DZETA,
                input: model.input(i).name.clone(),
                why: "it is parameter-only",
            });
        }
        for &i in &src_plant.inputs {
            if !model.input(i).role.is_some_and(InputRole::is_state) {
                return Err(LoadError::FunctionInput {
                    path: src_plant.json_path(),
                    function: PLANT,
                    input: model.input(i).name.clone(),
                    why: "the state only: q and q_dot",
                });
            }
        }

        let mut names: Vec<String> = [STEP, DIAG, DV_DZETA, PLANT].map(String::from).to_vec();
        if iface.swingup.is_some() {
            names.push(idapbc_codegen::interface::swingup::FUNCTION.into());
        }
        let program = compile(
            &model,
            &CompileOptions {
                passes: PassOptions {
                    reciprocals: opts.reciprocals,
                    ..PassOptions::default()
                },
                functions: Some(names),
            },
        )?;
        let mut layout =
            Layout::new(model.inputs.len(), model.params.len()).map_err(|_| too_large())?;
        let (prelude, pre_regs) = layout
            .compile(&program.prelude, &[])
            .map_err(|_| too_large())?;
        let slots: Vec<Reg> = program
            .hoisted
            .iter()
            .map(|id| pre_regs[id.index()])
            .collect();
        let mut tapes = Vec::with_capacity(4);
        for f in &program.functions {
            tapes.push(layout.compile(&f.graph, &slots).map_err(|_| too_large())?);
        }
        let mut tapes = tapes.into_iter().zip(&program.functions);
        // `compile` returns the functions in the order asked for.
        let (Some(step), Some(diag), Some(dv), Some(pl)) =
            (tapes.next(), tapes.next(), tapes.next(), tapes.next())
        else {
            return Err(too_large());
        };
        let ((step, step_regs), step_f) = step;
        let ((diag, diag_regs), diag_f) = diag;
        let ((_, dv_regs), dv_f) = dv;
        let ((plant_tape, plant_regs), plant_f) = pl;
        // The interface checked its outputs `v` and `E`: scalars, at these positions.
        let swingup = match (&iface.swingup, tapes.next()) {
            (Some(sw), Some(((tape, regs), f))) => Some((
                tape,
                regs[f.outputs[sw.v].nodes[0].index()],
                regs[f.outputs[sw.e].nodes[0].index()],
            )),
            _ => None,
        };
        let step_out = StepOut {
            v: scalar(step_f, &step_regs, STEP, "v")?,
            zeta_dot: scalar(step_f, &step_regs, STEP, "zeta_dot")?,
            u1: scalar(step_f, &step_regs, STEP, "u1")?,
            h_d: scalar(step_f, &step_regs, STEP, "H_d")?,
        };
        let diag_out = DiagOut {
            u_es: scalar(diag_f, &diag_regs, DIAG, "u_es")?,
            u_di: scalar(diag_f, &diag_regs, DIAG, "u_di")?,
            u_c: scalar(diag_f, &diag_regs, DIAG, "u_c")?,
            h_d: scalar(diag_f, &diag_regs, DIAG, "H_d")?,
            eps: scalar(diag_f, &diag_regs, DIAG, "eps")?,
        };
        let dv_dzeta = scalar(dv_f, &dv_regs, DV_DZETA, "dv_dzeta")?;

        let state_ids: Vec<_> = iface.state().collect();
        let plant = match (&iface.q[..], &iface.q_dot[..]) {
            (&[q1, q2], &[v1, v2]) => {
                let name = |i| intern(&model.input(i).name);
                Some(PlantTape {
                    regs: PlantRegs {
                        state: [q1, q2, v1, v2].map(|i| layout.input(i)),
                        f: pair(plant_f, &plant_regs, PLANT, "f")?,
                        g: pair(plant_f, &plant_regs, PLANT, "g")?,
                        g_dist: pair(plant_f, &plant_regs, PLANT, "g_dist")?,
                    },
                    tape: plant_tape,
                    names: [q1, q2, v1, v2].map(name),
                    angle: [q1, q2].map(|i| model.input(i).unit == "rad"),
                })
            }
            _ => None,
        };
        let size = |t: &Tape| (t.instructions().len(), t.blocks());
        let sizes = [
            size(&prelude),
            size(&step),
            size(&diag),
            plant.as_ref().map_or((0, 0), |p| size(&p.tape)),
        ];
        let inner = Inner {
            state: state_ids
                .iter()
                .map(|&i| intern(&model.input(i).name))
                .collect(),
            state_regs: state_ids.iter().map(|&i| layout.input(i)).collect(),
            zeta: layout.input(iface.zeta),
            guard: state_ids
                .iter()
                .map(|&i| {
                    let d = model.input(i);
                    if d.guarded {
                        d.domain
                    } else {
                        [f64::NEG_INFINITY, f64::INFINITY]
                    }
                })
                .collect(),
            param_names: model.params.iter().map(|p| intern(&p.name)).collect(),
            integral: iface.integral.clone(),
            physical: model
                .param_ids()
                .filter(|(_, d)| d.kind == ParamKind::Physical)
                .map(|(id, _)| id)
                .collect(),
            len: layout.len(),
            const_values: layout.const_values.clone(),
            param_regs: model.param_ids().map(|(id, _)| layout.param(id)).collect(),
            prelude,
            step,
            step_out,
            diag,
            diag_out,
            dv_dzeta,
            plant,
            swingup,
            sizes,
            model,
        };
        Ok(Runtime(Arc::new(inner)))
    }

    /// The model as parsed (names, units, domains, every function).
    pub fn model(&self) -> &Model {
        &self.0.model
    }

    /// The state inputs, in order: the configuration coordinates, then their rates (the
    /// compiled law's `STATE`).
    pub fn state(&self) -> &[&'static str] {
        &self.0.state
    }

    /// The certified interval of each state input: a guarded input's domain, ±∞ for the
    /// others (the compiled law's `GUARD`).
    pub fn guard(&self) -> &[[f64; 2]] {
        &self.0.guard
    }

    /// The parameter names, in the JSON's order (the compiled law's `PARAMS`).
    pub fn param_names(&self) -> &[&'static str] {
        &self.0.param_names
    }

    /// The parameter of that name.
    pub fn param_id(&self, name: &str) -> Option<ParamId> {
        self.0.model.param_id(name)
    }

    /// The JSON's defaults.
    pub fn default_params(&self) -> Params {
        Params {
            rt: self.clone(),
            values: self.0.model.default_params(),
        }
    }

    /// The instructions and blocks (runs of one kind) of each tape: the prelude (once per
    /// parameter set), `iida_step`, `iida_diag` and `plant`.
    pub fn tape_sizes(&self) -> [(usize, usize); 4] {
        self.0.sizes
    }

    /// A register file for `values`: the constants, the parameters and the hoisted values.
    pub(crate) fn image(&self, values: &[f64]) -> Image {
        let inner = &*self.0;
        let mut r = vec![0.0; inner.len];
        for &(reg, v) in &inner.const_values {
            r[reg.index()] = v;
        }
        for (&reg, &v) in inner.param_regs.iter().zip(values) {
            r[reg.index()] = v;
        }
        inner.prelude.run(&mut r);
        Image::new(r)
    }
}

/// A parameter set of one loaded model (the compiled law's `Params`): every parameter by its
/// [`ParamId`], and by name for the callers that have only names.
#[derive(Clone, Debug)]
pub struct Params {
    pub(crate) rt: Runtime,
    pub(crate) values: Vec<f64>,
}

impl PartialEq for Params {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.rt.0, &other.rt.0) && self.values == other.values
    }
}

impl Params {
    /// The model these parameters are of.
    pub fn runtime(&self) -> &Runtime {
        &self.rt
    }

    /// The values, in the JSON's order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The value of parameter `id`.
    pub fn get_id(&self, id: ParamId) -> f64 {
        self.values[id.index()]
    }

    /// Sets parameter `id`.
    pub fn set_id(&mut self, id: ParamId, value: f64) {
        self.values[id.index()] = value;
    }

    /// The parameter of that name, if the model has one.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.rt.param_id(name).map(|id| self.get_id(id))
    }

    /// Sets the parameter of that name; false if the model has none (the compiled law's
    /// `set_param`).
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        self.try_set(name, value).is_ok()
    }

    /// Sets the parameter of that name, or says which names there are.
    pub fn try_set(&mut self, name: &str, value: f64) -> Result<(), UnknownParam> {
        match self.rt.param_id(name) {
            Some(id) => {
                self.set_id(id, value);
                Ok(())
            }
            None => Err(UnknownParam {
                model: self.rt.0.model.name.clone(),
                name: name.to_owned(),
                known: self.rt.param_names().join(", "),
            }),
        }
    }

    /// Every parameter against its JSON `constraint` (the generated `Params::validate`):
    /// the first that fails.
    pub fn validate(&self) -> Result<(), controller::ParamError> {
        let inner = &*self.rt.0;
        for ((decl, &v), &name) in inner
            .model
            .params
            .iter()
            .zip(&self.values)
            .zip(&inner.param_names)
        {
            if !decl.constraint.holds(v) {
                return Err(controller::ParamError {
                    name,
                    value: v,
                    requirement: decl.constraint.requirement(),
                });
            }
        }
        Ok(())
    }

    /// The same parameters with the integral gains 0: plain IDA-PBC.
    pub fn without_integral(&self) -> Params {
        let mut p = self.clone();
        for &id in &self.rt.0.integral {
            p.set_id(id, 0.0);
        }
        p
    }
}
