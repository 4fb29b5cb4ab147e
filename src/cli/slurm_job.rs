//! Slurm job scripts for work that shards (`emns sweep slurm`, `emns workspace slurm`): a
//! job-array `sbatch` script whose tasks each run one shard (the command reads its shard
//! from `SLURM_ARRAY_TASK_ID/MIN/COUNT`), a merge job submitted with
//! `--dependency=afterok:<array>` so it runs only once every task succeeded, and
//! `submit.sh` that submits both. Paths in the scripts are absolute and shell-quoted.

use super::CliError;
use std::path::{Path, PathBuf};

/// The job options both commands take.
#[derive(clap::Args, Debug, Clone)]
pub struct JobArgs {
    /// Array tasks (shards).
    #[arg(long, default_value_t = 16)]
    pub tasks: usize,
    /// Wall-time limit of each task (Slurm's --time).
    #[arg(long, default_value = "01:00:00")]
    pub time: String,
    /// Partition (Slurm's --partition; default: the cluster's default).
    #[arg(long)]
    pub partition: Option<String>,
    /// CPUs per task (each task uses that many cores).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Memory per CPU (Slurm's --mem-per-cpu, e.g. 1G; default: the cluster's default).
    #[arg(long)]
    pub mem_per_cpu: Option<String>,
    /// The emns binary the jobs run (default: this one).
    #[arg(long)]
    pub emns: Option<PathBuf>,
}

/// What the scripts run.
pub struct JobSpec {
    /// Job name (`emns-…`).
    pub name: String,
    /// One line for the script's header comment (what the array computes).
    pub what: String,
    /// File name of the array script (`sweep.sbatch`, `workspace.sbatch`).
    pub array_file: &'static str,
    /// The task's command after `exec`, shell-quoted (its shard comes from the environment).
    pub task_cmd: String,
    /// The merge job's command after `exec`, shell-quoted.
    pub merge_cmd: String,
}

/// Quote `s` for a POSIX shell (bare when it is made of safe characters only).
pub fn sh(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-=:+,@".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// `p` made absolute (the jobs run in Slurm's working directory, not ours).
pub fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

impl JobArgs {
    /// Check the options; the number of tasks, at most `items` (no empty shards).
    pub fn tasks_for(&self, items: usize) -> Result<usize, CliError> {
        if self.tasks == 0 || self.tasks > 100_000 {
            return Err(CliError::input(format!(
                "--tasks {}: between 1 and 100000",
                self.tasks
            )));
        }
        if self.cpus_per_task == 0 {
            return Err(CliError::input("--cpus-per-task: at least 1"));
        }
        Ok(self.tasks.min(items.max(1)))
    }

    /// The emns binary the scripts call, as a shell word.
    pub fn emns_word(&self) -> Result<String, CliError> {
        let p = match &self.emns {
            Some(p) => absolute(p),
            None => std::env::current_exe()
                .map_err(|e| CliError::input(format!("--emns: cannot find this binary: {e}")))?,
        };
        Ok(sh(&p.display().to_string()))
    }
}

/// Write `out/<array_file>`, `out/merge.sbatch` and `out/submit.sh` (logs go to
/// `out/slurm/`) for `tasks` array tasks.
pub fn write_scripts(
    out: &Path,
    job: &JobArgs,
    spec: &JobSpec,
    tasks: usize,
) -> Result<(), CliError> {
    let logs = out.join("slurm");
    std::fs::create_dir_all(&logs)
        .map_err(|e| CliError::input(format!("{}: cannot create: {e}", logs.display())))?;
    let partition = job
        .partition
        .as_ref()
        .map(|p| format!("#SBATCH --partition={p}\n"))
        .unwrap_or_default();
    let name = &spec.name;
    let array = format!(
        "#!/bin/bash\n\
         # {name}: {} in {tasks} array tasks (written by emns)\n\
         #SBATCH --job-name={name}\n\
         #SBATCH --array=0-{}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={}\n\
         {}\
         #SBATCH --time={}\n\
         {partition}\
         #SBATCH --output={}/task-%a.out\n\
         set -euo pipefail\n\
         export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-1}}\"\n\
         # the shard comes from SLURM_ARRAY_TASK_ID/MIN/COUNT; work already done is skipped\n\
         exec {}\n",
        spec.what,
        tasks - 1,
        job.cpus_per_task,
        job.mem_per_cpu
            .as_ref()
            .map(|m| format!("#SBATCH --mem-per-cpu={m}\n"))
            .unwrap_or_default(),
        job.time,
        logs.display(),
        spec.task_cmd,
    );
    let merge = format!(
        "#!/bin/bash\n\
         # {name}: merge what the array's tasks wrote\n\
         #SBATCH --job-name={name}-merge\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --time=00:30:00\n\
         {partition}\
         #SBATCH --output={}/merge.out\n\
         set -euo pipefail\n\
         exec {}\n",
        logs.display(),
        spec.merge_cmd,
    );
    let submit = format!(
        "#!/bin/bash\n\
         # submit the array, then the merge job once every task succeeded (afterok)\n\
         set -euo pipefail\n\
         cd {}\n\
         array=$(sbatch --parsable {})\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" merge.sbatch)\n\
         echo \"array job $array ({tasks} tasks), merge job ${{merge%%;*}}\"\n",
        sh(&out.display().to_string()),
        spec.array_file,
    );
    for (f, text) in [
        (spec.array_file, &array),
        ("merge.sbatch", &merge),
        ("submit.sh", &submit),
    ] {
        let p = out.join(f);
        std::fs::write(&p, text)
            .map_err(|e| CliError::input(format!("{}: cannot write: {e}", p.display())))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_words_are_quoted_only_when_needed() {
        assert_eq!(sh("/a/b-c_d.toml"), "/a/b-c_d.toml");
        assert_eq!(sh("a b"), "'a b'");
        assert_eq!(sh("it's"), "'it'\\''s'");
        assert_eq!(sh(""), "''");
    }
}
