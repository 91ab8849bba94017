//! Property tests: arbitrary strings and numbers fed to every parser of user
//! input the library has (the flags' shapes are the binary's:
//! `cli/values.rs` holds their own) end in a value or an error, never a panic; and whatever a parser
//! accepts also passes the checks the run applies later (an accepted input
//! never fails, or misbehaves, deeper in).

use fullcar::analysis::grid::{frequency_steps, Linspace};
use fullcar::integrate::StepGrid;
use fullcar::model::config::apply_toml;
use fullcar::model::params::{Params, Value};
use fullcar::model::state::state_entry;
use proptest::prelude::*;
use std::path::Path;

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        -1e6..1e6f64,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(0.0),
        Just(1e-300)
    ]
}

/// Text that looks like our inputs often enough to reach deep into parsers.
fn inputish() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<String>(),
        "[a-z_]{0,8}=[-0-9.eE:naif]{0,12}",
        "[a-z_]{0,8}:[-0-9.e]{0,6}:[-0-9.e]{0,6}:[-0-9]{0,12}",
        "[-0-9.e]{0,6}:[-0-9.e]{0,6}:[-0-9]{0,20}",
        "([a-z_]{1,8} = [-0-9.\"a-z\\[\\]{}]{0,10}\n){0,4}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn overrides_and_config_files_never_panic(text in inputish()) {
        let mut p = Params::default();
        let _ = apply_toml(&text, Path::new("fuzz.toml"), &mut p);
        let _ = p.set(&text, &Value::Text(text.clone()));
        let _ = state_entry(&text);
    }

    #[test]
    fn numeric_ranges_never_panic(from in any_f64(), to in any_f64(), step in any_f64(), count in 0usize..100) {
        if let Ok(f) = frequency_steps(from, to, step) {
            prop_assert!(!f.is_empty() && f.iter().all(|v| v.is_finite() && *v > 0.0));
        }
        if let Ok(l) = Linspace::new("x", from, to, count) {
            prop_assert_eq!(l.values().len(), count);
        }
        if let Ok(g) = StepGrid::new(from, step.abs(), count as u32) {
            prop_assert!(g.steps_per_period >= 1 && g.dt > 0.0);
        }
    }

    #[test]
    fn accepted_parameters_validate(text in inputish()) {
        let mut p = Params::default();
        // What `--set KEY=VALUE` applies: the value's text to the key.
        let set = text
            .split_once('=')
            .is_some_and(|(k, v)| p.set(k.trim(), &Value::Text(v.trim().to_string())).is_ok());
        if set {
            prop_assert!(p.validate().is_ok(), "{text:?} gave {p:?}");
            prop_assert!(fullcar::model::params::TABLE.iter().all(|s| p.get(s.key).unwrap().is_finite()));
        }
        let mut q = Params::default();
        if apply_toml(&text, Path::new("fuzz.toml"), &mut q).is_ok() {
            prop_assert!(q.validate().is_ok(), "{text:?} gave {q:?}");
        }
    }

    #[test]
    fn accepted_shards_tile_their_members(k in 0usize..12, n in 0usize..12, total in 0usize..500) {
        use fullcar::analysis::shard::Shard;
        let s = Shard { k, n };
        {
            if s.range(total).is_ok() {
                let mut covered = Vec::new();
                for k in 1..=s.n {
                    let r = Shard { k, n: s.n }.range(total).unwrap();
                    prop_assert!(!r.is_empty() && r.end <= total);
                    covered.extend(r);
                }
                prop_assert_eq!(covered, (0..total).collect::<Vec<_>>());
            }
        }
    }
}
