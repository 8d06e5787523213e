// ductile — the benchmark's tables: `leaderboard`, the controllers of every preset side by side
// from the committed results (docs/results.md, "Benchmark v2").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/cli_common.hpp"
#include "core/io.hpp"

namespace ductile {
namespace {

namespace fs = std::filesystem;

// the baselines in the order of the table, then the learning algorithms of summary.csv
const char* const kBaselines[] = {"open_loop", "nearest_neighbour", "mpc", "oracle"};

struct Row {
  std::string preset;
  std::vector<std::pair<std::string, std::string>> cells;  ///< controller, its figure as text
};

std::string figure(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

// summary.csv of `ductile experiment --test-goals`: per algorithm the held-out success (mean over
// seeds x goals with its interval where the file has it, else the mean over seeds)
std::vector<std::pair<std::string, std::string>> agents_of(const fs::path& file) {
  std::vector<std::pair<std::string, std::string>> out;
  const std::string text = read_text_file(file.string());
  std::stringstream ss(text);
  std::string line;
  std::vector<std::string> header;
  const auto split = [](const std::string& l) {
    std::vector<std::string> v;
    std::stringstream ls(l);
    for (std::string c; std::getline(ls, c, ',');) v.push_back(c);
    if (!l.empty() && l.back() == ',') v.emplace_back();
    return v;
  };
  const std::string name = printable(file.string(), 200);
  if (!std::getline(ss, line)) throw InputError(name + ": empty");
  header = split(line);
  const auto col = [&](const char* c) {
    const auto it = std::find(header.begin(), header.end(), c);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  };
  const int algo = col("algo"), mean = col("test_success_0.06_mean"), lo = col("test_success_0.06_mean_lo"),
            hi = col("test_success_0.06_mean_hi"), plain = col("test_success_rate_mean");
  if (algo != 0 || (mean < 0 && plain < 0))
    throw InputError(name + ": not a summary.csv of `ductile experiment --test-goals` (no algo or test_success columns)");
  for (int n = 2; std::getline(ss, line); ++n) {
    const auto v = split(line);
    if (v.size() != header.size())
      throw InputError(name + ":" + std::to_string(n) + ": " + std::to_string(v.size()) + " cells, the header has " +
                       std::to_string(header.size()));
    const auto number = [&](int c, double* x) {
      if (c < 0 || v[c].empty()) return false;
      char* end = nullptr;
      *x = std::strtod(v[c].c_str(), &end);
      if (end != v[c].c_str() + v[c].size() || !std::isfinite(*x))
        throw InputError(name + ":" + std::to_string(n) + ": '" + printable(v[c], 40) + "' is not a finite number");
      return true;
    };
    double m = 0, a = 0, b = 0;
    std::string cell;
    if (number(mean, &m) && number(lo, &a) && number(hi, &b))
      cell = figure(m) + " [" + figure(a) + ", " + figure(b) + "]";
    else if (number(plain, &m))
      cell = figure(m) + " (over seeds)";
    else
      cell = "-";
    out.emplace_back(printable(v[0], 40), cell);
  }
  return out;
}

void register_leaderboard(CLI::App& app) {
  struct Opts {
    std::vector<std::string> dirs;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "leaderboard",
      "the markdown table, preset x controller, of committed results: each DIR holds baselines.json (`ductile "
      "baseline --out`) and optionally summary.csv (`ductile experiment --test-goals`)");
  cmd->add_option("dirs", o->dirs, "result directories, one per preset (the row is named after the directory)")
      ->required();
  cmd->callback([o] {
    cli::exit_code() = cli::guarded([&] {
      std::vector<Row> rows;
      std::vector<std::string> columns;
      const auto add_column = [&](const std::string& c) {
        if (std::find(columns.begin(), columns.end(), c) == columns.end()) columns.push_back(c);
      };
      for (const char* b : kBaselines) add_column(b);
      for (const auto& d : o->dirs) {
        const fs::path dir(d);
        const std::string name = printable(d, 200);
        std::error_code ec;
        if (!fs::is_directory(dir, ec)) throw InputError(name + ": not a directory");
        Row row;
        row.preset = dir.filename().empty() ? dir.parent_path().filename().string() : dir.filename().string();
        const fs::path base = dir / "baselines.json";
        if (!fs::exists(base, ec)) throw InputError(name + ": no baselines.json (from `ductile baseline --out`)");
        const nlohmann::json j = nlohmann::json::parse(read_text_file(base.string()), nullptr, false);
        if (!j.is_object()) throw InputError(printable(base.string(), 200) + ": not valid JSON");
        for (const char* b : kBaselines)
          if (j.contains(b) && j[b].is_object() && j[b].contains("success_rate") && j[b]["success_rate"].is_number())
            row.cells.emplace_back(b, figure(j[b]["success_rate"].get<double>()));
        if (fs::exists(dir / "summary.csv", ec))
          for (auto& c : agents_of(dir / "summary.csv")) {
            add_column(c.first);
            row.cells.push_back(c);
          }
        rows.push_back(row);
      }
      std::string out = "| preset |";
      for (const auto& c : columns) out += " " + c + " |";
      out += "\n|---|";
      for (size_t i = 0; i < columns.size(); ++i) out += "---|";
      out += "\n";
      for (const auto& r : rows) {
        out += "| " + r.preset + " |";
        for (const auto& c : columns) {
          const auto it = std::find_if(r.cells.begin(), r.cells.end(), [&](const auto& x) { return x.first == c; });
          out += " " + (it == r.cells.end() ? std::string("-") : it->second) + " |";
        }
        out += "\n";
      }
      std::printf("%s", out.c_str());
      return 0;
    });
  });
}

}  // namespace

void register_benchmark_commands(CLI::App& app) { register_leaderboard(app); }

}  // namespace ductile
