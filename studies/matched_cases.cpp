#include "studies/matched_cases.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/case_setup.hpp"
#include "common/errors.hpp"
#include "common/material.hpp"
#include "engines/hard_particle/hard_run.hpp"
#include "engines/soft_particle/soft_run.hpp"
#include "studies/tangential_calibration.hpp"

namespace bagnold::studies {

namespace {

// One point of the product of some sweep axes: the override of each axis.
using Choice = std::vector<std::pair<const SweepAxis*, std::string>>;

std::vector<Choice> product(const std::vector<const SweepAxis*>& axes) {
  std::vector<Choice> out{Choice{}};
  for (const SweepAxis* axis : axes) {
    std::vector<Choice> next;
    for (const Choice& partial : out)
      for (const auto& value : axis->values) {
        Choice c = partial;
        c.emplace_back(axis, value);
        next.push_back(std::move(c));
      }
    out = std::move(next);
  }
  return out;
}

// The short name of a swept key in ids and series labels ("nu" for state.nu), or the full key
// where two sections share a name.
std::string short_name(const std::string& key, const std::vector<SweepAxis>& sweep) {
  const std::string name = key.substr(key.find('.') + 1);
  int same = 0;
  for (const auto& axis : sweep)
    if (axis.key.substr(axis.key.find('.') + 1) == name) ++same;
  return same > 1 ? key : name;
}

// Folder names stay portable: letters, digits and ". + - _" only.
std::string slug_value(const std::string& value) {
  std::string out;
  for (const char ch : value)
    out += (std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '+' || ch == '-') ? ch : '_';
  return out;
}

std::string slug(const Choice& choice, const std::vector<SweepAxis>& sweep) {
  std::string out;
  for (const auto& [axis, value] : choice) out += fmt::format("-{}{}", short_name(axis->key, sweep), slug_value(value));
  return out;
}

std::vector<std::string> overrides_of(const Choice& choice) {
  std::vector<std::string> out;
  for (const auto& [axis, value] : choice) out.push_back(fmt::format("{}={}", axis->key, value));
  return out;
}

// Seconds on one core, roughly: soft cases cost particle-steps at 5e7 per second at nu = 0.35,
// falling as exp(-10.2 (nu - 0.35)) with the contacts per particle (measured: 3.9e6 at 0.6); hard cases cost
// collisions at ~4e5 per second, with the collision frequency of dense hard spheres (Enskog:
// omega/gammadot ~ 10 nu g0 at T ~ (gammadot d)^2, Carnahan-Starling g0, steepened above nu = 0.5).
double estimate_cost(const Case& c, double contact_time) {
  const auto schedule = run_schedule(c);
  const double n = static_cast<double>(c.state.N);
  const double run_time = (schedule.warmup + schedule.measure) * schedule.time_per_unit;
  const double nu = c.state.nu.value_or(0.3);
  if (c.engine.type == EngineType::soft)
    return n * run_time / (c.engine.dt_fraction * contact_time) / (5e7 * std::exp(-10.2 * (nu - 0.35)));
  const double g0 =
      (1 - nu / 2) / std::pow(1 - nu, 3) * (nu > 0.5 ? std::pow(0.14 / std::max(0.645 - nu, 0.01), 1.5) : 1.0);
  return n * run_time * c.flow.shear_rate * 10 * nu * g0 / 4e5;
}

StudyCase make_case(const StudySpec& spec, const std::vector<std::string>& overrides, std::string id) {
  StudyCase sc;
  sc.id = std::move(id);
  // Later overrides replace earlier ones of the same key: the study's own (sweep values, engine)
  // come after the user's --set.
  std::vector<std::string> all;
  std::map<std::string, std::size_t> position;
  const auto key_of = [](const std::string& o) { return o.substr(0, o.find('=')); };
  for (const std::vector<std::string>* list :
       {&spec.base_overrides, static_cast<const std::vector<std::string>*>(&overrides)})
    for (const auto& o : *list) {
      const auto [it, fresh] = position.emplace(key_of(o), all.size());
      if (fresh) all.push_back(o);
      else all[it->second] = o;
    }
  try {
    sc.resolved = parse_case(spec.base_case, all, "the study's base case", "its --set and sweep values");
    check_case_can_run(sc.resolved);
  } catch (const InputError& e) {
    // The case is the base case with the --set and sweep values: a clash of keys may come from any of
    // them (flow.kstar swept beside material.law = hertz set), so the swept keys are named with a way out.
    // Said only where the message names a swept key.
    std::vector<std::string> swept;
    bool names_swept = false;
    for (const auto& axis : spec.sweep) {
      swept.push_back(axis.key);
      names_swept = names_swept || std::string_view(e.what()).find(axis.key) != std::string_view::npos;
    }
    throw InputError(fmt::format("case {}: {}{}", sc.id, e.what(),
                                 !names_swept ? std::string()
                                              : fmt::format(" (the study sweeps {}: --set sweep.KEY=none drops a "
                                                            "swept key, --set sweep.KEY=a,b,c sweeps another)",
                                                            fmt::join(swept, ", "))));
  }
  sc.text = to_ini(sc.resolved);
  sc.hash = fingerprint(sc.text);
  sc.nu = *sc.resolved.state.nu;
  return sc;
}

} // namespace

std::string_view to_string(CaseRole role) {
  switch (role) {
  case CaseRole::soft:
    return "soft";
  case CaseRole::hard_limit:
    return "hard_limit";
  case CaseRole::hard_bridge:
    return "hard_bridge";
  }
  return "?";
}

std::string fingerprint(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char b : bytes) {
    h ^= b;
    h *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", h);
}

std::vector<StudyCase> expand_study(const StudySpec& spec) {
  std::vector<const SweepAxis*> series_axes;
  std::vector<const SweepAxis*> stiffness_axes;
  for (const auto& axis : spec.sweep) (is_stiffness_key(axis.key) ? stiffness_axes : series_axes).push_back(&axis);
  // Counted before anything is built: three sweeps of 1000 values each had filled the memory with a
  // billion cases (and ignored a stop meanwhile) before the first ran.
  constexpr double most_soft_cases = 10000;
  double soft_cases = 1;
  std::string sizes;
  for (const auto& axis : spec.sweep) {
    soft_cases *= static_cast<double>(axis.values.size());
    sizes += fmt::format("{}sweep.{}: {}", sizes.empty() ? "" : " x ", axis.key, axis.values.size());
  }
  if (soft_cases > most_soft_cases)
    throw InputError(fmt::format("the sweep makes {:.0f} soft cases ({}), more than the {:.0f} a study runs: sweep "
                                 "fewer values",
                                 soft_cases, sizes, most_soft_cases));

  std::vector<StudyCase> cases;
  std::set<std::string> ids;
  const auto add = [&](StudyCase sc) {
    if (!ids.insert(sc.id).second)
      throw InputError(fmt::format("two cases of the study would be named {}: give distinct sweep values", sc.id));
    sc.index = cases.size();
    cases.push_back(std::move(sc));
  };

  for (const Choice& series_choice : product(series_axes)) {
    const std::string series_slug = slug(series_choice, spec.sweep);
    const auto series_overrides = overrides_of(series_choice);
    std::vector<StudyCase> soft;
    for (const Choice& stiffness_choice : product(stiffness_axes)) {
      auto overrides = series_overrides;
      for (auto& o : overrides_of(stiffness_choice)) overrides.push_back(std::move(o));
      overrides.emplace_back("engine.type=soft");
      const std::string tail = series_slug + slug(stiffness_choice, spec.sweep);
      StudyCase sc = make_case(spec, overrides, "soft" + tail);
      const Material material(material_input(sc.resolved));
      const auto kstar = material.kstar();
      if (!kstar)
        throw InputError(fmt::format("case {}: a regime map needs shear: flow.shear_rate = {} gives no k*", sc.id,
                                     sc.resolved.flow.shear_rate));
      sc.role = CaseRole::soft;
      sc.map_kstar = *kstar;
      sc.contact_time = material.contact_time();
      soft.push_back(std::move(sc));
    }
    std::sort(soft.begin(), soft.end(),
              [](const StudyCase& a, const StudyCase& b) { return a.map_kstar < b.map_kstar; });
    // Distinct beyond round-off: the slope of the elastic stress is a difference quotient in ln k*, and
    // two k* a few ulps apart (1000 and 1000.0000000000001) had given it as NaN.
    for (std::size_t i = 1; i < soft.size(); ++i)
      if (soft[i].map_kstar <= soft[i - 1].map_kstar * (1.0 + 1e-6))
        throw InputError(fmt::format(
            "cases {} and {} have {}: a series needs distinct stiffnesses (k* apart by more "
            "than 1e-6 of itself)",
            soft[i - 1].id, soft[i].id,
            soft[i].map_kstar == soft[i - 1].map_kstar
                ? fmt::format("the same k* = {}", soft[i].map_kstar)
                : fmt::format("k* = {} and {}, the same to 1e-6", soft[i - 1].map_kstar, soft[i].map_kstar)));
    // The series' label: its swept values, and always its solid fraction.
    std::string label = fmt::format("nu={}", soft.front().nu);
    for (const auto& [axis, value] : series_choice)
      if (axis->key != "state.nu") label += fmt::format(" {}={}", short_name(axis->key, spec.sweep), value);

    const auto hard_from = [&](const StudyCase& s, CaseRole role, double tc, std::string id) {
      auto overrides = series_overrides;
      // The soft case's stiffness keys stay: its Material gives the hard law (realised e, beta0).
      for (const auto& [key, value] : case_fields(s.resolved))
        if (is_stiffness_key(key) && !value.empty()) overrides.push_back(fmt::format("{}={}", key, value));
      overrides.emplace_back("engine.type=hard");
      overrides.push_back(fmt::format("engine.tc={}", tc));
      const Material material(material_input(s.resolved));
      const double beta0 = spec.settings.calibrate_beta0
                               ? calibrate_tangential_restitution(material, s.resolved.engine.dt_fraction,
                                                                  s.resolved.material.tangential_damping)
                                     .beta0
                               : material.hard_law().beta0;
      overrides.push_back(fmt::format("engine.beta0={}", beta0));
      // The bridge measures the TC model at a finite contact time on purpose: no limit there.
      if (role == CaseRole::hard_limit)
        overrides.push_back(fmt::format("engine.tc_share_limit={}", spec.settings.tc_elastic_limit));
      StudyCase h = make_case(spec, overrides, std::move(id));
      h.role = role;
      h.beta0_closed_form = material.hard_law().beta0;
      h.contact_time = tc;
      h.map_kstar = role == CaseRole::hard_limit ? INFINITY : s.map_kstar;
      return h;
    };
    std::vector<StudyCase> series_cases = soft;
    const StudyCase& stiffest = soft.back();
    series_cases.push_back(hard_from(stiffest, CaseRole::hard_limit,
                                     spec.settings.hard_tc_fraction * stiffest.contact_time, "hard" + series_slug));
    if (spec.settings.hard_bridge)
      for (const auto& s : soft)
        series_cases.push_back(
            hard_from(s, CaseRole::hard_bridge, s.contact_time, "bridge" + s.id.substr(std::string("soft").size())));
    for (const auto& c : cases)
      if (c.series == label)
        throw InputError(
            fmt::format("two series of the study are both labelled '{}': give distinct sweep values", label));
    for (auto& sc : series_cases) {
      sc.series = label;
      sc.cost = estimate_cost(sc.resolved, sc.contact_time);
      add(std::move(sc));
    }
  }
  // What each engine checks before its packing, once the study as a whole is known to make a map, so
  // that a case that cannot run stops the study before any case runs (a box too small for the hard
  // engine's cells had failed the hard cases after the soft ones had run).
  // A too small box is said for every hard case at once, with the N that fits them all (the first
  // case's N alone had failed at the next one, at another nu).
  std::size_t fitting = 0;
  const StudyCase* first_small = nullptr;
  for (const auto& sc : cases)
    if (const auto n = hard::state_n_that_fits(sc.resolved)) {
      fitting = std::max(fitting, *n);
      if (!first_small) first_small = &sc;
    }
  if (first_small) {
    try {
      hard::check_case_fits(first_small->resolved);
    } catch (const InputError& e) {
      throw InputError(
          fmt::format("case {}: {}; state.N = {} fits every case of the study", first_small->id, e.what(), fitting));
    }
  }
  for (const auto& sc : cases) {
    try {
      hard::check_case_fits(sc.resolved);
      soft::check_case_fits(sc.resolved);
    } catch (const InputError& e) {
      throw InputError(fmt::format("case {}: {}", sc.id, e.what()));
    }
  }
  return cases;
}

} // namespace bagnold::studies
