// bagnold collide: one head-on collision of two equal spheres under the linear spring-dashpot law,
// integrated at dt = dt_fraction * t_c, against the seed formulas Npb1 / Npb2.
#include <cstdio>
#include <optional>
#include <vector>

#include <boost/program_options.hpp>
#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/head_on_collision.hpp"
#include "common/io/csv.hpp"
#include "tools/commands.hpp"
#include "tools/options.hpp"

namespace bagnold::cli {

namespace po = boost::program_options;

namespace {
// The restitutions of the default table: the range the validation tests cover.
const std::vector<double> default_restitutions{0.1, 0.3, 0.5, 0.7, 0.9, 0.99};

std::vector<std::string> header() {
  return {"engine",      "law",         "dimension",  "stiffness",   "damping",          "mass",
          "vn",          "dt_fraction", "phase",      "e_predicted", "e_measured", "e_error",
          "tc_predicted", "tc_measured", "tc_error",  "steps_in_contact"};
}
} // namespace

int collide(const Arguments& args) {
  po::options_description options("bagnold collide [options]\n\n"
                                  "One head-on collision of two equal spheres, integrated with velocity Verlet at\n"
                                  "dt = dt_fraction * t_c, the contact beginning a fraction `phase` into a step.\n"
                                  "Prints a CSV table: predicted (Npb1/Npb2) and measured restitution e and\n"
                                  "contact time t_c; e_error = measured - predicted, tc_error = measured/predicted - 1.\n"
                                  "Without --e, one row for each e in 0.1 0.3 0.5 0.7 0.9 0.99.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "engine", po::value<std::string>()->default_value("soft"), "soft (the contact law) | hard (not built yet)")(
      "K", po::value<double>(), "normal spring stiffness (default 1e5; or give --tc)")(
      "tc", po::value<double>(), "undamped-law contact time (Npb2) instead of K")(
      "e", po::value<double>(), "normal restitution, (0, 1]")(
      "mass", po::value<double>()->default_value(1.0), "mass m_p of each sphere")(
      "radius", po::value<double>()->default_value(0.5), "radius of each sphere")(
      "vn", po::value<double>()->default_value(1.0), "normal approach speed")(
      "dt-fraction", po::value<double>()->default_value(0.02), "time step as a fraction of t_c, (0, 0.5]")(
      "phase", po::value<double>()->default_value(0.0), "contact begins this fraction into a step, [0, 1)")(
      "clamp", po::bool_switch(), "clamp the normal force at zero (no attraction): realised e")(
      "dimension", po::value<int>()->default_value(3), "2 (disks) or 3 (spheres)");
  const auto vm = parse_options(args, options);
  if (vm.count("help")) {
    print_help(options);
    return exit_ok;
  }
  const auto engine = vm["engine"].as<std::string>();
  if (engine == "hard") {
    fmt::print(stderr, "bagnold collide: the hard-particle engine is not built yet (its issue has not landed); "
                       "use --engine soft\n");
    return exit_not_built;
  }
  if (engine != "soft") fail_input("--engine", engine, "soft or hard");
  if (vm.count("K") && vm.count("tc")) throw InputError("--K and --tc are both given: give one of them");

  HeadOnCollisionSetup base;
  base.mass = require_in_range("--mass", vm["mass"].as<double>(), Range::positive());
  base.radius = vm["radius"].as<double>();
  base.approach_speed = vm["vn"].as<double>();
  base.dt_fraction = vm["dt-fraction"].as<double>();
  base.phase = vm["phase"].as<double>();
  base.clamp_attraction = vm["clamp"].as<bool>();
  base.dimension = vm["dimension"].as<int>();
  const PairMass pair = PairMass::equal(base.mass);

  const std::vector<double> restitutions =
      vm.count("e") ? std::vector<double>{require_in_range("--e", vm["e"].as<double>(), Range::open_closed(0.0, 1.0))}
                    : default_restitutions;
  if (vm.count("K")) require_in_range("--K", vm["K"].as<double>(), Range::positive());
  if (vm.count("tc")) require_in_range("--tc", vm["tc"].as<double>(), Range::positive());
  CsvTable table(header());
  for (double e : restitutions) {
    HeadOnCollisionSetup s = base;
    if (vm.count("tc")) {
      s.law = SpringDashpot::from_contact_time_and_restitution(vm["tc"].as<double>(), e, pair);
    } else {
      const double K = vm.count("K") ? vm["K"].as<double>() : 1e5;
      s.law = SpringDashpot::from_stiffness_and_restitution(K, e, pair);
    }
    const auto r = simulate_head_on_collision(s);
    table.add_row({std::string("soft"), std::string(s.clamp_attraction ? "linear-clamped" : "linear"),
                   static_cast<long long>(s.dimension), s.law.K, s.law.C, s.mass, s.approach_speed, s.dt_fraction,
                   s.phase, r.restitution_predicted, r.restitution_measured, r.restitution_error(),
                   r.contact_time_predicted, r.contact_time_measured, r.contact_time_error(),
                   static_cast<long long>(r.steps_in_contact)});
  }
  std::fputs(table.str().c_str(), stdout);
  return exit_ok;
}

} // namespace bagnold::cli
