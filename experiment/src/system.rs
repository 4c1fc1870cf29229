//! The registry: each system's plant family, its generated f64 law, and its model file's
//! metadata, paired by name. The list is the controller crate's (`controller::with_systems!`);
//! a system's plant family is `plant::systems::<name>::FAMILY`.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use controller::{Config, Law};
use idapbc_codegen::ir::{Model, ParamKind, ParamRole};

use crate::law::{build_law, GeneratedLaw};

/// Why a system's controller cannot be built for a case.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LawError {
    #[error("no system named {name:?}; systems: {known}")]
    UnknownSystem { name: String, known: String },
    #[error("{system}: unknown gain {name:?}; the model's gains are {known}")]
    UnknownGain {
        system: &'static str,
        name: String,
        known: String,
    },
    #[error("{system}: {name} is a physical parameter of the model, not a gain: set it through the plant ([plant.overrides])")]
    PhysicalAsGain { system: &'static str, name: String },
    #[error("{system}: the plant gives no value for the controller's physical parameter {name}")]
    MissingPhysical { system: &'static str, name: String },
    #[error("{system}: parameter `{name}` = {value} must be {requirement} ({doc})")]
    BadValue {
        system: &'static str,
        name: String,
        value: f64,
        requirement: &'static str,
        doc: String,
    },
    #[error("{system}: {source}")]
    Param {
        system: &'static str,
        source: controller::ParamError,
    },
}

/// One registered system.
pub struct System {
    /// Its name, the design script's (`uips`).
    pub name: &'static str,
    /// Its hand-written plant.
    pub plant: plant::Family,
    /// The generated law's state names (`Law::STATE`), which the plant's must equal.
    pub state: &'static [&'static str],
    /// The law's guard (`Law::GUARD`).
    pub guard: &'static [[f64; 2]],
    json: &'static [u8],
    model: OnceLock<Model>,
    law: LawBuilder,
}

/// A registry entry's constructor of its f64 law (`build_law::<Model>`).
type LawBuilder = fn(&[(&str, f64)], Config<f64>) -> Result<GeneratedLaw, controller::ParamError>;

impl std::fmt::Debug for System {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("System")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

macro_rules! system {
    ($name:ident) => {
        System {
            name: stringify!($name),
            plant: plant::systems::$name::FAMILY,
            state: <controller::systems::$name::f64::Model as Law>::STATE,
            guard: <controller::systems::$name::f64::Model as Law>::GUARD,
            json: controller::systems::$name::MODEL_JSON,
            model: OnceLock::new(),
            law: build_law::<controller::systems::$name::f64::Model>,
        }
    };
}

macro_rules! registry {
    ($($name:ident),*) => {
        /// Every registered system, in the report's order (the controller crate's list).
        pub static SYSTEMS: [System; [$(stringify!($name)),*].len()] = [$(system!($name)),*];
    };
}

controller::with_systems!(registry);

/// The system of that name.
pub fn lookup(name: &str) -> Result<&'static System, LawError> {
    SYSTEMS
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| LawError::UnknownSystem {
            name: name.to_string(),
            known: names().join(", "),
        })
}

/// The registered names.
pub fn names() -> Vec<&'static str> {
    SYSTEMS.iter().map(|s| s.name).collect()
}

/// How a reader writes a state or column name (`theta` → `θ`): the `symbol` a registered
/// model file gives the input of that name, else the name itself. A name means the same
/// quantity in every system (a test checks that the models agree), so a plant's observable
/// named like another system's input (the robot's wheel angle `theta`) is written alike.
pub fn symbol(name: &str) -> &str {
    SYSTEMS.iter().find_map(|s| s.symbol(name)).unwrap_or(name)
}

impl System {
    /// The model file's metadata (units, docs, domains, parameters) and its functions, for
    /// the interpreter. The same bytes were validated when `model!` expanded them at compile
    /// time, so this cannot fail.
    pub fn model(&self) -> &Model {
        self.model.get_or_init(|| {
            idapbc_codegen::parse(self.json)
                .expect("the model file was validated by model! at compile time")
        })
    }

    /// The unit of an input (`x` → `m`), or of the standard output `u1`/`v`, as the model
    /// file states it ("" if it states none).
    pub fn unit(&self, name: &str) -> &str {
        let m = self.model();
        if let Some(i) = m.inputs.iter().find(|i| i.name == name) {
            return &i.unit;
        }
        m.function(idapbc_codegen::interface::STEP)
            .and_then(|f| f.outputs.iter().find(|o| o.name == name))
            .and_then(|o| o.unit.as_deref())
            .unwrap_or("")
    }

    /// The display symbol the model file gives its input `name`, if it gives one.
    pub fn symbol(&self, name: &str) -> Option<&str> {
        self.model()
            .inputs
            .iter()
            .find(|i| i.name == name)
            .and_then(|i| i.symbol.as_deref())
    }

    /// The names of the integral gains (c1, c2, c3).
    pub fn integral_gains(&self) -> Vec<&str> {
        self.model()
            .params
            .iter()
            .filter(|p| p.role == Some(ParamRole::Integral))
            .map(|p| p.name.as_str())
            .collect()
    }

    /// The names of the model's gains.
    pub fn gains(&self) -> Vec<&str> {
        self.model()
            .params
            .iter()
            .filter(|p| p.kind == ParamKind::Gain)
            .map(|p| p.name.as_str())
            .collect()
    }

    /// Every parameter of the controller for a case, in the model's order: each physical one
    /// from the nominal plant, each gain from `gains` or else the model's default; every value
    /// checked against the model file's constraint.
    pub fn controller_params(
        &self,
        nominal: &[(&str, f64)],
        gains: &BTreeMap<String, f64>,
    ) -> Result<Vec<(String, f64)>, LawError> {
        let m = self.model();
        for name in gains.keys() {
            match m.params.iter().find(|p| &p.name == name) {
                Some(p) if p.kind == ParamKind::Gain => {}
                Some(_) => {
                    return Err(LawError::PhysicalAsGain {
                        system: self.name,
                        name: name.clone(),
                    })
                }
                None => {
                    return Err(LawError::UnknownGain {
                        system: self.name,
                        name: name.clone(),
                        known: self.gains().join(", "),
                    })
                }
            }
        }
        m.params
            .iter()
            .map(|p| {
                let v = match p.kind {
                    ParamKind::Gain => gains.get(&p.name).copied().unwrap_or(p.default),
                    ParamKind::Physical => nominal
                        .iter()
                        .find(|(n, _)| *n == p.name)
                        .map(|(_, v)| *v)
                        .ok_or_else(|| LawError::MissingPhysical {
                            system: self.name,
                            name: p.name.clone(),
                        })?,
                };
                if !p.constraint.holds(v) {
                    return Err(LawError::BadValue {
                        system: self.name,
                        name: p.name.clone(),
                        value: v,
                        requirement: p.constraint.requirement(),
                        doc: p.doc.clone(),
                    });
                }
                Ok((p.name.clone(), v))
            })
            .collect()
    }

    /// The generated iIDA-PBC (IDA-PBC when the integral gains are 0) on these parameters.
    pub fn law(
        &self,
        params: &[(String, f64)],
        config: Config<f64>,
    ) -> Result<GeneratedLaw, LawError> {
        let pairs: Vec<(&str, f64)> = params.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        (self.law)(&pairs, config).map_err(|source| LawError::Param {
            system: self.name,
            source,
        })
    }

    /// Evaluates a function of the model file with the interpreter, at these parameters (in
    /// the model's order, as [`System::controller_params`] gives them).
    pub fn eval(
        &self,
        function: &str,
        inputs: &[f64],
        params: &[(String, f64)],
    ) -> Result<Vec<Vec<f64>>, idapbc_codegen::Error> {
        let values: Vec<f64> = params.iter().map(|(_, v)| *v).collect();
        self.model().eval(function, inputs, &values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_input_has_a_symbol_and_a_name_has_one_symbol_in_every_system() {
        let mut seen: BTreeMap<&str, (&str, &str)> = BTreeMap::new();
        for s in &SYSTEMS {
            for i in &s.model().inputs {
                let sym = i.symbol.as_deref().unwrap_or_else(|| {
                    panic!(
                        "{}: input {} has no symbol in its model file",
                        s.name, i.name
                    )
                });
                assert!(
                    !sym.is_empty(),
                    "{}: input {}: empty symbol",
                    s.name,
                    i.name
                );
                if let Some((other, first)) = seen.insert(&i.name, (s.name, sym)) {
                    assert_eq!(
                        first, sym,
                        "{} is {first} in {other} but {sym} in {}",
                        i.name, s.name
                    );
                }
            }
        }
        assert_eq!(symbol("theta_dot"), "θ\u{307}");
        assert_eq!(symbol("psi"), "ψ");
        assert_eq!(
            symbol("u1"),
            "u1",
            "a name no model declares stays as it is"
        );
    }
}
