//! A comparison's runs as a Slurm job array: one task per run, each task the
//! `babble run` command line that writes the run folder `babble compare`
//! would have written, into the same place. Slurm schedules them; babble
//! writes the script, submits it with `sbatch`, follows it with `squeue` and
//! then reads the run folders as it reads runs it finished itself.
//!
//! The output folder must be on a file system the cluster's nodes share
//! (the usual home or scratch), and `babble` and the assets must be at the
//! same path there.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;

/// How runs are sent to Slurm.
#[derive(Debug, Clone, Default, Args)]
pub struct SlurmArgs {
    /// Run the runs as Slurm job arrays (`sbatch --array`, one task per run)
    /// and wait for them, instead of on this machine's cores.
    #[arg(long)]
    pub slurm: bool,
    /// Write the job scripts and say how to submit them; submit nothing.
    #[arg(long)]
    pub slurm_dry_run: bool,
    /// The partition the tasks run in (default: the cluster's).
    #[arg(long, value_name = "NAME")]
    pub partition: Option<String>,
    /// Time limit of each task, as sbatch takes it (HH:MM:SS, or D-HH:MM:SS).
    #[arg(long, value_name = "TIME", default_value = "04:00:00")]
    pub time: String,
    /// Memory of each task, as sbatch takes it.
    #[arg(long, value_name = "MEM", default_value = "2G")]
    pub mem: String,
    /// CPUs of each task (a run uses one, and a second during evaluations).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub cpus_per_task: u32,
}

impl SlurmArgs {
    pub fn enabled(&self) -> bool {
        self.slurm || self.slurm_dry_run
    }
}

/// One task: the arguments of `babble` that write its run folder.
pub struct Task {
    pub args: Vec<String>,
}

/// What happened to a job array.
pub enum Submitted {
    /// Written, not submitted (`--slurm-dry-run`): the script to give sbatch.
    DryRun(PathBuf),
    /// Submitted and ended (every task, whatever became of it).
    Ended,
}

/// Writes `name`'s job array into `dir` (the comparison's output folder) and,
/// unless it is a dry run, submits it and waits until no task is left in
/// the queue.
pub fn run_array(name: &str, dir: &Path, tasks: &[Task], slurm: &SlurmArgs) -> Result<Submitted> {
    let root = std::path::absolute(dir.join("slurm"))?;
    let logs = root.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    let bin = std::env::current_exe().context("the path of babble itself")?;
    let mut list = String::new();
    for t in tasks {
        let mut line = quote(&bin.to_string_lossy());
        for a in &t.args {
            line.push(' ');
            line.push_str(&quote(a));
        }
        let _ = writeln!(list, "{line}");
    }
    let tasks_file = root.join("tasks.txt");
    std::fs::write(&tasks_file, list)?;
    let script = root.join("array.sh");
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(s, "#SBATCH --job-name=babble-{name}");
    let _ = writeln!(s, "#SBATCH --array=0-{}", tasks.len().saturating_sub(1));
    let _ = writeln!(s, "#SBATCH --output={}/task-%a.log", logs.display());
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", slurm.cpus_per_task);
    let _ = writeln!(s, "#SBATCH --mem={}", slurm.mem);
    let _ = writeln!(s, "#SBATCH --time={}", slurm.time);
    if let Some(p) = &slurm.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
    let _ = write!(
        s,
        "# One babble run per task: line SLURM_ARRAY_TASK_ID + 1 of tasks.txt.\nset -euo pipefail\necho \"babble task SLURM_JOB_ID=$SLURM_JOB_ID SLURM_ARRAY_TASK_ID=$SLURM_ARRAY_TASK_ID on $(hostname)\"\nline=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" {})\necho \"$line\"\neval \"$line\"\n",
        quote(&tasks_file.to_string_lossy())
    );
    std::fs::write(&script, s)?;
    if slurm.slurm_dry_run {
        eprintln!("  {} tasks: sbatch {}", tasks.len(), script.display());
        return Ok(Submitted::DryRun(script));
    }
    let out = Command::new("sbatch").arg("--parsable").arg(&script).output().context("running sbatch (is Slurm installed here?)")?;
    if !out.status.success() {
        bail!("sbatch {} failed: {}", script.display(), String::from_utf8_lossy(&out.stderr).trim());
    }
    let job = String::from_utf8_lossy(&out.stdout).trim().split(';').next().unwrap_or_default().to_owned();
    eprintln!("  submitted job array {job}: {} tasks, logs in {}", tasks.len(), logs.display());
    let mut last = usize::MAX;
    loop {
        let q = Command::new("squeue").args(["-h", "-r", "-j", &job, "-o", "%t"]).output().context("running squeue")?;
        let states = String::from_utf8_lossy(&q.stdout);
        let left = states.lines().filter(|l| !l.trim().is_empty()).count();
        // squeue forgets a job soon after it ends; an error then means "gone".
        if left == 0 {
            break;
        }
        if left != last {
            let running = states.lines().filter(|l| l.trim() == "R").count();
            eprintln!("  job {job}: {} of {} tasks done, {running} running", tasks.len() - left.min(tasks.len()), tasks.len());
            last = left;
        }
        std::thread::sleep(Duration::from_secs(2));
    }
    Ok(Submitted::Ended)
}

/// `s` as one word of a POSIX shell command line.
pub fn quote(s: &str) -> String {
    if !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_./=,:+@%".contains(&b)) {
        return s.to_owned();
    }
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The log of task `i` of the array written into `dir`.
pub fn log_of(dir: &Path, i: usize) -> PathBuf {
    dir.join("slurm").join("logs").join(format!("task-{i}.log"))
}

#[cfg(test)]
mod tests {
    use super::quote;

    #[test]
    fn words_are_quoted_for_the_shell_only_where_needed() {
        assert_eq!(quote("arm15-sagg-riac"), "arm15-sagg-riac");
        assert_eq!(quote("evaluation.every=1000"), "evaluation.every=1000");
        assert_eq!(quote("arm15-{strategy}"), "'arm15-{strategy}'");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote(""), "''");
        assert_eq!(quote("a b"), "'a b'");
    }
}
