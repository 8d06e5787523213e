#include "core/util/io.hpp"

#include <charconv>
#include <chrono>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace ductile {
namespace {

// a file name with a NUL byte would be cut there by the system calls (Python passes them whole)
void refuse_nul(const std::string& path) {
  if (path.find('\0') != std::string::npos)
    throw InputError(printable(path, 200) + ": the file name holds a NUL byte");
}

}  // namespace

std::string read_text_file(const std::string& path, size_t max_bytes) {
  const std::string name = printable(path, 200);
  if (path.empty()) throw InputError("empty file name");
  refuse_nul(path);
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError(name + ": cannot open file (" + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw InputError(name + ": is a directory, expected a file");
  if (!S_ISREG(st.st_mode)) throw InputError(name + ": is not a regular file");
  if (static_cast<uint64_t>(st.st_size) > max_bytes)
    throw InputError(name + ": " + std::to_string(st.st_size) + " bytes, more than the " + std::to_string(max_bytes) +
                     " this reader accepts");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(name + ": cannot open file (" + std::strerror(errno) + ")");
  std::string text(static_cast<size_t>(st.st_size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.gcount() != static_cast<std::streamsize>(text.size()))
    throw InputError(name + ": read " + std::to_string(in.gcount()) + " of " + std::to_string(text.size()) +
                     " bytes (the file changed while it was read)");
  return text;
}

std::string printable(const std::string& text, size_t max_chars) {
  std::string out;
  static const char* hex = "0123456789abcdef";
  for (size_t i = 0; i < text.size(); ++i) {
    if (out.size() >= max_chars) {
      out += "... (" + std::to_string(text.size()) + " bytes)";
      break;
    }
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

void write_file_atomic(const std::string& path, const std::string& content) {
  refuse_nul(path);
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode))
      throw InputError(printable(path, 200) + ": is a directory, expected a file name to write");
    // a device, a FIFO or a socket is never replaced by a regular file (a symlink is replaced
    // itself, not followed: the rename below swaps the name)
    if (!S_ISREG(st.st_mode) && !S_ISLNK(st.st_mode))
      throw InputError(printable(path, 200) + ": exists and is not a regular file; not replaced");
  }
  // an unpredictable temporary name, created exclusively and never through a symlink planted
  // there (O_CREAT | O_EXCL | O_NOFOLLOW), with the usual permissions (0666 less the umask)
  std::random_device entropy;
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    char suffix[17];
    std::snprintf(suffix, sizeof suffix, "%08x%08x", entropy(), entropy());
    tmp = path + ".tmp." + suffix;
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) throw std::runtime_error(printable(path, 200) + ": cannot write (" + std::strerror(errno) + ")");
  bool ok = true;
  for (size_t done = 0; ok && done < content.size();) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<size_t>(n);
  }
  // on the disk before the rename makes it the file: a crash leaves the old file or the new one
  if (ok && ::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) ok = false;  // EINVAL, EROFS: cannot sync
  const std::string why = ok ? "" : std::strerror(errno);
  ok = (::close(fd) == 0) && ok;
  if (!ok) {
    ::unlink(tmp.c_str());
    throw std::runtime_error(printable(path, 200) + ": write failed" + (why.empty() ? "" : " (" + why + ")"));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error(printable(path, 200) + ": cannot rename temporary file (" + reason + ")");
  }
}

void ensure_output_dir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (dir.empty()) throw InputError("output directory is empty");
  refuse_nul(dir);
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw InputError(dir + ": exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create output directory (" + ec.message() + ")");
  if (::access(dir.c_str(), W_OK) != 0) throw InputError(dir + ": output directory is not writable");
}

DirLock::DirLock(const std::string& dir, const std::string& owner) {
  refuse_nul(dir);
  const std::string path = dir + "/.lock";
  dir_fd_ = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd_ < 0) throw InputError(printable(dir, 200) + ": cannot open the directory (" + std::strerror(errno) + ")");
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);  // never through a symlink
  if (fd_ < 0) {
    const std::string why = std::strerror(errno);
    ::close(dir_fd_);
    dir_fd_ = -1;
    throw InputError(printable(path, 200) + ": cannot create the lock file (" + why + ")");
  }
  // the directory's lock is the one a deleted .lock cannot undo; a filesystem that has no locks
  // on directories (NFS) keeps the .lock file's alone
  bool busy = false;
  if (::flock(dir_fd_, LOCK_EX | LOCK_NB) != 0) {
    busy = errno == EWOULDBLOCK;
    if (!busy) {
      ::close(dir_fd_);
      dir_fd_ = -1;
    }
  }
  if (!busy && ::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    busy = errno == EWOULDBLOCK;
    if (!busy) {
      const std::string why = std::strerror(errno);
      ::close(fd_);
      if (dir_fd_ >= 0) ::close(dir_fd_);
      fd_ = dir_fd_ = -1;
      throw InputError(printable(path, 200) + ": cannot lock (" + why + ")");
    }
  }
  if (busy) {
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    if (dir_fd_ >= 0) ::close(dir_fd_);
    fd_ = dir_fd_ = -1;
    throw InputError(printable(dir, 200) + ": in use by another " + owner +
                     (n > 0 ? " (pid " + std::string(buf, static_cast<size_t>(n)) + ")" : std::string()) +
                     "; wait for it to finish or choose another directory");
  }
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // the lock holds without the pid; the pid is only for the message
  }
  // temporaries of write_file_atomic left by a writer that died mid-write: no writer of this
  // directory is running now, and one that finishes a write takes milliseconds, not a minute
  std::error_code ec;
  const auto now = std::filesystem::file_time_type::clock::now();
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const size_t at = name.rfind(".tmp.");
    if (at == std::string::npos || at == 0 || name.size() != at + 5 + 16 ||
        name.find_first_not_of("0123456789abcdef", at + 5) != std::string::npos || !e.is_regular_file(ec))
      continue;
    const auto age = now - e.last_write_time(ec);
    if (!ec && age > std::chrono::minutes(1)) std::filesystem::remove(e.path(), ec);
  }
}

DirLock::~DirLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flocks
  if (dir_fd_ >= 0) ::close(dir_fd_);
}

Eigen::MatrixXd read_numeric_csv(const std::string& path, int min_cols, int max_cols) {
  return parse_numeric_csv(read_text_file(path), printable(path, 200), min_cols, max_cols);
}

namespace {

// a header cell: a name (a letter or '_' first), never something that merely fails to parse as a
// number ("1.0x", a stray character)
bool is_name(const std::string& cell) {
  return !cell.empty() && (std::isalpha(static_cast<unsigned char>(cell[0])) || cell[0] == '_');
}

}  // namespace

Eigen::MatrixXd parse_numeric_csv(const std::string& text, const std::string& path, int min_cols, int max_cols) {
  // a UTF-8 byte order mark (spreadsheets write one) is not part of the first cell
  const bool bom = text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0;
  std::istringstream in(bom ? text.substr(3) : text);
  std::vector<std::vector<double>> rows;
  std::string line;
  int lineno = 0, cols = -1;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<double> row;
    std::stringstream ls(line);
    std::string cell;
    bool numeric = true, names = true;
    while (std::getline(ls, cell, ',')) {
      const auto b = cell.find_first_not_of(" \t");
      const auto e = cell.find_last_not_of(" \t");
      cell = b == std::string::npos ? "" : cell.substr(b, e - b + 1);
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size()) {
        numeric = false;
        // the rest of the line decides whether it is a header: every cell a name
        names = names && is_name(cell);
        std::string rest;
        while (names && std::getline(ls, rest, ',')) {
          const auto rb = rest.find_first_not_of(" \t");
          const auto re = rest.find_last_not_of(" \t");
          rest = rb == std::string::npos ? "" : rest.substr(rb, re - rb + 1);
          names = is_name(rest);
        }
        break;
      }
      names = false;  // a number
      if (!std::isfinite(v))
        throw InputError(path + ":" + std::to_string(lineno) + ": non-finite value '" + printable(cell, 40) + "'");
      row.push_back(v);
    }
    if (!numeric) {
      if (rows.empty() && cols < 0 && names) {  // a header line: names only
        cols = 0;
        continue;
      }
      throw InputError(path + ":" + std::to_string(lineno) + ": not a number: '" + printable(cell, 40) + "'");
    }
    if (static_cast<int>(row.size()) < min_cols || static_cast<int>(row.size()) > max_cols)
      throw InputError(path + ":" + std::to_string(lineno) + ": expected " +
                       (min_cols == max_cols ? std::to_string(min_cols)
                                             : std::to_string(min_cols) + " to " + std::to_string(max_cols)) +
                       " columns, got " + std::to_string(row.size()));
    if (!rows.empty() && row.size() != rows.front().size())
      throw InputError(path + ":" + std::to_string(lineno) + ": row has " + std::to_string(row.size()) +
                       " columns, earlier rows have " + std::to_string(rows.front().size()));
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw InputError(path + ": no data rows");
  Eigen::MatrixXd m(rows.size(), rows.front().size());
  for (size_t r = 0; r < rows.size(); ++r)
    for (size_t c = 0; c < rows[r].size(); ++c) m(r, c) = rows[r][c];
  return m;
}

size_t CsvTable::column(const std::string& c, const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), c);
  if (it == columns.end()) throw InputError(name + ": no column '" + c + "' in the header");
  return static_cast<size_t>(it - columns.begin());
}

namespace {
std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells(1);
  for (char ch : line) {
    if (ch == ',')
      cells.emplace_back();
    else
      cells.back() += ch;
  }
  return cells;
}
}  // namespace

CsvTable parse_csv_table(const std::string& text, const std::string& name) {
  CsvTable t;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = name + ":" + std::to_string(lineno) + ": ";
    if (t.columns.empty()) {
      if (std::count(line.begin(), line.end(), ',') > 10000)
        throw InputError(where + "a header of more than 10000 columns");
      t.columns = split_cells(line);
      for (const auto& c : t.columns)
        if (c.empty() ||
            c.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") != std::string::npos)
          throw InputError(where + "header cell '" + printable(c, 40) + "' is not a column name");
      continue;
    }
    if (line.empty()) continue;
    const size_t cell_count = static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1;
    if (cell_count != t.columns.size())  // before splitting: a line of commas is not a million cells
      throw InputError(where + std::to_string(cell_count) + " cells, the header has " +
                       std::to_string(t.columns.size()));
    const std::vector<std::string> cells = split_cells(line);
    std::vector<double> row;
    for (const auto& c : cells) {
      double v = NAN;
      if (!c.empty()) {
        const auto r = std::from_chars(c.data(), c.data() + c.size(), v);
        if (r.ec != std::errc() || r.ptr != c.data() + c.size() || !std::isfinite(v))
          throw InputError(where + "'" + printable(c, 40) + "' is not a finite number");
      }
      row.push_back(v);
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(line);
  }
  if (t.columns.empty()) throw InputError(name + ": empty file, expected a header line");
  return t;
}

CsvTable read_csv_table(const std::string& path) { return parse_csv_table(read_text_file(path), printable(path, 200)); }

std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back exactly
  return std::string(buf, r.ptr);
}

}  // namespace ductile
