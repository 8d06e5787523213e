// The output writer (write_file_atomic, behind every file the program writes) on any file name
// under a scratch folder: the input's first line is the name (relative; no `..`), the rest the
// contents. It either refuses (InputError, or std::runtime_error for a failed write, both one line
// naming the path) or writes exactly those contents there; either way it leaves no temporary
// file behind and never writes outside the folder it was given.
#include <unistd.h>

#include <filesystem>

#include "tests/fuzz/fuzz.hpp"

namespace fs = std::filesystem;

namespace {
fs::path g_root;  // the scratch folder, removed when the fuzzer exits
void remove_root() {
  std::error_code ec;
  fs::remove_all(g_root, ec);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ductile;
  static const fs::path root = [] {
    char tmpl[] = "/tmp/ductile_fuzz_output_XXXXXX";
    const char* d = ::mkdtemp(tmpl);
    if (!d) std::abort();
    g_root = d;
    std::atexit(remove_root);
    return g_root;
  }();
  const std::string t = fuzz::text(data, size);
  const size_t nl = t.find('\n');
  const std::string name = t.substr(0, nl), content = nl == std::string::npos ? "" : t.substr(nl + 1);
  // only names inside the scratch folder (this target must not write elsewhere)
  if (name.empty() || name[0] == '/' || name.size() > 300) return 0;
  for (const auto& part : fs::path(name))
    if (part == "..") return 0;
  std::error_code ec;
  fs::create_directories(root / "sub", ec);
  const fs::path target = root / name;
  bool written = false;
  try {
    write_file_atomic(target.string(), content);
    written = true;
  } catch (const InputError& e) {
    fuzz::check_message(e.what());
  } catch (const std::runtime_error& e) {
    fuzz::check_message(e.what());
  }
  if (written && read_text_file(target.string()) != content) {
    std::fprintf(stderr, "write_file_atomic wrote other contents than it was given\n");
    std::abort();
  }
  // write_file_atomic's temporaries are NAME.tmp.<16 hex digits>; the target may look like one
  const auto temporary = [&](const fs::path& p) {
    const std::string f = p.filename().string();
    const size_t at = f.rfind(".tmp.");
    return at != std::string::npos && f.size() == at + 5 + 16 &&
           f.find_first_not_of("0123456789abcdef", at + 5) == std::string::npos && !(written && p == target);
  };
  for (const auto& e : fs::recursive_directory_iterator(root, ec))
    if (temporary(e.path())) {
      std::fprintf(stderr, "a temporary file was left behind: %s\n", e.path().c_str());
      std::abort();
    }
  // the next input starts from an empty folder
  for (const auto& e : fs::directory_iterator(root, ec)) fs::remove_all(e.path(), ec);
  return 0;
}
