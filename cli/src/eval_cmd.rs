//! `idapbc eval`: any function of a model file at given states, through codegen's
//! interpreter (no compilation): to check a design against MATLAB or another tool, and to
//! compare two model files (a hand design against the engine's, say).
//!
//! The states come from a CSV whose header names the inputs (extra columns are ignored), or
//! from one `--at name=value,...` point. The output is CSV on stdout: a scalar output is a
//! column of its name, a vector `name[i]`, a matrix `name[i][j]` (row-major).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use idapbc_codegen::interp;
use idapbc_codegen::ir::{Function, Model};

/// `idapbc eval`.
#[derive(clap::Args, Debug)]
#[command(group = clap::ArgGroup::new("states").required(true).args(["inputs", "at"]))]
pub struct Args {
    /// A model file's path, or a shipped system's name (its model file, as compiled in).
    #[arg(long)]
    pub model: PathBuf,
    /// The function to evaluate (`M_d`, `iida_step`, …).
    #[arg(long)]
    pub function: String,
    /// A CSV of states: its header names the function's inputs; other columns are ignored.
    #[arg(long)]
    pub inputs: Option<PathBuf>,
    /// One state, `name=value,...` (every input of the function).
    #[arg(long)]
    pub at: Option<String>,
    /// A parameter value instead of the JSON's default, `NAME=VALUE` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

/// The function's output columns: `name`, `name[i]` or `name[i][j]`.
pub fn columns(f: &Function) -> Vec<String> {
    let mut out = Vec::new();
    for o in &f.outputs {
        let (rows, cols) = (o.rows as usize, o.cols as usize);
        for r in 0..rows {
            for c in 0..cols {
                out.push(match (rows, cols) {
                    (1, 1) => o.name.clone(),
                    (_, 1) => format!("{}[{r}]", o.name),
                    (1, _) => format!("{}[{c}]", o.name),
                    _ => format!("{}[{r}][{c}]", o.name),
                });
            }
        }
    }
    out
}

/// The model's parameters: the defaults, with `--set` values (by name, within the JSON's
/// constraint).
pub fn parameters(model: &Model, set: &[String]) -> Result<Vec<f64>> {
    let mut params = model.default_params();
    for item in set {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| anyhow!("--set takes NAME=VALUE, got `{item}`"))?;
        let name = name.trim();
        let Some(i) = model.params.iter().position(|p| p.name == name) else {
            let names: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
            bail!(
                "unknown parameter `{name}`; the model has: {}",
                names.join(", ")
            );
        };
        let v: f64 = value.trim().parse().map_err(|_| {
            anyhow!(
                "parameter `{name}` must be a number, not `{}`",
                value.trim()
            )
        })?;
        let p = &model.params[i];
        if !p.constraint.holds(v) {
            bail!(
                "parameter `{name}` = {v} must be {} ({})",
                p.constraint.requirement(),
                p.doc
            );
        }
        params[i] = v;
    }
    Ok(params)
}

/// The function's inputs, in its order, from a header and one row of values.
fn state(
    f: &Function,
    model: &Model,
    header: &[String],
    row: &[f64],
    at: &str,
) -> Result<Vec<f64>> {
    f.inputs
        .iter()
        .map(|&id| {
            let name = &model.input(id).name;
            header
                .iter()
                .position(|h| h == name)
                .map(|i| row[i])
                .ok_or_else(|| {
                    let need: Vec<&str> = f
                        .inputs
                        .iter()
                        .map(|&i| model.input(i).name.as_str())
                        .collect();
                    anyhow!(
                        "{at} has no input `{name}` (function `{}` needs {})",
                        f.name,
                        need.join(", ")
                    )
                })
        })
        .collect()
}

/// Evaluates `f` at every row: one line of values per row, each finite (a NaN or an
/// infinity is an error naming the row, the output and the state, never a silent value).
pub fn evaluate(
    model: &Model,
    f: &Function,
    params: &[f64],
    header: &[String],
    rows: &[Vec<f64>],
    what: &str,
) -> Result<Vec<Vec<f64>>> {
    let cols = columns(f);
    let mut out = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let at = format!("{what} row {}", k + 1);
        let x = state(f, model, header, row, what)?;
        let values: Vec<f64> = interp::eval(f, &x, params)
            .map_err(|e| anyhow!("{e}"))?
            .into_iter()
            .flatten()
            .collect();
        if let Some(j) = values.iter().position(|v| !v.is_finite()) {
            let point: Vec<String> = f
                .inputs
                .iter()
                .zip(&x)
                .map(|(&id, v)| format!("{}={v}", model.input(id).name))
                .collect();
            bail!(
                "{at}: `{}` of `{}` is {} at {}: outside the function's domain",
                cols[j],
                f.name,
                values[j],
                point.join(", ")
            );
        }
        out.push(values);
    }
    Ok(out)
}

/// A CSV of numbers: its header and rows (every row as long as the header). A UTF-8
/// byte-order mark before the header (what some spreadsheets write) is skipped.
pub fn read_states(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| {
            anyhow!(
                "{}: empty: the first line must name the inputs",
                path.display()
            )
        })?
        .split(',')
        .map(|h| h.trim().to_string())
        .collect();
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            bail!(
                "{} line {}: {} values for {} columns",
                path.display(),
                k + 2,
                cells.len(),
                header.len()
            );
        }
        let row = cells
            .iter()
            .zip(&header)
            .map(|(c, h)| {
                c.trim().parse::<f64>().map_err(|_| {
                    anyhow!(
                        "{} line {}: `{h}` is not a number: `{}`",
                        path.display(),
                        k + 2,
                        c.trim()
                    )
                })
            })
            .collect::<Result<Vec<f64>>>()?;
        rows.push(row);
    }
    Ok((header, rows))
}

/// `name=value,...` as a header and one row.
pub fn parse_point(at: &str) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let mut header = Vec::new();
    let mut row = Vec::new();
    let mut seen = BTreeMap::new();
    for item in at.split(',').filter(|s| !s.trim().is_empty()) {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| anyhow!("--at takes name=value,..., got `{item}`"))?;
        let name = name.trim().to_string();
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| anyhow!("--at: `{name}` is not a number: `{}`", value.trim()))?;
        if seen.insert(name.clone(), v).is_some() {
            bail!("--at: `{name}` is given twice");
        }
        header.push(name);
        row.push(v);
    }
    Ok((header, vec![row]))
}

/// The CSV text: the header, then one line per row (shortest round-trip decimals).
pub fn to_csv(columns: &[String], values: &[Vec<f64>]) -> String {
    let mut s = columns.join(",");
    s.push('\n');
    for row in values {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
        let _ = writeln!(s, "{}", cells.join(","));
    }
    s
}

pub fn run(args: &Args) -> Result<()> {
    let (bytes, _) = crate::output::read_model(&args.model)?;
    let model = idapbc_codegen::parse(&bytes).with_context(|| args.model.display().to_string())?;
    let Some(f) = model.function(&args.function) else {
        let names: Vec<&str> = model.functions.iter().map(|f| f.name.as_str()).collect();
        bail!(
            "{}: no function `{}`; it has: {}",
            args.model.display(),
            args.function,
            names.join(", ")
        );
    };
    let params = parameters(&model, &args.set).with_context(|| args.model.display().to_string())?;
    let (header, rows, what) = match (&args.inputs, &args.at) {
        (Some(p), _) => {
            let (h, r) = read_states(p)?;
            (h, r, p.display().to_string())
        }
        (None, Some(at)) => {
            let (h, r) = parse_point(at)?;
            (h, r, "--at".to_string())
        }
        (None, None) => bail!("give --inputs STATES.csv or --at name=value,..."),
    };
    let values = evaluate(&model, f, &params, &header, &rows, &what)?;
    print!("{}", to_csv(&columns(f), &values));
    Ok(())
}
