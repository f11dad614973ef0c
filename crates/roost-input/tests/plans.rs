//! Every plan shipped in `plans/` reads, expands and validates: a user
//! who runs one of the commands its header gives gets a sweep, not a
//! parse error.

use roost_input::plan::Plan;

#[test]
fn every_shipped_plan_reads_and_every_cell_is_a_valid_scenario() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../plans");
    let mut read = 0;
    for entry in std::fs::read_dir(&dir).expect("the plans folder") {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let plan = Plan::from_toml_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(plan.total_runs() > 0, "{}", path.display());
        for cell in plan.cell_specs() {
            if let Err(e) = cell.scenario.validate() {
                panic!("{}: cell {}: {e}", path.display(), cell.key);
            }
        }
        read += 1;
    }
    assert!(read >= 17, "only {read} plans read from {}", dir.display());
}
