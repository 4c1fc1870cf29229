//! The sampled verification (`idapbc verify` without `--certify`): every function with role
//! `residual` (the kinetic PDE (14), the potential PDE (15), an inertia ODE, the matching of
//! (12) with (16)) is evaluated by codegen's IR interpreter, without compiling anything, at a
//! deterministic spread of points of the inputs' declared domains. Also checked: M_d > 0 at
//! every point, and that q* is a strict minimum of V_d (`equilibrium_check`). A sample says
//! nothing about the points between the samples; [`crate::certify`] does. Nothing here knows
//! a system.

use std::fmt::Write as _;

use idapbc_codegen::interface;
use idapbc_codegen::ir::{Function, InputRole, Model, Role};

use crate::error::VerifyError;

/// Relative residual above which a check fails (the design script uses the same bound).
pub const REL_TOL: f64 = 1e-9;

/// One row of the table.
#[derive(Clone, Debug)]
pub struct Row {
    /// The check (a residual function's name, `M_d > 0`, `equilibrium_check`).
    pub name: String,
    /// Its equation number(s).
    pub equation: String,
    /// The largest |residual| (for `M_d > 0`: the smallest eigenvalue seen, at
    /// [`Row::smallest_at`]).
    pub max_abs: f64,
    /// The largest relative residual (for `M_d > 0`: the smallest ratio of the smaller
    /// eigenvalue to the larger one, at [`Row::worst`]).
    pub max_rel: f64,
    /// Where the relative residual is worst, by input name.
    pub worst: Vec<(String, f64)>,
    /// For `M_d > 0`: where the smallest eigenvalue (`max_abs`) was seen, which need not be
    /// the point of the worst ratio. Empty for the other checks.
    pub smallest_at: Vec<(String, f64)>,
    /// Whether the check passed.
    pub pass: bool,
}

/// The whole verification.
#[derive(Clone, Debug)]
pub struct Report {
    /// The seed of the points.
    pub seed: u64,
    /// How many points.
    pub points: usize,
    /// One row per check.
    pub rows: Vec<Row>,
}

impl Report {
    /// The rows that failed.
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
        for r in self.rows.iter().filter(|r| !r.smallest_at.is_empty()) {
            let at: Vec<String> = r
                .smallest_at
                .iter()
                .map(|(n, v)| format!("{n}={v:+.4}"))
                .collect();
            let _ = writeln!(
                s,
                "({}: max rel is the smallest ratio of the smaller eigenvalue to the larger, at the \
                 worst point; max |r| is the smallest eigenvalue seen, {:.3e}, at {})",
                r.name,
                r.max_abs,
                at.join(" ")
            );
        }
        s
    }
}

/// `points` points of every input's domain; the first three put every guarded input at its
/// two edges and at the middle, where the law is closest to singular.
pub fn sample(model: &Model, points: usize, seed: u64) -> Vec<Vec<f64>> {
    // splitmix64: a tiny, well-known generator, so that a seed names the points exactly.
    let mut rng = idapbc_rng::SplitMix64::new(seed);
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

fn eval(f: &Function, pt: &[f64], params: &[f64]) -> Result<Vec<Vec<f64>>, VerifyError> {
    let args: Vec<f64> = f.inputs.iter().map(|&i| pt[i.index()]).collect();
    Ok(idapbc_codegen::interp::eval(f, &args, params)?)
}

fn point_of(model: &Model, f: &Function, pt: &[f64]) -> Vec<(String, f64)> {
    f.inputs
        .iter()
        .map(|&i| (model.inputs[i.index()].name.clone(), pt[i.index()]))
        .collect()
}

/// The positions of a residual function's `residual` and `scale` outputs.
pub fn residual_outputs(f: &Function) -> Result<(usize, usize), VerifyError> {
    match (
        f.outputs.iter().position(|o| o.name == "residual"),
        f.outputs.iter().position(|o| o.name == "scale"),
    ) {
        (Some(r), Some(s)) => Ok((r, s)),
        _ => Err(VerifyError::BadFunction {
            function: f.name.clone(),
            reason:
                "a residual function needs outputs `residual` and `scale` (docs/graph-format.md)"
                    .into(),
        }),
    }
}

/// Runs every check at `points` points of seed `seed`. Never stops early: the table shows
/// them all.
pub fn verify(
    model: &Model,
    params: &[f64],
    points: usize,
    seed: u64,
) -> Result<Report, VerifyError> {
    if points == 0 {
        return Err(VerifyError::NoPoints);
    }
    let pts = sample(model, points, seed);
    let mut rows = Vec::new();
    for f in model.functions.iter().filter(|f| f.role == Role::Residual) {
        let (res, scale) = residual_outputs(f)?;
        let mut row = Row {
            name: f.name.clone(),
            equation: f.equation.clone(),
            max_abs: 0.0,
            max_rel: 0.0,
            worst: Vec::new(),
            smallest_at: Vec::new(),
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
fn inertia_pd(
    model: &Model,
    f: &Function,
    pts: &[Vec<f64>],
    params: &[f64],
) -> Result<Row, VerifyError> {
    let mut row = Row {
        name: "M_d > 0".into(),
        equation: f.equation.clone(),
        max_abs: f64::INFINITY,
        max_rel: f64::INFINITY,
        worst: Vec::new(),
        smallest_at: Vec::new(),
        pass: true,
    };
    // The smallest eigenvalue and the smallest ratio are tracked apart: the point where the
    // eigenvalue is smallest need not be where it is smallest against the larger one. A NaN
    // eigenvalue counts as the smallest.
    let mut smallest = f64::INFINITY;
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
        if margin < row.max_rel || row.worst.is_empty() {
            row.max_rel = margin;
            row.worst = point_of(model, f, pt);
        }
        let key = if lo.is_nan() { f64::NEG_INFINITY } else { lo };
        if key < smallest || row.smallest_at.is_empty() {
            smallest = key;
            row.max_abs = lo;
            row.smallest_at = point_of(model, f, pt);
        }
    }
    row.pass = row.max_rel > 0.0;
    Ok(row)
}

/// The design's equilibrium q*, by the names of the configuration inputs, from the model's
/// `predictions` (`x_iida`); empty if the model has none.
pub fn q_star(model: &Model, params: &[f64]) -> Vec<(String, f64)> {
    let Some(f) = model.function(interface::PREDICTIONS) else {
        return Vec::new();
    };
    let Some(k) = f
        .outputs
        .iter()
        .position(|o| o.name == interface::prediction::X_IIDA)
    else {
        return Vec::new();
    };
    let args = vec![0.0; f.inputs.len()];
    let Ok(out) = idapbc_codegen::interp::eval(f, &args, params) else {
        return Vec::new();
    };
    model
        .inputs
        .iter()
        .filter(|i| i.role == Some(InputRole::Q))
        .zip(&out[k])
        .map(|(i, v)| (i.name.clone(), *v))
        .collect()
}

/// ∇V_d(q*) = 0 and ∇²V_d(q*) > 0.
fn equilibrium(model: &Model, f: &Function, params: &[f64]) -> Result<Row, VerifyError> {
    let out = idapbc_codegen::interp::eval(f, &[], params)?;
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
        smallest_at: Vec::new(),
        pass: pd && gmax / scale <= REL_TOL && grad.iter().all(|g| g.is_finite()),
    })
}
