#include "studies/study_spec.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/errors.hpp"
#include "common/io/case_file.hpp"

namespace bagnold::studies {

namespace {

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

double parse_number(std::string_view field, std::string_view text) {
  const std::string t(trim(text));
  double value = 0.0;
  const auto [end, error] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || error != std::errc{} || end != t.data() + t.size() || !std::isfinite(value))
    throw InputError(fmt::format("{} = '{}' is not a number", field, text));
  return value;
}

// A number within range, or InputError naming the field, the text and the range.
double parse_in_range(std::string_view field, std::string_view text, const Range& range) {
  const std::string t(trim(text));
  double value = 0.0;
  const auto [end, error] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || error != std::errc{} || end != t.data() + t.size())
    throw InputError(fmt::format("{} = '{}' is not a number: expected a number in {}", field, text, range.str()));
  return require_in_range(field, value, range);
}

bool parse_on_off(std::string_view field, std::string_view text) {
  const auto t = trim(text);
  if (t == "on" || t == "true" || t == "yes") return true;
  if (t == "off" || t == "false" || t == "no") return false;
  fail_input(field, t, "on or off");
}

// Twelve significant digits: logspace(1e2, 1e6, 5) gives 10000, not 10000.000000000002, so that
// the values read as the user meant them (and name the cases so).
std::string tidy(double x) {
  double rounded = 0.0;
  const std::string text = fmt::format("{:.12g}", x);
  std::from_chars(text.data(), text.data() + text.size(), rounded);
  return fmt::format("{}", rounded);
}

struct StudyKey {
  std::string_view name;
  void (*set)(StudySettings&, std::string_view field, std::string_view text);
};

constexpr std::array<StudyKey, 9> study_keys{{
    {"name",
     [](StudySettings& s, std::string_view field, std::string_view text) {
       if (trim(text).empty()) fail_input(field, text, "a non-empty name");
       s.name = std::string(trim(text));
     }},
    {"tolerance",
     [](StudySettings& s, std::string_view field, std::string_view text) {
       s.rules.tolerance = parse_in_range(field, text, ClassificationRules::tolerance_range());
     }},
    {"error_multiplier",
     [](StudySettings& s, std::string_view field, std::string_view text) {
       s.rules.error_multiplier = parse_in_range(field, text, ClassificationRules::error_multiplier_range());
     }},
    {"quasistatic_slope",
     [](StudySettings& s, std::string_view field, std::string_view text) {
       s.rules.quasistatic_slope = parse_in_range(field, text, ClassificationRules::quasistatic_slope_range());
     }},
    {"persistent_stress_fraction",
     [](StudySettings& s, std::string_view field, std::string_view text) {
       s.rules.persistent_stress_fraction =
           parse_in_range(field, text, ClassificationRules::persistent_stress_fraction_range());
     }},
    {"hard_bridge", [](StudySettings& s, std::string_view field,
                       std::string_view text) { s.hard_bridge = parse_on_off(field, text); }},
    {"hard_tc_fraction",
     [](StudySettings& s, std::string_view field, std::string_view text) {
       s.hard_tc_fraction = parse_in_range(field, text, Range::closed(1e-9, 1.0));
     }},
    {"tc_elastic_limit",
     [](StudySettings& s, std::string_view field, std::string_view text) {
       s.tc_elastic_limit = parse_in_range(field, text, Range::open_closed(0.0, 1.0));
     }},
    {"hard_beta0",
     [](StudySettings& s, std::string_view field, std::string_view text) {
       const auto t = trim(text);
       if (t != "calibrated" && t != "closed-form") fail_input(field, t, "calibrated or closed-form");
       s.calibrate_beta0 = t == "calibrated";
     }},
}};

std::string study_key_names() {
  std::string out;
  for (const auto& k : study_keys) out += fmt::format("{}{}", out.empty() ? "" : ", ", k.name);
  return out;
}

void set_study_key(StudySettings& s, std::string_view name, std::string_view value) {
  const std::string field = fmt::format("study.{}", name);
  for (const auto& k : study_keys)
    if (k.name == name) return k.set(s, field, value);
  throw InputError(fmt::format("unknown key {} = '{}': [study] has {}", field, value, study_key_names()));
}

// The keys a study decides itself (which engine runs a case; the hard cases' TC time, beta0 and
// TC limit), and the setting that controls each.
std::string_view study_owned(std::string_view key) {
  if (key == "engine.type") return "the study runs every point with both engines";
  if (key == "engine.tc") return "study.hard_tc_fraction sets the hard cases' TC time";
  if (key == "engine.beta0") return "study.hard_beta0 sets the hard cases' beta0";
  if (key == "engine.tc_share_limit") return "study.tc_elastic_limit sets it for the hard limit case";
  return {};
}

void check_sweepable(std::string_view key) {
  if (const auto why = study_owned(key); !why.empty())
    throw InputError(fmt::format("sweep.{} cannot be swept: {}", key, why));
  if (key.find('.') == std::string_view::npos || key.front() == '.')
    throw InputError(fmt::format("sweep key '{}' does not name a case key: expected section.key, e.g. state.nu", key));
  // A key no case has (it had been reported for its first case, as '--set: unknown key').
  const auto fields = case_fields(Case{});
  if (std::none_of(fields.begin(), fields.end(), [&](const auto& f) { return f.first == key; })) {
    const std::string section(key.substr(0, key.find('.')));
    std::string known;
    for (const auto& [name, value] : fields)
      if (name.starts_with(section + ".")) known += (known.empty() ? "" : ", ") + name.substr(section.size() + 1);
    throw InputError(known.empty()
                         ? fmt::format("sweep.{} does not name a case key: there is no section [{}]", key, section)
                         : fmt::format("sweep.{} does not name a case key: [{}] has {}", key, section, known));
  }
}

void set_sweep(StudySpec& spec, std::string_view key, std::string_view text) {
  check_sweepable(key);
  SweepAxis axis{std::string(key), parse_sweep_values(fmt::format("sweep.{}", key), text)};
  for (auto& existing : spec.sweep)
    if (existing.key == key) {
      existing = std::move(axis);
      return;
    }
  spec.sweep.push_back(std::move(axis));
}

// Twice the same value, also as two spellings of one number (0.3 and 0.30) or from a range whose ends
// are equal (linspace(0.3, 0.3, 3)), would make two cases of one point.
std::vector<std::string> unique_values(std::string_view field, std::string_view text, std::vector<std::string> values) {
  std::map<std::string, std::string> seen;
  for (const auto& v : values) {
    double x = 0.0;
    const auto [end, error] = std::from_chars(v.data(), v.data() + v.size(), x);
    const std::string canonical = error == std::errc{} && end == v.data() + v.size() ? fmt::format("{}", x) : v;
    if (const auto [it, fresh] = seen.emplace(canonical, v); !fresh)
      throw InputError(fmt::format("{} = '{}' lists the same value twice ({} and {})", field, text, it->second, v));
  }
  return values;
}

} // namespace

std::vector<std::string> parse_sweep_values(std::string_view field, std::string_view text) {
  const auto t = trim(text);
  const bool log = t.starts_with("logspace(");
  if (log || t.starts_with("linspace(")) {
    if (t.back() != ')') {
      // Text after a closing parenthesis ("logspace(1, 10, 2) x") is not an unclosed one.
      const bool closed = t.find(')') != std::string_view::npos;
      throw InputError(fmt::format("{} = '{}' {}: expected {}(first, last, n)", field, text,
                                   closed ? "has text after its closing parenthesis" : "does not close its parenthesis",
                                   log ? "logspace" : "linspace"));
    }
    const auto inner = t.substr(9, t.size() - 10);
    const auto c1 = inner.find(',');
    const auto c2 = c1 == std::string_view::npos ? c1 : inner.find(',', c1 + 1);
    if (c2 == std::string_view::npos || inner.find(',', c2 + 1) != std::string_view::npos)
      throw InputError(fmt::format("{} = '{}' needs three arguments: {}(first, last, n)", field, text,
                                   log ? "logspace" : "linspace"));
    const double a = parse_number(field, inner.substr(0, c1));
    const double b = parse_number(field, inner.substr(c1 + 1, c2 - c1 - 1));
    const double n_real = parse_number(field, inner.substr(c2 + 1));
    if (n_real < 1 || n_real > 1000 || n_real != std::floor(n_real))
      throw InputError(fmt::format("{} = '{}': the number of values n = {} must be an integer in [1, 1000]", field,
                                   text, trim(inner.substr(c2 + 1))));
    if (log && (a <= 0 || b <= 0))
      throw InputError(fmt::format("{} = '{}': logspace needs positive ends (got {} and {})", field, text, a, b));
    // One value cannot hold two ends: the last would be dropped without a word.
    if (n_real == 1 && a != b)
      throw InputError(fmt::format("{} = '{}': n = 1 gives one value, but the ends {} and {} differ: use n >= 2, or "
                                   "the one value alone",
                                   field, text, a, b));
    const int n = static_cast<int>(n_real);
    std::vector<std::string> values;
    for (int i = 0; i < n; ++i) {
      const double f = n == 1 ? 0.0 : static_cast<double>(i) / (n - 1);
      // (1 - f) a + f b rather than a + f (b - a): b - a overflows for ends near the largest double.
      values.push_back(tidy(log ? std::exp((1.0 - f) * std::log(a) + f * std::log(b)) : (1.0 - f) * a + f * b));
    }
    return unique_values(field, text, std::move(values));
  }
  std::vector<std::string> values;
  std::string_view rest = t;
  while (true) {
    const auto comma = rest.find(',');
    const auto value = trim(rest.substr(0, comma));
    if (value.empty())
      throw InputError(fmt::format("{} = '{}' has an empty value: expected a list 'a, b, c', "
                                   "logspace(first, last, n) or linspace(first, last, n)",
                                   field, text));
    values.emplace_back(value);
    if (comma == std::string_view::npos) break;
    rest = rest.substr(comma + 1);
  }
  return unique_values(field, text, std::move(values));
}

bool is_stiffness_key(std::string_view key) {
  constexpr std::array<std::string_view, 7> stiffness{
      "flow.kstar", "flow.K",        "flow.shear_rate", "material.youngs_modulus", "material.poisson_ratio",
      "material.d", "material.rho_p"};
  for (const auto k : stiffness)
    if (k == key) return true;
  return false;
}

StudySpec parse_study(std::string_view ini_text, const std::vector<std::string>& overrides, std::string_view source) {
  StudySpec spec;
  if (ini_text.substr(0, 3) == "\xEF\xBB\xBF") ini_text.remove_prefix(3);
  std::string section;
  int number = 0;
  std::map<std::string, int> study_seen;
  while (!ini_text.empty()) {
    ++number;
    const auto eol = ini_text.find('\n');
    const std::string_view raw = ini_text.substr(0, eol);
    ini_text = eol == std::string_view::npos ? std::string_view{} : ini_text.substr(eol + 1);
    const auto line = trim(raw.substr(0, raw.find('#')));
    const auto where = [&] { return fmt::format("{}: line {}", source, number); };
    if (!line.empty() && line.front() == '[') {
      section = std::string(trim(line.substr(1, line.size() > 1 ? line.size() - 2 : 0)));
      if (section == "study" || section == "sweep") continue;
    } else if (section == "study" || section == "sweep") {
      if (line.empty()) continue;
      const auto eq = line.find('=');
      if (eq == std::string_view::npos) throw InputError(fmt::format("{}: '{}' is not 'key = value'", where(), line));
      const auto key = trim(line.substr(0, eq));
      const auto value = trim(line.substr(eq + 1));
      try {
        if (section == "study") {
          if (++study_seen[std::string(key)] > 1)
            throw InputError(fmt::format("study.{} is given twice: give it once", key));
          set_study_key(spec.settings, key, value);
        } else {
          for (const auto& axis : spec.sweep)
            if (axis.key == key) throw InputError(fmt::format("sweep.{} is given twice: give it once", key));
          set_sweep(spec, key, value);
        }
      } catch (const InputError& e) {
        throw InputError(fmt::format("{}: {}", where(), e.what()));
      }
      continue;
    }
    // Everything else is the base case, kept line for line so that case-file messages keep their
    // line numbers meaningful.
    if (const auto eq = line.find('='); eq != std::string_view::npos && !line.empty() && line.front() != '[') {
      const std::string key = fmt::format("{}.{}", section, trim(line.substr(0, eq)));
      if (const auto why = study_owned(key); !why.empty())
        throw InputError(fmt::format("{}: {} is set by the study, not in its base case ({})", where(), key, why));
    }
    spec.base_case.append(raw).push_back('\n');
  }
  std::map<std::string, std::string> set_before; // key -> the --set that gave it first
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    const std::string_view key =
        eq == std::string::npos ? std::string_view(o) : trim(std::string_view(o).substr(0, eq));
    if (const auto [it, fresh] = set_before.emplace(std::string(key), o); !fresh)
      throw InputError(fmt::format("--set {} is given twice ('{}' and '{}'): give it once", key, it->second, o));
    const std::string_view value =
        eq == std::string::npos ? std::string_view{} : trim(std::string_view(o).substr(eq + 1));
    if (key.starts_with("study.")) {
      set_study_key(spec.settings, key.substr(6), value);
    } else if (key.starts_with("sweep.") && value == "none") {
      // Drops a swept key (a study file's, or the embedded study's: its flow.kstar, for a Hertz map
      // swept in material.youngs_modulus instead).
      const std::string_view swept = key.substr(6);
      const auto it =
          std::find_if(spec.sweep.begin(), spec.sweep.end(), [&](const SweepAxis& a) { return a.key == swept; });
      if (it == spec.sweep.end()) {
        std::vector<std::string> keys;
        for (const auto& a : spec.sweep) keys.push_back(a.key);
        throw InputError(fmt::format("--set {}=none: the study does not sweep {} (it sweeps {})", key, swept,
                                     keys.empty() ? std::string("nothing") : fmt::format("{}", fmt::join(keys, ", "))));
      }
      spec.sweep.erase(it);
    } else if (key.starts_with("sweep.")) {
      set_sweep(spec, key.substr(6), value);
    } else {
      spec.base_overrides.push_back(o); // checked by parse_case with the case's own messages
    }
  }
  for (const auto& o : spec.base_overrides) {
    const std::string key(trim(std::string_view(o).substr(0, o.find('='))));
    for (const auto& axis : spec.sweep)
      if (axis.key == key)
        throw InputError(fmt::format("--set {}: {} is swept by the study; change its values with --set sweep.{}=a,b,c",
                                     o, key, key));
    if (const auto why = study_owned(key); !why.empty())
      throw InputError(fmt::format("--set {}: the study sets {} itself ({})", o, key, why));
  }
  validate(spec.settings.rules);
  return spec;
}

std::string settings_ini(const StudySpec& spec) {
  const auto& s = spec.settings;
  std::string out = "[study]\n";
  out += fmt::format("name = {}\n", s.name);
  out += fmt::format("tolerance = {}                # |delta| allowed for the inertial regime\n", s.rules.tolerance);
  out += fmt::format("error_multiplier = {}          # the boundary's band: where |delta| -+ m err crosses it\n",
                     s.rules.error_multiplier);
  out += fmt::format("quasistatic_slope = {}     # d ln(tau d/K)/d ln k* above this: quasi-static\n",
                     s.rules.quasistatic_slope);
  out += fmt::format("persistent_stress_fraction = {} # and this share of stress in enduring contacts\n",
                     s.rules.persistent_stress_fraction);
  out += fmt::format("hard_bridge = {}\n", s.hard_bridge ? "on" : "off");
  out += fmt::format("hard_tc_fraction = {}\n", s.hard_tc_fraction);
  out += fmt::format("hard_beta0 = {}\n", s.calibrate_beta0 ? "calibrated" : "closed-form");
  out +=
      fmt::format("tc_elastic_limit = {}          # hard limit: tc-dominated above this share\n", s.tc_elastic_limit);
  out += "\n[sweep]\n";
  for (const auto& axis : spec.sweep) {
    std::string list;
    for (const auto& v : axis.values) list += fmt::format("{}{}", list.empty() ? "" : ", ", v);
    out += fmt::format("{} = {}\n", axis.key, list);
  }
  return out;
}

std::string default_study_text(bool quick) {
  // Sized for the 2-core machines the project is tested on (docs/regime-map.md has the timings):
  // the full map in under 10 minutes (2 min 22 s measured), the quick one in under 2 (20 s).
  struct Size {
    const char* title;
    const char* name;
    int N;
    double warmup, measure;
    const char* nu;
    const char* kstar;
  };
  const Size size = quick ? Size{"The quick regime map: two solid fractions, three stiffnesses, small short runs",
                                 "regime-map-quick",
                                 250,
                                 3,
                                 10,
                                 "0.35, 0.60",
                                 "logspace(1e2, 1e6, 3)"}
                          : Size{"The default regime map (bagnold study regime-map): 3D, e = 0.7, mu = 0.5, Ks/K = 2/7",
                                 "regime-map",
                                 500,
                                 5,
                                 20,
                                 "0.30, 0.40, 0.50, 0.55, 0.58, 0.60",
                                 "logspace(1e2, 1e6, 5)"};
  return fmt::format(R"(# {}
[study]
name = {}
tolerance = 0.05

[state]
D = 3
N = {}
seed = 1

[material]
e = 0.7
mu = 0.5
ks_over_k = 0.2857142857142857   # 2/7
law = linear

[flow]
shear_rate = 1

[engine]
dt_fraction = 0.02

[run]
warmup_strain = {}
measure_strain = {}
checkpoint_interval = 2

[sweep]
state.nu = {}
flow.kstar = {}
)",
                     size.title, size.name, size.N, size.warmup, size.measure, size.nu, size.kstar);
}

} // namespace bagnold::studies
