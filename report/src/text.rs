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

/// A figure's title: the description, which names its scenario first (`nxt-cs2, …`), or
/// `name: description` when it does not; the name is never said twice.
pub fn titled(name: &str, description: &str) -> String {
    let d = description.trim();
    if d.is_empty() {
        name.to_string()
    } else if d.starts_with(name) {
        d.to_string()
    } else {
        format!("{name}: {d}")
    }
}

#[cfg(test)]
mod title_tests {
    use super::titled;

    #[test]
    fn a_title_names_its_scenario_once() {
        assert_eq!(
            titled("nxt-cs2", "nxt-cs2, from psi = 0.2 rad"),
            "nxt-cs2, from psi = 0.2 rad"
        );
        assert_eq!(
            titled("exp-ideal", "EXP, rig parameters"),
            "exp-ideal: EXP, rig parameters"
        );
        assert_eq!(titled("cs1", ""), "cs1");
    }
}
