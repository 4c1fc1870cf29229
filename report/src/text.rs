//! Names and units as a reader sees them, and markdown table rows.

use std::fmt::Write as _;

/// A state or law column's name as a symbol (`theta` → `θ`), for tables and axes: the
/// symbol the model files give it ([`idapbc_experiment::system::symbol`]).
pub fn symbol(name: &str) -> String {
    idapbc_experiment::system::symbol(name).to_string()
}

/// A unit as the model file writes it (`m/s^2`, `N*m`), for a reader (`m/s²`, `N·m`).
pub fn unit(u: &str) -> String {
    u.replace("^2", "²").replace("^3", "³").replace('*', "·")
}

/// `|` in labels would break a table row.
pub fn esc(s: &str) -> String {
    s.replace('|', "\\|")
}

/// A markdown table row.
pub fn row(o: &mut String, cells: &[String]) {
    let _ = writeln!(o, "| {} |", cells.join(" | "));
}

/// A markdown table header and its rule.
pub fn header(o: &mut String, cells: &[String]) {
    let _ = writeln!(o, "| {} |", cells.join(" | "));
    let _ = writeln!(
        o,
        "|{}|",
        cells.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
}
