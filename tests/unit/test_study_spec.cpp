// Study files, sweeps and the matched cases a study builds from them.
#include <catch2/catch.hpp>

#include <cmath>
#include <set>

#include "common/errors.hpp"
#include "common/material.hpp"
#include "studies/matched_cases.hpp"
#include "studies/regime_tables.hpp"
#include "studies/study_spec.hpp"
#include "studies/tangential_calibration.hpp"

using namespace bagnold;
using namespace bagnold::studies;
using Catch::Matchers::Contains;

namespace {

const char* small_study = R"(
[study]
name = small
tolerance = 0.08

[state]
N = 100
seed = 7

[material]
e = 0.8
mu = 0.3

[run]
warmup_strain = 0.5
measure_strain = 1

[sweep]
state.nu = 0.3, 0.4
flow.kstar = logspace(1e3, 1e5, 3)
)";

} // namespace

TEST_CASE("sweep values: lists and even log and linear ranges with their ends", "[study]") {
  CHECK(parse_sweep_values("sweep.x", " 0.3, 0.4 ,0.5") == std::vector<std::string>{"0.3", "0.4", "0.5"});
  CHECK(parse_sweep_values("sweep.x", "logspace(1e2, 1e6, 5)") ==
        std::vector<std::string>{"100", "1000", "10000", "100000", "1000000"});
  CHECK(parse_sweep_values("sweep.x", "linspace(0.3, 0.6, 4)") == std::vector<std::string>{"0.3", "0.4", "0.5", "0.6"});
  CHECK(parse_sweep_values("sweep.x", "logspace(10, 10, 1)") == std::vector<std::string>{"10"});
  CHECK(parse_sweep_values("sweep.x", "linear") == std::vector<std::string>{"linear"});
}

TEST_CASE("bad sweep values are refused with the field and the reason", "[study]") {
  CHECK_THROWS_WITH(parse_sweep_values("sweep.state.nu", "0.3,,0.4"), Contains("sweep.state.nu") && Contains("empty"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.state.nu", "0.3, 0.3"), Contains("twice"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.state.nu", "0.3, 0.30"), Contains("twice") && Contains("0.30"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.flow.kstar", "logspace(0, 1e6, 3)"), Contains("positive"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.flow.kstar", "logspace(1, 1e6, 2.5)"), Contains("integer"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.flow.kstar", "logspace(1, 1e6)"), Contains("three arguments"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.flow.kstar", "logspace(1, 1e6, 3"),
                    Contains("does not close its parenthesis"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.flow.kstar", "logspace(1, 1e6, 3) junk"),
                    Contains("has text after its closing parenthesis"));
  // One value of two different ends: the second end had been dropped without a word.
  CHECK_THROWS_WITH(parse_sweep_values("sweep.flow.kstar", "logspace(1e3, 1e4, 1)"),
                    Contains("sweep.flow.kstar") && Contains("n = 1 gives one value") && Contains("differ"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.state.nu", "linspace(0.3, 0.5, 1)"), Contains("differ"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.flow.kstar", "linspace(a, 1, 3)"), Contains("not a number"));
  // A range whose ends are equal lists one point several times.
  CHECK_THROWS_WITH(parse_sweep_values("sweep.flow.kstar", "linspace(1e4, 1e4, 3)"), Contains("twice"));
  CHECK_THROWS_WITH(parse_sweep_values("sweep.flow.kstar", "logspace(1e4, 1e4, 2)"), Contains("twice"));
}

TEST_CASE("a linear range near the largest double gives its ends, not NaN", "[study]") {
  // a + f (b - a) overflowed: b - a = -inf, and the first value 1e308 + 0 x (-inf) was NaN.
  CHECK(parse_sweep_values("sweep.x", "linspace(1e308, -1e308, 3)") ==
        std::vector<std::string>{"1e+308", "0", "-1e+308"});
  CHECK_THROWS_WITH(parse_sweep_values("sweep.x", "linspace(1, 1e309, 3)"),
                    Contains("sweep.x") && Contains("not a number"));
}

TEST_CASE("a study file splits into settings, base case and sweep", "[study]") {
  const auto spec = parse_study(small_study);
  CHECK(spec.settings.name == "small");
  CHECK(spec.settings.rules.tolerance == 0.08);
  CHECK(spec.settings.hard_tc_fraction == 0.01);
  CHECK(spec.settings.tc_elastic_limit == 0.025);
  CHECK(spec.settings.calibrate_beta0);
  REQUIRE(spec.sweep.size() == 2);
  CHECK(spec.sweep[0].key == "state.nu");
  CHECK(spec.sweep[1].values.size() == 3);
  CHECK_THAT(spec.base_case, Contains("[material]") && Contains("mu = 0.3") && !Contains("[sweep]"));
  CHECK_THAT(settings_ini(spec), Contains("tolerance = 0.08") && Contains("flow.kstar = 1000, 10000, 100000"));
  // The written settings read back the same.
  const auto again = parse_study(settings_ini(spec) + spec.base_case);
  CHECK(again.sweep == spec.sweep);
  CHECK(again.settings.rules.tolerance == spec.settings.rules.tolerance);
}

TEST_CASE("overrides reach the settings the sweep and the base case", "[study]") {
  const auto spec = parse_study(small_study, {"study.tolerance=0.02", "sweep.state.nu=0.5", "material.e=0.9",
                                              "sweep.material.mu=0.1,0.5", "study.hard_beta0=closed-form"});
  CHECK(spec.settings.rules.tolerance == 0.02);
  CHECK_FALSE(spec.settings.calibrate_beta0);
  REQUIRE(spec.sweep.size() == 3);
  CHECK(spec.sweep[0].values == std::vector<std::string>{"0.5"});
  CHECK(spec.sweep[2].key == "material.mu");
  CHECK(spec.base_overrides == std::vector<std::string>{"material.e=0.9"});
}

TEST_CASE("bad study settings name the key and what is allowed", "[study]") {
  CHECK_THROWS_WITH(parse_study("[study]\ntolerance = 2\n"), Contains("study.tolerance") && Contains("2"));
  CHECK_THROWS_WITH(parse_study("[study]\ntolerence = 0.1\n"), Contains("study.tolerence") && Contains("tolerance"));
  CHECK_THROWS_WITH(parse_study("[study]\nhard_bridge = maybe\n"),
                    Contains("study.hard_bridge") && Contains("on or off"));
  CHECK_THROWS_WITH(parse_study("[study]\nhard_tc_fraction = 0\n"), Contains("study.hard_tc_fraction"));
  // A word where a number belongs: the range as well (it had said only "is not a number").
  CHECK_THROWS_WITH(parse_study("[study]\ntolerance = abc\n"),
                    Contains("study.tolerance = 'abc' is not a number") && Contains("(0, 1)"));
  CHECK_THROWS_WITH(parse_study("[study]\nerror_multiplier = x\n"), Contains("[0, inf)"));
  CHECK_THROWS_WITH(parse_study("[study]\nquasistatic_slope = x\n"), Contains("(-1, 0.5)"));
  CHECK_THROWS_WITH(parse_study("[study]\npersistent_stress_fraction = x\n"), Contains("[0, 1]"));
  CHECK_THROWS_WITH(parse_study("[study]\nhard_tc_fraction = x\n"), Contains("[1e-09, 1]"));
  CHECK_THROWS_WITH(parse_study("[study]\ntc_elastic_limit = x\n"), Contains("(0, 1]"));
  CHECK_THROWS_WITH(parse_study("[study]\nhard_beta0 = guess\n"), Contains("calibrated or closed-form"));
  CHECK_THROWS_WITH(parse_study("[sweep]\nengine.type = soft, hard\n"), Contains("cannot be swept"));
  CHECK_THROWS_WITH(parse_study("[sweep]\nengine.tc = 1, 2\n"), Contains("cannot be swept"));
  CHECK_THROWS_WITH(parse_study("[sweep]\nnu = 1, 2\n"), Contains("section.key"));
  CHECK_THROWS_WITH(parse_study(small_study, {"state.nu=0.5"}), Contains("swept") && Contains("sweep.state.nu"));
  CHECK_THROWS_WITH(parse_study(small_study, {"engine.type=hard"}), Contains("sets engine.type itself"));
  CHECK_THROWS_WITH(parse_study("[study]\nname = a\nname = b\n"), Contains("twice"));
  // The hard cases' engine keys belong to the study: neither set, swept nor written in the base case.
  CHECK_THROWS_WITH(parse_study(small_study, {"engine.beta0=0.5"}), Contains("study.hard_beta0"));
  CHECK_THROWS_WITH(parse_study(small_study, {"engine.tc_share_limit=0.5"}), Contains("study.tc_elastic_limit"));
  CHECK_THROWS_WITH(parse_study("[sweep]\nengine.beta0 = 0.3, 0.9\n"), Contains("cannot be swept"));
  CHECK_THROWS_WITH(parse_study("[engine]\ntc = 1e-4\n"),
                    Contains("line 2") && Contains("engine.tc is set by the study"));
}

TEST_CASE("the matched cases: a soft case per stiffness and one hard limit per series", "[study]") {
  const auto cases = expand_study(parse_study(small_study));
  REQUIRE(cases.size() == std::size_t{2} * (3 + 1));
  std::set<std::string> ids;
  for (const auto& c : cases) ids.insert(c.id);
  CHECK(ids.size() == cases.size());
  CHECK(cases[0].id == "soft-nu0.3-kstar1000");
  CHECK(cases[3].id == "hard-nu0.3");
  CHECK(cases[3].role == CaseRole::hard_limit);
  CHECK(std::isinf(cases[3].map_kstar));
  CHECK(cases[4].series == "nu=0.4");
  for (std::size_t i = 0; i < cases.size(); ++i) CHECK(cases[i].index == i);
  // Same state and protocol; the hard limit is the stiffest soft case with the TC time a hundredth of its t_c.
  const auto& stiffest = cases[2];
  const auto& hard = cases[3];
  CHECK(stiffest.map_kstar == Approx(1e5));
  CHECK(hard.resolved.engine.type == EngineType::hard);
  CHECK(hard.resolved.state == stiffest.resolved.state);
  CHECK(hard.resolved.material == stiffest.resolved.material);
  CHECK(hard.resolved.run == stiffest.resolved.run);
  CHECK(hard.resolved.flow == stiffest.resolved.flow);
  CHECK(*hard.resolved.engine.tc == Approx(0.01 * stiffest.contact_time).epsilon(1e-12));
  CHECK(*hard.resolved.engine.tc_share_limit == 0.025);
  // t_c gammadot = 1.6075 / sqrt(k*) for light damping (VALIDATION.md), within the damping correction.
  CHECK(stiffest.contact_time * std::sqrt(1e5) == Approx(1.6075).epsilon(0.03));
  // The hard law: realised e and mu of the soft law, beta0 calibrated and recorded beside the closed form.
  CHECK(hard.beta0_closed_form ==
        Approx(Material(material_input(stiffest.resolved)).sticking_tangential_restitution()));
  CHECK(*hard.resolved.engine.beta0 < hard.beta0_closed_form);
  CHECK(cases[0].hash != cases[1].hash);
  CHECK(cases[0].hash.size() == 16);
}

TEST_CASE("the bridge adds a hard case at every stiffness with that stiffness's contact time", "[study]") {
  const auto cases = expand_study(parse_study(small_study, {"study.hard_bridge=on", "sweep.state.nu=0.3"}));
  REQUIRE(cases.size() == 3 + 1 + 3);
  for (int i = 0; i < 3; ++i) {
    const auto& bridge = cases[4 + i];
    CHECK(bridge.role == CaseRole::hard_bridge);
    CHECK(bridge.map_kstar == cases[i].map_kstar);
    CHECK(*bridge.resolved.engine.tc == Approx(cases[i].contact_time));
    CHECK(bridge.id == "bridge" + cases[i].id.substr(4));
  }
}

TEST_CASE("physical inputs: a fixed K and a range of shear rates give k* = K / (rho_p d^3 gammadot^2)", "[study]") {
  const auto cases = expand_study(
      parse_study("[state]\nN = 100\nnu = 0.3\n[material]\ne = 0.9\nd = 0.002\nrho_p = 2500\n[flow]\nK = 2000\n"
                  "[run]\nmeasure_strain = 1\n[sweep]\nflow.shear_rate = 10, 100\n"));
  REQUIRE(cases.size() == 3);
  // Sorted by k*: the slower shear is the stiffer case.
  CHECK(cases[0].map_kstar == Approx(2000 / (2500 * 8e-9 * 1e4)));
  CHECK(cases[1].map_kstar == Approx(2000 / (2500 * 8e-9 * 1e2)));
  CHECK(cases[2].resolved.flow.shear_rate == 10);
  CHECK(cases[0].series == "nu=0.3");
}

TEST_CASE("studies that cannot make a map are refused before anything runs", "[study]") {
  CHECK_THROWS_WITH(expand_study(parse_study("[state]\nN = 100\nnu = 0.3\n[material]\ne = 0.9\n[flow]\nshear_rate = 0\n"
                                             "K = 100\n[run]\nmeasure_time = 1\n")),
                    Contains("needs shear"));
  CHECK_THROWS_WITH(expand_study(parse_study(small_study, {"material.e=1.5"})),
                    Contains("case soft-nu0.3-kstar1000") && Contains("material.e"));
  CHECK_THROWS_WITH(expand_study(parse_study(small_study, {"sweep.state.nu=0.9"})), Contains("nu"));
  CHECK_THROWS_WITH(
      expand_study(parse_study("[state]\nN = 100\nnu = 0.3\n[material]\ne = 0.9\n[flow]\nK = 100\n"
                               "[run]\nmeasure_strain = 1\n[sweep]\nflow.shear_rate = 1, 2\nmaterial.rho_p = 1, 4\n")),
      Contains("same k*"));
  // A sweep key no case has is named as the sweep's, not as a --set of its first case.
  CHECK_THROWS_WITH(expand_study(parse_study(small_study, {"sweep.state.bogus=1,2"})),
                    Contains("sweep.state.bogus does not name a case key: [state] has D, N, nu"));
  CHECK_THROWS_WITH(expand_study(parse_study(small_study, {"sweep.foo.bar=1,2"})),
                    Contains("sweep.foo.bar does not name a case key: there is no section [foo]"));
  CHECK_THROWS_WITH(expand_study(parse_study(small_study, {"sweep.engine.tc_share_limit=0.1,0.2"})),
                    Contains("study.tc_elastic_limit sets it for the hard limit case"));
  // Distinct only in round-off: the slope between them would be NaN.
  CHECK_THROWS_WITH(expand_study(parse_study(small_study, {"sweep.flow.kstar=1000,1000.0000000000001"})),
                    Contains("k* = 1000 and 1000.0000000000001, the same to 1e-6"));
  CHECK_NOTHROW(expand_study(parse_study(small_study, {"sweep.flow.kstar=1000,1000.01"})));
}

TEST_CASE("a swept key set to none is dropped: a Hertz map from the embedded study", "[study]") {
  const std::vector<std::string> hertz{"material.law=hertz", "material.poisson_ratio=0.3"};
  // Hertz beside the embedded k* sweep is refused, naming the swept keys and the way out.
  auto with_modulus = hertz;
  with_modulus.emplace_back("material.youngs_modulus=1e6");
  CHECK_THROWS_WITH(expand_study(parse_study(default_study_text(true), with_modulus)),
                    Contains("flow.kstar = 100 is not used with material.law = hertz") &&
                        Contains("the study sweeps state.nu, flow.kstar: --set sweep.KEY=none drops a swept key"));
  auto swept = hertz;
  swept.insert(swept.end(), {"sweep.flow.kstar=none", "sweep.material.youngs_modulus=1e4,1e6,1e8"});
  const auto spec = parse_study(default_study_text(true), swept);
  REQUIRE(spec.sweep.size() == 2);
  CHECK(spec.sweep[0].key == "state.nu");
  CHECK(spec.sweep[1].key == "material.youngs_modulus");
  const auto cases = expand_study(spec);
  CHECK(cases.size() == std::size_t{2} * (3 + 1));
  for (const auto& c : cases) {
    CHECK(c.resolved.material.law == ContactLawKind::hertz);
    CHECK_FALSE(c.resolved.flow.kstar.has_value());
  }
  // The hint only where the message names a swept key.
  try {
    expand_study(parse_study(default_study_text(true), {"run.checkpoint_interval=-1"}));
    FAIL("a negative checkpoint interval was accepted");
  } catch (const InputError& e) {
    CHECK_THAT(e.what(), Contains("run.checkpoint_interval") && !Contains("--set sweep.KEY=none"));
  }
  // A key the study does not sweep.
  CHECK_THROWS_WITH(
      parse_study(default_study_text(true), {"sweep.flow.K=none"}),
      Contains("--set sweep.flow.K=none: the study does not sweep flow.K (it sweeps state.nu, flow.kstar)"));
}

TEST_CASE("a study whose hard runs outlast their clock is refused before any case runs, without an N that "
          "would not help",
          "[study]") {
  // The box first: N = 20 is too small for the hard engine's cells, and the N named fits them.
  CHECK_THROWS_WITH(
      expand_study(parse_study(default_study_text(true), {"state.N=20", "run.measure_strain=1e11",
                                                          "run.checkpoint_interval=0", "run.sample_interval=1e6"})),
      Contains("fits every case of the study"));
  // Then the clock: 1e11 strain units are past 10^12 / N at N = 250, and no larger N helps.
  try {
    expand_study(parse_study(default_study_text(true),
                             {"run.measure_strain=1e11", "run.checkpoint_interval=0", "run.sample_interval=1e6"}));
    FAIL("a run past its clock was accepted");
  } catch (const InputError& e) {
    CHECK_THAT(e.what(),
               Contains("past what it resolves") && Contains("at most 4e+09") && !Contains("fits every case"));
  }
}

TEST_CASE("the embedded studies build: the default map and the quick one", "[study]") {
  const auto full = expand_study(parse_study(default_study_text(false)));
  CHECK(full.size() == std::size_t{6} * (5 + 1));
  const auto quick = expand_study(parse_study(default_study_text(true)));
  CHECK(quick.size() == std::size_t{2} * (3 + 1));
  for (const auto& c : full) {
    CHECK(c.resolved.material.e == 0.7);
    CHECK(c.resolved.material.mu == 0.5);
    CHECK(c.resolved.state.D == 3);
  }
}

TEST_CASE("beta0 calibration: the closed form where contacts stick and more loss where the spring slips", "[study]") {
  MaterialInput in;
  in.restitution = 0.7;
  in.friction = 0.5;
  in.kstar = 1e5;
  const auto cal = calibrate_tangential_restitution(Material(in), 0.02);
  REQUIRE(cal.samples.size() > 10);
  // Small angles stick: beta = -cos(omega_t t_c), the closed form (to the time step's error).
  CHECK(cal.samples.front().beta_soft == Approx(cal.beta0_closed_form).margin(0.01));
  // Grazing impacts slide in both models alike.
  CHECK(cal.samples.back().beta_soft == Approx(cal.samples.back().beta_walton_closed_form).margin(0.02));
  CHECK(cal.loss_soft > cal.loss_closed_form);
  CHECK(cal.beta0 < cal.beta0_closed_form);
  CHECK(cal.beta0 > 0.5);
  // The calibrated Walton model loses what the soft law loses, by construction checked independently.
  const CollisionLaw law = CollisionLaw::rough(0.7, 0.5, cal.beta0);
  double loss = 0, norm = 0;
  for (const auto& s : cal.samples) {
    const double w = std::sin(s.angle) * std::cos(s.angle);
    const double b = law.tangential_restitution(std::cos(s.angle), std::sin(s.angle), 0.4);
    loss += w * (1 - b * b) * std::sin(s.angle) * std::sin(s.angle);
    norm += w;
  }
  CHECK(loss / norm == Approx(cal.loss_soft).epsilon(1e-9));
  // A tangential dashpot in the soft cases dissipates more at every sticking angle: the calibration
  // sees it (it had always been calibrated without one), and beta0 falls.
  const auto damped = calibrate_tangential_restitution(Material(in), 0.02, 2.0);
  CHECK(damped.loss_soft > cal.loss_soft + 0.01);
  CHECK(damped.beta0 < cal.beta0 - 0.05);
  in.friction = 0.0;
  CHECK(calibrate_tangential_restitution(Material(in), 0.02).beta0 == -1.0);
}

TEST_CASE("cases.csv records read back to the same table", "[study]") {
  const auto cases = expand_study(parse_study(small_study, {"sweep.state.nu=0.3"}));
  CsvTable soft_summary({"state", "tau_bagnold", "tau_bagnold_err"});
  soft_summary.add_row({"ok", 0.25, 0.01});
  CsvTable hard_summary({"state", "tau_bagnold", "collisions"});
  hard_summary.add_row({"ok", 0.26, 1000});
  std::vector<CaseRecord> records{case_record(cases[3], &hard_summary, "ok"),
                                  case_record(cases[0], &soft_summary, "ok"),
                                  case_record(cases[1], nullptr, "failed", "no, it broke")};
  const CsvTable table = cases_table(records);
  CHECK(table.header()[0] == "case_index");
  REQUIRE(table.row_count() == 3);
  CHECK(table.at(0, "case_id").text() == "soft-nu0.3-kstar1000"); // sorted by case_index
  CHECK(table.at(1, "error").text() == "no, it broke");
  CHECK(table.at(2, "collisions").text() == "1000");
  CHECK(table.at(0, "collisions").text().empty());
  CHECK(table.at(0, "material_mu").text() == "0.3");
  CHECK(table.at(2, "engine_type").text() == "hard");
  const CsvTable again = cases_table(records_of(parse_csv(table.str())));
  CHECK(again.str() == table.str());
}
