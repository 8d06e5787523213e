// ductile — the Slurm launcher of `ductile experiment`: one array task per trial.
#pragma once

#include <csignal>
#include <string>
#include <vector>

namespace ductile::cli {

/// One trial of an experiment: its run directory and the `ductile train` command that starts it.
struct Trial {
  std::string dir;                   ///< absolute
  std::vector<std::string> command;  ///< argv, the executable first
};

/// What the array script asks of Slurm (`sbatch` options; empty: the cluster's default).
struct SlurmOptions {
  std::string partition;
  std::string time;  ///< the time limit of one array task, sbatch's format (e.g. 30:00, 1-00:00:00)
  std::string mem;   ///< memory of one task, sbatch's format (e.g. 4G)
  int cpus_per_task = 1;
  int signal_lead = 120;                 ///< s: SIGUSR1 this long before the time limit
  std::vector<std::string> sbatch_args;  ///< more `#SBATCH` lines, as given (e.g. --account=X)
};

/// train's status when a signal stopped it (kTrainStopped), as the array script tests it
constexpr int kSlurmTrialStopped = 75;

/// Writes DIR/slurm/array.sbatch, the array script: task i runs trial i, its stderr appended to
/// TRIAL.log, its exit status written to TRIAL.status when it ends. A task warned of its time limit
/// (SIGUSR1) stops the trial at a step boundary, requeues itself and continues with
/// `ductile train --resume`; a task preempted or requeued by Slurm (SIGTERM) saves it the same way.
/// Returns the script's path. Throws InputError for an option sbatch could not take.
std::string write_array_script(const std::string& experiment_dir, const std::vector<Trial>& trials,
                               const SlurmOptions& opt);

/// Submits the script with `sbatch --parsable` and returns the job id (throws on failure, with
/// sbatch's message).
std::string submit_array(const std::string& script);

/// 1 if a task of the job is pending or running (squeue), 0 if none is, -status if squeue failed.
int job_queued(const std::string& job_id);

/// Blocks until no task of the job is pending or running (squeue polled every 2 s). Returns
/// false if `stop` was raised first (the job keeps running).
bool wait_for_job(const std::string& job_id, const volatile std::sig_atomic_t* stop);

}  // namespace ductile::cli
