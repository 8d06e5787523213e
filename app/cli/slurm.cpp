#include "app/cli/slurm.hpp"

#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <regex>
#include <sstream>
#include <thread>

#include "app/cli/process.hpp"
#include "core/util/io.hpp"

namespace fs = std::filesystem;

namespace ductile::cli {
namespace {

// a value that goes on an `#SBATCH` line: one printable line matching its format
void check_value(const std::string& what, const std::string& v, const std::regex& format, const char* expected) {
  if (!std::regex_match(v, format))
    throw InputError(what + " \"" + printable(v, 60) + "\" is not " + expected);
}

// sbatch's --time in seconds (minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS); -1: no limit
long long time_limit_seconds(const std::string& t) {
  if (t.empty() || t == "UNLIMITED" || t == "INFINITE") return -1;
  long long days = 0;
  std::string rest = t;
  const size_t dash = t.find('-');
  std::vector<long long> parts;
  if (dash != std::string::npos) {
    days = std::stoll(t.substr(0, dash));
    rest = t.substr(dash + 1);
  }
  std::istringstream in(rest);
  for (std::string p; std::getline(in, p, ':');) parts.push_back(std::stoll(p));
  if (dash != std::string::npos) {  // D-HH[:MM[:SS]]
    const long long h = parts[0], m = parts.size() > 1 ? parts[1] : 0, sec = parts.size() > 2 ? parts[2] : 0;
    return ((days * 24 + h) * 60 + m) * 60 + sec;
  }
  if (parts.size() == 1) return parts[0] * 60;                    // minutes
  if (parts.size() == 2) return parts[0] * 60 + parts[1];         // MM:SS
  return (parts[0] * 60 + parts[1]) * 60 + parts[2];              // HH:MM:SS
}

}  // namespace

std::string write_array_script(const std::string& experiment_dir, const std::vector<Trial>& trials,
                               const SlurmOptions& opt) {
  if (trials.empty()) throw InputError("--launcher slurm: no trials to submit");
  // #SBATCH lines are split at blanks and Slurm expands % in file names: the paths on them stay plain
  if (experiment_dir.find_first_of(" \t\n\r%'\"\\") != std::string::npos)
    throw InputError(printable(experiment_dir, 200) + ": the Slurm launcher needs a directory path without blanks, quotes, "
                     "backslashes or %");
  if (!opt.partition.empty())
    check_value("--partition", opt.partition, std::regex("[A-Za-z0-9_.,-]+"), "a partition name (or a list)");
  if (!opt.time.empty())
    check_value("--time", opt.time, std::regex("([0-9]+-)?[0-9]+(:[0-9]+){0,2}|[0-9]+-[0-9]+|UNLIMITED|INFINITE"),
                "a time limit of sbatch (minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS)");
  if (!opt.mem.empty())
    check_value("--mem", opt.mem, std::regex("[0-9]+[KMGT]?"), "a memory size of sbatch (e.g. 4G, 500M)");
  if (opt.cpus_per_task < 1 || opt.cpus_per_task > 4096)
    throw InputError("--cpus-per-task " + std::to_string(opt.cpus_per_task) + " is not within 1 .. 4096");
  if (opt.signal_lead < 1 || opt.signal_lead > 65535)
    throw InputError("--signal-lead " + std::to_string(opt.signal_lead) + " is not within 1 .. 65535 s");
  // a warning at or before the start would stop and requeue every task as soon as it starts
  long long limit = -1;
  try {
    limit = time_limit_seconds(opt.time);
  } catch (const std::exception&) {  // a field beyond a long long
    throw InputError("--time " + printable(opt.time, 60) + " is out of range");
  }
  if (limit >= 0 && opt.signal_lead >= limit)
    throw InputError("--signal-lead " + std::to_string(opt.signal_lead) + " s is not shorter than --time " + opt.time +
                     " (" + std::to_string(limit) + " s): each task would be told to stop as it starts");
  for (const auto& a : opt.sbatch_args)
    check_value("--sbatch", a, std::regex("--?[A-Za-z][A-Za-z0-9_-]*(=[^\\x00-\\x1f\\x7f]*)?"),
                "one sbatch option (--name or --name=value, on one line)");

  const std::string slurm_dir = experiment_dir + "/slurm";
  fs::create_directories(slurm_dir);
  std::string name = fs::path(experiment_dir).filename().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') c = '_';
  std::ostringstream s;
  s << "#!/bin/bash\n"
       "# ductile experiment " << experiment_dir << ": one Slurm array task per trial, written by\n"
       "# `ductile experiment --launcher slurm`.\n"
       "# Task i runs trial i below: train's progress goes to TRIAL.log, its exit status to TRIAL.status.\n"
       "# SIGUSR1 (sent " << opt.signal_lead << " s before the time limit) makes the trial save latest.safetensors at\n"
       "# a step boundary; the task then requeues itself and continues with `ductile train --resume`,\n"
       "# exactly. SIGTERM (preemption, `scontrol requeue`, `scancel`) saves it the same way; Slurm\n"
       "# then requeues the task or cancels it, as it was asked.\n"
       "#SBATCH --job-name=ductile-" << name << "\n"
       "#SBATCH --array=0-" << trials.size() - 1 << "\n"
       "#SBATCH --output=" << slurm_dir << "/task_%a.out\n"
       "#SBATCH --open-mode=append\n"
       "#SBATCH --requeue\n"
       "#SBATCH --signal=B:USR1@" << opt.signal_lead << "\n"
       "#SBATCH --cpus-per-task=" << opt.cpus_per_task << "\n";
  if (!opt.partition.empty()) s << "#SBATCH --partition=" << opt.partition << "\n";
  if (!opt.time.empty()) s << "#SBATCH --time=" << opt.time << "\n";
  if (!opt.mem.empty()) s << "#SBATCH --mem=" << opt.mem << "\n";
  for (const auto& a : opt.sbatch_args) s << "#SBATCH " << a << "\n";
  s << "set -u\n"
       "case \"${SLURM_ARRAY_TASK_ID:?this script runs as a Slurm array task}\" in\n";
  const std::string& exe = trials[0].command[0];
  for (size_t i = 0; i < trials.size(); ++i) {
    s << "  " << i << ") trial=" << shell_quote(trials[i].dir) << "; start=(";
    for (size_t k = 0; k < trials[i].command.size(); ++k) s << (k ? " " : "") << shell_quote(trials[i].command[k]);
    s << ") ;;\n";
  }
  s << "  *) echo \"no trial $SLURM_ARRAY_TASK_ID in this array\" >&2; exit 2 ;;\n"
       "esac\n"
       "# a requeued task goes on from the trial's latest.safetensors; a first start never resumes (a\n"
       "# directory that holds an earlier run is refused, unless the experiment was given --force)\n"
       "if [ \"${SLURM_RESTART_COUNT:-0}\" -gt 0 ] && [ -f \"$trial/latest.safetensors\" ]; then\n"
       "  cmd=(" << shell_quote(exe) << " train --resume \"$trial\")\n"
       "elif [ \"${SLURM_RESTART_COUNT:-0}\" -gt 0 ]; then\n"
       "  cmd=(\"${start[@]}\" --force)   # requeued before its first checkpoint: starts over\n"
       "else\n"
       "  cmd=(\"${start[@]}\")\n"
       "fi\n"
       "mkdir -p \"$(dirname \"$trial\")\"\n"
       "rm -f \"$trial.status\"\n"
       "echo \"task $SLURM_ARRAY_TASK_ID, restart ${SLURM_RESTART_COUNT:-0}, on $(hostname), $(date -Is): ${cmd[*]}\"\n"
       "# the trial is asked once, with USR1, to stop at its next step boundary (Slurm may also send\n"
       "# it TERM itself); USR1 to this script is the time-limit warning: it then requeues itself\n"
       "requeue=0 asked=0 pending=0 child=\"\"\n"
       "stop_trial() {\n"
       "  if [ -z \"$child\" ]; then pending=1; elif [ \"$asked\" = 0 ]; then asked=1; kill -USR1 \"$child\" 2>/dev/null; fi\n"
       "}\n"
       "trap 'requeue=1; stop_trial' USR1\n"
       "trap 'stop_trial' TERM\n"
       "\"${cmd[@]}\" >>\"$trial.log\" 2>&1 &\n"
       "child=$!\n"
       "[ \"$pending\" = 0 ] || stop_trial\n"
       "wait \"$child\"\n"
       "while kill -0 \"$child\" 2>/dev/null; do wait \"$child\"; done\n"
       "wait \"$child\"; rc=$?\n"
       "if [ \"$rc\" -eq " << kSlurmTrialStopped << " ]; then\n"
       "  echo \"task $SLURM_ARRAY_TASK_ID: stopped at a step boundary, latest.safetensors saved\"\n"
       "  if [ \"$requeue\" = 1 ]; then\n"
       "    scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\" ||\n"
       "      { echo \"task $SLURM_ARRAY_TASK_ID: scontrol requeue failed: continue it with ductile train --resume $trial\"; exit " << kSlurmTrialStopped << "; }\n"
       "  fi\n"
       "  exit 0\n"
       "fi\n"
       "echo \"$rc\" >\"$trial.status\"\n"
       "echo \"task $SLURM_ARRAY_TASK_ID: trial ended with exit status $rc\"\n"
       "exit \"$rc\"\n";
  const std::string script = slurm_dir + "/array.sbatch";
  write_file_atomic(script, s.str());
  ::chmod(script.c_str(), 0755);
  std::string list;
  for (const auto& t : trials) list += t.dir + "\n";
  write_file_atomic(slurm_dir + "/trials.txt", list);
  return script;
}

std::string submit_array(const std::string& script) {
  std::string out;
  const int rc = run_program({"sbatch", "--parsable", script}, &out);
  if (rc == 127) throw std::runtime_error("sbatch is not installed (or not on PATH): cannot submit " + script);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  if (rc != 0) throw std::runtime_error("sbatch refused " + script + " (exit " + std::to_string(rc) + ")");
  // --parsable prints JOBID or JOBID;CLUSTER
  const std::string id = out.substr(0, out.find(';'));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch printed \"" + printable(out, 80) + "\", not a job id");
  return id;
}

int job_queued(const std::string& job_id) {
  std::string out;
  // the user's jobs by array job id (asking for the id alone fails once Slurm has forgotten it)
  // (by user name: squeue's --me is Slurm 20.11 and later)
  const passwd* pw = ::getpwuid(::getuid());
  const std::string user = pw && pw->pw_name ? pw->pw_name : std::to_string(::getuid());
  const int rc = run_program({"squeue", "--noheader", "--user=" + user, "--format=%F"}, &out);
  if (rc != 0) return -rc;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);)
    if (line == job_id) return 1;
  return 0;
}

bool wait_for_job(const std::string& job_id, const volatile std::sig_atomic_t* stop) {
  int failures = 0;
  for (;;) {
    const int q = job_queued(job_id);
    if (q >= 0) {
      failures = 0;
      if (q == 0) return true;
    } else if (const int rc = -q; ++failures == 30) {  // a minute without an answer from the controller
      throw std::runtime_error("squeue failed 30 times in a row (exit " + std::to_string(rc) + ") while waiting for job " +
                               job_id);
    }
    for (int i = 0; i < 20; ++i) {
      if (stop && *stop) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
}

}  // namespace ductile::cli
