//! The outputs of `idapbc verify --certify`: the certificate as text, and as JSON.

use std::path::Path;

use idapbc_verify::{Certificate, Damping, Law, Status};

use crate::{Error, Result};

/// The certificate as text: one line per check, then the region of attraction.
pub fn summary(model_path: &Path, c: &Certificate) -> String {
    let mut s = format!(
        "idapbc verify --certify: {} ({}), {}, damping {}{}, {} boxes in {:.2} s\n",
        model_path.display(),
        c.model,
        match c.law {
            Law::Ida => "plain IDA-PBC",
            Law::Iida => "iIDA-PBC (Proposition 2)",
        },
        match c.damping {
            Damping::Model => "as in the model",
            Damping::None => "none",
        },
        if c.zeroed_parameters.is_empty() {
            String::new()
        } else {
            format!(" ({} = 0)", c.zeroed_parameters.join(", "))
        },
        c.boxes,
        c.seconds
    );
    s.push_str(&format!(
        "{:<22} {:<8} {:>13} {:>10} {:>8}  message\n",
        "check", "status", "margin", "boxes", "seconds"
    ));
    for k in &c.checks {
        s.push_str(&format!(
            "{:<22} {:<8} {:>13} {:>10} {:>8.2}  {}\n",
            k.name,
            match k.status {
                Status::Proved => "proved",
                Status::Refuted => "REFUTED",
                Status::Unknown => "unknown",
            },
            k.margin.map_or("-".to_string(), |m| format!("{m:.4e}")),
            k.boxes,
            k.seconds,
            k.message
        ));
    }
    match (c.roa_level, &c.rest_bound, &c.roa) {
        (Some(level), rest, Some(roa)) => {
            s.push_str(&format!(
                "region of attraction: {} < {level:.6e} (V_d(q*) ∈ [{:.6e}, {:.6e}])",
                if roa.lyapunov == "H_d" { "H_d" } else { "L" },
                roa.v_d_star[0],
                roa.v_d_star[1]
            ));
            if let Some(r) = rest {
                s.push_str(&format!("; from rest, |{}| ≤ {:.6}", r.input, r.value));
            }
            if roa.lyapunov != "H_d" {
                s.push_str(&format!("\n  with {}", roa.lyapunov));
            }
            s.push_str(&format!(
                "\n  convergence: {}\n  matching: {}\n",
                roa.convergence, roa.matching
            ));
        }
        _ => s.push_str("region of attraction: not certified (see the checks above)\n"),
    }
    if let Some(f) = &c.friction {
        s.push_str(&format!("friction: {}\n", f.message));
    }
    s.push_str(if c.all_proved() {
        "every condition is proved\n"
    } else {
        "not every condition is proved\n"
    });
    s
}

/// The certificate as JSON (`--out`, and `reproduce`'s `certificates/`), with a final newline.
pub fn json(c: &Certificate) -> Result<String> {
    serde_json::to_string_pretty(c)
        .map(|s| s + "\n")
        .map_err(|source| Error::Json {
            what: "a certificate",
            source,
        })
}
