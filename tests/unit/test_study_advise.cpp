// The regime map's figures (tools/plot_regime_map.py) on a synthetic study folder written here.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include "common/io/csv.hpp"
#include "tests/support/scratch_dir.hpp"

namespace {

namespace fs = std::filesystem;

// A map like the study writes it: series nu = 0.3 and 0.5 over k* = 1e2 ... 1e6, t_c omega ~ k*^-1/2,
// tau* approaching the hard limit as k* grows. Only the columns the readers use carry numbers.
void write_synthetic_figure_map(const fs::path& dir) {
  const std::vector<std::string> header = {
      "series",       "nu",        "kstar",          "soft_case_id",       "hard_case_id", "soft_state",
      "hard_state",   "tau_bagnold", "tau_bagnold_err", "tau_elastic",      "tau_elastic_err", "tc_omega",
      "tau_hard",     "tau_hard_err", "delta",          "delta_err",          "regime",       "reason"};
  bagnold::CsvTable map(header);
  bagnold::CsvTable boundary({"series", "nu", "boundary", "kstar_c", "kstar_c_low", "kstar_c_high", "tolerance"});
  for (const double nu : {0.3, 0.5}) {
    const double tau_hard = 2.0 * nu;
    const double kstar_c = nu < 0.4 ? 1e3 : 1e4;
    for (int k = 2; k <= 6; ++k) {
      const double kstar = std::pow(10.0, k);
      const double delta = 0.05 * std::sqrt(kstar_c / kstar);
      const double tau = tau_hard * (1.0 + delta);
      const std::string id = fmt::format("soft-{}-{}", nu, k);
      map.add_row({fmt::format("nu={}", nu), nu, kstar, id, fmt::format("hard-{}", nu), "ok", "ok", tau, 0.02 * tau,
                   tau / kstar, 0.02 * tau / kstar, 3.0 / std::sqrt(kstar), tau_hard, 0.01 * tau_hard, delta, 0.01,
                   delta <= 0.05 ? "inertial" : "elastic-inertial", "synthetic"});
    }
    boundary.add_row({fmt::format("nu={}", nu), nu, "crossed", kstar_c, kstar_c / 2, kstar_c * 2, 0.05});
  }
  map.write(dir / "regime_map.csv");
  boundary.write(dir / "boundary.csv");
}

int shell(const std::string& command) { return std::system(command.c_str()); }

} // namespace

TEST_CASE("plot_regime_map.py draws both figures of a synthetic study folder", "[advise][plot]") {
  if (shell("/usr/bin/python3 -c 'import matplotlib, numpy' >/dev/null 2>&1") != 0) {
    WARN("skipped: /usr/bin/python3 cannot import matplotlib and numpy (Debian: apt-get install python3-matplotlib)");
    return;
  }
  const bagnold::test::ScratchDir dir("plot-regime-map");
  write_synthetic_figure_map(dir.path());
  const std::string script = std::string(BAGNOLD_SOURCE_DIR) + "/tools/plot_regime_map.py";
  for (const std::string format : {"png", "svg"}) {
    CAPTURE(format);
    REQUIRE(shell(fmt::format("/usr/bin/python3 '{}' '{}' --format {} >/dev/null", script, dir.path().string(),
                              format)) == 0);
    for (const std::string name : {"regime_map", "stress_vs_kstar"}) {
      const fs::path figure = dir / "figures" / fmt::format("{}.{}", name, format);
      CAPTURE(figure);
      REQUIRE(fs::is_regular_file(figure));
      CHECK(fs::file_size(figure) > 0);
    }
  }
  // Only the figures: no temporary left behind.
  CHECK(std::distance(fs::directory_iterator(dir / "figures"), fs::directory_iterator{}) == 4);
}

TEST_CASE("plot_regime_map.py refuses a folder without regime_map.csv", "[advise][plot]") {
  if (shell("/usr/bin/python3 -c 'import matplotlib, numpy' >/dev/null 2>&1") != 0) {
    WARN("skipped: /usr/bin/python3 cannot import matplotlib and numpy");
    return;
  }
  const bagnold::test::ScratchDir dir("plot-regime-map-empty");
  const std::string script = std::string(BAGNOLD_SOURCE_DIR) + "/tools/plot_regime_map.py";
  const int status = shell(fmt::format("/usr/bin/python3 '{}' '{}' 2>/dev/null", script, dir.path().string()));
  CHECK(status != 0);
  CHECK_FALSE(fs::exists(dir / "figures"));
}
