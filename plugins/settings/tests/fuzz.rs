//! Property-based fuzzing of the Output Settings file and of `shapestudio settings
//! KEY=VALUE`: arbitrary text, and the saved file with its options set to values of every
//! kind (in and out of range), then mutated. Neither may panic or hang; what loads is
//! usable (every number of seconds fits a `Duration`, the file round-trips); what an
//! assignment gives, the file then holds and loads back, so `settings` can never save a
//! file the studio then refuses at launch.
//!
//! Long run: `FUZZ_CASES=1000000 cargo test --release -p shapestudio-settings --test fuzz -- --ignored --nocapture`.

#[path = "../../shapewrap/tests/fuzz/support.rs"]
mod support;

use proptest::prelude::*;
use settings::OutputSettings;
use std::path::{Path, PathBuf};
use support::{bound, bounded, fuzz, long_cases, mutate_text, mutations};

fn scratch_file(test: &str) -> PathBuf {
    support::scratch(test).join("output-settings.toml")
}

/// Every option's key (`trigger.FIELD` for the triggered ones), from the settings
/// themselves so that a new option is fuzzed too; optional ones unset are absent, so a
/// few are named here as well.
fn keys() -> Vec<String> {
    let table = toml::Table::try_from(OutputSettings::default()).expect("serialises");
    let mut keys = Vec::new();
    for (key, value) in &table {
        match value.as_table() {
            Some(section) => keys.extend(section.keys().map(|k| format!("{key}.{k}"))),
            None => keys.push(key.clone()),
        }
    }
    for key in [
        "trigger.port",
        "trigger.stop_after_samples",
        "trigger.stop_after_seconds",
        "max_clients_per_host",
        "max_bytes_per_host",
        "remote_trigger_from",
        "stream_format",
        "vmc",
        "no_such_option",
        "trigger.no_such_option",
        "nosection.x",
    ] {
        if !keys.iter().any(|k| k == key) {
            keys.push(key.into());
        }
    }
    keys
}

/// A value as TOML text, of every kind a setting has and then some.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<bool>().prop_map(|b| b.to_string()),
        any::<i64>().prop_map(|n| n.to_string()),
        // past i64::MAX: TOML reads these into u64 options but cannot hold them
        any::<u64>().prop_map(|n| n.to_string()),
        prop_oneof![
            Just(0i64),
            Just(1),
            Just(-1),
            Just(4),
            Just(7000),
            Just(65536)
        ]
        .prop_map(|n| n.to_string()),
        any::<f64>().prop_map(|x| format!("{x:?}")),
        prop_oneof![
            Just("1e300"),
            Just("-1.0"),
            Just("0.0"),
            Just("0.005"),
            Just("nan"),
            Just("inf"),
            Just("-inf"),
            Just("10.0"),
            Just("1e6"),
            Just("86400.5")
        ]
        .prop_map(str::to_string),
        prop_oneof![
            Just("\"127.0.0.1:7000\""),
            Just("\"[::]:7000\""),
            Just("\"0.0.0.0:0\""),
            Just("\"10.0.0.0/8\""),
            Just("\"::1/129\""),
            Just("\"takes/take\""),
            Just("\"/dev/ttyS0\""),
            Just("\"\""),
            Just("\"mobu\""),
            Just("\"bvh\""),
            Just("[\"gpo\", \"pbt\"]"),
            Just("[1, 2]"),
            Just("{ a = 1 }")
        ]
        .prop_map(str::to_string),
        "\"[ -~]{0,12}\"",
        "[ -~]{0,12}",
    ]
}

/// Loads `text` as the settings file; checks what loaded settings promise.
fn check_load(path: &Path, text: &str) -> Option<OutputSettings> {
    std::fs::write(path, text).expect("writing the input");
    let settings = bounded(text.as_bytes(), bound(text.len(), 64, 64 << 10), || {
        OutputSettings::load(path)
    })
    .ok()?;
    check_usable(path, &settings);
    Some(settings)
}

/// Every number of seconds fits a `Duration` (all the settings' floats are seconds), and
/// the settings survive their own file.
fn check_usable(path: &Path, settings: &OutputSettings) {
    let table = toml::Table::try_from(settings).expect("settings serialise");
    fn floats(value: &toml::Value, out: &mut Vec<f64>) {
        match value {
            toml::Value::Float(x) => out.push(*x),
            toml::Value::Table(t) => t.values().for_each(|v| floats(v, out)),
            toml::Value::Array(a) => a.iter().for_each(|v| floats(v, out)),
            _ => {}
        }
    }
    let mut seconds = Vec::new();
    floats(&toml::Value::Table(table), &mut seconds);
    for s in seconds {
        assert!(
            std::time::Duration::try_from_secs_f64(s).is_ok(),
            "{s} s loaded"
        );
    }
    let text = toml::to_string(settings).expect("settings serialise");
    std::fs::write(path, &text).expect("writing the settings");
    let again = OutputSettings::load(path).unwrap_or_else(|e| panic!("{e:#}: {text}"));
    assert_eq!(&again, settings);
}

fn file_arbitrary(cases: u32) {
    let path = scratch_file("settings-text");
    fuzz(
        "settings file, arbitrary text",
        cases,
        prop_oneof![any::<String>(), support::toml_like()],
        |text| check_load(&path, &text).is_some(),
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

fn file_structured(cases: u32) {
    let path = scratch_file("settings-file");
    let keys = keys();
    let set = (0..keys.len(), value());
    fuzz(
        "settings file, options set to values of every kind, mutated",
        cases,
        (proptest::collection::vec(set, 0..4), mutations(2)),
        |(sets, mutations)| {
            let mut table = toml::Table::try_from(OutputSettings::default()).unwrap();
            for (key, value) in &sets {
                let Ok(value) = toml::from_str::<toml::Table>(&format!("v = {value}")) else {
                    continue;
                };
                let value = value["v"].clone();
                match keys[*key].split_once('.') {
                    Some((section, field)) => {
                        if let Some(section) = table.get_mut(section).and_then(|s| s.as_table_mut())
                        {
                            section.insert(field.into(), value);
                        }
                    }
                    None => {
                        table.insert(keys[*key].clone(), value);
                    }
                }
            }
            let text = mutate_text(&toml::to_string(&table).unwrap(), &mutations);
            check_load(&path, &text).is_some()
        },
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

fn check_assignment(path: &Path, base: &OutputSettings, assignment: &str) -> bool {
    let changed = bounded(
        assignment.as_bytes(),
        bound(assignment.len(), 64, 256 << 10),
        || base.with(assignment),
    );
    let Ok(changed) = changed else {
        return false;
    };
    check_usable(path, &changed);
    true
}

fn assignments(cases: u32) {
    let path = scratch_file("settings-with");
    let keys = keys();
    let base = OutputSettings::default();
    fuzz(
        "shapestudio settings KEY=VALUE",
        cases,
        prop_oneof![
            1 => any::<String>(),
            1 => "[a-z_.]{0,24}=[ -~]{0,16}",
            4 => ((0..keys.len()), value(), "[ ]{0,2}")
                .prop_map(move |(k, v, space)| format!("{}{space}={space}{v}", keys[k])),
        ],
        |assignment| check_assignment(&path, &base, &assignment),
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

#[test]
fn fuzz_settings() {
    file_arbitrary(support::SHORT_CASES);
    file_structured(support::SHORT_CASES);
    assignments(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_settings_long() {
    file_arbitrary(long_cases());
    file_structured(long_cases());
    assignments(long_cases());
}

/// Found by the fuzz: TOML reads an integer up to u64::MAX into a u64 option, but holds
/// only up to i64::MAX, so such a file loaded and then `settings KEY=VALUE` on it
/// panicked ("settings always serialise"). It is refused at load, naming the file.
#[test]
fn a_number_too_large_for_the_file_is_refused_at_load() {
    let path = scratch_file("settings-huge");
    std::fs::write(
        &path,
        "[trigger]\nstop_after_samples = 10000000000000000000\n",
    )
    .unwrap();
    let loaded = OutputSettings::load(&path);
    let changed = loaded
        .as_ref()
        .ok()
        .map(|s| s.with("bvh=false").map(|_| ()));
    let error = format!("{:#}", loaded.unwrap_err());
    assert!(error.contains("output-settings.toml"), "{error}");
    assert!(error.contains("too large"), "{error}");
    assert!(changed.is_none());
    std::fs::write(
        &path,
        "[trigger]\nstop_after_samples = 9223372036854775807\n",
    )
    .unwrap();
    let settings = OutputSettings::load(&path).expect("the largest TOML integer");
    assert!(settings.with("bvh=false").is_ok());
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}
