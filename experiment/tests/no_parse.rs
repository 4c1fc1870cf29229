//! Running a shipped system parses no model file: its metadata was written as Rust at compile
//! time (`idapbc_derive::meta!`), its law and its `predictions` are compiled. Only a
//! certificate, or a check of the law against its graph, reads the graphs
//! (`System::graphs`). One test in its own binary, so that no other test parses first.

use idapbc_experiment::montecarlo::{montecarlo, McSpec};
use idapbc_experiment::summary::summary;
use idapbc_experiment::tune::space::default_gains;
use idapbc_experiment::{load_scenario, run_variant, Prepared, SYSTEMS};

#[test]
fn loading_running_summarising_choosing_gains_and_a_monte_carlo_parse_no_model_file() {
    for name in ["cs2", "iwp-vd", "furuta-cs2", "nxt-cs2"] {
        let sc = load_scenario(name).unwrap();
        let v = Prepared::new(&sc.name.clone(), sc, None).unwrap();
        let first = v.scenario.cases[0].number;
        let trajs = run_variant(&v, &[first], &|| {}).unwrap();
        let s = summary(&v, &[first], &trajs, &|_| None).unwrap();
        assert!(
            s.cases[0].predictions.is_some(),
            "{name}: the summary has the predictions"
        );
        default_gains(&v, &v.scenario.cases[0]).unwrap();
        let mc = McSpec {
            catchable: true,
            ..McSpec::new(first, 0.1, 4, 1)
        };
        assert_eq!(montecarlo(&v, &mc, &|| {}).unwrap().runs.len(), 4, "{name}");
        let _ = (v.system.rig(), v.system.unit("v"), v.system.gains());
    }
    for s in SYSTEMS.iter() {
        assert!(!s.graphs_parsed(), "{}: its model file was parsed", s.name);
    }
    // The check sees a parse.
    let _ = SYSTEMS[0].graphs();
    assert!(SYSTEMS[0].graphs_parsed());
}
