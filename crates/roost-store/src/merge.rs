//! Merging shard stores into one: every input must come from the same plan
//! (same plan hash); runs are copied once; a run present in several inputs
//! is checked to be identical there (duplicates are reported, conflicts are
//! an error); runs present in no input are reported as missing. Merging
//! into an existing store of the same plan adds what it lacks, so a merge
//! after resubmitting failed shards is just the same command again.

use std::path::{Path, PathBuf};

use crate::{Store, StoreError, SweepInfo};

/// What a merge found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MergeReport {
    /// Number of input stores.
    pub inputs: usize,
    /// Runs in the plan.
    pub total_runs: u64,
    /// Runs copied into the output by this merge.
    pub added: u64,
    /// Runs found in more than one place (identical; kept once).
    pub duplicated: u64,
    /// Ids of runs in no input (nor in the output before).
    pub missing: Vec<u64>,
}

/// Why a merge failed.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// An input or the output could not be used.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// No inputs.
    #[error("roost merge: no input stores given")]
    NoInputs,
    /// Inputs from different plans.
    #[error("{file} was made by another plan than {first} (plan hash {found} vs {expected}): only shards of one plan can be merged")]
    OtherPlan {
        /// The odd input.
        file: String,
        /// The first input.
        first: String,
        /// Its plan hash.
        found: String,
        /// The first input's plan hash.
        expected: String,
    },
    /// The same run with different values in two stores.
    #[error("run {run_id} differs between {file} and the stores merged before it: refusing to merge inconsistent results")]
    Conflict {
        /// The run.
        run_id: u64,
        /// The input where it differs.
        file: String,
    },
}

fn sql(path: &Path) -> impl Fn(rusqlite::Error) -> StoreError + '_ {
    move |cause| StoreError::Sqlite {
        path: path.display().to_string(),
        cause,
    }
}

/// Merges `inputs` into `out` (created if absent), comparing the plan
/// hashes the stores carry.
pub fn merge(out: &Path, inputs: &[PathBuf]) -> Result<MergeReport, MergeError> {
    merge_with(out, inputs, &|info: &SweepInfo| info.plan_hash.clone())
}

/// As [`merge`], with `plan_hash` giving the hash each store's plan has
/// today (from its `plan_toml`), so that shards written before and after a
/// change of the hash's definition merge; the output carries today's hash.
pub fn merge_with(
    out: &Path,
    inputs: &[PathBuf],
    plan_hash: &dyn Fn(&SweepInfo) -> String,
) -> Result<MergeReport, MergeError> {
    let first = inputs.first().ok_or(MergeError::NoInputs)?;
    let mut info = crate::read_sweep_info(first)?;
    info.plan_hash = plan_hash(&info);
    // The rows are copied by SQL: check every input's values first, so
    // that a corrupt shard is refused by name instead of copied.
    for p in inputs {
        crate::read_runs(p)?;
        crate::read_cells(p)?;
    }
    for p in &inputs[1..] {
        let other = plan_hash(&crate::read_sweep_info(p)?);
        if other != info.plan_hash {
            return Err(MergeError::OtherPlan {
                file: p.display().to_string(),
                first: first.display().to_string(),
                found: other,
                expected: info.plan_hash,
            });
        }
    }
    // An existing output of the same plan, with the hash of an older roost,
    // is migrated to today's.
    let legacy = crate::read_sweep_info(out)
        .ok()
        .filter(|o| plan_hash(o) == info.plan_hash)
        .map(|o| o.plan_hash);
    let mut db = Store::open_or_create_migrating(out, &info, &[], legacy.as_deref())?;
    let e = sql(out);
    let mut added = 0u64;
    let mut duplicated = 0u64;
    for p in inputs {
        let conn = &mut db.conn;
        conn.execute("ATTACH DATABASE ?1 AS src", [p.display().to_string()])
            .map_err(&e)?;
        let result = (|| -> Result<(u64, u64), MergeError> {
            let tx = conn.transaction().map_err(&e)?;
            tx.execute(
                "INSERT OR IGNORE INTO main.cells SELECT * FROM src.cells",
                [],
            )
            .map_err(&e)?;
            let dup: i64 = tx
                .query_row(
                    "SELECT count(*) FROM src.runs WHERE run_id IN (SELECT run_id FROM main.runs)",
                    [],
                    |r| r.get(0),
                )
                .map_err(&e)?;
            // Identical but for timing: every column of the record that is
            // not timing and that both stores have, and the series.
            let main_columns = crate::schema::runs_columns_in(&tx, "main", out)?;
            let src_columns = crate::schema::runs_columns_in(&tx, "src", out)?;
            let differs: Vec<String> = crate::record::RUN_COLUMNS
                .iter()
                .filter(|c| {
                    !c.timing
                        && main_columns.iter().any(|m| m == c.name)
                        && src_columns.iter().any(|m| m == c.name)
                })
                .map(|c| format!("s.{0} IS NOT m.{0}", c.name))
                .chain(std::iter::once("ss.counts IS NOT ms.counts".to_string()))
                .collect();
            let conflict: Option<i64> = tx
                .query_row(
                    &format!(
                        "SELECT s.run_id FROM src.runs s JOIN main.runs m USING (run_id)
                         LEFT JOIN src.series ss ON ss.run_id = s.run_id
                         LEFT JOIN main.series ms ON ms.run_id = s.run_id
                         WHERE {} LIMIT 1",
                        differs.join(" OR ")
                    ),
                    [],
                    |r| r.get(0),
                )
                .map(Some)
                .or_else(|err| match err {
                    rusqlite::Error::QueryReturnedNoRows => Ok(None),
                    other => Err(other),
                })
                .map_err(&e)?;
            if let Some(run_id) = conflict {
                return Err(MergeError::Conflict {
                    run_id: run_id as u64,
                    file: p.display().to_string(),
                });
            }
            // By name, from the record: a version-1 input has
            // `site_colours` for `site_kinds` and no winner nor kinds (copied
            // NULL, then filled in); an input made before a metric existed
            // gives NULL for it.
            let src_columns = crate::schema::runs_columns_in(&tx, "src", out)?;
            let v1 = src_columns.iter().any(|c| c == "site_colours");
            let select: Vec<String> = crate::record::RUN_COLUMNS
                .iter()
                .map(|c| {
                    [Some(c.name), c.v1_name]
                        .into_iter()
                        .flatten()
                        .find(|n| src_columns.iter().any(|s| s == n))
                        .map_or_else(|| "NULL".to_string(), str::to_string)
                })
                .collect();
            let n = tx
                .execute(
                    &format!(
                        "INSERT INTO main.runs({}) SELECT {} FROM src.runs WHERE run_id NOT IN (SELECT run_id FROM main.runs)",
                        crate::record::column_list(),
                        select.join(", ")
                    ),
                    [],
                )
                .map_err(&e)?;
            if v1 {
                crate::schema::backfill(&tx, out)?;
            }
            tx.execute(
                "INSERT INTO main.series SELECT * FROM src.series WHERE run_id NOT IN (SELECT run_id FROM main.series)",
                [],
            )
            .map_err(&e)?;
            tx.commit().map_err(&e)?;
            Ok((n as u64, dup as u64))
        })();
        conn.execute("DETACH DATABASE src", []).map_err(&e)?;
        let (n, dup) = result?;
        added += n;
        duplicated += dup;
    }
    let present = db.run_ids()?;
    let missing = (0..info.total_runs)
        .filter(|i| !present.contains(i))
        .collect();
    Ok(MergeReport {
        inputs: inputs.len(),
        total_runs: info.total_runs,
        added,
        duplicated,
        missing,
    })
}

impl roost_core::Classify for MergeError {
    fn class(&self) -> roost_core::ErrorClass {
        match self {
            MergeError::Store(e) => roost_core::Classify::class(e),
            MergeError::NoInputs | MergeError::OtherPlan { .. } | MergeError::Conflict { .. } => {
                roost_core::ErrorClass::Input
            }
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            MergeError::Store(e) => roost_core::Classify::io_error(e),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{read_runs, CellRow, RunRow, SweepInfo};
    use roost_core::metrics::Series;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("roost-merge-unit-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn info(hash: &str) -> SweepInfo {
        SweepInfo {
            plan_toml: "# test plan".into(),
            plan_hash: hash.into(),
            roost_version: "test".into(),
            git_commit: None,
            master_seed: 1,
            total_runs: 6,
            created_at: "2026-01-01T00:00:00Z".into(),
            command: "merge unit test".into(),
        }
    }

    fn row(run_id: u64, black: u32) -> RunRow {
        RunRow {
            run_id,
            cell: "base".into(),
            arena: Some("I".into()),
            robots: 20,
            informed: 0.0,
            informed_count: 0,
            profile: "paper".into(),
            replicate: run_id as u32,
            seed: 100 + run_id,
            ticks: 100,
            sample_every: 100,
            params: serde_json::json!({}),
            phi_b: f64::from(black) / 20.0,
            phi_w: 0.0,
            first_tick_over_90: None,
            final_counts: vec![black, 0],
            site_kinds: vec!["black".into(), "white".into()],
            kinds: crate::default_kind_stats(&[black, 0], &["black".into(), "white".into()], 20).0,
            winner: crate::default_kind_stats(&[black, 0], &["black".into(), "white".into()], 20).1,
            wall_seconds: run_id as f64,
            metrics: Vec::new(),
        }
    }

    /// A store of plan `hash` holding the runs `ids` (run i has i robots on black).
    fn shard(path: &Path, hash: &str, ids: &[u64]) {
        let params = serde_json::json!({});
        let cell = CellRow {
            cell: "base",
            index: 0,
            arena: Some("I"),
            robots: 20,
            informed: 0.0,
            informed_count: 0,
            profile: "paper",
            replicates: 6,
            params: &params,
            scenario_toml: "version = 1\n".into(),
        };
        let mut s = Store::open_or_create(path, &info(hash), &[cell]).unwrap();
        for &i in ids {
            let mut series = Series::new(2);
            series.push(100, &[i as u32, 0]);
            s.insert_run(&row(i, i as u32), &format!("base;rep={i}"), &series)
                .unwrap();
        }
    }

    #[test]
    fn shards_merge_into_every_run_once_with_duplicates_and_gaps_reported() {
        let d = scratch("ok");
        let (a, b, out) = (d.join("a.sqlite"), d.join("b.sqlite"), d.join("out.sqlite"));
        shard(&a, "h", &[0, 2, 4]);
        shard(&b, "h", &[1, 2, 3]);
        let r = merge(&out, &[a.clone(), b.clone()]).unwrap();
        assert_eq!(
            (r.inputs, r.total_runs, r.added, r.duplicated),
            (2, 6, 5, 1)
        );
        assert_eq!(r.missing, [5]);
        let ids: Vec<u64> = read_runs(&out).unwrap().iter().map(|r| r.run_id).collect();
        assert_eq!(ids, [0, 1, 2, 3, 4]);
        // Merging again adds nothing and still finds run 5 missing.
        let again = merge(&out, &[a, b]).unwrap();
        assert_eq!((again.added, again.missing.clone()), (0, vec![5]));
    }

    #[test]
    fn other_plans_and_conflicting_runs_are_refused() {
        let d = scratch("bad");
        let (a, b, c, out) = (
            d.join("a.sqlite"),
            d.join("b.sqlite"),
            d.join("c.sqlite"),
            d.join("out.sqlite"),
        );
        shard(&a, "h", &[0, 1]);
        shard(&b, "other", &[2]);
        let e = merge(&out, &[a.clone(), b]).unwrap_err();
        assert!(matches!(e, MergeError::OtherPlan { .. }), "{e}");
        // The same run id with another result.
        let params = serde_json::json!({});
        let cell = CellRow {
            cell: "base",
            index: 0,
            arena: Some("I"),
            robots: 20,
            informed: 0.0,
            informed_count: 0,
            profile: "paper",
            replicates: 6,
            params: &params,
            scenario_toml: "version = 1\n".into(),
        };
        let mut s = Store::open_or_create(&c, &info("h"), &[cell]).unwrap();
        let mut series = Series::new(2);
        series.push(100, &[7, 0]);
        s.insert_run(&row(1, 7), "base;rep=1", &series).unwrap();
        drop(s);
        let e = merge(&out, &[a, c]).unwrap_err();
        assert!(matches!(e, MergeError::Conflict { run_id: 1, .. }), "{e}");
        assert!(matches!(merge(&out, &[]), Err(MergeError::NoInputs)));
    }
}
