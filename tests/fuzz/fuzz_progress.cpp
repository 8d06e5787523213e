// progress.csv (read by `experiment --aggregate` and by `train --resume`): a header of column
// names, rows as long as it, cells finite numbers or empty.
#include "tests/fuzz/fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ductile;
  return fuzz::refuse_or_accept([&] {
    const CsvTable t = parse_csv_table(fuzz::text(data, size), "progress.csv");
    for (const auto& row : t.rows)
      if (row.size() != t.columns.size()) std::abort();
    t.column("env_steps", "progress.csv");
  });
}
