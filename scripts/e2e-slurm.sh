#!/usr/bin/env bash
# End-to-end check of `roost slurm` on a real one-machine Slurm cluster: a
# small plan is submitted as a job array (3 shards), waited for, merged, and
# compared with the same plan run locally; any difference fails. Uses the
# binary built by `cargo test --profile ci` (builds it only if missing).
# Without slurm: a skip note and exit 0, unless CI is set (then an error).
set -euo pipefail
# Daemons live in /usr/sbin, which a non-login PATH may lack.
export PATH="$PATH:/usr/sbin:/sbin"
cd "$(dirname "$0")/.."
root=$(pwd)

if ! command -v slurmctld >/dev/null || ! command -v sbatch >/dev/null; then
  if [ -n "${CI:-}" ]; then
    echo "e2e-slurm: slurm is not installed but CI is set (run scripts/ci-install.sh as root)" >&2
    exit 1
  fi
  echo "e2e-slurm: skipped (slurm not installed; scripts/ci-install.sh installs it)"
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  if [ -n "${CI:-}" ]; then
    echo "e2e-slurm: must run as root under CI (it starts slurm daemons)" >&2
    exit 1
  fi
  echo "e2e-slurm: skipped (needs root to start the test cluster)"
  exit 0
fi

roost=$root/target/ci/roost
[ -x "$roost" ] || cargo build --profile ci -p roost
work=$(mktemp -d /tmp/roost-e2e-slurm.XXXXXX)
export SLURM_DIR=$work/cluster
export SLURM_CONF=$SLURM_DIR/slurm.conf
cleanup() {
  scripts/slurm-test-cluster.sh down || true
  if [ -z "${KEEP:-}" ]; then rm -rf "$work" || true; fi
}
trap cleanup EXIT
scripts/slurm-test-cluster.sh up

cat > "$work/plan.toml" <<'PLAN'
version = 1
name = "e2e-slurm"
master_seed = 2024
replicates = 3
[base]
robots = 20
ticks = 6000
[axes]
arena = ["I", "II"]
informed = [0.0, 0.3, 0.6]
PLAN

# Submit through roost itself (--submit --wait: sbatch --wait, which fails
# if any array task fails) and check that a job id comes back.
job=$("$roost" slurm --plan "$work/plan.toml" --shards 3 --store-dir "$work/job" --submit --wait)
case "$job" in
  ''|*[!0-9]*) echo "e2e-slurm: roost slurm printed no job id: '$job'" >&2; exit 1 ;;
esac
echo "e2e-slurm: job array $job finished"
for i in 0 1 2; do
  [ -s "$work/job/shard-$i.sqlite" ] || { echo "e2e-slurm: shard $i wrote no store" >&2; cat "$work/job/logs/"* >&2; exit 1; }
  [ -s "$work/job/logs/shard-$i.log" ] || { echo "e2e-slurm: shard $i wrote no log" >&2; exit 1; }
done
"$roost" merge --complete --out "$work/merged.sqlite" "$work"/job/shard-*.sqlite

# Resubmitting a task resumes it: nothing to do, same store.
sbatch --wait --quiet --array=1 "$work/job/sweep.sbatch" >/dev/null
grep -q "(0 now, 6 already there)" "$work/job/logs/shard-1.log" || {
  echo "e2e-slurm: resubmitted shard 1 did not resume" >&2; cat "$work/job/logs/shard-1.log" >&2; exit 1; }

"$roost" sweep --plan "$work/plan.toml" --store "$work/local.sqlite" --quiet

# Compare exports without the timing column (wall_seconds, last in runs).
for s in merged local; do
  "$roost" export --store "$work/$s.sqlite" --format csv --out "$work/$s.csv" 2>/dev/null
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "wall_seconds") w = i }
           { out = ""; for (i = 1; i <= NF; i++) if (i != w) out = out (out == "" ? "" : ",") $i; print out }' \
    "$work/$s.csv" > "$work/$s.runs.cmp"
done
if ! diff -u "$work/local.runs.cmp" "$work/merged.runs.cmp"; then
  echo "e2e-slurm: runs differ between the Slurm job array and the local sweep" >&2
  exit 1
fi
if ! cmp "$work/local.series.csv" "$work/merged.series.csv"; then
  echo "e2e-slurm: series differ between the Slurm job array and the local sweep" >&2
  exit 1
fi
rows=$(($(wc -l < "$work/local.csv") - 1))
[ "$rows" -eq 18 ] || { echo "e2e-slurm: expected 18 runs, got $rows" >&2; exit 1; }
echo "e2e-slurm: ok ($rows runs in 3 shards via Slurm job $job, identical to the local sweep)"
