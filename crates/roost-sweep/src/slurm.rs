//! Slurm job arrays: one array task per shard. [`write_job`] writes, into
//! one folder, the canonical plan (`plan.toml`, so that the job does not
//! depend on presets or paths of the submitting shell), the sbatch script
//! (`sweep.sbatch`) and a `logs/` folder. Task `i` runs
//! `roost sweep --plan plan.toml --shard i/K --store shard-i.sqlite`;
//! because a sweep resumes, a failed or cancelled task is fixed by
//! resubmitting the script, or only its ids (`sbatch --array=3,7
//! sweep.sbatch`); `roost merge` then joins the shard stores.
//!
//! Nothing reaches the script unchecked ([`SlurmJob::check`]): the
//! partition must be Slurm names (`[A-Za-z0-9._-]+`, comma-separated), the
//! time limit one of Slurm's formats, the counts at least 1 and the shards
//! at most the plan's runs; paths may not hold what an `#SBATCH` line
//! cannot (control characters, `"`, `\`, `#`). Values on `#SBATCH` lines
//! are double-quoted where needed and words of the shell lines are
//! single-quoted, so no option can add a line or a command to the script.

use std::path::{Path, PathBuf};

use roost_input::plan::Plan;

/// What goes into the job script.
#[derive(Clone, Debug)]
pub struct SlurmJob {
    /// Folder for the plan, script, shard stores and logs (absolute).
    pub dir: PathBuf,
    /// Number of shards = array tasks.
    pub shards: u32,
    /// The roost binary the tasks run (absolute; must be reachable from
    /// the compute nodes).
    pub roost: PathBuf,
    /// CPUs per task (the sweep's `--jobs`).
    pub cpus_per_task: u32,
    /// `--partition`, if any.
    pub partition: Option<String>,
    /// `--time` limit per task, if any (Slurm syntax, e.g. `02:00:00`).
    pub time: Option<String>,
    /// `--job-name`; characters outside `[A-Za-z0-9._-]` are written as
    /// `-` (see [`job_name`]).
    pub job_name: String,
}

/// `name` as a Slurm job name: characters outside `[A-Za-z0-9._-]`
/// replaced by `-`, at most 64 of them, `roost-sweep` if nothing is left.
pub fn job_name(name: &str) -> String {
    let n: String = name
        .chars()
        .take(64)
        .map(|c| if is_name_char(c) { c } else { '-' })
        .collect();
    if n.is_empty() {
        "roost-sweep".into()
    } else {
        n
    }
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || "._-".contains(c)
}

/// Whether `t` is a Slurm time limit: `minutes`, `minutes:seconds`,
/// `hours:minutes:seconds`, `days-hours`, `days-hours:minutes`,
/// `days-hours:minutes:seconds` (each field digits; seconds and minutes
/// after the first field below 60, hours after days below 24), or
/// `UNLIMITED` / `INFINITE`.
pub fn is_slurm_time(t: &str) -> bool {
    if t.eq_ignore_ascii_case("unlimited") || t.eq_ignore_ascii_case("infinite") {
        return true;
    }
    let field = |f: &str| (1..=9).contains(&f.len()) && f.bytes().all(|b| b.is_ascii_digit());
    let value = |f: &str| f.parse::<u64>().unwrap_or(u64::MAX);
    let (days, rest) = match t.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, t),
    };
    let parts: Vec<&str> = rest.split(':').collect();
    if !parts.iter().all(|p| field(p)) || days.is_some_and(|d| !field(d)) {
        return false;
    }
    match (days, parts.len()) {
        // minutes | minutes:seconds | hours:minutes:seconds
        (None, 1) => true,
        (None, 2) => value(parts[1]) < 60,
        (None, 3) => value(parts[1]) < 60 && value(parts[2]) < 60,
        // days-hours | days-hours:minutes | days-hours:minutes:seconds
        (Some(_), n @ 1..=3) => value(parts[0]) < 24 && parts[1..n].iter().all(|p| value(p) < 60),
        _ => false,
    }
}

/// Whether `p` is one Slurm partition name or a comma-separated list.
fn is_partition_list(p: &str) -> bool {
    !p.is_empty()
        && p.len() <= 256
        && p.split(',')
            .all(|n| !n.is_empty() && n.chars().all(is_name_char))
}

/// A path as an `#SBATCH` value may hold it: no control characters, and
/// none of `"`, `\`, `#`, which sbatch's parser gives a meaning even in
/// quotes (in older versions).
fn sbatch_safe(p: &str) -> bool {
    !p.chars()
        .any(|c| c.is_control() || matches!(c, '"' | '\\' | '#'))
}

/// `v` as one `#SBATCH` value: as is when plain, else in double quotes
/// (checked by [`sbatch_safe`] to need no escapes inside them).
fn sbatch_value(v: &str) -> String {
    if v.bytes()
        .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,%".contains(&b))
    {
        v.to_string()
    } else {
        format!("\"{v}\"")
    }
}

/// Files written for a job.
#[derive(Clone, Debug)]
pub struct SlurmFiles {
    /// The sbatch script.
    pub script: PathBuf,
    /// The plan it runs.
    pub plan: PathBuf,
    /// Shard store `i` is `dir/shard-<i>.sqlite`.
    pub dir: PathBuf,
    /// The merge command to run after the job.
    pub merge_command: String,
}

/// Why writing or submitting failed.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// A file refused by the output guard, or an operating-system failure
    /// while writing it.
    #[error(transparent)]
    Output(#[from] roost_io::IoError),
    /// `--shards 0`.
    #[error("--shards {0}: expected at least 1")]
    Shards(u32),
    /// More shards than runs: some array tasks would have nothing to do.
    #[error("--shards {shards}: expected at most {runs}, the number of runs in the plan")]
    TooManyShards {
        /// Shards asked for.
        shards: u32,
        /// Runs in the plan.
        runs: u64,
    },
    /// An option that cannot go into the script as given.
    #[error("{flag} {value:?}: expected {expected}")]
    Invalid {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: String,
        /// What it accepts.
        expected: &'static str,
    },
    /// A file could not be written.
    #[error("cannot write {path}: {cause}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// sbatch could not run or refused the job.
    #[error("sbatch {script}: {message}")]
    Submit {
        /// The script.
        script: String,
        /// What went wrong (sbatch's stderr).
        message: String,
    },
}

/// Quotes `s` for a POSIX shell.
fn sh(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,".contains(&b))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

impl SlurmJob {
    /// Checks every option against Slurm's syntax and the plan's `runs`;
    /// the error names the flag.
    pub fn check(&self, runs: u64) -> Result<(), SlurmError> {
        if self.shards == 0 {
            return Err(SlurmError::Shards(0));
        }
        if u64::from(self.shards) > runs {
            return Err(SlurmError::TooManyShards {
                shards: self.shards,
                runs,
            });
        }
        let invalid = |flag, value: &str, expected| {
            Err(SlurmError::Invalid {
                flag,
                value: value.to_string(),
                expected,
            })
        };
        if self.cpus_per_task == 0 {
            return invalid("--cpus-per-task", "0", "at least 1 CPU per task");
        }
        if let Some(p) = &self.partition {
            if !is_partition_list(p) {
                return invalid(
                    "--partition",
                    p,
                    "a Slurm partition name of letters, digits, '.', '_' and '-' (or several, comma-separated)",
                );
            }
        }
        if let Some(t) = &self.time {
            if !is_slurm_time(t) {
                return invalid(
                    "--time",
                    t,
                    "a Slurm time limit: minutes, minutes:seconds, hours:minutes:seconds, days-hours, days-hours:minutes or days-hours:minutes:seconds (e.g. 90, 02:00:00, 1-12)",
                );
            }
        }
        let dir = self.dir.display().to_string();
        if !sbatch_safe(&dir) {
            return invalid(
                "--store-dir",
                &dir,
                "a folder path without control characters, '\"', '\\' or '#' (an #SBATCH line cannot hold them)",
            );
        }
        let roost = self.roost.display().to_string();
        if roost.chars().any(char::is_control) {
            return invalid(
                "the roost binary",
                &roost,
                "a path without control characters",
            );
        }
        if job_name(&self.job_name) != self.job_name {
            return invalid(
                "--job-name",
                &self.job_name,
                "letters, digits, '.', '_' and '-' (at most 64)",
            );
        }
        Ok(())
    }

    /// The sbatch script text (of a job that passed [`SlurmJob::check`]).
    pub fn script(&self) -> String {
        let dir = self.dir.display().to_string();
        let roost = sh(&self.roost.display().to_string());
        let k = self.shards;
        let mut s = String::new();
        s.push_str("#!/bin/bash\n");
        s.push_str(&format!("#SBATCH --job-name={}\n", self.job_name));
        s.push_str(&format!("#SBATCH --array=0-{}\n", k - 1));
        s.push_str("#SBATCH --ntasks=1\n");
        s.push_str(&format!("#SBATCH --cpus-per-task={}\n", self.cpus_per_task));
        // `%` is a replacement symbol in Slurm file names: `%%` is one.
        s.push_str(&format!(
            "#SBATCH --output={}\n",
            sbatch_value(&format!("{}/logs/shard-%a.log", dir.replace('%', "%%")))
        ));
        s.push_str("#SBATCH --open-mode=append\n");
        if let Some(p) = &self.partition {
            s.push_str(&format!("#SBATCH --partition={}\n", sbatch_value(p)));
        }
        if let Some(t) = &self.time {
            s.push_str(&format!("#SBATCH --time={}\n", sbatch_value(t)));
        }
        s.push_str(&format!(
            "# Written by `roost slurm`: one array task per shard of {k}; task i runs\n\
             # the runs with id = i (mod {k}) into shard-i.sqlite beside this script.\n\
             # A sweep resumes, so a failed task is rerun by resubmitting this script\n\
             # or just its ids: sbatch --array=3,7 {d}/sweep.sbatch\n\
             # Then merge: {roost} merge --out {d}/roost.sqlite {d}/shard-*.sqlite\n",
            d = sh(&dir)
        ));
        s.push_str("set -euo pipefail\n");
        s.push_str(
            ": \"${SLURM_ARRAY_TASK_ID:?run this script with sbatch (it is a job array)}\"\n",
        );
        s.push_str(&format!(
            "echo \"roost shard $SLURM_ARRAY_TASK_ID/{k} on $(hostname) from $(date -u +%FT%TZ)\"\n"
        ));
        s.push_str(&format!(
            "exec {roost} sweep --plan {d}/plan.toml --shard \"$SLURM_ARRAY_TASK_ID/{k}\" \\\n  \
             --store {d}/shard-\"$SLURM_ARRAY_TASK_ID\".sqlite --jobs \"${{SLURM_CPUS_PER_TASK:-{c}}}\"\n",
            d = sh(&dir),
            c = self.cpus_per_task
        ));
        s
    }
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SlurmError + '_ {
    move |cause| SlurmError::Io {
        path: path.display().to_string(),
        cause,
    }
}

/// Writes `plan.toml`, `sweep.sbatch` and `logs/` into `job.dir`.
pub fn write_job(plan: &Plan, job: &SlurmJob) -> Result<SlurmFiles, SlurmError> {
    job.check(plan.total_runs())?;
    let logs = job.dir.join("logs");
    roost_io::check_folder(&job.dir)?;
    roost_io::check_folder(&logs)?;
    std::fs::create_dir_all(&logs).map_err(io(&logs))?;
    let plan_path = job.dir.join("plan.toml");
    roost_io::write(&plan_path, plan.to_toml())?;
    let script = job.dir.join("sweep.sbatch");
    roost_io::write(&script, job.script())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755))
            .map_err(io(&script))?;
    }
    Ok(SlurmFiles {
        merge_command: format!(
            "{} merge --out {} {}/shard-*.sqlite",
            sh(&job.roost.display().to_string()),
            sh(&job.dir.join("roost.sqlite").display().to_string()),
            sh(&job.dir.display().to_string())
        ),
        script,
        plan: plan_path,
        dir: job.dir.clone(),
    })
}

/// Submits `script` with `sbatch --parsable` (plus `--wait` if asked) and
/// returns the job id.
pub fn submit(script: &Path, wait: bool) -> Result<String, SlurmError> {
    let mut cmd = std::process::Command::new("sbatch");
    cmd.arg("--parsable");
    if wait {
        cmd.arg("--wait");
    }
    cmd.arg(script);
    let fail = |message: String| SlurmError::Submit {
        script: script.display().to_string(),
        message,
    };
    let out = cmd
        .output()
        .map_err(|e| fail(format!("cannot run sbatch: {e}")))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    // --parsable prints "jobid[;cluster]" on the first line.
    let id = stdout
        .lines()
        .next()
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_string();
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr).trim().to_string();
        return Err(fail(if id.is_empty() {
            err
        } else {
            format!(
                "job {id} finished with a failed task ({}): {err}",
                out.status
            )
        }));
    }
    if id.is_empty() {
        return Err(fail("sbatch printed no job id".into()));
    }
    Ok(id)
}

impl roost_core::Classify for SlurmError {
    fn class(&self) -> roost_core::ErrorClass {
        use roost_core::ErrorClass;
        match self {
            SlurmError::Io { cause, .. } => roost_core::Classify::class(cause),
            SlurmError::Submit { .. } => ErrorClass::Runtime,
            SlurmError::Output(e) => roost_core::Classify::class(e),
            _ => ErrorClass::Input,
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            SlurmError::Io { cause, .. } => roost_core::Classify::io_error(cause),
            SlurmError::Output(e) => roost_core::Classify::io_error(e),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn script_is_an_array_over_shards() {
        let job = SlurmJob {
            dir: "/data/sweep".into(),
            shards: 4,
            roost: "/opt/roost".into(),
            cpus_per_task: 2,
            partition: None,
            time: None,
            job_name: "roost".into(),
        };
        let s = job.script();
        assert!(s.contains("#SBATCH --array=0-3\n"), "{s}");
        assert!(s.contains("--shard \"$SLURM_ARRAY_TASK_ID/4\""), "{s}");
        assert!(
            s.contains("/data/sweep/shard-\"$SLURM_ARRAY_TASK_ID\".sqlite"),
            "{s}"
        );
        assert!(
            s.contains("#SBATCH --output=/data/sweep/logs/shard-%a.log"),
            "{s}"
        );
    }

    #[test]
    fn time_limits_follow_slurm_formats() {
        for ok in [
            "0",
            "90",
            "90:30",
            "02:00:00",
            "100:00:00",
            "1-12",
            "1-12:30",
            "7-00:00:00",
            "UNLIMITED",
            "infinite",
        ] {
            assert!(is_slurm_time(ok), "{ok}");
        }
        for bad in [
            "",
            "banana",
            "1:60",
            "1:2:60",
            "1:60:00",
            "1-24",
            "1-1:60",
            "1-",
            "-1",
            "1--2",
            "1:2:3:4",
            "1-1:1:1:1",
            " 90",
            "90\n",
            "1.5",
            "+1",
            "1234567890",
        ] {
            assert!(!is_slurm_time(bad), "{bad:?}");
        }
    }

    #[test]
    fn every_option_is_checked_and_quoted() {
        let job = |f: &dyn Fn(&mut SlurmJob)| {
            let mut j = SlurmJob {
                dir: "/data/sweep".into(),
                shards: 4,
                roost: "/opt/roost".into(),
                cpus_per_task: 2,
                partition: Some("gpu,long.q".into()),
                time: Some("1-12:00".into()),
                job_name: "roost-x".into(),
            };
            f(&mut j);
            j.check(60).map(|()| j.script())
        };
        let s = job(&|_| {}).unwrap();
        assert!(s.contains("#SBATCH --partition=gpu,long.q\n#"), "{s}");
        let e = |f: &dyn Fn(&mut SlurmJob)| job(f).unwrap_err().to_string();
        assert!(e(&|j| j.partition = Some("gpu\necho x".into()))
            .starts_with("--partition \"gpu\\necho x\""));
        assert!(e(&|j| j.partition = Some("".into())).starts_with("--partition"));
        assert!(e(&|j| j.partition = Some("a,,b".into())).starts_with("--partition"));
        assert!(e(&|j| j.time = Some("banana".into())).starts_with("--time \"banana\""));
        assert!(e(&|j| j.cpus_per_task = 0).starts_with("--cpus-per-task"));
        assert_eq!(
            e(&|j| j.shards = 61),
            "--shards 61: expected at most 60, the number of runs in the plan"
        );
        assert_eq!(e(&|j| j.shards = 0), "--shards 0: expected at least 1");
        for dir in ["/a\nb", "/a\"b", "/a\\b", "/a#b", "/a\rb"] {
            assert!(
                e(&|j| j.dir = dir.into()).starts_with("--store-dir"),
                "{dir:?}"
            );
        }
        assert!(e(&|j| j.job_name = "a b".into()).starts_with("--job-name"));
        assert_eq!(job_name("a\nb c;d"), "a-b-c-d");
        assert_eq!(job_name(""), "roost-sweep");
        // Quoted where needed: spaces in #SBATCH values, single quotes in
        // shell words, % doubled in file-name patterns.
        let s = job(&|j| j.dir = "/data/my sweep's %x".into()).unwrap();
        assert!(
            s.contains("#SBATCH --output=\"/data/my sweep's %%x/logs/shard-%a.log\"\n"),
            "{s}"
        );
        assert!(s.contains("'/data/my sweep'\\''s %x'/plan.toml"), "{s}");
    }
}
