//! The README's command list is the user's map of the CLI: every command `idapbc --help`
//! lists must appear in it (as `idapbc <command> `), so a new command cannot be left out.

use std::process::Command;

fn help_commands() -> Vec<String> {
    let out = Command::new(env!("CARGO_BIN_EXE_idapbc"))
        .arg("--help")
        .output()
        .expect("run idapbc --help");
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).expect("utf-8 help");
    let mut lines = text.lines().skip_while(|l| l.trim() != "Commands:").skip(1);
    let mut names = Vec::new();
    for line in lines.by_ref() {
        // clap indents each command by two spaces; the section ends at the first other line.
        let Some(rest) = line.strip_prefix("  ") else {
            break;
        };
        let name = rest.split_whitespace().next().unwrap_or_default();
        if !name.is_empty() && name != "help" {
            names.push(name.to_string());
        }
    }
    names
}

#[test]
fn every_command_of_the_help_is_in_the_readme() {
    let names = help_commands();
    // At least the commands this file was written with: a parser that reads nothing fails.
    for known in [
        "design",
        "codegen",
        "verify",
        "simulate",
        "reproduce",
        "tune",
        "montecarlo",
    ] {
        assert!(names.iter().any(|n| n == known), "{known} not in {names:?}");
    }
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"))
        .expect("read README.md");
    let missing: Vec<&String> = names
        .iter()
        .filter(|n| !readme.contains(&format!("idapbc {n} ")))
        .collect();
    assert!(
        missing.is_empty(),
        "commands of `idapbc --help` missing from README.md: {missing:?}"
    );
}
