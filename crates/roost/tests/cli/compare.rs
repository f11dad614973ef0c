//! `roost compare`: a store against a reference file of the same set-up,
//! the tables it prints and the files it writes.

use super::{roost, scratch};

/// A reference file with the header of tests/data/argos/I-N20-rho0.jsonl
/// but runs of `ticks` ticks, and `runs` made-up runs that all form a
/// > 90 % aggregate on black at 500 ticks.
fn reference_runs(ticks: u64, runs: u64) -> String {
    let committed = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/argos/I-N20-rho0.jsonl"),
    )
    .unwrap();
    let mut header: serde_json::Value =
        serde_json::from_str(committed.lines().next().unwrap()).unwrap();
    header["setup"]["ticks"] = ticks.into();
    let mut out = format!("{header}\n");
    for seed in 1..=runs {
        out.push_str(&format!(
            "{{\"seed\": {seed}, \"phi_b\": 1.0, \"phi_w\": 0.0, \"first_tick_over_90\": 500, \"final_counts\": [20, 0], \"samples\": {}}}\n",
            ticks / 100
        ));
    }
    out
}

#[test]
fn compare_prints_each_condition_the_pool_and_the_family_and_writes_the_pooled_csv() {
    let dir = scratch("compare", "tables");
    let plan = dir.join("plan.toml");
    std::fs::write(
        &plan,
        "version = 1\nname = \"c\"\nmaster_seed = 1\nreplicates = 6\n[base]\narena = \"I\"\nrobots = 20\ninformed = 0.0\nprofile = \"argos-2018\"\nticks = 2000\nsample_every = 100\n",
    )
    .unwrap();
    let store = dir.join("s.sqlite");
    let out = roost(&[
        "sweep",
        "--plan",
        plan.to_str().unwrap(),
        "--store",
        store.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let reference = dir.join("I-N20-rho0-short.jsonl");
    std::fs::write(&reference, reference_runs(2000, 10)).unwrap();
    let folder = dir.join("out");
    let out = roost(&[
        "compare",
        "--store",
        store.to_str().unwrap(),
        "--reference",
        reference.to_str().unwrap(),
        "--out",
        folder.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 2,000 ticks is too short to aggregate: roost's six runs never do,
    // the made-up reference always does: different, pooled and as a family.
    assert!(text.contains("I-N20-rho0-short"), "{text}");
    assert!(text.contains("different"), "{text}");
    assert!(text.contains("Pooled over conditions"), "{text}");
    assert!(text.contains("All 7 tests as one family"), "{text}");
    assert!(
        text.contains("Verdicts: 0 equivalent, 1 different, 0 undecided (of 1 conditions)"),
        "{text}"
    );
    let pooled = std::fs::read_to_string(folder.join("compare-pooled.csv")).unwrap();
    assert_eq!(pooled.lines().count(), 2, "{pooled}");
    assert!(pooled.contains("argos-2018"), "{pooled}");
    let per = std::fs::read_to_string(folder.join("compare.csv")).unwrap();
    assert!(
        per.lines().next().unwrap().contains("detectable (pp)"),
        "{per}"
    );
}
