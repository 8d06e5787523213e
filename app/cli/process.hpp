// ductile — running other programs (ffmpeg, sbatch, squeue) without a shell.
#pragma once

#include <string>
#include <vector>

namespace ductile::cli {

/// Runs a program found on PATH with these arguments, through posix_spawnp (no shell, so no
/// word of `args` is ever interpreted). Returns its exit status, 127 if it could not be started
/// (not installed), 128 + N if signal N ended it. With `out`, its standard output is collected
/// there (at most `max_out` bytes; the rest is read and dropped); otherwise it is the caller's.
int run_program(const std::vector<std::string>& args, std::string* out = nullptr, size_t max_out = 1 << 20);

/// One word for a POSIX shell: as it is when it holds only safe characters, otherwise in single
/// quotes (for printed commands and generated scripts, never for running them).
std::string shell_quote(const std::string& word);

}  // namespace ductile::cli
