//! `idapbc._core`: the Rust side of the Python package `idapbc`.
//!
//! A model file's law on idapbc-runtime's tapes, as native code (the same bits as the
//! generated f64 code), its plant on the runtime's `plant` tape (the one a simulation of the file runs), any
//! function of the file through codegen's interpreter, a scenario's simulation and
//! summary (idapbc-experiment, idapbc-report), and the certificate (idapbc-verify). Batched
//! loops run with the GIL released. The Python modules (`idapbc/__init__.py`) wrap these in
//! the documented API; the exception classes are created here so that every error of the Rust
//! layers arrives as one of them, with its message once.

#![forbid(unsafe_code)]

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    IntoPyArray, PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use idapbc_codegen::interp;
use idapbc_codegen::ir::Function;
use idapbc_experiment::Error as ExpError;
use idapbc_runtime::{Options, Params, Runtime, RuntimeLaw, RuntimePlant};
use plant::PlantModel;

mod tune;

create_exception!(
    idapbc,
    IdapbcError,
    PyException,
    "The base of every error the idapbc package raises."
);
create_exception!(
    idapbc,
    ModelError,
    IdapbcError,
    "A model file that cannot be read or loaded (codegen's parser, the runtime's checks)."
);
create_exception!(
    idapbc,
    ParameterError,
    IdapbcError,
    "A parameter name the model does not have, or a value outside its constraint."
);
create_exception!(
    idapbc,
    FunctionError,
    IdapbcError,
    "A function the model does not have, or inputs of the wrong shape for it."
);
create_exception!(
    idapbc,
    DomainError,
    IdapbcError,
    "A state the law is not defined at: a guarded coordinate outside the certified domain, or a non-finite input (controller::StepError)."
);
create_exception!(
    idapbc,
    ScenarioError,
    IdapbcError,
    "A scenario that does not load: an unknown name, a missing or invalid file, an unknown case."
);
create_exception!(
    idapbc,
    SimulationError,
    IdapbcError,
    "A closed-loop run that failed (it left the domain, the integrator failed, a plant refused)."
);
create_exception!(
    idapbc,
    MonteCarloError,
    IdapbcError,
    "A Monte Carlo's settings refused (the spread, the kept parameters, the number of runs)."
);
create_exception!(
    idapbc,
    TuneError,
    IdapbcError,
    "A tune's settings refused (the gains, their bounds, the budget, the objective), or its search failed."
);
create_exception!(
    idapbc,
    CertifyError,
    IdapbcError,
    "A certificate that cannot be computed for this model (idapbc_verify::VerifyError)."
);

/// An experiment-layer error as the exception of its kind (the message is the error's whole
/// `Display`, which by the layer's convention states every cause once).
fn exp_err(e: ExpError) -> PyErr {
    let msg = e.to_string();
    match e {
        ExpError::EmptyScenarioName
        | ExpError::NoScenarioFile(_)
        | ExpError::UnknownScenario { .. }
        | ExpError::ScenarioFile { .. }
        | ExpError::Scenario(_)
        | ExpError::BadName(_)
        | ExpError::NoCase { .. }
        | ExpError::SideBySide { .. } => ScenarioError::new_err(msg),
        ExpError::Run { .. } | ExpError::Sim(_) | ExpError::Plant(_) | ExpError::Config { .. } => {
            SimulationError::new_err(msg)
        }
        ExpError::Law(_) => ParameterError::new_err(msg),
        ExpError::Model(_) => ModelError::new_err(msg),
        ExpError::Draws(_) | ExpError::MonteCarlo(_) | ExpError::Catch(_) => {
            MonteCarloError::new_err(msg)
        }
        ExpError::Objective(_)
        | ExpError::Space(_)
        | ExpError::Search(_)
        | ExpError::Evaluation(_) => TuneError::new_err(msg),
        _ => IdapbcError::new_err(msg),
    }
}

/// A loaded model file: the runtime's tapes and the parsed IR.
#[pyclass(module = "idapbc._core", frozen)]
pub struct Model {
    rt: Runtime,
    path: String,
}

fn params_from(rt: &Runtime, values: Option<&Bound<'_, PyDict>>) -> PyResult<Params> {
    let mut p = rt.default_params();
    if let Some(d) = values {
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            let value: f64 = v.extract().map_err(|_| {
                ParameterError::new_err(format!(
                    "{}: parameter {name:?} must be a number, not {}",
                    rt.model().name,
                    v.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            p.try_set(&name, value)
                .map_err(|e| ParameterError::new_err(e.to_string()))?;
        }
    }
    p.validate()
        .map_err(|e| ParameterError::new_err(format!("{}: {e}", rt.model().name)))?;
    Ok(p)
}

fn function<'a>(rt: &'a Runtime, name: &str) -> PyResult<&'a Function> {
    rt.model().function(name).ok_or_else(|| {
        let names: Vec<&str> = rt
            .model()
            .functions
            .iter()
            .map(|f| f.name.as_str())
            .collect();
        FunctionError::new_err(format!(
            "{}: no function `{name}`; it has: {}",
            rt.model().name,
            names.join(", ")
        ))
    })
}

#[pymethods]
impl Model {
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let rt = py
            .detach(|| Runtime::load(&path, &Options::default()))
            .map_err(|e| match e {
                // The read error names the file; the others name the model or a JSON path.
                idapbc_runtime::LoadError::Io { .. } => ModelError::new_err(e.to_string()),
                _ => ModelError::new_err(format!("{}: {e}", path.display())),
            })?;
        Ok(Model {
            rt,
            path: path.display().to_string(),
        })
    }

    /// A model file's text, loaded as [`Model::new`] loads a file; `name` says where it came
    /// from in messages.
    #[staticmethod]
    #[pyo3(signature = (text, name="<text>"))]
    fn from_json(py: Python<'_>, text: &str, name: &str) -> PyResult<Self> {
        let rt = py
            .detach(|| Runtime::from_json(text.as_bytes(), &Options::default()))
            .map_err(|e| ModelError::new_err(format!("{name}: {e}")))?;
        Ok(Model {
            rt,
            path: name.to_string(),
        })
    }

    /// The path it was loaded from.
    #[getter]
    fn path(&self) -> &str {
        &self.path
    }

    /// The model's name.
    #[getter]
    fn name(&self) -> &str {
        &self.rt.model().name
    }

    /// The state inputs, in order (q, then q̇).
    #[getter]
    fn state(&self) -> Vec<&'static str> {
        self.rt.state().to_vec()
    }

    /// The certified interval of each state input (±inf for an unguarded one).
    #[getter]
    fn guard(&self) -> Vec<(f64, f64)> {
        self.rt.guard().iter().map(|g| (g[0], g[1])).collect()
    }

    /// The parameters and their defaults, in the file's order.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for p in &self.rt.model().params {
            d.set_item(&p.name, p.default)?;
        }
        Ok(d)
    }

    /// The function names, in the file's order.
    #[getter]
    fn functions(&self) -> Vec<String> {
        self.rt
            .model()
            .functions
            .iter()
            .map(|f| f.name.clone())
            .collect()
    }

    /// The input names of function `name`, in its order.
    fn inputs(&self, name: &str) -> PyResult<Vec<String>> {
        let m = self.rt.model();
        let f = function(&self.rt, name)?;
        Ok(f.inputs.iter().map(|&i| m.input(i).name.clone()).collect())
    }

    /// The output names and shapes `(rows, cols)` of function `name`.
    fn outputs(&self, name: &str) -> PyResult<Vec<(String, u32, u32)>> {
        let f = function(&self.rt, name)?;
        Ok(f.outputs
            .iter()
            .map(|o| (o.name.clone(), o.rows, o.cols))
            .collect())
    }

    /// The law at the defaults with `params` overriding them (validated).
    #[pyo3(signature = (**params))]
    fn law(&self, params: Option<&Bound<'_, PyDict>>) -> PyResult<Law> {
        let p = params_from(&self.rt, params)?;
        Ok(Law {
            law: RuntimeLaw::build(&p),
        })
    }

    /// The plant at the defaults with `params` overriding them (validated): q̈ = f + g v +
    /// g_dist d of the file's `plant` function, on the runtime's tape.
    #[pyo3(signature = (**params))]
    fn plant(&self, params: Option<&Bound<'_, PyDict>>) -> PyResult<Plant> {
        let p = params_from(&self.rt, params)?;
        Plant::new(&p)
    }

    /// `self.plant(**params).to_iosys()`: the plant as a python-control `NonlinearIOSystem`.
    #[pyo3(signature = (**params))]
    fn plant_iosys<'py>(
        &self,
        py: Python<'py>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let plant = Bound::new(py, self.plant(params)?)?;
        iosys(py, "plant_iosys", (plant, "plant"))
    }

    /// The certificate (`idapbc verify --certify`), the fields of its JSON as a dict.
    #[pyo3(signature = (law="ida", damping="model", max_boxes=1_000_000, residual_boxes=20_000, time=600.0, params=None))]
    #[allow(clippy::too_many_arguments)]
    fn certify<'py>(
        &self,
        py: Python<'py>,
        law: &str,
        damping: &str,
        max_boxes: u64,
        residual_boxes: u64,
        time: f64,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let p = params_from(&self.rt, params)?;
        let law = match law {
            "ida" => idapbc_verify::Law::Ida,
            "iida" => idapbc_verify::Law::Iida,
            other => {
                return Err(CertifyError::new_err(format!(
                    "law must be \"ida\" or \"iida\", not {other:?}"
                )))
            }
        };
        let damping = match damping {
            "model" => idapbc_verify::Damping::Model,
            "none" => idapbc_verify::Damping::None,
            other => {
                return Err(CertifyError::new_err(format!(
                    "damping must be \"model\" or \"none\", not {other:?}"
                )))
            }
        };
        if !(time.is_finite() && time > 0.0) {
            return Err(CertifyError::new_err(format!(
                "time must be a positive number of seconds, not {time}"
            )));
        }
        let opts = idapbc_verify::Options {
            max_boxes,
            residual_boxes,
            time: Duration::from_secs_f64(time),
            damping,
            law,
        };
        let model = self.rt.model();
        let values = p.values().to_vec();
        let text = py.detach(|| {
            let cert = idapbc_verify::certify(model, &values, &opts)
                .map_err(|e| CertifyError::new_err(e.to_string()))?;
            idapbc_report::verify::json(&cert).map_err(|e| IdapbcError::new_err(e.to_string()))
        })?;
        py.import("json")?.call_method1("loads", (text,))
    }

    fn __repr__(&self) -> String {
        format!(
            "<idapbc.Model {} from {:?}>",
            self.rt.model().name,
            self.path
        )
    }
}

/// v, ζ̇, u1 and H_d (the outputs of `iida_step`, in its order).
#[pyclass(module = "idapbc._core", frozen, get_all)]
pub struct LawOutput {
    /// The voltage.
    v: Py<PyAny>,
    /// ζ̇ (25).
    zeta_dot: Py<PyAny>,
    /// u1 (37).
    u1: Py<PyAny>,
    /// H_d.
    #[pyo3(name = "H_d")]
    h_d: Py<PyAny>,
}

#[pymethods]
impl LawOutput {
    fn __len__(&self) -> usize {
        4
    }
    fn __getitem__(&self, py: Python<'_>, i: isize) -> PyResult<Py<PyAny>> {
        let i = if i < 0 { i + 4 } else { i };
        Ok(match i {
            0 => self.v.clone_ref(py),
            1 => self.zeta_dot.clone_ref(py),
            2 => self.u1.clone_ref(py),
            3 => self.h_d.clone_ref(py),
            _ => {
                return Err(pyo3::exceptions::PyIndexError::new_err(
                    "LawOutput has 4 fields",
                ))
            }
        })
    }
    /// `{"v": …, "zeta_dot": …, "u1": …, "H_d": …}`.
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("v", &self.v)?;
        d.set_item("zeta_dot", &self.zeta_dot)?;
        d.set_item("u1", &self.u1)?;
        d.set_item("H_d", &self.h_d)?;
        Ok(d)
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let r = |o: &Py<PyAny>| -> PyResult<String> { Ok(o.bind(py).repr()?.to_string()) };
        Ok(format!(
            "LawOutput(v={}, zeta_dot={}, u1={}, H_d={})",
            r(&self.v)?,
            r(&self.zeta_dot)?,
            r(&self.u1)?,
            r(&self.h_d)?
        ))
    }
}

/// A float64 array view of `x` (converting lists, ints and non-contiguous arrays once).
fn as_f64<'py>(x: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = x.extract::<PyReadonlyArrayDyn<'py, f64>>() {
        return Ok(a);
    }
    let np = x.py().import("numpy")?;
    let a = np.call_method1("ascontiguousarray", (x, "float64"))?;
    Ok(a.extract::<PyReadonlyArrayDyn<'py, f64>>()?)
}

/// A numpy shape as Python writes it: `(3,)`, `(5, 2)`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [k] => format!("({k},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `x` as rows of `n` values: `(rows, batched)`, or a FunctionError naming the shape.
fn rows(
    a: &PyReadonlyArrayDyn<'_, f64>,
    n: usize,
    what: &str,
) -> PyResult<(Vec<f64>, usize, bool)> {
    let shape = a.shape().to_vec();
    let (count, batched) = match shape.as_slice() {
        [k] if *k == n => (1, false),
        [m, k] if *k == n => (*m, true),
        _ => {
            return Err(FunctionError::new_err(format!(
                "{what} takes an array of shape ({n},) or (N, {n}), not {}",
                shape_text(&shape)
            )))
        }
    };
    let view = a.as_array();
    let flat: Vec<f64> = match view.as_slice() {
        Some(s) => s.to_vec(),
        None => view.iter().copied().collect(),
    };
    Ok((flat, count, batched))
}

/// The law of a model at one parameter set.
#[pyclass(module = "idapbc._core", frozen)]
pub struct Law {
    law: RuntimeLaw,
}

impl Law {
    /// The controller's test of the law's inputs ([`controller::check_inputs`]), as a
    /// `DomainError` naming the row of a batch.
    fn check(&self, s: &[f64], zeta: f64, row: Option<usize>) -> PyResult<()> {
        controller::check_inputs(s, self.law.state(), self.law.guard(), zeta).map_err(|e| {
            let at = row.map(|r| format!(" (row {r})")).unwrap_or_default();
            DomainError::new_err(format!(
                "{}: law(x){at}: {e}",
                self.law.runtime().model().name
            ))
        })
    }
}

#[pymethods]
impl Law {
    /// The state inputs, in order.
    #[getter]
    fn state(&self) -> Vec<&'static str> {
        self.law.state().to_vec()
    }

    /// The certified interval of each state input.
    #[getter]
    fn guard(&self) -> Vec<(f64, f64)> {
        self.law.guard().iter().map(|g| (g[0], g[1])).collect()
    }

    /// The parameter values it was built from.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, v) in self
            .law
            .param_names()
            .iter()
            .zip(self.law.params().values())
        {
            d.set_item(*n, *v)?;
        }
        Ok(d)
    }

    /// ∂v/∂ζ (parameter-only).
    #[getter]
    fn dv_dzeta(&self) -> f64 {
        self.law.dv_dzeta()
    }

    /// The plant at the law's parameters (its physical ones; gains do not enter `plant`).
    fn plant(&self) -> PyResult<Plant> {
        Plant::new(self.law.params())
    }

    /// The law as a python-control `NonlinearIOSystem` (idapbc._iosys.law_iosys).
    #[pyo3(signature = (name="controller"))]
    fn to_iosys<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        iosys(slf.py(), "law_iosys", (slf, name))
    }

    /// The closed loop with the law's plant, linearised at its equilibrium under a constant
    /// `d` (idapbc._iosys.linearize).
    #[pyo3(signature = (d=0.0, x0=None, zeta0=None))]
    fn linearize<'py>(
        slf: &Bound<'py, Self>,
        d: f64,
        x0: Option<&Bound<'py, PyAny>>,
        zeta0: Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        iosys(slf.py(), "linearize", (slf, d, x0, zeta0))
    }

    /// `iida_step` at `x` (shape (n,) or (N, n)) and `zeta` (a number or shape (N,)). With
    /// `check` (the default), a state outside the certified domain or not finite is a
    /// `DomainError`, as the controller's step refuses it; `check=False` evaluates anyway.
    #[pyo3(signature = (x, zeta=None, *, check=true))]
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        zeta: Option<&Bound<'py, PyAny>>,
        check: bool,
    ) -> PyResult<LawOutput> {
        let n = self.law.state().len();
        let a = as_f64(x)?;
        // One state: no copies, no arrays.
        if a.ndim() == 1 && a.len() == n && zeta.map_or(true, |z| z.extract::<f64>().is_ok()) {
            let z = match zeta {
                Some(z) => z.extract::<f64>()?,
                None => 0.0,
            };
            let view = a.as_array();
            let owned;
            let s = match view.as_slice() {
                Some(s) => s,
                None => {
                    owned = view.iter().copied().collect::<Vec<_>>();
                    &owned
                }
            };
            if check {
                self.check(s, z, None)?;
            }
            let r = self.law.step(s, z);
            return Ok(LawOutput {
                v: r.v.into_pyobject(py)?.into_any().unbind(),
                zeta_dot: r.zeta_dot.into_pyobject(py)?.into_any().unbind(),
                u1: r.u1.into_pyobject(py)?.into_any().unbind(),
                h_d: r.h_d.into_pyobject(py)?.into_any().unbind(),
            });
        }
        let (flat, count, batched) = rows(&a, n, "law(x)")?;
        if !batched {
            return Err(FunctionError::new_err(
                "law(x): a single state takes a single zeta (a number)",
            ));
        }
        let zetas: Vec<f64> = match zeta {
            None => vec![0.0; count],
            Some(z) => match z.extract::<f64>() {
                Ok(v) => vec![v; count],
                Err(_) => {
                    let za = as_f64(z)?;
                    if za.shape() != [count] {
                        return Err(FunctionError::new_err(format!(
                            "law(x, zeta): zeta must be a number or of shape ({count},), not {}",
                            shape_text(za.shape())
                        )));
                    }
                    za.as_array().iter().copied().collect()
                }
            },
        };
        if check {
            for (row, (s, &z)) in flat.chunks_exact(n.max(1)).zip(&zetas).enumerate() {
                self.check(s, z, Some(row))?;
            }
        }
        let law = &self.law;
        let out = py.detach(|| {
            let mut out = [
                Vec::with_capacity(count),
                Vec::with_capacity(count),
                Vec::with_capacity(count),
                Vec::with_capacity(count),
            ];
            for (s, &z) in flat.chunks_exact(n.max(1)).zip(&zetas) {
                let r = law.step(s, z);
                out[0].push(r.v);
                out[1].push(r.zeta_dot);
                out[2].push(r.u1);
                out[3].push(r.h_d);
            }
            out
        });
        let [v, zd, u1, hd] = out;
        let arr = |v: Vec<f64>| PyArray1::from_vec(py, v).into_any().unbind();
        Ok(LawOutput {
            v: arr(v),
            zeta_dot: arr(zd),
            u1: arr(u1),
            h_d: arr(hd),
        })
    }

    /// Any function of the model at these parameters, through codegen's interpreter: `q` of
    /// shape (k,) or (N, k), k the function's inputs. Returns the output's array for a
    /// function of one output, else `{output: array}`.
    #[pyo3(signature = (name, q=None))]
    fn function<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        q: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rt = self.law.runtime();
        let f = function(rt, name)?;
        let k = f.inputs.len();
        let (flat, count, batched) = match q {
            None if k == 0 => (Vec::new(), 1, false),
            None => {
                return Err(FunctionError::new_err(format!(
                    "function({name:?}) takes q: its inputs are {}",
                    f.inputs
                        .iter()
                        .map(|&i| rt.model().input(i).name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )))
            }
            Some(q) => {
                let a = as_f64(q)?;
                if k == 0 && a.len() == 0 {
                    (Vec::new(), 1, false)
                } else {
                    rows(&a, k, &format!("function({name:?}, q)"))?
                }
            }
        };
        let params = self.law.params().values();
        let sizes: Vec<usize> = f
            .outputs
            .iter()
            .map(|o| (o.rows * o.cols) as usize)
            .collect();
        let values = py.detach(|| -> Result<Vec<Vec<f64>>, idapbc_codegen::Error> {
            let mut outs: Vec<Vec<f64>> = sizes
                .iter()
                .map(|s| Vec::with_capacity(s * count))
                .collect();
            for i in 0..count {
                let x = &flat[i * k..(i + 1) * k];
                for (o, vals) in outs.iter_mut().zip(interp::eval(f, x, params)?) {
                    o.extend(vals);
                }
            }
            Ok(outs)
        });
        let values = values.map_err(|e| FunctionError::new_err(e.to_string()))?;
        let d = PyDict::new(py);
        for (o, vals) in f.outputs.iter().zip(values) {
            let mut shape: Vec<usize> = Vec::new();
            if batched {
                shape.push(count);
            }
            match (o.rows, o.cols) {
                (1, 1) => {}
                (r, 1) => shape.push(r as usize),
                (1, c) => shape.push(c as usize),
                (r, c) => {
                    shape.push(r as usize);
                    shape.push(c as usize)
                }
            }
            let arr = ArrayD::from_shape_vec(IxDyn(&shape), vals)
                .map_err(|e| IdapbcError::new_err(format!("internal: {e}")))?;
            let arr: Bound<'py, PyArrayDyn<f64>> = arr.into_pyarray(py);
            let value = if shape.is_empty() {
                arr.call_method0("item")?
            } else {
                arr.into_any()
            };
            if f.outputs.len() == 1 {
                return Ok(value);
            }
            d.set_item(&o.name, value)?;
        }
        Ok(d.into_any())
    }

    fn __repr__(&self) -> String {
        format!("<idapbc.Law of {}>", self.law.runtime().model().name)
    }
}

/// Calls `idapbc._iosys.<name>(*args)` (the python-control side, in Python).
fn iosys<'py>(
    py: Python<'py>,
    name: &str,
    args: impl pyo3::call::PyCallArgs<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    py.import("idapbc._iosys")?.getattr(name)?.call1(args)
}

/// A model file's plant at one parameter set: q̈ = f + g v + g_dist d, the `plant` function
/// on the runtime's tape (the plant a simulation of the file runs).
#[pyclass(module = "idapbc._core", frozen)]
pub struct Plant {
    plant: RuntimePlant,
}

impl Plant {
    fn new(p: &Params) -> PyResult<Self> {
        let plant = RuntimePlant::new(p).map_err(|e| ModelError::new_err(e.to_string()))?;
        Ok(Plant { plant })
    }
}

/// `x` as one plant state `[q, q̇]`.
fn plant_state(x: &[f64]) -> [f64; 4] {
    [x[0], x[1], x[2], x[3]]
}

/// `v` or `d` of a batched call: a number for every state, or an array of shape (count,).
fn per_state(value: &Bound<'_, PyAny>, count: usize, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(v) = value.extract::<f64>() {
        return Ok(vec![v; count]);
    }
    let a = as_f64(value)?;
    if a.shape() != [count] {
        return Err(FunctionError::new_err(format!(
            "plant.derivative(x, v, d): {what} must be a number or of shape ({count},), not {}",
            shape_text(a.shape())
        )));
    }
    Ok(a.as_array().iter().copied().collect())
}

#[pymethods]
impl Plant {
    /// The state, in order (q, then q̇).
    #[getter]
    fn state(&self) -> Vec<&'static str> {
        self.plant.state_names().to_vec()
    }

    /// The physical parameters it was built from.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, v) in PlantModel::params(&self.plant) {
            d.set_item(n, v)?;
        }
        Ok(d)
    }

    /// d/dt (q, q̇) at the state `x` (shape (4,) or (N, 4)), the voltage `v` and the matched
    /// disturbance `d` (numbers, or of shape (N,) with N states).
    #[pyo3(signature = (x, v=None, d=None))]
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        v: Option<&Bound<'py, PyAny>>,
        d: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = as_f64(x)?;
        let (flat, count, batched) = rows(&a, 4, "plant.derivative(x)")?;
        let vs = match v {
            Some(v) => per_state(v, count, "v")?,
            None => vec![0.0; count],
        };
        let ds = match d {
            Some(d) => per_state(d, count, "d")?,
            None => vec![0.0; count],
        };
        let plant = &self.plant;
        let out = py.detach(|| {
            let mut out = Vec::with_capacity(4 * count);
            for ((s, &v), &d) in flat.chunks_exact(4).zip(&vs).zip(&ds) {
                out.extend(plant.derivative(&plant_state(s), v, d));
            }
            out
        });
        let arr = PyArray1::from_vec(py, out);
        if batched {
            Ok(arr.reshape([count, 4])?.into_any())
        } else {
            Ok(arr.into_any())
        }
    }

    /// `(f, g, g_dist)` at one state `x` (shape (4,)), each of shape (2,).
    fn terms<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let a = as_f64(x)?;
        let (flat, _, batched) = rows(&a, 4, "plant.terms(x)")?;
        if batched {
            return Err(FunctionError::new_err(
                "plant.terms(x) takes one state, of shape (4,)",
            ));
        }
        let (f, g, gd) = self.plant.terms(&plant_state(&flat));
        Ok((
            PyArray1::from_slice(py, &f),
            PyArray1::from_slice(py, &g),
            PyArray1::from_slice(py, &gd),
        ))
    }

    /// The plant as a python-control `NonlinearIOSystem` (idapbc._iosys.plant_iosys).
    #[pyo3(signature = (name="plant"))]
    fn to_iosys<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        iosys(slf.py(), "plant_iosys", (slf, name))
    }

    fn __repr__(&self) -> String {
        format!("<idapbc.Plant of {}>", self.plant.runtime().model().name)
    }
}

/// Runs a scenario (all its cases, or `case`): `(summary JSON, {case: {column: array}})`.
#[pyfunction]
#[pyo3(signature = (scenario, case=None, actuator=None))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &str,
    case: Option<u32>,
    actuator: Option<&str>,
) -> PyResult<(String, Bound<'py, PyDict>)> {
    let (json, trajs) = py.detach(|| -> Result<_, PyErr> {
        let sc = idapbc_experiment::load_scenario(scenario).map_err(exp_err)?;
        let name = sc.name.clone();
        let variant = idapbc_experiment::Prepared::new(&name, sc, actuator).map_err(exp_err)?;
        let cases: Vec<u32> = match case {
            Some(n) => vec![variant.case(n).map_err(exp_err)?.number],
            None => variant.scenario.cases.iter().map(|c| c.number).collect(),
        };
        let trajs = idapbc_experiment::run_variant(&variant, &cases, &|| {}).map_err(exp_err)?;
        let s = idapbc_experiment::summary::summary(&variant, &cases, &trajs, &|_| None)
            .map_err(exp_err)?;
        let json =
            idapbc_report::simulate::json(&s).map_err(|e| IdapbcError::new_err(e.to_string()))?;
        let keep: BTreeMap<u32, idapbc_experiment::Trajectory> = trajs
            .into_iter()
            .filter(|(n, _)| cases.contains(n))
            .collect();
        Ok((json, keep))
    })?;
    let out = PyDict::new(py);
    for (n, t) in trajs {
        let cols = PyDict::new(py);
        for name in t.names() {
            let c = t.column(name).unwrap_or(&[]);
            cols.set_item(name, PyArray1::from_slice(py, c))?;
        }
        out.set_item(n, cols)?;
    }
    Ok((json, out))
}

/// The runs `start..stop` of a Monte Carlo (as `idapbc montecarlo`): the lines of their
/// `runs.csv` (the header first), and the nominal ζ* and predicted final configuration.
#[pyfunction]
#[pyo3(signature = (scenario, case, spread, runs, seed, start, stop, keep=Vec::new(), output_dt=None, actuator=None, catchable=false))]
#[allow(clippy::too_many_arguments)]
fn montecarlo_part(
    py: Python<'_>,
    scenario: &str,
    case: u32,
    spread: f64,
    runs: usize,
    seed: u64,
    start: usize,
    stop: usize,
    keep: Vec<String>,
    output_dt: Option<f64>,
    actuator: Option<&str>,
    catchable: bool,
) -> PyResult<(String, Option<f64>, (f64, f64))> {
    use idapbc_experiment::montecarlo::{default_output_dt, montecarlo_part, McSpec};
    py.detach(|| {
        let sc = idapbc_experiment::load_scenario(scenario).map_err(exp_err)?;
        let name = sc.name.clone();
        let v = idapbc_experiment::Prepared::new(&name, sc, actuator).map_err(exp_err)?;
        v.case(case).map_err(exp_err)?;
        let spec = McSpec {
            case,
            spread,
            runs,
            seed,
            keep: keep.iter().map(|k| k.trim().to_string()).collect(),
            output_dt: Some(output_dt.unwrap_or_else(|| default_output_dt(&v))),
            catchable,
            objective: None,
        };
        let res = montecarlo_part(&v, &spec, start..stop, &|| {}).map_err(exp_err)?;
        Ok((
            idapbc_report::montecarlo::runs_csv(&res, &v),
            res.zeta_star,
            (res.q_final[0], res.q_final[1]),
        ))
    })
}

/// The generated Rust of a model file's text (`idapbc codegen`): `float` "f64" or "f32",
/// `math` "libm", "std" or "kernels" (f32 only; default: kernels for f32, libm for f64).
#[pyfunction]
#[pyo3(signature = (text, name, float="f64", math=None))]
fn codegen(
    py: Python<'_>,
    text: &str,
    name: &str,
    float: &str,
    math: Option<&str>,
) -> PyResult<String> {
    use idapbc_codegen::{Float, Math};
    let float: Float = float.parse().map_err(|e: String| ModelError::new_err(e))?;
    let math = match math {
        Some(m) => m.parse().map_err(|e: String| ModelError::new_err(e))?,
        None => Math::default_for(float),
    };
    let opts = idapbc_codegen::Options {
        emit: idapbc_codegen::EmitOptions { float, math },
        ..Default::default()
    };
    py.detach(|| idapbc_codegen::generate(text.as_bytes(), &opts))
        .map_err(|e| ModelError::new_err(format!("{name}: {e}")))
}

/// The shipped scenarios' names.
#[pyfunction]
fn shipped_scenarios() -> Vec<&'static str> {
    idapbc_experiment::shipped_names()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<Model>()?;
    m.add_class::<Law>()?;
    m.add_class::<LawOutput>()?;
    m.add_class::<Plant>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(shipped_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_part, m)?)?;
    m.add_function(wrap_pyfunction!(tune::tune, m)?)?;
    m.add_function(wrap_pyfunction!(tune::robust_draws, m)?)?;
    m.add_function(wrap_pyfunction!(codegen, m)?)?;
    m.add("IdapbcError", py.get_type::<IdapbcError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("ParameterError", py.get_type::<ParameterError>())?;
    m.add("FunctionError", py.get_type::<FunctionError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("MonteCarloError", py.get_type::<MonteCarloError>())?;
    m.add("CertifyError", py.get_type::<CertifyError>())?;
    m.add("TuneError", py.get_type::<TuneError>())?;
    m.add("DomainError", py.get_type::<DomainError>())?;
    Ok(())
}
