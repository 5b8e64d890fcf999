#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/io/atomic_file.hpp"
#include "common/io/csv.hpp"
#include "tests/support/scratch_dir.hpp"

using namespace bagnold;
namespace fs = std::filesystem;

namespace {

using test::ScratchDir;

using Names = std::vector<std::string>;

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

} // namespace

// ------------------------------------------------------------------ atomic files

TEST_CASE("an atomic write replaces the content and leaves no temporary file", "[io][atomic]") {
  ScratchDir dir;
  const fs::path target = dir / "out.txt";
  write_file_atomically(target, "first version\n");
  REQUIRE(read_file(target) == "first version\n");
  write_file_atomically(target, "second");
  REQUIRE(read_file(target) == "second");
  write_file_atomically(target, "");
  REQUIRE(read_file(target).empty());
  REQUIRE(dir.entries() == Names{"out.txt"});
}

TEST_CASE("an atomic write keeps binary content byte for byte", "[io][atomic]") {
  ScratchDir dir;
  std::string bytes;
  for (int i = 0; i < 3 * 65536 + 17; ++i) bytes += static_cast<char>(i * 7 % 256); // spans several read chunks
  write_file_atomically(dir / "blob.bin", bytes);
  REQUIRE(read_file(dir / "blob.bin") == bytes);
}

TEST_CASE("writing into a missing folder fails with the path and the reason and creates nothing", "[io][atomic]") {
  ScratchDir dir;
  const fs::path target = dir / "missing" / "out.csv";
  REQUIRE_THROWS_AS(write_file_atomically(target, "x"), InputError);
  REQUIRE_THROWS_WITH(write_file_atomically(target, "x"),
                      Catch::Contains(target.string()) && Catch::Contains("No such file or directory"));
  REQUIRE(dir.entries().empty());
}

TEST_CASE("writing under a regular file fails clearly and leaves nothing behind", "[io][atomic]") {
  // chmod does not stop root, so "unwritable" is made with a path whose folder is a regular file.
  ScratchDir dir;
  write_file_atomically(dir / "somefile", "keep me");
  const fs::path target = dir / "somefile" / "out.csv";
  REQUIRE_THROWS_WITH(write_file_atomically(target, "x"),
                      Catch::Contains(target.string()) && Catch::Contains("Not a directory"));
  REQUIRE(dir.entries() == Names{"somefile"});
  REQUIRE(read_file(dir / "somefile") == "keep me");
}

TEST_CASE("a failed rename removes the temporary it had written", "[io][atomic]") {
  // The target is a folder: the temporary is created and filled, then rename fails.
  ScratchDir dir;
  fs::create_directory(dir / "target");
  REQUIRE_THROWS_WITH(write_file_atomically(dir / "target", "x"),
                      Catch::Contains((dir / "target").string()) && Catch::Contains("rename"));
  REQUIRE(dir.entries() == Names{"target"});
}

TEST_CASE("concurrent atomic writers never expose a partial file", "[io][atomic]") {
  ScratchDir dir;
  const fs::path target = dir / "shared.txt";
  auto content = [](int writer) { return std::string(20000 + writer, static_cast<char>('a' + writer)); };
  write_file_atomically(target, content(0));
  std::atomic<bool> done{false};
  std::atomic<int> bad_reads{0};
  std::thread reader([&] {
    while (!done) {
      const std::string s = read_file(target);
      const int w = static_cast<int>(s.size()) - 20000;
      if (w < 0 || w > 3 || s != content(w)) ++bad_reads;
    }
  });
  std::vector<std::thread> writers;
  writers.reserve(4);
  for (int w = 0; w < 4; ++w)
    writers.emplace_back([&, w] {
      for (int k = 0; k < 50; ++k) write_file_atomically(target, content(w));
    });
  for (auto& t : writers) t.join();
  done = true;
  reader.join();
  REQUIRE(bad_reads == 0);
  REQUIRE(dir.entries() == Names{"shared.txt"});
}

TEST_CASE("append_to_file creates and then extends a file", "[io][atomic]") {
  ScratchDir dir;
  append_to_file(dir / "log.txt", "one\n");
  append_to_file(dir / "log.txt", "two\n");
  REQUIRE(read_file(dir / "log.txt") == "one\ntwo\n");
  REQUIRE_THROWS_WITH(append_to_file(dir / "nope" / "log.txt", "x"), Catch::Contains("nope"));
}

TEST_CASE("reading a missing file names the path", "[io][atomic]") {
  ScratchDir dir;
  REQUIRE_THROWS_WITH(read_file(dir / "absent.csv"),
                      Catch::Contains((dir / "absent.csv").string()) && Catch::Contains("No such file"));
}

TEST_CASE("ensure_directory creates nested folders and rejects what cannot be a folder", "[io][atomic]") {
  ScratchDir dir;
  const fs::path nested = dir / "a" / "b" / "c";
  ensure_directory(nested);
  REQUIRE(fs::is_directory(nested));
  ensure_directory(nested); // already there: fine
  write_file_atomically(dir / "plain", "x");
  REQUIRE_THROWS_AS(ensure_directory(dir / "plain"), InputError);
  REQUIRE_THROWS_WITH(ensure_directory(dir / "plain"), Catch::Contains((dir / "plain").string()));
  REQUIRE_THROWS_WITH(ensure_directory(dir / "plain" / "sub"), Catch::Contains((dir / "plain" / "sub").string()));
}

// ------------------------------------------------------------------ CSV writing

TEST_CASE("CSV strings are quoted only when they need it (RFC 4180)", "[io][csv]") {
  CsvTable table({"name", "note"});
  table.add_row({"plain", "a,b"});
  table.add_row({"say \"hi\"", "line\nbreak"});
  table.add_row({"", "cr\rhere"});
  table.add_row({"with space", "trailing "});
  REQUIRE(table.str() == "name,note\n"
                         "plain,\"a,b\"\n"
                         "\"say \"\"hi\"\"\",\"line\nbreak\"\n"
                         ",\"cr\rhere\"\n"
                         "with space,trailing \n");
  const CsvTable back = parse_csv(table.str());
  REQUIRE(back.header() == table.header());
  REQUIRE(back.row_count() == table.row_count());
  for (std::size_t r = 0; r < table.row_count(); ++r)
    for (std::size_t c = 0; c < table.column_count(); ++c) REQUIRE(back.rows()[r][c] == table.rows()[r][c]);
}

TEST_CASE("CSV numbers use the shortest round-trip text", "[io][csv]") {
  CsvTable table({"x", "n", "u"});
  table.add_row({0.1, 42, std::size_t{7}});
  table.add_row({1.0, -3, std::numeric_limits<std::uint64_t>::max()});
  table.add_row({std::nan(""), std::numeric_limits<std::int64_t>::min(), 0u});
  table.add_row({-std::nan(""), 0, 1u});
  table.add_row({INFINITY, 0, 1u});
  REQUIRE(table.str() == "x,n,u\n"
                         "0.1,42,7\n"
                         "1,-3,18446744073709551615\n"
                         "nan,-9223372036854775808,0\n"
                         "nan,0,1\n"
                         "inf,0,1\n");
}

TEST_CASE("doubles survive a CSV round trip bit for bit", "[io][csv]") {
  std::vector<double> values = {
      0.1,     1.0 / 3.0,         -0.0,     0.0,      5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
      -1e-300, 3.141592653589793, INFINITY, -INFINITY};
  std::mt19937_64 rng(5);
  while (values.size() < 2000) {
    const double x = std::bit_cast<double>(rng());
    if (std::isfinite(x)) values.push_back(x);
  }
  CsvTable table({"value", "label"});
  for (double x : values) table.add_row({x, "v"});
  const CsvTable back = parse_csv(table.str());
  REQUIRE(back.row_count() == values.size());
  const std::size_t col = back.column("value");
  for (std::size_t i = 0; i < values.size(); ++i) {
    INFO("row " << i << " text " << back.rows()[i][col].text());
    REQUIRE(bits(back.rows()[i][col].number()) == bits(values[i]));
  }
  REQUIRE(std::isnan(parse_csv("x\nnan\n").rows()[0][0].number()));
}

TEST_CASE("a CSV row must match the header and column names must be snake_case", "[io][csv]") {
  CsvTable table({"a", "b_2"});
  REQUIRE_THROWS_AS(table.add_row({1.0}), std::logic_error);
  REQUIRE_THROWS_AS(table.add_row({1.0, 2.0, 3.0}), std::logic_error);
  REQUIRE(table.row_count() == 0);
  REQUIRE_THROWS_AS(CsvTable({"Sigma"}), std::logic_error);
  REQUIRE_THROWS_AS(CsvTable({"a b"}), std::logic_error);
  REQUIRE_THROWS_AS(CsvTable({"2nd"}), std::logic_error);
  REQUIRE_THROWS_AS(CsvTable({"a", "a"}), std::logic_error);
  REQUIRE_THROWS_AS(CsvTable(std::vector<std::string>{}), std::logic_error);
  REQUIRE_THROWS_WITH(table.column("c"), Catch::Contains("no column 'c'") && Catch::Contains("a, b_2"));
}

TEST_CASE("CsvTable::write is atomic and reads back with read_csv", "[io][csv]") {
  ScratchDir dir;
  CsvTable table({"case", "nu", "k_star"});
  table.add_row({"dense, soft", 0.6, 1000});
  table.write(dir / "summary.csv");
  REQUIRE(dir.entries() == Names{"summary.csv"});
  const CsvTable back = read_csv(dir / "summary.csv");
  REQUIRE(back.at(0, "case").text() == "dense, soft");
  REQUIRE(back.at(0, "nu").number() == 0.6);
  REQUIRE(back.at(0, "k_star").number() == 1000.0);
  REQUIRE_THROWS_AS(table.write(dir / "no" / "summary.csv"), InputError);
}

// ------------------------------------------------------------------ CSV reading

TEST_CASE("parse_csv reads CRLF, quoted line breaks, a BOM and a missing final newline", "[io][csv]") {
  const CsvTable t = parse_csv("\xEF\xBB\xBF"
                               "a,b\r\n"
                               "1,\"x\r\ny\"\r\n"
                               "\"\",\"q\"\"\"\r\n"
                               "3,last");
  REQUIRE(t.header() == std::vector<std::string>{"a", "b"});
  REQUIRE(t.row_count() == 3);
  REQUIRE(t.rows()[0][1].text() == "x\r\ny");
  REQUIRE(t.rows()[1][0].text().empty());
  REQUIRE(t.rows()[1][1].text() == "q\"");
  REQUIRE(t.rows()[2][1].text() == "last");
  REQUIRE(t.rows()[2][0].is_string()); // parsed cells are text until asked for a number
}

TEST_CASE("parse_csv rejects malformed text with the source and line", "[io][csv]") {
  REQUIRE_THROWS_WITH(parse_csv("", "runs.csv"), Catch::Contains("runs.csv") && Catch::Contains("empty"));
  REQUIRE_THROWS_WITH(parse_csv("a,b\n1,2\n3\n", "runs.csv"),
                      Catch::Contains("runs.csv: line 3") && Catch::Contains("1 fields, the header has 2"));
  REQUIRE_THROWS_WITH(parse_csv("a\n\"open\nstill open\n"), Catch::Contains("line 2: unterminated"));
  REQUIRE_THROWS_WITH(parse_csv("a\n\"x\"y\n"), Catch::Contains("text after a closing quote"));
  REQUIRE_THROWS_WITH(parse_csv("a\nx\"y\n"), Catch::Contains("quote inside an unquoted field"));
  REQUIRE_THROWS_WITH(parse_csv("a\nabc\n").rows()[0][0].number(), Catch::Contains("'abc' is not a number"));
  REQUIRE_THROWS_AS(parse_csv("a\n1.5x\n").rows()[0][0].number(), InputError);
}

// ------------------------------------------------------------------ time series

TEST_CASE("TimeSeriesWriter rewrites the whole file on flush and never leaves a temporary", "[io][csv]") {
  ScratchDir dir;
  const fs::path path = dir / "series.csv";
  TimeSeriesWriter series(path, {"time", "sigma_xy"});
  series.append({0.0, -0.25});
  REQUIRE_FALSE(fs::exists(path)); // nothing is written before the first flush
  series.flush();
  REQUIRE(read_file(path) == "time,sigma_xy\n0,-0.25\n");
  series.append({0.5, -0.3});
  series.append({1.0, -0.35});
  REQUIRE(read_file(path) == "time,sigma_xy\n0,-0.25\n"); // the file holds the last flushed state
  series.flush();
  REQUIRE(read_file(path) == "time,sigma_xy\n0,-0.25\n0.5,-0.3\n1,-0.35\n");
  REQUIRE(series.row_count() == 3);
  REQUIRE(dir.entries() == Names{"series.csv"});
  REQUIRE_THROWS_AS(series.append({1.0}), std::logic_error);
  REQUIRE(parse_csv(read_file(path)).row_count() == 3);
}

TEST_CASE("TimeSeriesWriter flushes unflushed rows when destroyed and reports bad folders on flush", "[io][csv]") {
  ScratchDir dir;
  {
    TimeSeriesWriter series(dir / "series.csv", {"step"});
    series.append({1});
    TimeSeriesWriter moved(std::move(series)); // only the moved-to writer owns the file
    moved.append({2});
  }
  REQUIRE(read_file(dir / "series.csv") == "step\n1\n2\n");
  TimeSeriesWriter bad(dir / "missing" / "series.csv", {"step"});
  REQUIRE_THROWS_WITH(bad.flush(), Catch::Contains("missing"));
  bad.append({1}); // the destructor's flush fails silently; it must not throw
}

TEST_CASE("temporaries of killed writers are removed and a live writer's are kept", "[io][atomic]") {
  bagnold::test::ScratchDir dir("stale");
  const std::string dead = ".summary.csv.999999999-3-ab12.tmp"; // beyond any pid_max: no such process
  const std::string live = fmt::format(".summary.csv.{}-0-cd34.tmp", ::getpid());
  for (const auto& name : {dead, live, std::string("notes.tmp"), std::string("summary.csv")})
    bagnold::write_file_atomically(dir / name, "x");
  CHECK(bagnold::remove_stale_temporaries(dir.path()) == 1);
  CHECK(dir.entries() == std::vector<std::string>{live, "notes.tmp", "summary.csv"});
}

TEST_CASE("read_file reads a device or pipe up to a limit and refuses one that does not end", "[io]") {
  CHECK(read_file("/dev/null").empty()); // a device that ends
  try {
    (void)read_file("/dev/zero", "case file"); // one that never does: refused, not read forever
    FAIL("no InputError");
  } catch (const InputError& e) {
    const std::string message = e.what();
    CHECK_THAT(message, Catch::Contains("cannot read case file '/dev/zero'") && Catch::Contains("not a regular file") &&
                            Catch::Contains("64 MiB"));
  }
  test::ScratchDir dir("read-file");
  CHECK_THROWS_WITH(read_file(dir.path()), Catch::Contains("it is a folder"));
}
