// bagnold collide: one binary collision of two equal spheres through the soft engine's own contact
// loop and integrator, head-on or oblique, against the seed formulas Npb1 / Npb2 and Walton's model.
#include <cmath>
#include <cstdio>
#include <vector>

#include <boost/program_options.hpp>
#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/geometry.hpp"
#include "common/io/csv.hpp"
#include "common/material.hpp"
#include "engines/soft_particle/pair_collision.hpp"
#include "tools/commands.hpp"
#include "tools/options.hpp"

namespace bagnold::cli {

namespace po = boost::program_options;

namespace {
// The restitutions of the default table: the range the validation tests cover.
const std::vector<double> default_restitutions{0.1, 0.3, 0.5, 0.7, 0.9, 0.99};

std::vector<std::string> header() {
  return {"engine",      "law",          "dimension",   "stiffness",          "damping",       "mass",
          "vn",          "angle",        "dt_fraction", "phase",              "e_predicted",   "e_measured",
          "e_error",     "tc_predicted", "tc_measured", "tc_error",           "beta_measured", "beta_walton",
          "spin_after",  "energy_loss"};
}

po::options_description describe() {
  po::options_description options(
      "bagnold collide [options]\n\n"
      "One binary collision of two equal spheres through the soft engine (velocity Verlet at\n"
      "dt = dt_fraction * t_c, contact beginning a fraction `phase` into a step). Prints a CSV table:\n"
      "predicted (Npb1/Npb2) and measured restitution e and contact time t_c, e_error = measured -\n"
      "predicted, tc_error = measured/predicted - 1; for oblique impacts (--angle) the tangential\n"
      "restitution beta = -g_t'/g_t of the contact point against Walton's model, and the spin after.\n"
      "Without --e, one row for each e in 0.1 0.3 0.5 0.7 0.9 0.99. Columns: docs/collide.md.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "engine", po::value<std::string>()->default_value("soft"), "soft | hard (not built yet)")(
      "K", po::value<double>(), "normal spring stiffness (default 1e5; or give --tc)")(
      "tc", po::value<double>(), "contact time (Npb2) instead of K")(
      "e", po::value<double>(), "normal restitution, (0, 1]")(
      "mass", po::value<double>()->default_value(1.0), "mass m_p of each sphere")(
      "radius", po::value<double>()->default_value(0.5), "radius of each sphere")(
      "vn", po::value<double>()->default_value(1.0), "approach speed |g|")(
      "angle", po::value<double>()->default_value(0.0), "impact angle in degrees, [0, 90)")(
      "mu", po::value<double>()->default_value(0.0), "Coulomb friction")(
      "ks-over-k", po::value<double>()->default_value(2.0 / 7.0), "tangential / normal spring")(
      "dt-fraction", po::value<double>()->default_value(0.02), "time step as a fraction of t_c, (0, 0.5]")(
      "phase", po::value<double>()->default_value(0.0), "contact begins this fraction into a step, [0, 1)")(
      "clamp", po::bool_switch(), "clamp the normal force at zero (no attraction): realised e")(
      "dimension", po::value<int>()->default_value(3), "2 (disks) or 3 (spheres)");
  return options;
}
} // namespace

int collide(const Arguments& args) {
  const auto options = describe();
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
  const int dimension = vm["dimension"].as<int>();
  if (dimension != 2 && dimension != 3)
    throw InputError(fmt::format("--dimension = {} is invalid: expected 2 or 3", dimension));
  const double mass = require_in_range("--mass", vm["mass"].as<double>(), Range::positive());
  const double radius = require_in_range("--radius", vm["radius"].as<double>(), Range::positive());
  const double degrees = require_in_range("--angle", vm["angle"].as<double>(), Range{0.0, 90.0, false, true});
  const std::vector<double> restitutions =
      vm.count("e") ? std::vector<double>{require_in_range("--e", vm["e"].as<double>(), Range::open_closed(0.0, 1.0))}
                    : default_restitutions;
  if (vm.count("K")) require_in_range("--K", vm["K"].as<double>(), Range::positive());
  if (vm.count("tc")) require_in_range("--tc", vm["tc"].as<double>(), Range::positive());

  soft::PairCollisionSetup setup;
  setup.approach_speed = vm["vn"].as<double>();
  setup.angle = degrees * pi / 180.0;
  setup.dt_fraction = vm["dt-fraction"].as<double>();
  setup.phase = vm["phase"].as<double>();
  setup.dimension = dimension;

  CsvTable table(header());
  for (double e : restitutions) {
    MaterialInput in;
    in.dimension = dimension;
    in.diameter = 2.0 * radius;
    in.density = mass / (dimension == 2 ? ball_volume<2>(radius) : ball_volume<3>(radius));
    in.restitution = e;
    in.friction = require_in_range("--mu", vm["mu"].as<double>(), Range::non_negative());
    in.ks_over_k = require_in_range("--ks-over-k", vm["ks-over-k"].as<double>(), Range::non_negative());
    in.clamp_attraction = vm["clamp"].as<bool>();
    in.shear_rate = 0.0;
    const PairMass pair = PairMass::equal(mass);
    in.stiffness = vm.count("tc") ? SpringDashpot::from_contact_time_and_restitution(vm["tc"].as<double>(), e, pair).K
                                  : (vm.count("K") ? vm["K"].as<double>() : 1e5);
    const Material material(in);
    const auto r = soft::simulate_pair_collision(material, setup);
    const double gn = std::cos(setup.angle), gt = std::sin(setup.angle);
    const double walton = gt > 0.0 ? material.hard_law().tangential_restitution(gn, gt, material.inertia_factor()) : NAN;
    table.add_row({"soft", in.clamp_attraction ? "linear-clamped" : "linear", static_cast<long long>(dimension),
                   material.normal_law().K, material.normal_law().C, mass, setup.approach_speed, degrees,
                   setup.dt_fraction, setup.phase, r.restitution_predicted, r.restitution_measured,
                   r.restitution_measured - r.restitution_predicted, r.contact_time_predicted,
                   r.contact_time_measured, r.contact_time_measured / r.contact_time_predicted - 1.0,
                   r.tangential_restitution, walton, r.spin_after, r.energy_loss_fraction});
  }
  std::fputs(table.str().c_str(), stdout);
  return exit_ok;
}

} // namespace bagnold::cli
