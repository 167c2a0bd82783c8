// Slurm through its own command-line tools: Glint writes batch scripts and submits them with
// sbatch; it has no scheduler of its own. A job here is an array of tasks (one per sweep part or
// frame tile) and one job that runs after every task succeeded (afterok): the collect or merge.
//
// Every task script retries a bounded number of times: a task that fails for any reason but bad
// input (exit 2, which a retry would repeat) requeues itself with `scontrol requeue` while
// SLURM_RESTART_COUNT is below the limit; after that it stays failed, the dependent job never
// starts, and `glint compare --resume` (or a resubmission) runs only what is missing.
#pragma once
#include <iosfwd>
#include <string>
#include <vector>

namespace glint {

struct SlurmSettings {
  std::string partition;   // --partition (empty: the cluster's default)
  int threads = 0;         // each task's --cpus-per-task; 0: --exclusive (a whole node per task)
  int retries = 2;         // requeues after a failed run
  bool dryRun = false;     // write the scripts and print the sbatch lines; submit nothing
};

// One batch script: the lines of shell that run the task (already quoted), wrapped with #SBATCH
// options, the log file pattern and, for array tasks, the bounded retry.
struct BatchScript {
  std::string path;     // the script file, written atomically
  std::string jobName;  // glint-compare, glint-collect, glint-render, glint-merge
  std::string logDir;   // logs go to LOGDIR/JOBNAME-<job>_<task>.log
  std::string body;     // shell lines; in an array task $SLURM_ARRAY_TASK_ID is the task
  bool retry = true;    // requeue a failed run (settings.retries times)
};
void writeBatchScript(const BatchScript& script, const SlurmSettings& settings);

// What was (or, with dryRun, would be) submitted: the array's job id and the dependent job's.
struct SubmittedJobs {
  std::string arrayJob, afterJob;
};
// Submits `arrayScript` as the tasks `arraySpec` ("0-6", "2,5") and `afterScript` to run after
// all of them succeeded. With settings.dryRun, prints the two sbatch lines to `out` as shell that
// submits them (the second names the first's id) and returns no ids. Throws RenderError with
// sbatch's own message when a submission fails.
SubmittedJobs submitArrayThen(const std::string& arrayScript, const std::string& arraySpec, const std::string& afterScript,
                              const SlurmSettings& settings, std::ostream& out);

// The array spec of the given task numbers: "0-6" when contiguous, else "2,5,9".
std::string arraySpec(const std::vector<int>& tasks);

// `text` as one word of POSIX shell: single-quoted, a single quote written as '\''.
std::string shellQuote(const std::string& text);
// Words quoted and joined by spaces.
std::string shellCommand(const std::vector<std::string>& words);
// The absolute path of the `glint` command that started this program: the launcher beside the
// running program (/proc/self/exe), or the program itself when it was run directly (no launcher
// there). What the scripts run on every node.
std::string glintExecutable();

// Runs `argv` (no shell), waits, and returns its exit status (128 + signal when killed);
// `output` receives its standard output and `errors` its standard error.
int runProgram(const std::vector<std::string>& argv, std::string& output, std::string& errors);

}  // namespace glint
