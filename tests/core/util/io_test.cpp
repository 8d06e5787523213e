#include "core/util/io.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <cmath>
#include <fstream>
#include <functional>

using namespace ductile;

namespace {
std::string temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / "ductile_io_test" / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}
std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}
}  // namespace

TEST(Io, ReadersTakeRegularFilesOnly) {
  const std::string d = temp_dir("regular");
  EXPECT_NE(refusal([&] { read_text_file(d); }).find("is a directory"), std::string::npos);
  EXPECT_NE(refusal([&] { read_text_file("/dev/zero"); }).find("not a regular file"), std::string::npos);
  EXPECT_NE(refusal([&] { read_text_file(d + "/none"); }).find("cannot open"), std::string::npos);
  std::ofstream(d + "/big") << std::string(2000, 'x');
  EXPECT_NE(refusal([&] { read_text_file(d + "/big", 1000); }).find("more than the 1000"), std::string::npos);
  EXPECT_EQ(read_text_file(d + "/big").size(), 2000u);
  EXPECT_NE(refusal([&] { write_file_atomic(d, "x"); }).find("is a directory"), std::string::npos);
}

TEST(Io, PrintableKeepsOneShortLine) {
  EXPECT_EQ(printable("a\nb\t\x01\xff"), "a\\nb\\t\\x01\\xff");
  const std::string cut = printable(std::string(5000, 'k'), 100);
  EXPECT_EQ(cut, std::string(100, 'k') + "... (5000 bytes)");
}

TEST(Io, ADirectoryLockHasOneOwner) {
  const std::string d = temp_dir("lock");
  {
    const DirLock first(d, "test");
    EXPECT_NE(refusal([&] { DirLock second(d, "test"); }).find("in use by another test (pid "), std::string::npos);
  }
  EXPECT_NO_THROW(DirLock again(d, "test"));  // released with its owner
}

TEST(Io, TableCsvIsCheckedCellByCell) {
  const CsvTable t = parse_csv_table("a,b_2\n1,\n-2.5,3e4\n", "t.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_TRUE(std::isnan(t.rows[0][1]));
  EXPECT_EQ(t.rows[1][1], 3e4);
  EXPECT_EQ(t.column("b_2", "t.csv"), 1u);
  EXPECT_NE(refusal([&] { t.column("c", "t.csv"); }).find("no column 'c'"), std::string::npos);
  EXPECT_NE(refusal([&] { parse_csv_table("a,b\n1\n", "t.csv"); }).find("t.csv:2: 1 cells"), std::string::npos);
  EXPECT_NE(refusal([&] { parse_csv_table("a,b\n1,3abc\n", "t.csv"); }).find("'3abc'"), std::string::npos);
  EXPECT_NE(refusal([&] { parse_csv_table("a,b\n1,nan\n", "t.csv"); }).find("finite"), std::string::npos);
  EXPECT_NE(refusal([&] { parse_csv_table("a,\n", "t.csv"); }).find("header"), std::string::npos);
  EXPECT_NE(refusal([&] { parse_csv_table("", "t.csv"); }).find("empty"), std::string::npos);
}

TEST(Io, NumericCsvRefusesNonNumbersAndNonFiniteValues) {
  EXPECT_EQ(parse_numeric_csv("x,y\n1,2\n", "p.csv", 2, 2).rows(), 1);
  EXPECT_NE(refusal([&] { parse_numeric_csv("1,2\n1e400,2\n", "p.csv", 2, 2); }).find("p.csv:2: non-finite"),
            std::string::npos);
  EXPECT_NE(refusal([&] { parse_numeric_csv("1,2\n1,2,3\n", "p.csv", 2, 3); }).find("earlier rows"), std::string::npos);
  EXPECT_NE(refusal([&] { parse_numeric_csv("h\n", "p.csv", 1, 1); }).find("no data rows"), std::string::npos);
}
