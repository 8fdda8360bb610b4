//! `contourlab sweep ... --slurm DIR`: the sweep as a Slurm job array.
//!
//! Into DIR go two job scripts and a state file, and `sbatch` gets them:
//! - `shard.sh`, an array job of N tasks numbered 1 to N (`--array=1-N`): task K runs the same
//!   sweep with `--shard auto --shard-count N --json` and writes `DIR/shard-K.json` (its log
//!   `DIR/shard-K.log`); the file appears only when the shard is whole (written beside, then
//!   renamed);
//! - `merge.sh`, a job that depends on the array (`afterok`, cancelled by Slurm if a task
//!   fails: `--kill-on-invalid-dep=yes`) and runs `sweep merge` over the N files into
//!   `DIR/sweep.json` (log `DIR/merge.log`);
//! - `slurm.json`: the sweep's header, N, the binary, the tasks' arguments and every
//!   submission's job IDs.
//!
//! Running the same command again submits only the shards whose file is missing (and the
//! merge), follows jobs still in the queue instead of submitting twice, and refuses a DIR that
//! holds another sweep. `--wait` follows the jobs with `squeue` (and `sacct` for jobs that have
//! left the queue) and prints the merged report, or names each failed task with its Slurm state
//! and the end of its log.

use super::out;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use sim::sweep::{SweepHeader, SweepReport};
use std::collections::BTreeMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The default number of array tasks.
const DEFAULT_TASKS: u32 = 4;

/// How often `--wait` asks the queue, s.
const POLL_SECS: f64 = 1.0;

/// `--slurm DIR` and what goes with it.
#[derive(clap::Args)]
pub(crate) struct SlurmArgs {
    /// Run the sweep as a Slurm job array (docs/sweeps.md): write the job scripts into DIR and
    /// submit them with sbatch; each task writes DIR/shard-K.json, a merge job that depends on
    /// them writes DIR/sweep.json. The same command again submits only the missing shards.
    #[arg(long = "slurm", id = "slurm_dir", value_name = "DIR")]
    pub(crate) dir: Option<PathBuf>,
    /// Tasks in the array (default 4; at most one per run).
    #[arg(long, value_name = "N", requires = "slurm_dir",
          value_parser = clap::value_parser!(u32).range(1..=10_000))]
    array: Option<u32>,
    /// An option for sbatch, for both jobs (repeatable): `--sbatch-arg=--partition=batch
    /// --sbatch-arg=--time=30 --sbatch-arg=--cpus-per-task=8`.
    #[arg(
        long = "sbatch-arg",
        value_name = "ARG",
        requires = "slurm_dir",
        allow_hyphen_values = true
    )]
    sbatch_args: Vec<String>,
    /// Follow the jobs (squeue, sacct) with a progress bar and print the merged report.
    #[arg(long, requires = "slurm_dir")]
    wait: bool,
    /// The contourlab binary the tasks run (default: this one); it must be at this path on
    /// every node (a shared file system).
    #[arg(long, value_name = "PATH", requires = "slurm_dir")]
    slurm_bin: Option<PathBuf>,
}

impl SlurmArgs {
    /// Whether `--wait` was given.
    pub(crate) fn waits(&self) -> bool {
        self.wait
    }
}

/// One `sbatch` of the array (or of the merge alone) and its merge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Submission {
    /// The array job's ID (`None`: every shard was there, only the merge was submitted).
    array_job_id: Option<String>,
    /// The merge job's ID.
    merge_job_id: String,
    /// The shards submitted (1-based).
    shards: Vec<usize>,
}

/// `DIR/slurm.json`.
#[derive(Debug, Serialize, Deserialize)]
struct State {
    sweep: SweepHeader,
    array: usize,
    bin: PathBuf,
    workdir: PathBuf,
    task_args: Vec<String>,
    submissions: Vec<Submission>,
}

/// A Slurm job state that is final.
fn is_final(state: &str) -> bool {
    let s = state.split_whitespace().next().unwrap_or("");
    matches!(
        s,
        "COMPLETED"
            | "FAILED"
            | "CANCELLED"
            | "TIMEOUT"
            | "OUT_OF_MEMORY"
            | "NODE_FAIL"
            | "PREEMPTED"
            | "BOOT_FAIL"
            | "DEADLINE"
            | "REVOKED"
    )
}

fn run_tool(cmd: &mut Command, what: &str) -> Result<String> {
    let out = cmd.output().map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            anyhow::anyhow!(
                "{what} not found: --slurm needs Slurm's commands on PATH (Debian: apt-get \
                 install slurm-client) and a cluster (tools/slurm/local-cluster start makes one \
                 on this machine)"
            )
        } else {
            anyhow::anyhow!("{what}: cannot run it: {e}")
        }
    })?;
    if !out.status.success() {
        bail!(
            "{what} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// A word for `sh`, in single quotes.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The sweep's own arguments as this process got them, without what only the submitting
/// command uses (`--slurm` and its options, the output options, `--shard`).
fn task_args(raw: &[OsString]) -> Result<Vec<String>> {
    // Options dropped with their value, and flags dropped alone.
    const WITH_VALUE: [&str; 9] = [
        "--slurm",
        "--array",
        "--sbatch-arg",
        "--slurm-bin",
        "--csv",
        "--parquet",
        "--metric",
        "--shard",
        "--shard-count",
    ];
    const FLAGS: [&str; 2] = ["--wait", "--json"];
    let args: Vec<String> = raw
        .iter()
        .map(|a| {
            a.to_str().map(str::to_string).with_context(|| {
                format!("{a:?}: an argument that is not UTF-8 cannot go into a job script")
            })
        })
        .collect::<Result<_>>()?;
    let start = args
        .iter()
        .position(|a| a == "sweep")
        .context("--slurm: cannot find the sweep's arguments on the command line")?;
    let mut kept = Vec::new();
    let mut i = start + 1;
    while i < args.len() {
        let a = &args[i];
        let name = a.split_once('=').map_or(a.as_str(), |(n, _)| n);
        if WITH_VALUE.contains(&name) {
            i += if a.contains('=') { 1 } else { 2 };
            continue;
        }
        if FLAGS.contains(&a.as_str()) {
            i += 1;
            continue;
        }
        kept.push(a.clone());
        i += 1;
    }
    Ok(kept)
}

fn shard_file(dir: &Path, k: usize) -> PathBuf {
    dir.join(format!("shard-{k}.json"))
}

/// Whether `DIR/shard-K.json` is a whole shard K of this sweep.
fn shard_done(dir: &Path, k: usize, n: usize, header: &SweepHeader) -> bool {
    let Ok(text) = std::fs::read_to_string(shard_file(dir, k)) else {
        return false;
    };
    let Ok(r) = serde_json::from_str::<SweepReport>(&text) else {
        return false;
    };
    let shard = sim::sweep::Shard { k, n };
    let expected = (0..header.total_runs).filter(|i| shard.takes(*i)).count();
    r.sweep.shard == Some(shard)
        && r.runs.len() == expected
        && r.runs.iter().all(|run| shard.takes(run.index))
        && SweepHeader {
            shard: None,
            ..r.sweep
        } == *header
}

fn read_merged(dir: &Path, header: &SweepHeader) -> Option<SweepReport> {
    let text = std::fs::read_to_string(dir.join("sweep.json")).ok()?;
    let r: SweepReport = serde_json::from_str(&text).ok()?;
    (r.sweep == *header).then_some(r)
}

/// `1-3,5,8-9` for sbatch's `--array`.
fn ranges(ks: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < ks.len() {
        let mut j = i;
        while j + 1 < ks.len() && ks[j + 1] == ks[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            ks[i].to_string()
        } else {
            format!("{}-{}", ks[i], ks[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

fn write_script(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("{}: cannot make it executable", path.display()))?;
    }
    Ok(())
}

fn sbatch(args: &[String], script: &Path) -> Result<String> {
    let out = run_tool(
        Command::new("sbatch")
            .arg("--parsable")
            .args(args)
            .arg(script),
        "sbatch",
    )?;
    let id = out.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        bail!("sbatch printed no job ID (it printed {out:?})");
    }
    Ok(id)
}

/// The states of the jobs' tasks as the queue has them: `(job, task) -> state`, `task` the
/// array task's ID or `None` for a job of its own. Jobs that have left the queue are asked of
/// `sacct` (which needs Slurm's accounting).
fn job_states(sub: &Submission) -> (BTreeMap<(String, Option<usize>), String>, bool) {
    let ids: Vec<&str> = sub
        .array_job_id
        .iter()
        .map(String::as_str)
        .chain([sub.merge_job_id.as_str()])
        .collect();
    let ids = ids.join(",");
    let queue = run_tool(
        Command::new("squeue").args(["-h", "-r", "-t", "all", "-o", "%i|%T", "-j", &ids]),
        "squeue",
    );
    // squeue refuses job IDs it no longer knows ("Invalid job id"): read, and nothing there.
    let read = match &queue {
        Ok(_) => true,
        Err(e) => e.to_string().contains("Invalid job id"),
    };
    let mut states = queue.map(|t| parse_states(&t)).unwrap_or_default();
    let seen_merge = states.contains_key(&(sub.merge_job_id.clone(), None));
    let seen_tasks = sub.array_job_id.as_ref().is_none_or(|a| {
        sub.shards
            .iter()
            .all(|k| states.contains_key(&(a.clone(), Some(*k))))
    });
    if !(seen_merge && seen_tasks)
        && let Ok(text) = run_tool(
            Command::new("sacct").args(["-X", "-P", "-n", "-o", "JobID,State", "-j", &ids]),
            "sacct",
        )
    {
        for (k, v) in parse_states(&text) {
            states.entry(k).or_insert(v);
        }
    }
    (states, read)
}

/// `JOB[_TASK]|STATE` lines; pending ranges such as `12_[2-4]` are left out.
fn parse_states(text: &str) -> BTreeMap<(String, Option<usize>), String> {
    let mut states = BTreeMap::new();
    for line in text.lines() {
        let f: Vec<&str> = line.trim().split('|').collect();
        let [id, state] = f[..] else { continue };
        let (job, task) = match id.split_once('_') {
            Some((j, t)) => match t.parse::<usize>() {
                Ok(t) => (j.to_string(), Some(t)),
                Err(_) => continue,
            },
            None => (id.to_string(), None),
        };
        states.insert((job, task), state.to_string());
    }
    states
}

fn log_tail(path: &Path) -> String {
    match std::fs::read_to_string(path) {
        Ok(t) => {
            let lines: Vec<&str> = t.lines().filter(|l| !l.trim().is_empty()).collect();
            let from = lines.len().saturating_sub(3);
            if lines.is_empty() {
                "(empty)".into()
            } else {
                lines[from..].join(" | ")
            }
        }
        Err(_) => "(no log)".into(),
    }
}

/// Follows a submission until its merge job is over; an error names every task that failed.
fn follow(dir: &Path, sub: &Submission, n: usize) -> Result<()> {
    let bar = ProgressBar::new(sub.shards.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} shards  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let mut gone_polls = 0u32;
    loop {
        if contourlab::interrupted() {
            bar.abandon();
            bail!(
                "stopped following (Ctrl+C); the jobs go on: the same command with --wait \
                 follows them again"
            );
        }
        let (states, read) = job_states(sub);
        let task_state = |k: usize| -> Option<&String> {
            let a = sub.array_job_id.as_ref()?;
            states.get(&(a.clone(), Some(k)))
        };
        let over = sub
            .shards
            .iter()
            .filter(|k| {
                task_state(**k).is_some_and(|s| is_final(s)) || shard_file(dir, **k).exists()
            })
            .count();
        let running = sub
            .shards
            .iter()
            .filter(|k| task_state(**k).is_some_and(|s| s == "RUNNING"))
            .count();
        bar.set_position(over as u64);
        bar.set_message(format!("{running} running"));
        let merge = states.get(&(sub.merge_job_id.clone(), None));
        // Over when the merge is, and no task is still queued or running (a failed task
        // cancels the merge at once while the others go on).
        let tasks_active = states
            .iter()
            .any(|((j, t), s)| t.is_some() && Some(j) == sub.array_job_id.as_ref() && !is_final(s));
        let merge_over = merge.is_some_and(|s| is_final(s)) && !tasks_active;
        // A merge job the queue, read, no longer shows (it left the queue, and there is no
        // accounting to ask) is over once its file is there, or after a minute of polls.
        if merge.is_some() {
            gone_polls = 0;
        } else if read {
            gone_polls += 1;
        }
        if merge_over || dir.join("sweep.json").exists() || gone_polls > 60 {
            bar.finish_and_clear();
            if merge.is_some_and(|s| s.starts_with("COMPLETED")) || dir.join("sweep.json").exists()
            {
                return Ok(());
            }
            let mut failed = Vec::new();
            for &k in &sub.shards {
                if shard_file(dir, k).exists() {
                    continue;
                }
                let id = sub
                    .array_job_id
                    .as_ref()
                    .map_or_else(String::new, |a| format!("{a}_{k}"));
                let log = dir.join(format!("shard-{k}.log"));
                failed.push(format!(
                    "shard {k}/{n} (job {id}): {}; {} ends: {}",
                    task_state(k).map_or("not in the queue", String::as_str),
                    log.display(),
                    log_tail(&log)
                ));
            }
            if failed.is_empty() {
                let log = dir.join("merge.log");
                failed.push(format!(
                    "merge job {}: {}; {} ends: {}",
                    sub.merge_job_id,
                    merge.map_or("not in the queue", String::as_str),
                    log.display(),
                    log_tail(&log)
                ));
            }
            bail!(
                "the sweep did not finish:\n  {}\nthe same command again submits only the \
                 missing shards",
                failed.join("\n  ")
            );
        }
        std::thread::sleep(std::time::Duration::from_secs_f64(POLL_SECS));
    }
}

/// Writes and submits the sweep's array and merge jobs into `args.dir` (or follows or reports
/// what an earlier submission there did); `print` shows the merged report.
pub(crate) fn submit(
    args: &SlurmArgs,
    header: &SweepHeader,
    json: bool,
    print: impl Fn(&SweepReport) -> Result<()>,
) -> Result<()> {
    let dir = args.dir.as_ref().context("--slurm DIR")?;
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let dir = dir
        .canonicalize()
        .with_context(|| format!("{}: cannot resolve", dir.display()))?;
    let n = (args.array.unwrap_or(DEFAULT_TASKS) as usize).min(header.total_runs.max(1));
    let state_path = dir.join("slurm.json");
    let mut state = if state_path.exists() {
        let text = std::fs::read_to_string(&state_path)
            .with_context(|| format!("{}: cannot read", state_path.display()))?;
        let s: State = serde_json::from_str(&text).with_context(|| {
            format!(
                "{}: not a sweep's Slurm state (another tool's folder?)",
                state_path.display()
            )
        })?;
        if s.sweep != *header {
            bail!(
                "{}: holds another sweep (parameters, rig, seeds, duration, base set or \
                 workpiece differ): choose another --slurm DIR",
                dir.display()
            );
        }
        let raw: Vec<OsString> = std::env::args_os().collect();
        let now = task_args(&raw)?;
        if s.task_args != now {
            bail!(
                "{}: holds a sweep submitted with other arguments ({}): choose another --slurm \
                 DIR",
                dir.display(),
                s.task_args.join(" ")
            );
        }
        if s.array != n {
            bail!(
                "{}: holds this sweep cut into {} shards, not {n}: give --array {} (or another \
                 --slurm DIR)",
                dir.display(),
                s.array,
                s.array
            );
        }
        s
    } else {
        let bin = match &args.slurm_bin {
            Some(p) => p.clone(),
            None => std::env::current_exe().context("cannot find this program's path")?,
        };
        let bin = bin
            .canonicalize()
            .with_context(|| format!("--slurm-bin {}: not found", bin.display()))?;
        let raw: Vec<OsString> = std::env::args_os().collect();
        State {
            sweep: header.clone(),
            array: n,
            bin,
            workdir: std::env::current_dir().context("cannot read the working directory")?,
            task_args: task_args(&raw)?,
            submissions: Vec::new(),
        }
    };

    // Jobs of an earlier submission still in the queue: follow them, do not submit twice.
    if let Some(last) = state.submissions.last().cloned() {
        let (states, read) = job_states(&last);
        if !read && states.is_empty() {
            bail!(
                "{}: cannot read the queue (squeue) to see whether jobs {} of the last \
                 submission still run; not submitting again",
                dir.display(),
                last.array_job_id
                    .iter()
                    .chain([&last.merge_job_id])
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        let active: Vec<String> = states
            .iter()
            .filter(|(_, s)| !is_final(s))
            .map(|((j, t), s)| match t {
                Some(t) => format!("{j}_{t} {s}"),
                None => format!("{j} {s}"),
            })
            .collect();
        if !active.is_empty() {
            eprintln!(
                "{}: jobs of the last submission are still in the queue ({}); not submitting \
                 again",
                dir.display(),
                active.join(", ")
            );
            if !args.wait {
                return Ok(());
            }
            follow(&dir, &last, n)?;
            return print_merged(&dir, header, &print);
        }
    }

    let missing: Vec<usize> = (1..=n)
        .filter(|&k| !shard_done(&dir, k, n, header))
        .collect();
    if missing.is_empty() && read_merged(&dir, header).is_some() {
        eprintln!(
            "{}: all {n} shards and the merged report are there; nothing to submit",
            dir.display()
        );
        return print_merged(&dir, header, &print);
    }
    for &k in &missing {
        let f = shard_file(&dir, k);
        if f.exists() {
            let bad = dir.join(format!("shard-{k}.json.bad"));
            std::fs::rename(&f, &bad)
                .with_context(|| format!("{}: cannot move aside", f.display()))?;
            eprintln!(
                "{}: not a whole shard {k}/{n} of this sweep; moved to {} and submitted again",
                f.display(),
                bad.display()
            );
        }
    }
    let _ = std::fs::remove_file(dir.join("sweep.json"));

    let q = |p: &Path| sh_quote(&p.display().to_string());
    let task_words: Vec<String> = state.task_args.iter().map(|a| sh_quote(a)).collect();
    write_script(
        &dir.join("shard.sh"),
        &format!(
            "#!/bin/sh\n# Written by `contourlab sweep --slurm`: array task K (1 to {n}) runs \
             shard K of {n} of the sweep and writes shard-K.json here.\nset -e\nout={dir}/shard-\
             \"$SLURM_ARRAY_TASK_ID\".json\n{bin} sweep {args} --shard auto --shard-count {n} \
             --json > \"$out.$SLURM_JOB_ID.part\"\nmv \"$out.$SLURM_JOB_ID.part\" \"$out\"\n",
            dir = q(&dir),
            bin = q(&state.bin),
            args = task_words.join(" "),
        ),
    )?;
    let files: Vec<String> = (1..=n).map(|k| q(&shard_file(&dir, k))).collect();
    write_script(
        &dir.join("merge.sh"),
        &format!(
            "#!/bin/sh\n# Written by `contourlab sweep --slurm`: joins the {n} shards into \
             sweep.json here.\nset -e\n{bin} sweep merge {files} --json > {out}.part\nmv \
             {out}.part {out}\n",
            bin = q(&state.bin),
            files = files.join(" "),
            out = q(&dir.join("sweep.json")),
        ),
    )?;
    let common = |name: &str, log: &str| -> Vec<String> {
        let mut v = vec![
            format!("--job-name={name}"),
            format!("--output={}", dir.join(log).display()),
            format!("--chdir={}", state.workdir.display()),
        ];
        v.extend(args.sbatch_args.iter().cloned());
        v
    };
    let array_job_id = if missing.is_empty() {
        None
    } else {
        let mut a = common("contourlab-sweep", "shard-%a.log");
        a.push(format!("--array={}", ranges(&missing)));
        Some(sbatch(&a, &dir.join("shard.sh"))?)
    };
    let mut m = common("contourlab-merge", "merge.log");
    if let Some(id) = &array_job_id {
        m.push(format!("--dependency=afterok:{id}"));
        m.push("--kill-on-invalid-dep=yes".into());
    }
    let merge_job_id = match sbatch(&m, &dir.join("merge.sh")) {
        Ok(id) => id,
        Err(e) => {
            // Not left running unrecorded: the array goes too.
            if let Some(a) = &array_job_id {
                let _ = run_tool(Command::new("scancel").arg(a), "scancel");
            }
            bail!(
                "the merge job (merge.sh) could not be submitted, so array job {} was cancelled: \
                 {e}",
                array_job_id.as_deref().unwrap_or("-")
            );
        }
    };
    let sub = Submission {
        array_job_id,
        merge_job_id,
        shards: missing,
    };
    state.submissions.push(sub.clone());
    std::fs::write(&state_path, serde_json::to_string_pretty(&state)?)
        .with_context(|| format!("{}: cannot write", state_path.display()))?;
    let said = format!(
        "submitted {}merge job {} into {}",
        match &sub.array_job_id {
            Some(a) => format!(
                "array job {a} (shards {} of {n}, {} runs in all) and ",
                ranges(&sub.shards),
                header.total_runs
            ),
            None => String::new(),
        },
        sub.merge_job_id,
        dir.display()
    );
    if !args.wait {
        if json {
            out!(
                "{}",
                serde_json::json!({
                    "dir": dir,
                    "array_job_id": sub.array_job_id,
                    "merge_job_id": sub.merge_job_id,
                    "shards": sub.shards,
                    "array": n,
                })
            )?;
        } else {
            out!("{said}")?;
            out!(
                "follow: squeue -j {}; the report: {}",
                sub.merge_job_id,
                dir.join("sweep.json").display()
            )?;
        }
        return Ok(());
    }
    eprintln!("{said}");
    follow(&dir, &sub, n)?;
    print_merged(&dir, header, &print)
}

fn print_merged(
    dir: &Path,
    header: &SweepHeader,
    print: &impl Fn(&SweepReport) -> Result<()>,
) -> Result<()> {
    let path = dir.join("sweep.json");
    let report = read_merged(dir, header).with_context(|| {
        format!(
            "{}: missing or not this sweep's merged report",
            path.display()
        )
    })?;
    print(&report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tasks_get_the_sweeps_arguments_without_the_submitters() {
        let raw: Vec<OsString> = [
            "contourlab",
            "sweep",
            "--param",
            "velocity.k_v=5:20:4",
            "--slurm",
            "d",
            "--array=8",
            "--sbatch-arg",
            "--time=5",
            "--wait",
            "--json",
            "--csv=x.csv",
            "--seeds",
            "1-2",
            "--shard",
            "1/2",
        ]
        .iter()
        .map(OsString::from)
        .collect();
        assert_eq!(
            task_args(&raw).expect("args"),
            ["--param", "velocity.k_v=5:20:4", "--seeds", "1-2"]
        );
    }

    #[test]
    fn shard_lists_are_sbatch_ranges() {
        assert_eq!(ranges(&[1, 2, 3, 5, 8, 9]), "1-3,5,8-9");
        assert_eq!(ranges(&[4]), "4");
        assert_eq!(sh_quote("it's"), "'it'\\''s'");
    }
}
