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
use crate::tape::{Engine, Layout, Reg, Tape};

/// The physical plant q̈ = f + g v + g_dist d (a JSON function of every design).
pub const PLANT: &str = "plant";

/// How a model is compiled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Options {
    /// codegen's [`idapbc_codegen::passes::recip`]: shared and parameter-only divisors as
    /// reciprocals. Faster, but not exact (a unit or two in the last place per division), so
    /// off by default: without it a tape returns the generated f64 code's bits.
    pub reciprocals: bool,
    /// How the law's, the diagnostics', the plant's and the swing-up's tapes run (the
    /// prelude, once per parameter set, always on the interpreter).
    pub engine: Engine,
}

/// A loaded model: its IR and its compiled tapes, shared (cheap to clone).
#[derive(Clone, Debug)]
pub struct Runtime(pub(crate) Arc<Inner>);

/// The plant function's tape, for a 2-DOF model.
#[derive(Debug)]
pub(crate) struct PlantTape {
    /// Bound to `(q1, q2, q̇1, q̇2) → (f, g, g_dist)`, six outputs.
    pub(crate) tape: Tape,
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
    /// Bound to `(state, ζ) → (v, ζ̇, u1, H_d)`.
    pub(crate) step: Tape,
    /// Bound to `(state, ζ) → (u_es, u_di, u_c, H_d, ε)`.
    pub(crate) diag: Tape,
    /// ∂v/∂ζ: parameter-only, so a register of the image.
    pub(crate) dv_dzeta: Reg,
    /// `None` for a model that is not 2-DOF.
    pub(crate) plant: Option<PlantTape>,
    /// The swing-up's tape, bound to `state → (v, E)`; `None` for a model without one.
    pub(crate) swingup: Option<Tape>,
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
        let mut tapes = Vec::with_capacity(5);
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
        let state_ids: Vec<_> = iface.state().collect();
        let state_regs: Vec<Reg> = state_ids.iter().map(|&i| layout.input(i)).collect();
        let zeta = Some(layout.input(iface.zeta));
        let e = opts.engine;
        // The interface checked its outputs `v` and `E`: scalars, at these positions.
        let swingup = match (&iface.swingup, tapes.next()) {
            (Some(sw), Some(((tape, regs), f))) => Some(tape.bind(
                e,
                &state_regs,
                None,
                &[
                    regs[f.outputs[sw.v].nodes[0].index()],
                    regs[f.outputs[sw.e].nodes[0].index()],
                ],
            )),
            _ => None,
        };
        let step_out = [
            scalar(step_f, &step_regs, STEP, "v")?,
            scalar(step_f, &step_regs, STEP, "zeta_dot")?,
            scalar(step_f, &step_regs, STEP, "u1")?,
            scalar(step_f, &step_regs, STEP, "H_d")?,
        ];
        let step = step.bind(e, &state_regs, zeta, &step_out);
        let diag_out = [
            scalar(diag_f, &diag_regs, DIAG, "u_es")?,
            scalar(diag_f, &diag_regs, DIAG, "u_di")?,
            scalar(diag_f, &diag_regs, DIAG, "u_c")?,
            scalar(diag_f, &diag_regs, DIAG, "H_d")?,
            scalar(diag_f, &diag_regs, DIAG, "eps")?,
        ];
        let diag = diag.bind(e, &state_regs, zeta, &diag_out);
        let dv_dzeta = scalar(dv_f, &dv_regs, DV_DZETA, "dv_dzeta")?;

        let plant = match (&iface.q[..], &iface.q_dot[..]) {
            (&[q1, q2], &[v1, v2]) => {
                let name = |i| intern(&model.input(i).name);
                let [f, g, gd] = ["f", "g", "g_dist"].map(|o| pair(plant_f, &plant_regs, PLANT, o));
                let outs = [f?, g?, gd?].concat();
                let state = [q1, q2, v1, v2].map(|i| layout.input(i));
                Some(PlantTape {
                    tape: plant_tape.bind(e, &state, None, &outs),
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
            diag,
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

    /// True if every tape that runs per step (the law's, the diagnostics', the plant's and the
    /// swing-up's) runs native code: [`Engine::Native`] on a host Cranelift has a backend for.
    pub fn is_native(&self) -> bool {
        let i = &*self.0;
        i.step.is_native()
            && i.diag.is_native()
            && i.plant.as_ref().is_none_or(|p| p.tape.is_native())
            && i.swingup.as_ref().is_none_or(Tape::is_native)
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
