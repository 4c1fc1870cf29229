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

/// A title broken at spaces into lines of at most `max` characters (a word longer than that
/// gets a line of its own): a figure's title is drawn in full, never clipped at the edge.
pub fn wrap(text: &str, max: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in text.split(' ') {
        let fits = cur.chars().count() + 1 + word.chars().count() <= max;
        if cur.is_empty() {
            cur = word.to_string();
        } else if fits {
            cur.push(' ');
            cur.push_str(word);
        } else {
            lines.push(std::mem::replace(&mut cur, word.to_string()));
        }
    }
    lines.push(cur);
    lines
}

#[cfg(test)]
mod title_tests {
    use super::{titled, wrap};

    #[test]
    fn a_long_title_wraps_at_spaces_and_loses_nothing() {
        let t = "exp-compensated: EXP with dead-zone compensation (centred on the integral \
                 action) and tuned gains, rig actuator, 1 kHz sampled control";
        let lines = wrap(t, 40);
        assert!(lines.len() > 1);
        assert!(lines.iter().all(|l| l.chars().count() <= 40), "{lines:?}");
        assert_eq!(lines.join(" "), t);
        assert_eq!(wrap("short", 40), ["short"]);
        assert_eq!(
            wrap("a_word_longer_than_the_line x", 10),
            ["a_word_longer_than_the_line", "x"]
        );
    }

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
