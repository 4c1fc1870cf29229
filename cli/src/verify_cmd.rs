//! `idapbc verify`: the matching conditions, checked numerically before a design is trusted.
//!
//! Every function with role `residual` in the JSON (the kinetic PDE (14), the potential
//! PDE (15), an inertia ODE, the matching of (12) with (16)) is evaluated by codegen's IR
//! interpreter, without compiling anything, at a deterministic spread of points of the
//! inputs' declared domains. Also checked: M_d > 0 at every point, and that q* is a strict
//! minimum of V_d (`equilibrium_check`). Nothing here knows a system.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use idapbc_codegen::interface;
use idapbc_codegen::ir::{Function, Model, Role};

/// `idapbc verify`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The model JSON.
    #[arg(long, default_value = "controller/model/uips.json")]
    pub model: PathBuf,
    /// A TOML table `name = value` overriding the JSON's parameter defaults.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Points of the domain to evaluate each residual at.
    #[arg(long, default_value_t = 4096)]
    pub points: usize,
    /// Seed of the point generator (printed, so a run can be repeated).
    #[arg(long, default_value_t = 20250612)]
    pub seed: u64,
}

/// Relative residual above which a check fails (the design script uses the same bound).
pub const REL_TOL: f64 = 1e-9;

/// One row of the table.
#[derive(Clone, Debug)]
pub struct Row {
    pub name: String,
    pub equation: String,
    pub max_abs: f64,
    pub max_rel: f64,
    pub worst: Vec<(String, f64)>,
    pub pass: bool,
}

/// The whole verification.
#[derive(Clone, Debug)]
pub struct Report {
    pub seed: u64,
    pub points: usize,
    pub rows: Vec<Row>,
}

impl Report {
    pub fn failed(&self) -> Vec<&Row> {
        self.rows.iter().filter(|r| !r.pass).collect()
    }

    /// The table, fixed-width, one row per check.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<18} {:<22} {:>10} {:>10}  {:<62} result",
            "check", "equation", "max |r|", "max rel", "worst point"
        );
        for r in &self.rows {
            let worst: Vec<String> = r
                .worst
                .iter()
                .map(|(n, v)| format!("{n}={v:+.4}"))
                .collect();
            let _ = writeln!(
                s,
                "{:<18} {:<22} {:>10.3e} {:>10.3e}  {:<62} {}",
                r.name,
                r.equation,
                r.max_abs,
                r.max_rel,
                worst.join(" "),
                if r.pass { "pass" } else { "FAIL" }
            );
        }
        s.push_str("(M_d > 0: max |r| is the smallest eigenvalue seen, max rel its ratio to the larger one)\n");
        s
    }
}

/// splitmix64: a tiny, well-known generator, so that a seed names the points exactly.
struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `points` points of every input's domain; the first three put every guarded input at its
/// two edges and at the middle, where the law is closest to singular.
pub fn sample(model: &Model, points: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix(seed);
    (0..points)
        .map(|k| {
            model
                .inputs
                .iter()
                .map(|d| {
                    let [lo, hi] = d.domain;
                    let u = rng.next_f64();
                    match (d.guarded, k) {
                        (true, 0) => lo,
                        (true, 1) => hi,
                        (true, 2) => 0.5 * (lo + hi),
                        _ => lo + (hi - lo) * u,
                    }
                })
                .collect()
        })
        .collect()
}

/// Parameter values: the JSON defaults, overridden by a TOML table `name = value`.
pub fn params(model: &Model, file: Option<&Path>) -> Result<Vec<f64>> {
    let mut values = model.default_params();
    let Some(file) = file else { return Ok(values) };
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let table: BTreeMap<String, toml::Value> = toml::from_str(&text)
        .with_context(|| format!("{}: not a TOML table of parameters", file.display()))?;
    for (name, value) in table {
        let Some(i) = model.params.iter().position(|p| p.name == name) else {
            let known: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
            bail!(
                "{}: unknown parameter `{name}`; the model has: {}",
                file.display(),
                known.join(", ")
            );
        };
        let v = match value {
            toml::Value::Float(f) => f,
            toml::Value::Integer(n) => n as f64,
            other => bail!(
                "{}: parameter `{name}` must be a number, not {other}",
                file.display()
            ),
        };
        values[i] = v;
    }
    check_param_rules(model, &values)
        .with_context(|| format!("{}: parameter refused", file.display()))?;
    Ok(values)
}

/// Every parameter must satisfy the `constraint` its JSON declaration states.
pub fn check_param_rules(model: &Model, values: &[f64]) -> Result<()> {
    for (p, &v) in model.params.iter().zip(values) {
        if !p.constraint.holds(v) {
            bail!(
                "parameter `{}` = {v} must be {} ({})",
                p.name,
                p.constraint.requirement(),
                p.doc
            );
        }
    }
    Ok(())
}

fn eval(f: &Function, pt: &[f64], params: &[f64]) -> Result<Vec<Vec<f64>>> {
    let args: Vec<f64> = f.inputs.iter().map(|&i| pt[i.index()]).collect();
    idapbc_codegen::interp::eval(f, &args, params).map_err(|e| anyhow!("{}: {e}", f.name))
}

fn point_of(model: &Model, f: &Function, pt: &[f64]) -> Vec<(String, f64)> {
    f.inputs
        .iter()
        .map(|&i| (model.inputs[i.index()].name.clone(), pt[i.index()]))
        .collect()
}

/// Runs every check. Never stops early: the table shows them all.
pub fn verify(model: &Model, params: &[f64], points: usize, seed: u64) -> Result<Report> {
    let pts = sample(model, points, seed);
    let mut rows = Vec::new();
    for f in model.functions.iter().filter(|f| f.role == Role::Residual) {
        let (Some(res), Some(scale)) = (
            f.outputs.iter().position(|o| o.name == "residual"),
            f.outputs.iter().position(|o| o.name == "scale"),
        ) else {
            bail!("{}: a residual function needs outputs `residual` and `scale` (docs/graph-format.md)", f.name);
        };
        let mut row = Row {
            name: f.name.clone(),
            equation: f.equation.clone(),
            max_abs: 0.0,
            max_rel: 0.0,
            worst: Vec::new(),
            pass: true,
        };
        for pt in &pts {
            let out = eval(f, pt, params)?;
            for (r, s) in out[res].iter().zip(&out[scale]) {
                let rel = if r.is_finite() && s.is_finite() {
                    r.abs() / s.max(1e-300)
                } else {
                    f64::INFINITY
                };
                row.max_abs = row.max_abs.max(if r.is_finite() {
                    r.abs()
                } else {
                    f64::INFINITY
                });
                if rel > row.max_rel || row.worst.is_empty() {
                    row.max_rel = rel;
                    row.worst = point_of(model, f, pt);
                }
            }
        }
        row.pass = row.max_rel <= REL_TOL;
        rows.push(row);
    }
    if let Some(f) = model.function(interface::M_D) {
        rows.push(inertia_pd(model, f, &pts, params)?);
    }
    if let Some(f) = model.function(interface::EQUILIBRIUM) {
        rows.push(equilibrium(model, f, params)?);
    }
    Ok(Report { seed, points, rows })
}

/// M_d > 0 at every point: the smaller eigenvalue of the symmetric 2×2, relative to the larger.
fn inertia_pd(model: &Model, f: &Function, pts: &[Vec<f64>], params: &[f64]) -> Result<Row> {
    let mut row = Row {
        name: "M_d > 0".into(),
        equation: f.equation.clone(),
        max_abs: f64::INFINITY,
        max_rel: f64::INFINITY,
        worst: Vec::new(),
        pass: true,
    };
    for pt in pts {
        let m = &eval(f, pt, params)?[0];
        let [a, b, c, d] = [m[0], m[1], m[2], m[3]];
        let det = a * d - b * c;
        let hi = (a + d) / 2.0 + (((a - d) / 2.0).powi(2) + b * c).max(0.0).sqrt();
        // The smaller eigenvalue as det/hi: no cancellation, unlike (tr − disc)/2.
        let lo = det / hi;
        let margin = if a > 0.0 && det > 0.0 && (lo / hi).is_finite() {
            lo / hi
        } else {
            -1.0
        };
        if margin < row.max_rel {
            row.max_rel = margin;
            row.max_abs = lo;
            row.worst = point_of(model, f, pt);
        }
    }
    // max |r| shows the smallest eigenvalue seen, max rel its ratio to the larger one.
    row.pass = row.max_rel > 0.0;
    Ok(row)
}

/// The design's equilibrium q*, by the names of the configuration inputs, from the model's
/// `predictions` (`x_iida`); empty if the model has none.
fn q_star(model: &Model, params: &[f64]) -> Vec<(String, f64)> {
    let Some(f) = model.function(interface::PREDICTIONS) else {
        return Vec::new();
    };
    let Some(k) = f.outputs.iter().position(|o| o.name == "x_iida") else {
        return Vec::new();
    };
    let Ok(out) = idapbc_codegen::interp::eval(f, &[0.0], params) else {
        return Vec::new();
    };
    model
        .inputs
        .iter()
        .filter(|i| i.role == Some(idapbc_codegen::ir::InputRole::Q))
        .zip(&out[k])
        .map(|(i, v)| (i.name.clone(), *v))
        .collect()
}

/// ∇V_d(q*) = 0 and ∇²V_d(q*) > 0.
fn equilibrium(model: &Model, f: &Function, params: &[f64]) -> Result<Row> {
    let out =
        idapbc_codegen::interp::eval(f, &[], params).map_err(|e| anyhow!("{}: {e}", f.name))?;
    let (grad, h) = (&out[0], &out[1]);
    let scale = h.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    let gmax = grad.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let pd = h.len() == 4 && h[0] > 0.0 && h[0] * h[3] - h[1] * h[2] > 0.0;
    Ok(Row {
        name: f.name.clone(),
        equation: f.equation.clone(),
        max_abs: gmax,
        max_rel: gmax / scale,
        worst: q_star(model, params),
        pass: pd && gmax / scale <= REL_TOL && grad.iter().all(|g| g.is_finite()),
    })
}

/// The `idapbc verify` command.
pub fn run(args: &Args) -> Result<bool> {
    check(&args.model, args.params.as_deref(), args.points, args.seed)
}

/// [`run`] with its arguments spelt out: prints the table, and whether every check passed.
pub fn check(
    model_path: &Path,
    params_path: Option<&Path>,
    points: usize,
    seed: u64,
) -> Result<bool> {
    let bytes = std::fs::read(model_path)
        .with_context(|| format!("cannot read {}", model_path.display()))?;
    let model = idapbc_codegen::schema::parse(&bytes)
        .with_context(|| format!("{}", model_path.display()))?;
    let values = params(&model, params_path)?;
    let report = verify(&model, &values, points, seed)?;
    println!(
        "idapbc verify: {} ({}), {} points, seed {}, relative tolerance {:.0e}",
        model_path.display(),
        model.name,
        points,
        seed,
        REL_TOL
    );
    print!("{}", report.table());
    let failed = report.failed();
    if failed.is_empty() {
        println!("all {} checks pass", report.rows.len());
        Ok(true)
    } else {
        let names: Vec<String> = failed
            .iter()
            .map(|r| format!("{} {}", r.name, r.equation))
            .collect();
        eprintln!("idapbc verify: FAILED: {}", names.join(", "));
        Ok(false)
    }
}
