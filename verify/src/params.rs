//! Parameter values: the model's defaults, overridden by a TOML table `name = value`, each
//! checked against the parameter's declared `constraint`.

use std::collections::BTreeMap;

use idapbc_codegen::ir::Model;

use crate::error::VerifyError;

/// The model's defaults overridden by `text`, a TOML table `name = value` (`origin` names it
/// in the errors).
pub fn from_toml(model: &Model, text: &str, origin: &str) -> Result<Vec<f64>, VerifyError> {
    let mut values = model.default_params();
    let table: BTreeMap<String, toml::Value> =
        toml::from_str(text).map_err(|e| VerifyError::ParamsSyntax {
            origin: origin.to_string(),
            message: e.message().to_string(),
        })?;
    for (name, value) in table {
        let Some(i) = model.params.iter().position(|p| p.name == name) else {
            let known: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
            return Err(VerifyError::UnknownParam {
                origin: origin.to_string(),
                name,
                known: known.join(", "),
            });
        };
        values[i] = match value {
            toml::Value::Float(f) => f,
            toml::Value::Integer(n) => n as f64,
            other => {
                return Err(VerifyError::ParamNotNumber {
                    origin: origin.to_string(),
                    name,
                    found: other.to_string(),
                })
            }
        };
    }
    check_rules(model, &values, origin)?;
    Ok(values)
}

/// Every value must satisfy the `constraint` its JSON declaration states.
pub fn check_rules(model: &Model, values: &[f64], origin: &str) -> Result<(), VerifyError> {
    for (p, &v) in model.params.iter().zip(values) {
        if !p.constraint.holds(v) {
            return Err(VerifyError::ParamRefused {
                origin: origin.to_string(),
                name: p.name.clone(),
                value: v,
                requirement: p.constraint.requirement(),
                doc: p.doc.clone(),
            });
        }
    }
    Ok(())
}
