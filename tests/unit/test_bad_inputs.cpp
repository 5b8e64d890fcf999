// The bad-input catalogue (tests/bad_inputs/): every file is one malformed input with the command
// that reads it and what the message must say. Each must exit with status 2 (or the file's
// `# status:`), print every `# expect:` text, and leave no new file behind (no half-written result).
//
// File header lines: `# what:`, `# command:` (CASE = the file itself, OUT = a results folder, DIR = a
// scratch folder), `# setup:` (checkpoint-garbage, checkpoint-truncated, out-is-file), `# status:`,
// `# expect:` (any number; OUT and DIR are replaced as in the command).
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

#include "common/io/atomic_file.hpp"
#include "tests/support/scratch_dir.hpp"

namespace fs = std::filesystem;
using namespace bagnold;

namespace {

struct BadInput {
  fs::path file;
  std::string what, command, setup;
  int status = 2;
  std::vector<std::string> expects;
};

BadInput read_entry(const fs::path& file) {
  BadInput b;
  b.file = file;
  std::istringstream in(read_file(file));
  std::string line;
  while (std::getline(in, line)) {
    const auto value = [&](std::string_view tag) { return line.substr(tag.size()); };
    if (line.starts_with("# what: ")) b.what = value("# what: ");
    else if (line.starts_with("# command: ")) b.command = value("# command: ");
    else if (line.starts_with("# setup: ")) b.setup = value("# setup: ");
    else if (line.starts_with("# status: ")) b.status = std::stoi(value("# status: "));
    else if (line.starts_with("# expect: ")) b.expects.push_back(value("# expect: "));
  }
  return b;
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

std::set<std::string> files_under(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) out.insert(fs::relative(e.path(), dir).string());
  return out;
}

std::pair<int, std::string> run(const std::string& arguments) {
  // `timeout`: a hang is a failure too.
  const std::string command = "timeout 60 " + std::string(BAGNOLD_EXECUTABLE) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::string out;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) out += buffer.data();
  const int raw = pclose(pipe);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out};
}

} // namespace

TEST_CASE("every input of the bad-input catalogue is refused with its message and leaves nothing behind",
          "[bad-input]") {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(BAGNOLD_SOURCE_DIR) / "tests" / "bad_inputs"))
    if (e.path().extension() == ".ini") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  CHECK(files.size() >= 40);
  for (const auto& file : files) {
    const BadInput b = read_entry(file);
    DYNAMIC_SECTION(file.filename().string() << ": " << b.what) {
      REQUIRE_FALSE(b.command.empty());
      REQUIRE_FALSE(b.expects.empty());
      test::ScratchDir dir("bad-input");
      const fs::path out = dir / "out";
      if (b.setup == "checkpoint-garbage" || b.setup == "checkpoint-truncated") {
        fs::create_directories(out);
        write_file_atomically(out / "checkpoint.bin",
                              b.setup == "checkpoint-garbage" ? "garbage, not a checkpoint" : "BAGNOLD-CHECKPOINT");
      } else if (b.setup == "out-is-file") {
        write_file_atomically(out, "a file where the results folder should go");
      } else {
        REQUIRE(b.setup.empty());
      }
      const auto before = files_under(dir.path());
      const auto substitute = [&](const std::string& text) {
        return replace_all(replace_all(replace_all(text, "CASE", file.string()), "OUT", out.string()), "DIR",
                           dir.path().string());
      };
      const auto [status, message] = run(substitute(b.command));
      INFO("bagnold " << substitute(b.command) << "\n" << message);
      CHECK(status == b.status);
      for (const auto& expect : b.expects) CHECK_THAT(message, Catch::Contains(substitute(expect)));
      CHECK(files_under(dir.path()) == before);
    }
  }
}
