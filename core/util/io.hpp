// ductile — small file helpers: atomic writes and numeric CSV.
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

namespace ductile {

/// Bad input file or argument: the message names the file, line and what is wrong (exit code 2).
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Bytes a text reader accepts by default (goal files, configurations, CSV, scripts).
inline constexpr size_t kMaxTextFileBytes = size_t{64} << 20;

/// Reads a whole regular file of at most `max_bytes`. Throws InputError (naming the file) for a
/// missing file, a directory, a device or FIFO, a larger file or a short read.
std::string read_text_file(const std::string& path, size_t max_bytes = kMaxTextFileBytes);
/// `text` safe for one line of a terminal or an ImGui label: printable ASCII kept, every other
/// byte as \n, \t or \xNN, cut after `max_chars` characters with the full length named.
std::string printable(const std::string& text, size_t max_chars = 300);
/// Writes `content` to `path` through a temporary file and a rename, so that readers never see a
/// partial file. The temporary name is unpredictable and created exclusively, never through a
/// symlink; a `path` that is a symlink is replaced itself, not followed. Throws InputError for a
/// `path` that is a directory, a device, a FIFO or a socket (never replaced), std::runtime_error
/// on other failures (nothing is left behind).
void write_file_atomic(const std::string& path, const std::string& content);
/// Creates a directory (and parents) if needed and checks it is writable. Throws InputError.
void ensure_output_dir(const std::string& dir);

/// An exclusive lock on a directory, held for the object's lifetime and released by the kernel if
/// the process dies: flock on the directory itself, so that deleting DIR/.lock (which holds the
/// owner's pid, for the message, and is locked too) lets no second writer in. Throws InputError
/// naming the directory and the owner when another process holds it. Once held, the temporary
/// files a writer killed mid-write left in DIR (`NAME.tmp.<16 hex digits>`, older than a minute)
/// are removed.
class DirLock {
public:
  DirLock(const std::string& dir, const std::string& owner);
  ~DirLock();
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

private:
  int fd_ = -1;
  int dir_fd_ = -1;
};

/// Parses a numeric CSV: an optional header line, then rows of `min_cols` .. `max_cols` finite
/// numbers. Throws InputError naming the file and line.
Eigen::MatrixXd read_numeric_csv(const std::string& path, int min_cols, int max_cols);
/// The same on the text of a file; `name` is used in the messages.
Eigen::MatrixXd parse_numeric_csv(const std::string& text, const std::string& name, int min_cols, int max_cols);

/// A CSV with a header of column names, each cell a finite number or empty (NaN), every row as
/// long as the header (progress.csv).
struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> lines;  ///< each row's text as read
  /// Index of a column, or InputError naming `name` and the column.
  size_t column(const std::string& column, const std::string& name) const;
};
/// Parses a CsvTable from a file's text; InputError naming `name` and the line for anything else.
CsvTable parse_csv_table(const std::string& text, const std::string& name);
CsvTable read_csv_table(const std::string& path);

/// Formats a double with enough digits to round-trip.
std::string num(double v);

}  // namespace ductile
