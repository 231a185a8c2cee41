//! A comparison's runs as a Slurm job array: one task per run, each task the
//! `babble run` command line that writes the run folder `babble compare`
//! would have written, into the same place. Slurm schedules them; babble
//! writes the script, submits it with `sbatch`, follows it with `squeue` and
//! then reads the run folders as it reads runs it finished itself.
//!
//! The output folder must be on a file system the cluster's nodes share
//! (the usual home or scratch), and `babble` and the assets must be at the
//! same path there.
//!
//! What a task asks of the cluster comes from the flags, else from the
//! `[slurm]` table of `--slurm-config FILE` (a file kept per cluster), else
//! from the defaults below.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Deserialize;

const DEFAULT_TIME: &str = "04:00:00";
const DEFAULT_MEM: &str = "2G";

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
    /// A TOML file whose `[slurm]` table gives what the flags below give
    /// (partition, time, mem, cpus_per_task, account, qos), and more: `sbatch`,
    /// further sbatch options, and `setup`, shell lines each task runs first
    /// (`module load …`). A flag wins over the file.
    #[arg(long, value_name = "FILE")]
    pub slurm_config: Option<PathBuf>,
    /// The partition the tasks run in (default: the cluster's).
    #[arg(long, value_name = "NAME")]
    pub partition: Option<String>,
    /// Time limit of each task, as sbatch takes it (HH:MM:SS, or D-HH:MM:SS)
    /// [default: 04:00:00].
    #[arg(long, value_name = "TIME")]
    pub time: Option<String>,
    /// Memory of each task, as sbatch takes it [default: 2G].
    #[arg(long, value_name = "MEM")]
    pub mem: Option<String>,
    /// CPUs of each task (a run uses one, and a second during evaluations)
    /// [default: 1].
    #[arg(long, value_name = "N")]
    pub cpus_per_task: Option<u32>,
    /// The account the tasks are charged to (default: yours).
    #[arg(long, value_name = "NAME")]
    pub account: Option<String>,
    /// The quality of service of the tasks (default: the cluster's).
    #[arg(long, value_name = "NAME")]
    pub qos: Option<String>,
}

/// The `[slurm]` table of a `--slurm-config` file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmSection {
    pub partition: Option<String>,
    pub time: Option<String>,
    pub mem: Option<String>,
    pub cpus_per_task: Option<u32>,
    pub account: Option<String>,
    pub qos: Option<String>,
    /// Further sbatch options, each as `--name=value`.
    #[serde(default)]
    pub sbatch: Vec<String>,
    /// Shell lines each task runs before its `babble run`.
    #[serde(default)]
    pub setup: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SlurmFile {
    slurm: SlurmSection,
}

/// What every task of an array asks for: the flags over the file over the
/// defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub partition: Option<String>,
    pub time: String,
    pub mem: String,
    pub cpus_per_task: u32,
    pub account: Option<String>,
    pub qos: Option<String>,
    pub sbatch: Vec<String>,
    pub setup: Vec<String>,
}

impl SlurmArgs {
    pub fn enabled(&self) -> bool {
        self.slurm || self.slurm_dry_run
    }

    /// The settings of the tasks: reads `--slurm-config` if given.
    pub fn settings(&self) -> Result<Settings> {
        let file = match &self.slurm_config {
            Some(path) => {
                let text = std::fs::read_to_string(path).with_context(|| format!("reading the Slurm config {}", path.display()))?;
                parse_section(&text).with_context(|| format!("in the Slurm config {}", path.display()))?
            }
            None => SlurmSection::default(),
        };
        Ok(self.over(file))
    }

    fn over(&self, file: SlurmSection) -> Settings {
        Settings {
            partition: self.partition.clone().or(file.partition),
            time: self.time.clone().or(file.time).unwrap_or_else(|| DEFAULT_TIME.into()),
            mem: self.mem.clone().or(file.mem).unwrap_or_else(|| DEFAULT_MEM.into()),
            cpus_per_task: self.cpus_per_task.or(file.cpus_per_task).unwrap_or(1),
            account: self.account.clone().or(file.account),
            qos: self.qos.clone().or(file.qos),
            sbatch: file.sbatch,
            setup: file.setup,
        }
    }
}

/// The `[slurm]` table of a config file's text.
fn parse_section(text: &str) -> Result<SlurmSection> {
    let file: SlurmFile = toml::from_str(text)?;
    let s = file.slurm;
    if s.cpus_per_task == Some(0) {
        bail!("cpus_per_task must be at least 1");
    }
    if let Some(bad) = s.sbatch.iter().find(|o| !o.starts_with("--") || o.contains('\n')) {
        bail!("sbatch options are written as `--name=value`, one per string: {bad:?}");
    }
    if let Some(bad) = s.setup.iter().find(|l| l.contains('\n')) {
        bail!("setup holds one shell line per string: {bad:?}");
    }
    Ok(s)
}

/// One task: the arguments of `babble` that write its run folder.
pub struct Task {
    pub args: Vec<String>,
}

/// What happened to a job array.
pub enum Submitted {
    /// Written, not submitted (`--slurm-dry-run`): the script to give sbatch.
    DryRun(PathBuf),
    /// Submitted and ended (every task, whatever became of it): its job id.
    Ended { job: String },
}

/// Writes `name`'s job array into `dir` (the comparison's output folder) and,
/// unless it is a dry run, submits it and waits until no task is left in
/// the queue.
pub fn run_array(name: &str, dir: &Path, tasks: &[Task], slurm: &SlurmArgs) -> Result<Submitted> {
    let settings = slurm.settings()?;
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
    std::fs::write(&script, array_script(name, tasks.len(), &logs, &tasks_file, &settings))?;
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
    Ok(Submitted::Ended { job })
}

/// The sbatch script of an array of `n` tasks, task `i` running line `i + 1`
/// of `tasks_file`.
fn array_script(name: &str, n: usize, logs: &Path, tasks_file: &Path, s: &Settings) -> String {
    let mut out = String::from("#!/bin/bash\n");
    let mut option = |o: String| {
        let _ = writeln!(out, "#SBATCH {o}");
    };
    option(format!("--job-name=babble-{name}"));
    option(format!("--array=0-{}", n.saturating_sub(1)));
    option(format!("--output={}/task-%a.log", logs.display()));
    option(format!("--cpus-per-task={}", s.cpus_per_task));
    option(format!("--mem={}", s.mem));
    option(format!("--time={}", s.time));
    for (flag, value) in [("partition", &s.partition), ("account", &s.account), ("qos", &s.qos)] {
        if let Some(v) = value {
            option(format!("--{flag}={v}"));
        }
    }
    for o in &s.sbatch {
        option(o.clone());
    }
    out.push_str("# One babble run per task: line SLURM_ARRAY_TASK_ID + 1 of tasks.txt.\nset -euo pipefail\n");
    out.push_str("echo \"babble task SLURM_JOB_ID=$SLURM_JOB_ID SLURM_ARRAY_TASK_ID=$SLURM_ARRAY_TASK_ID on $(hostname)\"\n");
    for line in &s.setup {
        let _ = writeln!(out, "{line}");
    }
    let _ = write!(out, "line=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" {})\necho \"$line\"\neval \"$line\"\n", quote(&tasks_file.to_string_lossy()));
    out
}

/// Why tasks of an ended array failed: Slurm's accounting (`sacct`) where
/// the cluster keeps it, else each task's own log.
pub struct Failures {
    dir: PathBuf,
    /// Task index → "STATE" or "STATE, exit N", from sacct.
    states: Option<BTreeMap<usize, String>>,
}

impl Failures {
    /// Asks sacct about `job` once; a cluster without accounting answers
    /// with an error, and the logs are read instead.
    pub fn of(job: &str, dir: &Path) -> Failures {
        let states = Command::new("sacct")
            .args(["-X", "-n", "-P", "-j", job, "-o", "JobID,State,ExitCode"])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| parse_sacct(&String::from_utf8_lossy(&o.stdout)))
            .filter(|m| !m.is_empty());
        Failures { dir: dir.to_owned(), states }
    }

    /// Task `i`'s failure in a line: its state and exit code if accounted,
    /// then what its log says last.
    pub fn why(&self, i: usize) -> String {
        let log = log_of(&self.dir, i);
        let said = std::fs::read_to_string(&log).map(|t| last_word(&t)).unwrap_or_else(|_| "no log".into());
        match self.states.as_ref().and_then(|m| m.get(&i)) {
            Some(state) => format!("{state}: {said} (log: {})", log.display()),
            None => format!("{said} (log: {})", log.display()),
        }
    }
}

/// `sacct -X -n -P -o JobID,State,ExitCode` lines (`123_4|FAILED|3:0`) as
/// task index → state. Pending ranges (`123_[5-9]`) are left out: they
/// did not run.
fn parse_sacct(text: &str) -> BTreeMap<usize, String> {
    let mut states = BTreeMap::new();
    for line in text.lines() {
        let mut cols = line.split('|');
        let (Some(id), Some(state), exit) = (cols.next(), cols.next(), cols.next()) else { continue };
        let Some(Ok(task)) = id.rsplit_once('_').map(|(_, t)| t.trim().parse::<usize>()) else { continue };
        let code = exit.and_then(|e| e.split(':').next()).unwrap_or("0").trim();
        let state = state.trim();
        let text = if code == "0" { state.to_owned() } else { format!("{state}, exit {code}") };
        states.insert(task, text);
    }
    states
}

/// What a task's log says of its end: slurmstepd's `*** … ***` line (a time
/// limit, a cancellation) if there is one, else its last line.
fn last_word(log: &str) -> String {
    let line = log
        .lines()
        .find_map(|l| l.find("***").map(|at| l[at..].trim()))
        .or_else(|| log.lines().rev().map(str::trim).find(|l| !l.is_empty()))
        .unwrap_or("an empty log");
    let mut line = line.to_owned();
    if line.len() > 200 {
        let cut = (0..=200).rev().find(|&i| line.is_char_boundary(i)).unwrap_or(0);
        line.truncate(cut);
        line.push('…');
    }
    line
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
    use super::*;

    #[test]
    fn words_are_quoted_for_the_shell_only_where_needed() {
        assert_eq!(quote("arm15-sagg-riac"), "arm15-sagg-riac");
        assert_eq!(quote("evaluation.every=1000"), "evaluation.every=1000");
        assert_eq!(quote("arm15-{strategy}"), "'arm15-{strategy}'");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote(""), "''");
        assert_eq!(quote("a b"), "'a b'");
    }

    #[test]
    fn flags_win_over_the_file_and_the_file_over_the_defaults() {
        let file = parse_section(
            "[slurm]\npartition = \"short\"\ntime = \"01:00:00\"\naccount = \"lab\"\nsbatch = [\"--constraint=avx2\"]\nsetup = [\"module load rust\"]\n",
        )
        .unwrap();
        let flags = SlurmArgs { time: Some("00:30:00".into()), ..SlurmArgs::default() };
        let s = flags.over(file);
        assert_eq!(s.partition.as_deref(), Some("short"));
        assert_eq!(s.time, "00:30:00");
        assert_eq!(s.mem, DEFAULT_MEM);
        assert_eq!(s.cpus_per_task, 1);
        assert_eq!(s.account.as_deref(), Some("lab"));
        let script = array_script("arm", 3, Path::new("/l"), Path::new("/t.txt"), &s);
        for line in [
            "#SBATCH --array=0-2",
            "#SBATCH --time=00:30:00",
            "#SBATCH --partition=short",
            "#SBATCH --account=lab",
            "#SBATCH --constraint=avx2",
            "module load rust",
        ] {
            assert!(script.lines().any(|l| l == line), "{line} not in\n{script}");
        }
        assert!(script.find("module load rust") < script.find("eval"), "setup runs before the task");
        assert!(!script.contains("--qos"));
    }

    #[test]
    fn a_bad_config_says_what_is_wrong() {
        let unknown = parse_section("[slurm]\npartion = \"short\"\n").unwrap_err();
        assert!(format!("{unknown:#}").contains("partion"), "{unknown:#}");
        assert!(parse_section("[slurm]\nsbatch = [\"constraint=avx2\"]\n").is_err());
        assert!(parse_section("[slurm]\ncpus_per_task = 0\n").is_err());
        assert!(parse_section("[slurm]\nsetup = [\"a\\nb\"]\n").is_err());
        assert!(parse_section("partition = \"short\"\n").is_err(), "the table is [slurm]");
    }

    #[test]
    fn sacct_states_are_read_per_task() {
        let states = parse_sacct("812_0|COMPLETED|0:0\n812_1|FAILED|3:0\n812_2|TIMEOUT|0:15\n812_3|CANCELLED by 1000|0:0\n812_[4-9]|PENDING|0:0\n");
        assert_eq!(states.get(&0).map(String::as_str), Some("COMPLETED"));
        assert_eq!(states.get(&1).map(String::as_str), Some("FAILED, exit 3"));
        assert_eq!(states.get(&2).map(String::as_str), Some("TIMEOUT"));
        assert_eq!(states.get(&3).map(String::as_str), Some("CANCELLED by 1000"));
        assert_eq!(states.len(), 4);
    }

    #[test]
    fn a_log_says_why_a_task_ended() {
        let timeout = "babble task SLURM_JOB_ID=1 SLURM_ARRAY_TASK_ID=2 on vm\nslurmstepd-vm: error: *** JOB 1 ON vm CANCELLED AT 2026-12-21T02:09:54 DUE TO TIME LIMIT ***\n";
        assert_eq!(last_word(timeout), "*** JOB 1 ON vm CANCELLED AT 2026-12-21T02:09:54 DUE TO TIME LIMIT ***");
        assert_eq!(last_word("babble task …\nError: creating run folder: Not a directory\n\n"), "Error: creating run folder: Not a directory");
        assert_eq!(last_word(""), "an empty log");
        assert!(last_word(&"é".repeat(300)).ends_with('…'));
    }
}
