//! End-to-end test of `msml sweep`: one scenario per value, all sharing one cache, asserted from each scenario's
//! manifest.

use std::path::Path;
use std::process::Command;

use msml_core::manifest::{Manifest, TaskStatus};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/run");
const ALPHABET: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/crates/msml-example-op/alphabet");

fn statuses(m: &Manifest) -> Vec<(&str, TaskStatus)> {
    m.tasks.iter().map(|t| (t.id.as_str(), t.status)).collect()
}

use TaskStatus::{Cached, Ran};

#[test]
fn a_sweep_runs_each_scenario_and_shares_the_cache() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_msml"))
        .current_dir(dir.path())
        .args(["sweep", &format!("{FIXTURES}/diamond.msml.xml"), "--alphabet", ALPHABET, "-o", "sw", "-j", "2"])
        .args(["--set", "rightFactor=3,4,5"])
        .output()
        .unwrap();
    let text = format!("{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.code(), Some(0), "{text}");
    let sw = dir.path().join("sw");
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(sw.join("sweep.json")).unwrap()).unwrap();
    let scenarios = summary["scenarios"].as_array().unwrap();
    // Folders: the value's stem and a digest, as sweep.json lists them.
    let dirs: Vec<String> = scenarios.iter().map(|s| s["scenario"].as_str().unwrap().to_string()).collect();
    for (d, v) in dirs.iter().zip(["3", "4", "5"]) {
        assert!(d.starts_with(&format!("{v}-")) && d.len() == v.len() + 9, "{d}");
    }
    let m = |name: &str| Manifest::read(&sw.join(name).join("manifest.json")).unwrap();

    let first = m(&dirs[0]);
    assert!(first.tasks.iter().all(|t| t.status == Ran), "{:?}", statuses(&first));
    for (name, total) in [(&dirs[1], 90.0), (&dirs[2], 105.0)] {
        let s = m(name);
        // Only the swept task and its downstream run; the rest comes from the shared cache.
        assert_eq!(
            statuses(&s),
            vec![("numbers", Cached), ("left", Cached), ("right", Ran), ("report", Ran), ("hello", Cached)],
            "{name}"
        );
        assert_eq!(s.task("report").unwrap().outputs["total"], serde_json::json!(total));
        assert_eq!(s.cache_dir, first.cache_dir, "one cache for the sweep");
        // Cached outputs are materialised in every scenario folder.
        let left = std::fs::read_to_string(Path::new(&sw).join(name).join("left.txt")).unwrap();
        assert_eq!(left, "2\n4\n6\n8\n10\n");
    }
    assert_eq!(scenarios.len(), 3);
    assert_eq!(scenarios[2]["sets"]["rightFactor"], "5");
    assert_eq!((scenarios[2]["ran"].as_u64(), scenarios[2]["cached"].as_u64()), (Some(2), Some(3)));
    assert_eq!(summary["schema_version"], 1);
    // Every scenario (2..N run side by side included) logs its tasks to its own msml.log, and the sweep's
    // OUT/msml.log holds them all, one header per scenario.
    let sweep_log = std::fs::read_to_string(sw.join("msml.log")).unwrap();
    for (i, d) in dirs.iter().enumerate() {
        let own = std::fs::read_to_string(sw.join(d).join("msml.log")).unwrap();
        assert!(own.contains("report") && own.contains("tasks:"), "{d}: {own}");
        assert!(sweep_log.contains(&format!("== scenario {i} {d}\n")), "{sweep_log}");
        assert!(sweep_log.contains(&own), "{d}'s log not in the sweep log");
    }

    // The whole sweep again: nothing runs.
    let o = Command::new(env!("CARGO_BIN_EXE_msml"))
        .current_dir(dir.path())
        .args(["sweep", &format!("{FIXTURES}/diamond.msml.xml"), "--alphabet", ALPHABET, "-o", "sw"])
        .args(["--set", "rightFactor=3,4,5"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    for name in &dirs {
        assert!(m(name).tasks.iter().all(|t| t.status == Cached), "{name}");
    }
}
