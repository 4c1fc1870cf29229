//! A closed-loop run, a row every output step: `t`, the system's state names, then the law's
//! columns [`LAW_COLUMNS`] (and `v_motor`, kept but not written to the CSV).

use std::io::{self, Write};
use std::path::Path;

use plant::State;

/// The column of the time.
pub const TIME: &str = "t";
/// The law's columns, after the state: ζ (25), u1 (37), the commanded voltage, and the
/// equivalent matched disturbance (a voltage offset logged as `−k v_d`).
pub const LAW_COLUMNS: [&str; 4] = ["zeta", "u1", "v", "d"];
/// The voltage the motor got, after the voltage offset and the actuator model (not in the CSV).
pub const V_MOTOR: &str = "v_motor";
/// The supervisor's mode, the last CSV column of a swing-up run (crate::swingup): 0 while
/// the swing-up runs, 1 once the iIDA-PBC law has the loop.
pub const MODE: &str = "mode";

/// The rows of one run. Columns by name through [`Trajectory::column`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    state_names: [&'static str; 4],
    pub t: Vec<f64>,
    /// The state, then the law's columns, then `v_motor`.
    cols: [Vec<f64>; 9],
    /// [`MODE`], for a supervised run only.
    mode: Option<Vec<f64>>,
}

/// A CSV cell: the shortest decimal that reads back to the same `f64`, scientific only for
/// tiny or huge values (the metrics of a table are [`crate::summary::fmt_metric`]).
pub fn csv_num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || (1e-4..1e15).contains(&a) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

impl Trajectory {
    /// An empty trajectory of a system with these state names.
    pub fn with_capacity(state_names: [&'static str; 4], n: usize) -> Self {
        Self {
            state_names,
            t: Vec::with_capacity(n),
            cols: std::array::from_fn(|_| Vec::with_capacity(n)),
            mode: None,
        }
    }

    /// Wraps state column `i` (an angle) into (centre − π, centre + π].
    pub fn wrap_column(&mut self, i: usize, centre: f64) {
        use std::f64::consts::PI;
        for x in &mut self.cols[i] {
            let d = *x - centre;
            *x = centre + (d - 2.0 * PI * ((d + PI) / (2.0 * PI)).floor());
        }
    }

    /// Adds the [`MODE`] column of a supervised run: 0 from the start, then each switch
    /// `(t, law)` in time order sets it to 1 (`law`) or back to 0 from `t` on.
    pub fn set_modes(&mut self, switches: &[(f64, bool)]) {
        let mut k = 0;
        let mut m = 0.0;
        let mut col = Vec::with_capacity(self.t.len());
        for &t in &self.t {
            while k < switches.len() && switches[k].0 <= t {
                m = if switches[k].1 { 1.0 } else { 0.0 };
                k += 1;
            }
            col.push(m);
        }
        self.mode = Some(col);
    }

    /// Appends one row.
    #[allow(clippy::too_many_arguments)]
    pub fn push(&mut self, t: f64, s: &State, zeta: f64, u1: f64, v: f64, d: f64, v_motor: f64) {
        self.t.push(t);
        let row = [s[0], s[1], s[2], s[3], zeta, u1, v, d, v_motor];
        for (c, x) in self.cols.iter_mut().zip(row) {
            c.push(x);
        }
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The state names, in order.
    pub fn state_names(&self) -> [&'static str; 4] {
        self.state_names
    }

    /// The configuration coordinates' names (the first two state names).
    pub fn q_names(&self) -> [&'static str; 2] {
        [self.state_names[0], self.state_names[1]]
    }

    /// Every column name [`Trajectory::column`] knows, CSV columns first.
    pub fn names(&self) -> Vec<&'static str> {
        let mut v = vec![TIME];
        v.extend(self.state_names);
        v.extend(LAW_COLUMNS);
        v.push(V_MOTOR);
        if self.mode.is_some() {
            v.push(MODE);
        }
        v
    }

    /// A column by its name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        if name == TIME {
            return Some(&self.t);
        }
        if name == MODE {
            return self.mode.as_deref();
        }
        let i = self
            .state_names
            .iter()
            .chain(&LAW_COLUMNS)
            .chain(std::iter::once(&V_MOTOR))
            .position(|n| *n == name)?;
        Some(&self.cols[i])
    }

    /// The plant state at row `i`.
    pub fn state(&self, i: usize) -> Option<State> {
        Some([
            *self.cols[0].get(i)?,
            *self.cols[1].get(i)?,
            *self.cols[2].get(i)?,
            *self.cols[3].get(i)?,
        ])
    }

    /// The CSV header: `t`, the state names, the law's columns (and the mode of a supervised run).
    pub fn csv_header(&self) -> String {
        let n: Vec<&str> = self.names().into_iter().filter(|n| *n != V_MOTOR).collect();
        n.join(",")
    }

    /// Writes the CSV, every `every`-th row (1: all; the last row is always written).
    pub fn write_csv<W: Write>(&self, mut w: W, every: usize) -> io::Result<()> {
        let every = every.max(1);
        writeln!(w, "{}", self.csv_header())?;
        let n = self.len();
        for i in (0..n).filter(|&i| i % every == 0 || i + 1 == n) {
            let mut line = csv_num(self.t[i]);
            for c in self.cols[..8].iter().chain(&self.mode) {
                line.push(',');
                line.push_str(&csv_num(c[i]));
            }
            writeln!(w, "{line}")?;
        }
        w.flush()
    }

    /// [`Trajectory::write_csv`] into a file.
    pub fn write_csv_file(&self, path: impl AsRef<Path>, every: usize) -> io::Result<()> {
        let f = std::fs::File::create(path)?;
        self.write_csv(io::BufWriter::new(f), every)
    }
}
