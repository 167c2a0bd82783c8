#include "cluster/slurm_job.h"

#include <fmt/format.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <ostream>

#include "core/diagnostics.h"
#include "core/output_file.h"

extern char** environ;

namespace fs = std::filesystem;

namespace glint {

std::string shellQuote(const std::string& text) {
  std::string q = "'";
  for (char c : text) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string shellCommand(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& w : words) {  // piece by piece: GCC 12's false -Wrestrict (bug 105329) on "" + …
    if (!out.empty()) out += ' ';
    out += shellQuote(w);
  }
  return out;
}

std::string glintExecutable() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw RenderError("cannot find the running glint's path (/proc/self/exe): " + ec.message());
  // The launcher (app/launcher.cpp) gives the nodes' processes huge pages, as it gave this one.
  const fs::path launcher = self.parent_path() / "glint";
  return fs::exists(launcher, ec) ? launcher.string() : self.string();
}

std::string arraySpec(const std::vector<int>& tasks) {
  bool contiguous = !tasks.empty();
  for (size_t i = 1; i < tasks.size(); ++i) contiguous = contiguous && tasks[i] == tasks[i - 1] + 1;
  if (contiguous) return tasks.size() == 1 ? std::to_string(tasks[0]) : fmt::format("{}-{}", tasks.front(), tasks.back());
  std::string out;
  for (int t : tasks) {
    if (!out.empty()) out += ',';
    out += std::to_string(t);
  }
  return out;
}

void writeBatchScript(const BatchScript& s, const SlurmSettings& settings) {
  std::error_code ec;
  fs::create_directories(s.logDir, ec);
  if (ec) throw RenderError(fmt::format("cannot create the log folder {}: {}", s.logDir, ec.message()));
  std::string text = "#!/bin/bash\n# Written by glint (" + s.jobName + "); submitted with sbatch. Edit freely: glint does not read it back.\n";
  text += "#SBATCH --job-name=" + s.jobName + "\n";
  text += "#SBATCH --output=" + (fs::path(s.logDir) / (s.jobName + (s.retry ? "-%A_%a.log" : "-%j.log"))).string() + "\n";
  text += settings.threads > 0 ? fmt::format("#SBATCH --cpus-per-task={}\n", settings.threads) : "#SBATCH --exclusive\n";
  if (!settings.partition.empty()) text += "#SBATCH --partition=" + settings.partition + "\n";
  // A requeued run appends to its task's log: the failed attempt's messages stay readable.
  if (s.retry) text += "#SBATCH --requeue\n#SBATCH --open-mode=append\n";
  text += "set -u\n" + s.body + "\nstatus=$?\n";
  if (s.retry && settings.retries > 0)
    text += fmt::format(
        "# Bounded retries: a run that failed for another reason than bad input (exit 2) is requeued until\n"
        "# the task has run {} times; then it stays failed and the dependent job does not start.\n"
        "if [ \"$status\" -ne 0 ] && [ \"$status\" -ne 2 ] && [ \"${{SLURM_RESTART_COUNT:-0}}\" -lt {} ]; then\n"
        "  echo \"glint: task ${{SLURM_ARRAY_TASK_ID:-}} failed with exit $status; requeued (restart ${{SLURM_RESTART_COUNT:-0}} of {})\" >&2\n"
        "  scontrol requeue \"${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}\"\n"
        "fi\n",
        settings.retries + 1, settings.retries, settings.retries);
  text += "exit \"$status\"\n";
  writeTextFile(s.path, text);
  fs::permissions(s.path, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add, ec);
}

namespace {

// sbatch --parsable prints "JOBID" or "JOBID;CLUSTER".
std::string submit(const std::vector<std::string>& argv) {
  std::string output, errors;
  const int status = runProgram(argv, output, errors);
  const std::string id = output.substr(0, output.find_first_of(";\n"));
  if (status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw RenderError(fmt::format("{} failed (exit {}): {}", shellCommand(argv), status, printable(errors.empty() ? output : errors)));
  return id;
}

}  // namespace

SubmittedJobs submitArrayThen(const std::string& arrayScript, const std::string& spec, const std::string& afterScript, const SlurmSettings& settings,
                              std::ostream& out) {
  const std::vector<std::string> first{"sbatch", "--parsable", "--array=" + spec, arrayScript};
  auto second = [&](const std::string& id) { return std::vector<std::string>{"sbatch", "--parsable", "--dependency=afterok:" + id, afterScript}; };
  if (settings.dryRun) {
    out << "array=$(" << shellCommand(first) << ") && array=${array%%;*} &&\n"
        << "sbatch --parsable --dependency=afterok:\"$array\" " << shellQuote(afterScript) << "\n";
    return {};
  }
  SubmittedJobs jobs;
  jobs.arrayJob = submit(first);
  jobs.afterJob = submit(second(jobs.arrayJob));
  return jobs;
}

int runProgram(const std::vector<std::string>& argv, std::string& output, std::string& errors) {
  int outPipe[2], errPipe[2];
  if (pipe(outPipe) != 0) throw RenderError("cannot run " + argv[0] + ": pipe failed");
  if (pipe(errPipe) != 0) {
    close(outPipe[0]);
    close(outPipe[1]);
    throw RenderError("cannot run " + argv[0] + ": pipe failed");
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, outPipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, errPipe[1], 2);
  posix_spawn_file_actions_addclose(&actions, outPipe[0]);
  posix_spawn_file_actions_addclose(&actions, errPipe[0]);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(outPipe[1]);
  close(errPipe[1]);
  if (rc != 0) {
    close(outPipe[0]);
    close(errPipe[0]);
    throw RenderError(fmt::format("cannot run {}: {} (is Slurm installed and on the PATH?)", argv[0], std::strerror(rc)));
  }
  // Both pipes drained together, so that neither fills while the other is read.
  pollfd fds[2] = {{outPipe[0], POLLIN, 0}, {errPipe[0], POLLIN, 0}};
  std::string* sinks[2] = {&output, &errors};
  for (int open = 2; open > 0;) {
    if (poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = read(fds[k].fd, buf, sizeof buf);
      if (n > 0) {
        sinks[k]->append(buf, size_t(n));
      } else if (n == 0 || errno != EINTR) {
        close(fds[k].fd);
        fds[k].fd = -1;
        --open;
      }
    }
  }
  for (pollfd& f : fds)
    if (f.fd >= 0) close(f.fd);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace glint
