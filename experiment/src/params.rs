//! A case's controller parameters, resolved: one value per parameter of the system's model,
//! indexed by its [`ParamId`]. Names are matched once, where a scenario is resolved
//! ([`crate::System::controller_params`]); what holds a [`ControllerParams`] holds a complete
//! set, each value within its declared constraint, and reads it without a string lookup.

use idapbc_codegen::ir::{ParamDecl, ParamId, ParamKind};

use crate::system::{LawError, System};

/// Every parameter of `system`'s model at one case, in the model's order.
#[derive(Clone, Debug)]
pub struct ControllerParams {
    system: &'static System,
    values: Box<[f64]>,
}

impl PartialEq for ControllerParams {
    fn eq(&self, other: &Self) -> bool {
        std::ptr::eq(self.system, other.system) && self.values == other.values
    }
}

impl ControllerParams {
    /// The values in the model's order, each checked against its declaration's constraint:
    /// the constructor every other one goes through, so a held value is a valid one.
    pub(crate) fn checked(system: &'static System, values: Vec<f64>) -> Result<Self, LawError> {
        let decls = &system.meta().params;
        debug_assert_eq!(decls.len(), values.len(), "one value per parameter");
        for (p, &v) in decls.iter().zip(&values) {
            if !p.constraint.holds(v) {
                return Err(LawError::BadValue {
                    system: system.name,
                    name: p.name.clone(),
                    value: v,
                    requirement: p.constraint.requirement(),
                    doc: p.doc.clone(),
                });
            }
        }
        Ok(ControllerParams {
            system,
            values: values.into_boxed_slice(),
        })
    }

    /// The system whose model these are parameters of.
    pub fn system(&self) -> &'static System {
        self.system
    }

    /// The values, in the model's order (what a compiled or runtime law's parameter set is
    /// built from, and what the interpreter takes).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The value of parameter `id`.
    pub fn get(&self, id: ParamId) -> f64 {
        self.values[id.index()]
    }

    /// Each parameter's id, declaration and value, in the model's order.
    pub fn iter(&self) -> impl Iterator<Item = (ParamId, &'static ParamDecl, f64)> + '_ {
        self.system
            .meta()
            .param_ids()
            .zip(self.values.iter())
            .map(|((id, d), &v)| (id, d, v))
    }

    /// The same set with the gains `changes` set, checked again: a tune candidate, or a
    /// gain perturbed to see whether the law depends on it. A physical parameter among
    /// `changes` is refused by name, since it is the plant's.
    pub fn with_gains(&self, changes: &[(ParamId, f64)]) -> Result<Self, LawError> {
        let model = self.system.meta();
        let mut values = self.values.to_vec();
        for &(id, v) in changes {
            let p = model.param(id);
            if p.kind != ParamKind::Gain {
                return Err(LawError::PhysicalAsGain {
                    system: self.system.name,
                    name: p.name.clone(),
                });
            }
            values[id.index()] = v;
        }
        Self::checked(self.system, values)
    }

    /// The gains only, by name, in the model's order: what a report or a written case shows.
    pub fn gains(&self) -> Vec<(String, f64)> {
        self.iter()
            .filter(|(_, d, _)| d.kind == ParamKind::Gain)
            .map(|(_, d, v)| (d.name.clone(), v))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{load_scenario, Prepared};

    fn cs2() -> Prepared {
        let sc = load_scenario("cs2").unwrap();
        Prepared::new(&sc.name.clone(), sc, None).unwrap()
    }

    #[test]
    fn a_scenarios_own_case_reads_the_parameters_resolved_with_it() {
        let v = cs2();
        for c in &v.scenario.cases {
            let nominal = v.scenario.nominal_params(&*v.config.plant).unwrap();
            let fresh = v.system.controller_params(&nominal, &c.gains).unwrap();
            assert_eq!(v.params(c).unwrap(), fresh, "case {}", c.number);
            for (id, d, x) in fresh.iter() {
                let want = c
                    .gains
                    .get(&d.name)
                    .copied()
                    .unwrap_or_else(|| nominal.iter().find(|(n, _)| *n == d.name).unwrap().1);
                assert_eq!(x, want, "case {}: {}", c.number, d.name);
                assert_eq!(fresh.get(id), x);
            }
        }
    }

    #[test]
    fn another_case_is_resolved_on_its_own_gains() {
        let v = cs2();
        let mut c = v.scenario.cases[0].clone();
        let k = v.system.meta().param_id("k").unwrap();
        let before = v.params(&c).unwrap().get(k);
        c.gains.insert("k".into(), before + 1.0);
        assert_eq!(v.params(&c).unwrap().get(k), before + 1.0);
    }

    #[test]
    fn a_changed_gain_is_checked_again_and_a_physical_parameter_is_refused() {
        let v = cs2();
        let p = v.params(&v.scenario.cases[0]).unwrap();
        let m = v.system.meta();
        let k = m.param_id("k").unwrap();
        assert_eq!(p.with_gains(&[(k, 7.0)]).unwrap().get(k), 7.0);
        assert!(matches!(
            p.with_gains(&[(k, f64::NAN)]),
            Err(LawError::BadValue { .. })
        ));
        let (physical, _) = m
            .param_ids()
            .find(|(_, d)| d.kind == ParamKind::Physical)
            .unwrap();
        assert!(matches!(
            p.with_gains(&[(physical, 1.0)]),
            Err(LawError::PhysicalAsGain { .. })
        ));
    }
}
