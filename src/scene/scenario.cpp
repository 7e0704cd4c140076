// Scenario files: TOML (toml++) in, a checked Scenario with concrete bodies out.
//
// Every table is read through a Reader that knows the table's vocabulary: a key outside it is
// refused before anything else (with a "did you mean"), a key of the vocabulary that the table's
// shape does not use is refused at the end, so nothing a user typed is silently ignored. Errors
// are thrown internally as InputError (one message, already located) and returned as Error at the
// API boundary; no exception leaves this file.
#include "tridem/scene/scenario.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <utility>

#include "scene_geometry.hpp"
#include "tridem/geometry/generators.hpp"
#include "tridem/geometry/mass_properties.hpp"
#include "tridem/geometry/mesh_validation.hpp"
#include "tridem/io/mesh_io.hpp"
#include "tridem/math/random.hpp"

namespace tridem {

std::string_view shape_kind_name(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::sphere:
      return "sphere";
    case ShapeKind::box:
      return "box";
    case ShapeKind::icosphere:
      return "icosphere";
    case ShapeKind::granulate:
      return "granulate";
    case ShapeKind::mesh:
      return "mesh";
    case ShapeKind::hopper:
      return "hopper";
    case ShapeKind::plate:
      return "plate";
  }
  return "?";
}

std::vector<BodyId> Scenario::traced_bodies() const {
  std::vector<BodyId> ids;
  for (std::size_t i = 0; i < bodies.size(); ++i)
    if (bodies[i].trace) ids.push_back(static_cast<BodyId>(i));
  return ids;
}

std::size_t Scenario::particle_count() const {
  return static_cast<std::size_t>(
      std::count_if(bodies.begin(), bodies.end(),
                    [](const ScenarioBody& b) { return b.motion == Motion::free; }));
}

double Scenario::particle_mass() const {
  double m = 0.0;
  for (const ScenarioBody& b : bodies)
    if (b.motion == Motion::free) m += b.volume * materials[b.material].density;
  return m;
}

namespace {

using Vocabulary = std::span<const std::string_view>;

struct InputError {
  std::string message;
};

struct Context {
  std::string file;                // the scenario's name in messages
  std::filesystem::path base_dir;  // relative files are resolved against it
  double contact_range = 0.001;    // known once [simulation] is read
  std::uint64_t seed = 1;
};

constexpr double kPi = std::numbers::pi;

double sphere_volume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

SourceLocation to_location(const toml::source_region& r) {
  return {static_cast<std::uint32_t>(r.begin.line), static_cast<std::uint32_t>(r.begin.column)};
}

std::string at(const Context& c, const toml::source_region& r) {
  // A value given on the command line (apply_override) carries its own origin.
  if (r.path && *r.path != c.file) return *r.path;
  return fmt::format("{}:{}:{}", c.file, r.begin.line, r.begin.column);
}

[[noreturn]] void fail_at(const Context& c, const toml::source_region& r, std::string_view key,
                          std::string_view message) {
  throw InputError{fmt::format("{}: key '{}': {}", at(c, r), key, message)};
}

// ---- words --------------------------------------------------------------------------------

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

// Levenshtein distance, case-insensitive (a misspelling is a misspelling in any case).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + cost});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// "; did you mean 'radius'?" for the closest word within a third of the length (at least 2
// edits), else "".
std::string did_you_mean(std::string_view word, Vocabulary choices) {
  // A plural of a known word ("bodies", "materials") is a common slip that edits miss.
  std::string singular(word);
  if (singular.size() > 3 && singular.ends_with("ies"))
    singular.replace(singular.size() - 3, 3, "y");
  else if (singular.size() > 1 && singular.ends_with('s'))
    singular.pop_back();
  for (std::string_view c : choices)
    if (c == singular && c != word) return fmt::format("; did you mean '{}'?", c);
  std::string_view best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (std::string_view c : choices) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  if (best.empty() || best_d > limit) return {};
  return fmt::format("; did you mean '{}'?", best);
}

std::string join(Vocabulary words) {
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i) s += ", ";
    s += words[i];
  }
  return s;
}

std::string_view type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

// The value as a user would recognise it in a message.
std::string show(const toml::node& n) {
  if (auto* s = n.as_string()) return fmt::format("\"{}\"", s->get());
  if (auto* i = n.as_integer()) return fmt::format("{}", i->get());
  if (auto* f = n.as_floating_point()) return fmt::format("{}", f->get());
  if (auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  return std::string(type_name(n));
}

std::string show(const Vec3& v) { return fmt::format("[{}, {}, {}]", v.x, v.y, v.z); }

// ---- seeds --------------------------------------------------------------------------------

std::uint64_t mix64(std::uint64_t z) {  // SplitMix64's finaliser
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Independent streams from one seed: sizes, shapes, jitter, orientations and positions each
// draw from their own, so that changing the shape keeps the sizes (a granulate lattice has the
// radii of the sphere lattice with the same seed) and every particle's shape has its own seed.
enum class Stream : std::uint64_t { sizes = 1, shapes, jitter, orientation, positions };
std::uint64_t derive_seed(std::uint64_t seed, Stream stream, std::uint64_t index = 0) {
  return mix64(mix64(mix64(seed) ^ static_cast<std::uint64_t>(stream)) ^ index);
}

// A uniformly distributed rotation (Shoemake 1992, from three uniform numbers).
Quat random_rotation(Random& rng) {
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return normalized(Quat{b * std::cos(2.0 * kPi * u3), a * std::sin(2.0 * kPi * u2),
                         a * std::cos(2.0 * kPi * u2), b * std::sin(2.0 * kPi * u3)});
}

// ---- the table reader ---------------------------------------------------------------------

enum class Range { any, positive, nonnegative };

class Reader {
 public:
  Reader(const Context& ctx, const toml::table& table, std::string path, Vocabulary vocabulary)
      : ctx_(ctx), table_(table), path_(std::move(path)), vocabulary_(vocabulary) {
    // Unknown keys first: a misspelt key is the likeliest cause of any later "missing" error.
    for (auto&& [k, v] : table_) {
      const std::string_view name = k.str();
      if (std::find(vocabulary_.begin(), vocabulary_.end(), name) != vocabulary_.end()) continue;
      throw InputError{fmt::format("{}: key '{}': unknown key{} (known {}: {})",
                                   at(ctx_, k.source()), key(name), did_you_mean(name, vocabulary_),
                                   section(), join(vocabulary_))};
    }
  }

  const Context& ctx() const { return ctx_; }
  const toml::table& table() const { return table_; }
  const std::string& path() const { return path_; }
  std::string key(std::string_view k) const {
    return path_.empty() ? std::string(k) : fmt::format("{}.{}", path_, k);
  }
  SourceLocation where() const { return to_location(table_.source()); }
  bool has(std::string_view k) const { return table_.contains(k); }

  const toml::node* get(std::string_view k) {
    const toml::node* n = table_.get(k);
    if (n) used_.emplace_back(k);
    return n;
  }

  [[noreturn]] void fail(std::string_view k, std::string_view message) const {
    const toml::node* n = table_.get(k);
    fail_at(ctx_, n ? n->source() : table_.source(), key(k), message);
  }
  [[noreturn]] void fail_table(std::string_view message) const {
    fail_at(ctx_, table_.source(), path_, message);
  }
  [[noreturn]] void missing(std::string_view k, std::string_view what) const {
    fail_at(ctx_, table_.source(), key(k), fmt::format("missing (required: {})", what));
  }

  // A number (integer or float), finite, in range.
  double number_of(const toml::node& n, const std::string& k, Range range) const {
    double v;
    if (auto* i = n.as_integer())
      v = static_cast<double>(i->get());
    else if (auto* f = n.as_floating_point())
      v = f->get();
    else
      fail_at(ctx_, n.source(), k, fmt::format("must be a number, got {}", show(n)));
    if (!std::isfinite(v))
      fail_at(ctx_, n.source(), k, fmt::format("must be a finite number, got {}", v));
    if (range == Range::positive && !(v > 0.0))
      fail_at(ctx_, n.source(), k, fmt::format("must be > 0, got {}", v));
    if (range == Range::nonnegative && !(v >= 0.0))
      fail_at(ctx_, n.source(), k, fmt::format("must be >= 0, got {}", v));
    return v;
  }
  std::optional<double> opt_number(std::string_view k, Range range = Range::any) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    return number_of(*n, key(k), range);
  }
  double number(std::string_view k, Range range, std::string_view what) {
    auto v = opt_number(k, range);
    if (!v) missing(k, what);
    return *v;
  }
  double number_or(std::string_view k, double fallback, Range range = Range::any) {
    return opt_number(k, range).value_or(fallback);
  }

  std::optional<std::int64_t> opt_integer(std::string_view k, std::int64_t lo, std::int64_t hi) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    return integer_of(*n, key(k), lo, hi);
  }
  std::int64_t integer_of(const toml::node& n, const std::string& k, std::int64_t lo,
                          std::int64_t hi) const {
    auto* i = n.as_integer();
    if (!i) fail_at(ctx_, n.source(), k, fmt::format("must be an integer, got {}", show(n)));
    const std::int64_t v = i->get();
    if (v < lo || v > hi) {
      if (hi == std::numeric_limits<std::int64_t>::max())
        fail_at(ctx_, n.source(), k, fmt::format("must be >= {}, got {}", lo, v));
      fail_at(ctx_, n.source(), k, fmt::format("must be between {} and {}, got {}", lo, hi, v));
    }
    return v;
  }

  std::optional<bool> opt_bool(std::string_view k) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    auto* b = n->as_boolean();
    if (!b) fail(k, fmt::format("must be true or false, got {}", show(*n)));
    return b->get();
  }

  std::optional<std::string> opt_string(std::string_view k) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    auto* s = n->as_string();
    if (!s) fail(k, fmt::format("must be a string, got {}", show(*n)));
    return s->get();
  }

  // One of `choices`.
  std::optional<std::string> opt_choice(std::string_view k, Vocabulary choices) {
    auto s = opt_string(k);
    if (!s) return s;
    if (std::find(choices.begin(), choices.end(), *s) == choices.end())
      fail(k, fmt::format("must be one of {}, got \"{}\"{}", join(choices), *s,
                          did_you_mean(*s, choices)));
    return s;
  }

  const toml::array& array_of(const toml::node& n, const std::string& k, std::size_t size,
                              std::string_view what) const {
    auto* a = n.as_array();
    if (!a || a->size() != size)
      fail_at(ctx_, n.source(), k,
              fmt::format("must be {}, got {}", what,
                          a ? fmt::format("an array of {}", a->size()) : show(n)));
    return *a;
  }

  std::optional<Vec3> opt_vec3(std::string_view k, Range range = Range::any) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    const toml::array& a = array_of(*n, key(k), 3, "an array of 3 numbers [x, y, z]");
    Vec3 v;
    for (int i = 0; i < 3; ++i)
      v[i] = number_of(a[static_cast<std::size_t>(i)], fmt::format("{}[{}]", key(k), i), range);
    return v;
  }

  std::optional<Quat> opt_quat(std::string_view k) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    const toml::array& a = array_of(*n, key(k), 4, "a quaternion [w, x, y, z]");
    double q[4];
    for (std::size_t i = 0; i < 4; ++i)
      q[i] = number_of(a[i], fmt::format("{}[{}]", key(k), i), Range::any);
    const Quat quat{q[0], q[1], q[2], q[3]};
    const double len = norm(quat);
    if (!(len > 1e-12)) fail(k, "must be a non-zero quaternion [w, x, y, z] (it is normalised)");
    return normalized(quat);
  }

  const toml::table* opt_table(std::string_view k) {
    const toml::node* n = get(k);
    if (!n) return nullptr;
    auto* t = n->as_table();
    if (!t) fail(k, fmt::format("must be a table {{ ... }}, got {}", show(*n)));
    return t;
  }

  // Known keys that were not read do not apply here (e.g. `size` for a sphere).
  void finish(std::string_view context) const {
    for (auto&& [k, v] : table_) {
      const std::string_view name = k.str();
      if (std::find(used_.begin(), used_.end(), name) != used_.end()) continue;
      throw InputError{
          fmt::format("{}: key '{}': does not apply {}", at(ctx_, k.source()), key(name), context)};
    }
  }

 private:
  std::string section() const {
    // "" -> "at the top level"; "body[3]" -> "in [[body]]"; "simulation" -> "in [simulation]"
    if (path_.empty()) return "at the top level";
    const auto bracket = path_.find('[');
    if (path_.find('.') != std::string::npos) return fmt::format("in {}", path_);
    if (bracket != std::string::npos) return fmt::format("in [[{}]]", path_.substr(0, bracket));
    return fmt::format("in [{}]", path_);
  }

  const Context& ctx_;
  const toml::table& table_;
  std::string path_;
  Vocabulary vocabulary_;
  std::vector<std::string> used_;
};

// Every table of an array of tables ([[body]]); a plain table or value is refused.
std::vector<const toml::table*> tables_of(Reader& root, std::string_view k) {
  std::vector<const toml::table*> out;
  const toml::node* n = root.get(k);
  if (!n) return out;
  auto* a = n->as_array();
  if (!a) root.fail(k, fmt::format("must be an array of tables: write [[{}]]", k));
  for (std::size_t i = 0; i < a->size(); ++i) {
    auto* t = (*a)[i].as_table();
    if (!t)
      fail_at(root.ctx(), (*a)[i].source(), fmt::format("{}[{}]", k, i),
              fmt::format("must be a table: write [[{}]]", k));
    out.push_back(t);
  }
  return out;
}

// ---- vocabularies -------------------------------------------------------------------------

constexpr std::array<std::string_view, 8> kTopKeys = {"simulation",    "material", "material_pair",
                                                      "body",          "lattice",  "random_packing",
                                                      "particle_list", "output"};
constexpr std::array<std::string_view, 13> kSimulationKeys = {"end_time",
                                                              "dt",
                                                              "gravity",
                                                              "contact_range",
                                                              "seed",
                                                              "threads",
                                                              "domain",
                                                              "stop_when_at_rest",
                                                              "dt_fraction",
                                                              "max_motion_fraction",
                                                              "skin",
                                                              "penetration_limit",
                                                              "energy_blowup_factor"};
constexpr std::array<std::string_view, 2> kBoxKeys = {"min", "max"};
constexpr std::array<std::string_view, 8> kMaterialKeys = {"name",      "density",
                                                           "stiffness", "tangential_stiffness",
                                                           "damping",   "tangential_damping",
                                                           "friction",  "rolling_friction"};
constexpr std::array<std::string_view, 8> kPairKeys = {
    "materials",          "stiffness", "tangential_stiffness", "damping",
    "tangential_damping", "friction",  "rolling_friction",     "rolling_omega0"};
constexpr std::array<std::string_view, 25> kBodyKeys = {"name",
                                                        "shape",
                                                        "material",
                                                        "position",
                                                        "orientation",
                                                        "velocity",
                                                        "angular_velocity",
                                                        "motion",
                                                        "trace",
                                                        "radius",
                                                        "size",
                                                        "divisions",
                                                        "subdivisions",
                                                        "triangles",
                                                        "volume",
                                                        "seed",
                                                        "file",
                                                        "scale",
                                                        "top_width",
                                                        "outlet_width",
                                                        "height",
                                                        "wall_thickness",
                                                        "width",
                                                        "depth",
                                                        "thickness"};
constexpr std::array<std::string_view, 24> kLatticeKeys = {"name",
                                                           "count",
                                                           "origin",
                                                           "center",
                                                           "spacing",
                                                           "shape",
                                                           "radius",
                                                           "size",
                                                           "triangles",
                                                           "subdivisions",
                                                           "divisions",
                                                           "sizes",
                                                           "size_ratio",
                                                           "total_mass",
                                                           "jitter",
                                                           "material",
                                                           "seed",
                                                           "trace",
                                                           "velocity",
                                                           "angular_velocity",
                                                           "random_orientation",
                                                           "mass_per_particle",
                                                           "upright",
                                                           "bottom_center"};
constexpr std::array<std::string_view, 20> kPackingKeys = {"name",
                                                           "count",
                                                           "box",
                                                           "shape",
                                                           "radius",
                                                           "size",
                                                           "triangles",
                                                           "subdivisions",
                                                           "divisions",
                                                           "sizes",
                                                           "size_ratio",
                                                           "total_mass",
                                                           "material",
                                                           "seed",
                                                           "trace",
                                                           "velocity",
                                                           "angular_velocity",
                                                           "random_orientation",
                                                           "max_attempts",
                                                           "mass_per_particle"};
constexpr std::array<std::string_view, 11> kListKeys = {"name",
                                                        "file",
                                                        "shape",
                                                        "triangles",
                                                        "seed",
                                                        "material",
                                                        "trace",
                                                        "offset",
                                                        "velocity",
                                                        "angular_velocity",
                                                        "random_orientation"};
constexpr std::array<std::string_view, 7> kOutputKeys = {
    "dir", "vtk_every", "trace_every", "checkpoint_every", "png", "png_every", "hopper_every"};

constexpr std::array<std::string_view, 7> kBodyShapes = {
    "sphere", "box", "icosphere", "granulate", "mesh", "hopper", "plate"};
constexpr std::array<std::string_view, 4> kParticleShapes = {"sphere", "granulate", "icosphere",
                                                             "box"};
constexpr std::array<std::string_view, 2> kListShapes = {"sphere", "granulate"};
constexpr std::array<std::string_view, 3> kMotions = {"free", "fixed", "kinematic"};
constexpr std::array<std::string_view, 2> kSizes = {"uniform", "nonuniform"};

ShapeKind shape_from(std::string_view s) {
  for (std::size_t i = 0; i < kBodyShapes.size(); ++i)
    if (kBodyShapes[i] == s) return static_cast<ShapeKind>(i);
  return ShapeKind::sphere;
}

Motion motion_from(std::string_view s) {
  if (s == "fixed") return Motion::fixed;
  if (s == "kinematic") return Motion::kinematic;
  return Motion::free;
}

// The message of a failed Result, with the key it came from.
template <class T>
T value_or_fail(Result<T> r, const Reader& reader, std::string_view k) {
  if (!r) reader.fail(k, r.error().message);
  return std::move(r).value();
}

// ---- [simulation], [output], materials -----------------------------------------------------

Aabb read_box(Reader& parent, std::string_view k, const toml::table& t) {
  Reader r(parent.ctx(), t, parent.key(k), kBoxKeys);
  auto lo = r.opt_vec3("min");
  auto hi = r.opt_vec3("max");
  if (!lo) r.missing("min", "the box's lower corner [x, y, z] in m");
  if (!hi) r.missing("max", "the box's upper corner [x, y, z] in m");
  for (int i = 0; i < 3; ++i)
    if (!((*lo)[i] < (*hi)[i]))
      r.fail("max", fmt::format("must exceed min on every axis, got min {} and max {}", show(*lo),
                                show(*hi)));
  r.finish("here");
  return {*lo, *hi};
}

void read_simulation(Reader& root, Scenario& s, Context& ctx) {
  const toml::table* t = root.opt_table("simulation");
  if (!t) {
    if (root.has("simulation")) root.fail("simulation", "must be a table: write [simulation]");
    fail_at(ctx, root.table().source(), "simulation",
            "missing (required: a [simulation] table with at least end_time)");
  }
  Reader r(ctx, *t, "simulation", kSimulationKeys);
  s.end_time = r.number("end_time", Range::positive, "the simulated time in s");
  WorldSettings& w = s.world;
  if (const toml::node* dt = r.get("dt")) {
    if (auto* str = dt->as_string()) {
      if (str->get() != "auto")
        r.fail("dt", fmt::format("must be a time step in s or \"auto\", got \"{}\"", str->get()));
      w.dt = 0.0;
    } else {
      w.dt = r.number_of(*dt, r.key("dt"), Range::positive);
    }
  }
  w.gravity = r.opt_vec3("gravity").value_or(Vec3{0.0, 0.0, -9.81});
  w.contact_range = r.number_or("contact_range", 0.001, Range::nonnegative);
  ctx.contact_range = w.contact_range;
  s.seed = static_cast<std::uint64_t>(
      r.opt_integer("seed", 0, std::numeric_limits<std::int64_t>::max()).value_or(1));
  ctx.seed = s.seed;
  w.threads = static_cast<int>(r.opt_integer("threads", 0, 4096).value_or(0));
  s.stop_when_at_rest = r.opt_number("stop_when_at_rest", Range::positive);
  if (const toml::table* d = r.opt_table("domain")) {
    w.domain = read_box(r, "domain", *d);
    s.has_domain = true;
  }
  if (auto f = r.opt_number("dt_fraction", Range::positive)) {
    if (*f > 1.0) r.fail("dt_fraction", fmt::format("must be <= 1, got {}", *f));
    w.dt_fraction_of_contact_period = *f;
  }
  w.max_motion_fraction =
      r.number_or("max_motion_fraction", w.max_motion_fraction, Range::positive);
  w.skin = r.number_or("skin", w.skin, Range::nonnegative);
  w.penetration_limit = r.number_or("penetration_limit", w.penetration_limit, Range::nonnegative);
  w.energy_blowup_factor =
      r.number_or("energy_blowup_factor", w.energy_blowup_factor, Range::nonnegative);
  r.finish("here");
}

void read_output(Reader& root, Scenario& s, const Context& ctx) {
  std::filesystem::path stem = std::filesystem::path(ctx.file).stem();
  s.output.dir = std::filesystem::path("output") / (stem.empty() ? "scenario" : stem);
  const toml::table* t = root.opt_table("output");
  if (!t) {
    if (root.has("output")) root.fail("output", "must be a table: write [output]");
    return;
  }
  Reader r(ctx, *t, "output", kOutputKeys);
  if (auto d = r.opt_string("dir")) {
    if (d->empty()) r.fail("dir", "must not be empty");
    s.output.dir = *d;
  }
  s.output.vtk_every = r.number_or("vtk_every", 0.0, Range::nonnegative);
  s.output.trace_every = r.number_or("trace_every", 0.0, Range::nonnegative);
  s.output.checkpoint_every = r.number_or("checkpoint_every", 0.0, Range::nonnegative);
  s.output.png = r.opt_bool("png").value_or(true);
  s.output.png_every = r.number_or("png_every", 0.0, Range::nonnegative);
  if (auto h = r.opt_number("hopper_every", Range::nonnegative)) s.output.hopper_every = *h;
  r.finish("here");
}

void read_materials(Reader& root, Scenario& s, const Context& ctx) {
  const auto tables = tables_of(root, "material");
  for (std::size_t i = 0; i < tables.size(); ++i) {
    Reader r(ctx, *tables[i], fmt::format("material[{}]", i), kMaterialKeys);
    Material m;
    auto name = r.opt_string("name");
    if (!name) r.missing("name", "the name bodies refer to");
    if (name->empty()) r.fail("name", "must not be empty");
    for (const Material& other : s.materials)
      if (other.name == *name)
        r.fail("name", fmt::format("material '{}' is declared twice", *name));
    m.name = *name;
    m.density = r.number_or("density", m.density, Range::positive);
    m.stiffness = r.number_or("stiffness", m.stiffness, Range::positive);
    m.tangential_stiffness = r.opt_number("tangential_stiffness", Range::positive);
    m.damping = r.number_or("damping", m.damping, Range::nonnegative);
    m.tangential_damping =
        r.number_or("tangential_damping", m.tangential_damping, Range::nonnegative);
    m.friction = r.number_or("friction", m.friction, Range::nonnegative);
    m.rolling_friction = r.number_or("rolling_friction", m.rolling_friction, Range::nonnegative);
    r.finish("here");
    if (auto ok = validate(m); !ok) r.fail_table(ok.error().message);
    s.materials.push_back(std::move(m));
  }
  if (s.materials.empty()) {
    Material m;
    m.name = "default";
    s.materials.push_back(m);
  }
}

std::uint32_t material_index(const Scenario& s, Reader& r, std::string_view k, const toml::node& n,
                             std::string_view name) {
  for (std::uint32_t i = 0; i < s.materials.size(); ++i)
    if (s.materials[i].name == name) return i;
  std::vector<std::string_view> names;
  for (const Material& m : s.materials) names.push_back(m.name);
  fail_at(r.ctx(), n.source(), r.key(k),
          fmt::format("unknown material '{}' (declared: {}){}", name, join(names),
                      did_you_mean(name, names)));
}

// The body's material: by name, or the first material when the key is absent.
std::uint32_t read_material_ref(Reader& r, const Scenario& s) {
  auto name = r.opt_string("material");
  if (!name) return 0;
  return material_index(s, r, "material", *r.table().get("material"), *name);
}

void read_pairs(Reader& root, Scenario& s, const Context& ctx) {
  const auto tables = tables_of(root, "material_pair");
  for (std::size_t i = 0; i < tables.size(); ++i) {
    Reader r(ctx, *tables[i], fmt::format("material_pair[{}]", i), kPairKeys);
    const toml::node* n = r.get("materials");
    if (!n) r.missing("materials", "the two material names [\"a\", \"b\"]");
    const toml::array& a =
        r.array_of(*n, r.key("materials"), 2, "two material names [\"a\", \"b\"]");
    std::uint32_t ids[2];
    for (std::size_t j = 0; j < 2; ++j) {
      auto* str = a[j].as_string();
      if (!str)
        fail_at(ctx, a[j].source(), r.key("materials"),
                fmt::format("must hold material names, got {}", show(a[j])));
      ids[j] = material_index(s, r, "materials", a[j], str->get());
    }
    for (const MaterialPairSpec& p : s.pairs)
      if ((p.a == ids[0] && p.b == ids[1]) || (p.a == ids[1] && p.b == ids[0]))
        r.fail("materials", fmt::format("the pair '{}'/'{}' is declared twice",
                                        s.materials[ids[0]].name, s.materials[ids[1]].name));
    // Unset constants keep the mixed value of the pair; a new k_n without k_t gives 2/7 k_n,
    // the same default a material has.
    ContactParams p = mix(s.materials[ids[0]], s.materials[ids[1]]);
    if (auto k = r.opt_number("stiffness", Range::positive)) {
      p.k_n = *k;
      p.k_t = *k * (2.0 / 7.0);
    }
    if (auto k = r.opt_number("tangential_stiffness", Range::positive)) p.k_t = *k;
    p.damping_ratio = r.number_or("damping", p.damping_ratio, Range::nonnegative);
    p.tangential_damping_ratio =
        r.number_or("tangential_damping", p.tangential_damping_ratio, Range::nonnegative);
    p.mu = r.number_or("friction", p.mu, Range::nonnegative);
    p.mu_roll = r.number_or("rolling_friction", p.mu_roll, Range::nonnegative);
    p.rolling_omega0 = r.number_or("rolling_omega0", p.rolling_omega0, Range::nonnegative);
    r.finish("here");
    const std::string what =
        fmt::format("pair '{}'/'{}'", s.materials[ids[0]].name, s.materials[ids[1]].name);
    if (auto ok = validate(p, what); !ok) r.fail_table(ok.error().message);
    s.pairs.push_back({ids[0], ids[1], p, r.where()});
  }
}

// ---- shapes ---------------------------------------------------------------------------------

std::uint32_t add_shape(Scenario& s, TriangleMesh mesh, std::string source, bool solid) {
  s.shapes.push_back({std::move(mesh), std::move(source), solid});
  return static_cast<std::uint32_t>(s.shapes.size() - 1);
}

double mesh_volume(const TriangleMesh& m) { return mass_properties(m, 1.0).volume; }

double radius_about_origin(const TriangleMesh& m) {
  double r = 0.0;
  for (const Vec3& v : m.vertices) r = std::max(r, norm(v));
  return r;
}

// Names of bodies and generators must be unique (they name output columns and messages).
struct Names {
  std::map<std::string, std::string> owner;  // name -> origin
  void claim(Reader& r, const std::string& name, const std::string& origin) {
    auto [it, fresh] = owner.emplace(name, origin);
    if (!fresh) r.fail("name", fmt::format("'{}' is already the name of {}", name, it->second));
  }
};

struct MeshFileCache {
  std::map<std::pair<std::string, double>, std::uint32_t> shapes;  // (path, scale) -> shape
};

std::filesystem::path resolve(const Context& ctx, const std::string& file) {
  const std::filesystem::path p(file);
  return p.is_absolute() ? p : ctx.base_dir / p;
}

// A mesh file: loaded once per (file, scale). Open surfaces are kept (obstacles may be open);
// anything else the World would refuse is refused here, with the key.
std::uint32_t load_mesh_shape(Scenario& s, Reader& r, MeshFileCache& cache) {
  auto file = r.opt_string("file");
  if (!file) r.missing("file", "an STL or OBJ file, relative to the scenario's folder");
  const double scale = r.number_or("scale", 1.0, Range::positive);
  const std::filesystem::path path = resolve(r.ctx(), *file);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    r.fail("file", fmt::format("mesh file '{}' not found (looked for {})", *file, path.string()));
  const auto key = std::make_pair(path.lexically_normal().string(), scale);
  if (auto it = cache.shapes.find(key); it != cache.shapes.end()) return it->second;
  TriangleMesh mesh = value_or_fail(load_mesh(path, scale), r, "file");
  const MeshCheck check = check_mesh(mesh);
  const bool surface = check.boundary_edges > 0 && check.non_manifold_edges == 0 &&
                       check.misoriented_edges == 0 && check.degenerate_triangles == 0 &&
                       check.bad_indices == 0 && check.non_finite_vertices == 0;
  if (!check.defect.empty() && !surface)
    r.fail("file", fmt::format("{}: not a valid solid: {}", path.string(), check.defect));
  const std::uint32_t id = add_shape(s, std::move(mesh), path.string(), check.defect.empty());
  cache.shapes.emplace(key, id);
  return id;
}

// ---- [[body]] -----------------------------------------------------------------------------

void read_pose(Reader& r, ScenarioBody& b) {
  b.position = r.opt_vec3("position").value_or(Vec3{0, 0, 0});
  b.orientation = r.opt_quat("orientation").value_or(Quat{});
  b.velocity = r.opt_vec3("velocity").value_or(Vec3{0, 0, 0});
  b.angular_velocity = r.opt_vec3("angular_velocity").value_or(Vec3{0, 0, 0});
  if (b.motion == Motion::fixed) {
    // The World would zero them silently; a user who typed a velocity meant something.
    for (std::string_view k : {"velocity", "angular_velocity"})
      if (r.has(k) && (k == "velocity" ? b.velocity : b.angular_velocity) != Vec3{0, 0, 0})
        r.fail(k, "a fixed body never moves; use motion = \"kinematic\" for a prescribed motion");
  }
}

void read_bodies(Reader& root, Scenario& s, const Context& ctx, Names& names,
                 MeshFileCache& cache) {
  const auto tables = tables_of(root, "body");
  for (std::size_t i = 0; i < tables.size(); ++i) {
    const std::string origin = fmt::format("body[{}]", i);
    Reader r(ctx, *tables[i], origin, kBodyKeys);
    auto shape_name = r.opt_choice("shape", kBodyShapes);
    if (!shape_name) r.missing("shape", join(kBodyShapes));
    ScenarioBody b;
    b.shape_kind = shape_from(*shape_name);
    b.name = r.opt_string("name").value_or(origin);
    names.claim(r, b.name, origin);
    b.origin = origin;
    b.where = r.where();
    b.material = read_material_ref(r, s);
    const bool obstacle_shape =
        b.shape_kind == ShapeKind::hopper || b.shape_kind == ShapeKind::plate;
    b.motion =
        motion_from(r.opt_choice("motion", kMotions).value_or(obstacle_shape ? "fixed" : "free"));
    read_pose(r, b);
    b.trace = r.opt_bool("trace").value_or(false);

    std::optional<TriangleMesh> mesh;  // generated shapes
    switch (b.shape_kind) {
      case ShapeKind::sphere:
        b.radius = r.number("radius", Range::positive, "the sphere's radius in m");
        b.volume = sphere_volume(b.radius);
        break;
      case ShapeKind::box: {
        auto size = r.opt_vec3("size", Range::positive);
        if (!size) r.missing("size", "the edge lengths [x, y, z] in m");
        const auto div = static_cast<int>(r.opt_integer("divisions", 1, 1000).value_or(1));
        mesh = value_or_fail(make_box(*size, div), r, "size");
        break;
      }
      case ShapeKind::icosphere: {
        const double radius = r.number("radius", Range::positive, "the icosphere's radius in m");
        const auto sub = static_cast<int>(r.opt_integer("subdivisions", 0, 7).value_or(2));
        mesh = value_or_fail(make_icosphere(radius, sub), r, "radius");
        break;
      }
      case ShapeKind::granulate: {
        GranulateParams g;
        g.radius = r.number("radius", Range::positive, "the granulate's radius in m");
        g.triangles = static_cast<int>(r.opt_integer("triangles", 4, 20000).value_or(20));
        // The SPEC's granulates weigh what their sphere weighs (§6): that is the default.
        g.volume = r.opt_number("volume", Range::positive).value_or(sphere_volume(g.radius));
        g.seed = static_cast<std::uint64_t>(
            r.opt_integer("seed", 0, std::numeric_limits<std::int64_t>::max())
                .value_or(static_cast<std::int64_t>(
                    derive_seed(ctx.seed, Stream::shapes, 0x100000000ULL + i) >> 1)));
        mesh = value_or_fail(make_granulate(g), r, "triangles");
        break;
      }
      case ShapeKind::mesh:
        b.shape = load_mesh_shape(s, r, cache);
        break;
      case ShapeKind::hopper: {
        HopperParams h;
        h.top_width = r.number_or("top_width", h.top_width, Range::positive);
        h.outlet_width = r.number_or("outlet_width", h.outlet_width, Range::positive);
        h.height = r.number_or("height", h.height, Range::positive);
        h.wall_thickness = r.number_or("wall_thickness", h.wall_thickness, Range::positive);
        auto m = make_hopper(h);
        if (!m) r.fail_table(m.error().message);
        mesh = std::move(m).value();
        if (!s.hopper) {
          HopperInfo info;
          info.body = s.bodies.size();
          info.outlet_centre = b.position;
          info.axis = rotate(b.orientation, Vec3{0, 0, 1});
          info.top_width = h.top_width;
          info.outlet_width = h.outlet_width;
          info.height = h.height;
          info.wall_thickness = h.wall_thickness;
          s.hopper = info;
        }
        break;
      }
      case ShapeKind::plate: {
        const double w = r.number_or("width", 0.32, Range::positive);
        const double d = r.number_or("depth", 0.32, Range::positive);
        const double t = r.number_or("thickness", 0.01, Range::positive);
        auto m = make_plate(w, d, t);
        if (!m) r.fail_table(m.error().message);
        mesh = std::move(m).value();
        break;
      }
    }
    r.finish(fmt::format("to shape '{}'", *shape_name));
    if (mesh) {
      if (auto ok = validate_solid(*mesh, origin); !ok) r.fail_table(ok.error().message);
      b.shape = add_shape(s, std::move(*mesh), fmt::format("{} '{}'", origin, b.name), true);
    }
    if (b.shape_kind != ShapeKind::sphere) {
      const ScenarioShape& sh = s.shapes[b.shape];
      if (!sh.solid && b.motion == Motion::free)
        r.fail("file", fmt::format("{} is an open surface: it can only be a fixed or kinematic "
                                   "obstacle (motion = \"fixed\")",
                                   sh.source));
      b.volume = sh.solid ? mesh_volume(sh.mesh) : 0.0;
    }
    ScenarioGroup g;
    g.kind = "body";
    g.name = b.name;
    g.origin = origin;
    g.where = b.where;
    g.first = s.bodies.size();
    g.count = 1;
    g.shape_kind = b.shape_kind;
    g.total_volume = b.volume;
    g.max_bounding_radius =
        b.shape_kind == ShapeKind::sphere ? b.radius : scene_detail::pose_body(s, b).radius;
    g.total_mass = b.motion == Motion::free ? b.volume * s.materials[b.material].density : 0.0;
    b.group = static_cast<std::uint32_t>(s.groups.size());
    s.groups.push_back(g);
    s.bodies.push_back(std::move(b));
  }
}

// ---- particles of the generators ----------------------------------------------------------

struct ParticleSpec {
  ShapeKind kind = ShapeKind::sphere;
  std::string shape_name = "sphere";
  std::optional<double> radius;  // reference radius of sphere-like particles [m]
  Vec3 size{};                   // box edge lengths [m]
  int triangles = 20, subdivisions = 2, divisions = 1;
  bool nonuniform = false;
  double size_ratio = 2.0;
  std::optional<double> total_mass;         // kg
  std::optional<double> mass_per_particle;  // kg: total_mass = count × this
  bool random_orientation = false;
  std::uint32_t material = 0;
  Vec3 velocity{0, 0, 0}, angular_velocity{0, 0, 0};
  bool trace = false;
  std::uint64_t seed = 1;
};

bool sphere_like(ShapeKind k) { return k != ShapeKind::box; }

// The keys shared by [[lattice]], [[random_packing]] and [[particle_list]]. `generated_sizes`:
// the generator decides the sizes (a particle list reads them from its file).
ParticleSpec read_particle_spec(Reader& r, const Scenario& s, Vocabulary shapes,
                                std::uint64_t default_seed, bool generated_sizes) {
  ParticleSpec p;
  p.shape_name = r.opt_choice("shape", shapes).value_or("sphere");
  p.kind = shape_from(p.shape_name);
  p.material = read_material_ref(r, s);
  if (p.kind == ShapeKind::granulate)
    p.triangles = static_cast<int>(r.opt_integer("triangles", 4, 20000).value_or(20));
  if (p.kind == ShapeKind::icosphere)
    p.subdivisions = static_cast<int>(r.opt_integer("subdivisions", 0, 7).value_or(2));
  if (p.kind == ShapeKind::box)
    p.divisions = static_cast<int>(r.opt_integer("divisions", 1, 1000).value_or(1));
  if (generated_sizes) {
    if (sphere_like(p.kind)) {
      p.radius = r.opt_number("radius", Range::positive);
    } else {
      auto size = r.opt_vec3("size", Range::positive);
      if (!size) r.missing("size", "the box edge lengths [x, y, z] in m");
      p.size = *size;
    }
    p.nonuniform = r.opt_choice("sizes", kSizes).value_or("uniform") == "nonuniform";
    if (p.nonuniform) {
      p.size_ratio = r.number_or("size_ratio", 2.0, Range::positive);
      if (p.size_ratio < 1.0)
        r.fail("size_ratio", fmt::format("must be >= 1, got {}", p.size_ratio));
    }
    p.total_mass = r.opt_number("total_mass", Range::positive);
    p.mass_per_particle = r.opt_number("mass_per_particle", Range::positive);
    if (p.total_mass && p.mass_per_particle)
      r.fail("mass_per_particle",
             "give total_mass or mass_per_particle, not both (total_mass = count x "
             "mass_per_particle)");
    const char* mass_key = p.total_mass ? "total_mass" : "mass_per_particle";
    const bool mass_given = p.total_mass || p.mass_per_particle;
    if (sphere_like(p.kind)) {
      if (!p.nonuniform && p.radius && mass_given)
        r.fail(mass_key,
               fmt::format("give radius or {}, not both: with uniform sizes {} sets the radius "
                           "from the density",
                           mass_key, mass_key));
      if (!p.radius && !mass_given)
        r.missing("radius", "the particle radius in m, or total_mass or mass_per_particle in kg");
    }
  }
  p.random_orientation = r.opt_bool("random_orientation").value_or(false);
  p.velocity = r.opt_vec3("velocity").value_or(Vec3{0, 0, 0});
  p.angular_velocity = r.opt_vec3("angular_velocity").value_or(Vec3{0, 0, 0});
  p.trace = r.opt_bool("trace").value_or(false);
  p.seed =
      static_cast<std::uint64_t>(r.opt_integer("seed", 0, std::numeric_limits<std::int64_t>::max())
                                     .value_or(static_cast<std::int64_t>(default_seed >> 1)));
  return p;
}

std::string spec_context(const ParticleSpec& p) {
  return fmt::format("here (shape '{}', sizes '{}')", p.shape_name,
                     p.nonuniform ? "nonuniform" : "uniform");
}

// Linear size factors of n particles relative to the reference size: uniform sizes give 1,
// non-uniform ones a factor uniform in [1, size_ratio] (radii uniform in [r, 2r] by default);
// with total_mass (or mass_per_particle × n), all are then multiplied by c so that
// Σ ρ V_ref (c s_i)³ = total_mass.
std::vector<double> size_factors(const ParticleSpec& p, std::size_t n, double density) {
  std::vector<double> f(n, 1.0);
  if (p.nonuniform) {
    Random rng(derive_seed(p.seed, Stream::sizes));
    for (double& x : f) x = rng.uniform(1.0, p.size_ratio);
  }
  std::optional<double> total = p.total_mass;
  if (p.mass_per_particle) total = *p.mass_per_particle * static_cast<double>(n);
  if (total) {
    const double v_ref = sphere_like(p.kind) ? sphere_volume(p.radius.value_or(1.0))
                                             : p.size.x * p.size.y * p.size.z;
    double sum = 0.0;
    for (double x : f) sum += x * x * x;
    const double c = std::cbrt(*total / (density * v_ref * sum));
    for (double& x : f) x *= c;
  }
  return f;
}

struct Particle {
  ShapeKind kind = ShapeKind::sphere;
  double radius = 0.0;  // sphere
  std::uint32_t shape = 0;
  double volume = 0.0;
  double bounding_radius = 0.0;  // about the particle's centre (its position)
};

// One particle of linear factor f. Granulates get the volume of their sphere (SPEC §6) and each
// its own seed; icospheres are rescaled to their sphere's volume too, so that the same lattice of
// spheres, icospheres or granulates weighs the same. Boxes and icospheres of equal size share
// one shape.
Particle make_particle(Scenario& s, const ParticleSpec& p, double f, std::uint64_t index,
                       const std::string& source, const Reader& r,
                       std::map<double, Particle>& shared) {
  Particle out;
  out.kind = p.kind;
  const double radius = p.radius.value_or(1.0) * f;
  switch (p.kind) {
    case ShapeKind::sphere:
      out.radius = radius;
      out.volume = sphere_volume(radius);
      out.bounding_radius = radius;
      return out;
    case ShapeKind::granulate: {
      GranulateParams g;
      g.radius = radius;
      g.triangles = p.triangles;
      g.volume = sphere_volume(radius);
      g.seed = derive_seed(p.seed, Stream::shapes, index);
      TriangleMesh mesh = value_or_fail(make_granulate(g), r, "triangles");
      out.volume = mesh_volume(mesh);
      out.bounding_radius = radius_about_origin(mesh);
      out.shape = add_shape(s, std::move(mesh), fmt::format("granulate {}", source), true);
      return out;
    }
    default:
      break;
  }
  if (auto it = shared.find(f); it != shared.end()) return it->second;
  TriangleMesh mesh;
  if (p.kind == ShapeKind::icosphere) {
    mesh = value_or_fail(make_icosphere(radius, p.subdivisions), r, "radius");
    const double k = std::cbrt(sphere_volume(radius) / mesh_volume(mesh));
    scale_and_translate(mesh, k, {0, 0, 0});
  } else {
    mesh = value_or_fail(make_box(p.size * f, p.divisions), r, "size");
  }
  out.volume = mesh_volume(mesh);
  out.bounding_radius = radius_about_origin(mesh);
  out.shape =
      add_shape(s, std::move(mesh), fmt::format("{} {}", shape_kind_name(p.kind), source), true);
  shared.emplace(f, out);
  return out;
}

ScenarioBody particle_body(const Particle& q, const ParticleSpec& p, const std::string& gname,
                           const std::string& origin, std::size_t index, const Reader& r,
                           std::uint32_t group) {
  ScenarioBody b;
  b.name = fmt::format("{}#{}", gname, index);
  b.shape_kind = q.kind;
  b.radius = q.radius;
  b.shape = q.shape;
  b.material = p.material;
  b.motion = Motion::free;
  b.velocity = p.velocity;
  b.angular_velocity = p.angular_velocity;
  b.trace = p.trace;
  b.volume = q.volume;
  b.origin = origin;
  b.index = static_cast<std::int64_t>(index);
  b.where = r.where();
  b.group = group;
  return b;
}

ScenarioGroup begin_group(const Scenario& s, std::string kind, const std::string& name,
                          const std::string& origin, const Reader& r, ShapeKind shape) {
  ScenarioGroup g;
  g.kind = std::move(kind);
  g.name = name;
  g.origin = origin;
  g.where = r.where();
  g.first = s.bodies.size();
  g.shape_kind = shape;
  return g;
}

void end_group(Scenario& s, ScenarioGroup g) {
  g.count = s.bodies.size() - g.first;
  for (std::size_t i = g.first; i < s.bodies.size(); ++i) {
    g.total_volume += s.bodies[i].volume;
    g.total_mass += s.bodies[i].volume * s.materials[s.bodies[i].material].density;
  }
  s.groups.push_back(std::move(g));
}

constexpr std::int64_t kMaxParticles = 10'000'000;

std::uint64_t generator_seed(const Context& ctx, std::uint64_t kind, std::size_t index) {
  return mix64(mix64(ctx.seed) ^ mix64(kind * 0x10000ULL + index));
}

// ---- [[lattice]] ----------------------------------------------------------------------------

// The extent of a particle as posed (turned by `turn`) about its position: its box.
Aabb posed_box(const Scenario& s, const Particle& q, const Quat& turn) {
  if (q.kind == ShapeKind::sphere) {
    const Vec3 r{q.radius, q.radius, q.radius};
    return {-1.0 * r, r};
  }
  Aabb box{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  for (const Vec3& v : s.shapes[q.shape].mesh.vertices) {
    const Vec3 w = rotate(turn, v);
    for (int a = 0; a < 3; ++a) {
      box.min[a] = std::min(box.min[a], w[a]);
      box.max[a] = std::max(box.max[a], w[a]);
    }
  }
  return box;
}

// spacing = "compact": the smallest pitch s·(E + gap) at which no two particles of the lattice
// come closer than `gap` with their real geometry (as posed, before jitter), E the extent per
// axis of the union of the particles' boxes about their positions. At s = 1 the boxes stay gap
// apart along every axis, so that always works; s is found by bisection in [1/4, 1]. For the
// convex generator shapes "too close" is monotone in s along every lattice direction (the set of
// offsets at which two convex bodies meet is convex and contains 0), so bisection is exact up to
// its tolerance, 1e-4. Useful for granulates, whose worst bounding radius over many particles is
// far above the typical one, and for upright ones, which are longer than wide.
Vec3 compact_pitch(const Scenario& s, const std::vector<Particle>& particles,
                   const std::vector<Quat>& turns, const std::int64_t count[3], double gap) {
  double r_max = 0.0;
  Aabb all{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  for (std::size_t n = 0; n < particles.size(); ++n) {
    r_max = std::max(r_max, particles[n].bounding_radius);
    const Aabb b = posed_box(s, particles[n], turns[n]);
    for (int a = 0; a < 3; ++a) {
      all.min[a] = std::min(all.min[a], b.min[a]);
      all.max[a] = std::max(all.max[a], b.max[a]);
    }
  }
  const Vec3 full = (all.max - all.min) + Vec3{gap, gap, gap};
  auto index = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return static_cast<std::size_t>((k * count[1] + j) * count[0] + i);
  };
  auto fits = [&](const Vec3& pitch) {
    std::vector<scene_detail::PosedBody> posed(particles.size());
    for (std::int64_t k = 0; k < count[2]; ++k)
      for (std::int64_t j = 0; j < count[1]; ++j)
        for (std::int64_t i = 0; i < count[0]; ++i) {
          const std::size_t n = index(i, j, k);
          ScenarioBody b;
          b.shape_kind = particles[n].kind;
          b.radius = particles[n].radius;
          b.shape = particles[n].shape;
          b.orientation = turns[n];
          b.position = Vec3{static_cast<double>(i) * pitch.x, static_cast<double>(j) * pitch.y,
                            static_cast<double>(k) * pitch.z};
          posed[n] = scene_detail::pose_body(s, b);
        }
    // Neighbours up to m cells away can touch when the pitch is below the bounding diameter.
    std::int64_t m[3];
    for (int a = 0; a < 3; ++a)
      m[a] = static_cast<std::int64_t>(std::ceil((2.0 * r_max + gap) / pitch[a]));
    for (std::int64_t k = 0; k < count[2]; ++k)
      for (std::int64_t j = 0; j < count[1]; ++j)
        for (std::int64_t i = 0; i < count[0]; ++i) {
          const std::size_t a = index(i, j, k);
          for (std::int64_t dk = 0; dk <= m[2]; ++dk)
            for (std::int64_t dj = -m[1]; dj <= m[1]; ++dj)
              for (std::int64_t di = -m[0]; di <= m[0]; ++di) {
                // Half of the neighbourhood: each pair once.
                if (dk == 0 && (dj < 0 || (dj == 0 && di <= 0))) continue;
                const std::int64_t i2 = i + di, j2 = j + dj, k2 = k + dk;
                if (i2 < 0 || j2 < 0 || k2 >= count[2] || i2 >= count[0] || j2 >= count[1])
                  continue;
                const std::size_t b = index(i2, j2, k2);
                if (distance(posed[a].centre, posed[b].centre) >=
                    posed[a].radius + posed[b].radius + gap)
                  continue;
                if (scene_detail::closer_than(posed[a], posed[b], gap)) return false;
              }
        }
    return true;
  };
  double lo = 0.25, hi = 1.0;
  if (fits(lo * full)) return lo * full;
  while (hi - lo > 1e-4) {
    const double mid = 0.5 * (lo + hi);
    (fits(mid * full) ? hi : lo) = mid;
  }
  return hi * full;
}

// The rotation that turns a mesh particle's longest extent (its two vertices farthest apart,
// the first such pair in vertex order) onto +z, then about z so that its footprint's bounding
// square is smallest (the larger of its x and y extents, over 1-degree turns): `upright = true`,
// so that a lattice of elongated granulates is as narrow as they allow.
Quat upright_turn(const Scenario& s, const Particle& q) {
  if (q.kind == ShapeKind::sphere) return Quat{};
  const std::vector<Vec3>& v = s.shapes[q.shape].mesh.vertices;
  Vec3 d = normalized(scene_detail::longest_extent(v));
  if (d.z < 0) d = -1.0 * d;
  // Shortest arc from d to z: axis d × z, angle atan2(|d × z|, d·z).
  const Vec3 axis = cross(d, Vec3{0, 0, 1});
  const double sin_angle = norm(axis);
  const Quat stand = sin_angle > 1e-12
                         ? Quat::from_axis_angle(axis / sin_angle, std::atan2(sin_angle, d.z))
                         : Quat{};
  Quat chosen = stand;
  double narrowest = INFINITY;
  for (int deg = 0; deg < 90; ++deg) {  // the bounding square repeats every 90 degrees
    const Quat turn = Quat::from_axis_angle({0, 0, 1}, deg * std::numbers::pi / 180.0) * stand;
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (const Vec3& p : v) {
      const Vec3 w = rotate(turn, p);
      lo[0] = std::min(lo[0], w.x), hi[0] = std::max(hi[0], w.x);
      lo[1] = std::min(lo[1], w.y), hi[1] = std::max(hi[1], w.y);
    }
    const double side = std::max(hi[0] - lo[0], hi[1] - lo[1]);
    if (side < narrowest) narrowest = side, chosen = turn;
  }
  return chosen;
}

void read_lattices(Reader& root, Scenario& s, const Context& ctx, Names& names) {
  const auto tables = tables_of(root, "lattice");
  for (std::size_t li = 0; li < tables.size(); ++li) {
    const std::string origin = fmt::format("lattice[{}]", li);
    Reader r(ctx, *tables[li], origin, kLatticeKeys);
    const std::string gname = r.opt_string("name").value_or(origin);
    names.claim(r, gname, origin);
    const toml::node* cn = r.get("count");
    if (!cn) r.missing("count", "the particles per axis [nx, ny, nz]");
    const toml::array& ca =
        r.array_of(*cn, r.key("count"), 3, "an array of 3 integers [nx, ny, nz]");
    std::int64_t count[3];
    for (std::size_t a = 0; a < 3; ++a)
      count[a] = r.integer_of(ca[a], fmt::format("{}[{}]", r.key("count"), a), 1, kMaxParticles);
    // In double: the product of three counts of up to 10^7 overflows 64 bits.
    const double total = static_cast<double>(count[0]) * static_cast<double>(count[1]) *
                         static_cast<double>(count[2]);
    if (total > static_cast<double>(kMaxParticles))
      r.fail("count", fmt::format("at most {} particles, got {}", kMaxParticles, total));
    const bool has_bottom = r.has("bottom_center");
    const bool has_center = r.has("center") || has_bottom, has_origin = r.has("origin");
    if (has_center == has_origin || (has_bottom && r.has("center")))
      r.fail(has_origin ? "origin" : (has_bottom ? "bottom_center" : "count"),
             "give exactly one of center (the lattice's centre), bottom_center (the centre of "
             "its lowest layer) and origin (the centre of particle [0, 0, 0])");
    const Vec3 anchor =
        *r.opt_vec3(has_bottom ? "bottom_center" : (has_center ? "center" : "origin"));
    std::optional<Vec3> spacing;
    bool compact = false;
    if (const toml::node* sn = r.get("spacing")) {
      if (auto* str = sn->as_string()) {
        if (str->get() != "compact" && str->get() != "auto")
          r.fail("spacing", fmt::format("must be a length in m, [x, y, z], \"auto\" or "
                                        "\"compact\", got \"{}\"",
                                        str->get()));
        compact = str->get() == "compact";
      } else if (sn->is_array()) {
        spacing = r.opt_vec3("spacing", Range::positive);
      } else {
        const double d = r.number_of(*sn, r.key("spacing"), Range::positive);
        spacing = Vec3{d, d, d};
      }
    }
    const double jitter = r.number_or("jitter", 0.0, Range::nonnegative);
    const bool upright = r.opt_bool("upright").value_or(false);
    const ParticleSpec p =
        read_particle_spec(r, s, kParticleShapes, generator_seed(ctx, 1, li), true);
    if (upright && p.random_orientation)
      r.fail("upright", "give upright or random_orientation, not both");
    r.finish(spec_context(p));

    const auto n = static_cast<std::size_t>(count[0] * count[1] * count[2]);
    const double density = s.materials[p.material].density;
    const std::vector<double> f = size_factors(p, n, density);
    std::vector<Particle> particles;
    particles.reserve(n);
    std::map<double, Particle> shared;
    double r_max = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      particles.push_back(make_particle(s, p, f[i], i, fmt::format("{}#{}", gname, i), r, shared));
      r_max = std::max(r_max, particles.back().bounding_radius);
    }
    // SPEC §6: the pitch adapts to the largest bounding diameter plus ε, so no two particles
    // start in contact; the jitter (per axis, at most ±jitter) is added on both sides.
    const double auto_pitch = 2.0 * r_max + ctx.contact_range + 2.0 * jitter;
    Vec3 pitch = spacing.value_or(Vec3{auto_pitch, auto_pitch, auto_pitch});
    Random turn_rng(derive_seed(p.seed, Stream::orientation));
    std::vector<Quat> turns(n);
    if (p.random_orientation && p.kind != ShapeKind::sphere)
      for (Quat& q : turns) q = random_rotation(turn_rng);
    if (upright)
      for (std::size_t i = 0; i < n; ++i) turns[i] = upright_turn(s, particles[i]);
    if (compact)
      pitch = compact_pitch(s, particles, turns, count,
                            ctx.contact_range + 2.0 * std::sqrt(3.0) * jitter);
    Random jitter_rng(derive_seed(p.seed, Stream::jitter));
    ScenarioGroup g = begin_group(s, "lattice", gname, origin, r, p.kind);
    g.pitch = pitch;
    g.max_bounding_radius = r_max;
    const auto group = static_cast<std::uint32_t>(s.groups.size());
    std::size_t idx = 0;
    for (std::int64_t k = 0; k < count[2]; ++k)
      for (std::int64_t j = 0; j < count[1]; ++j)
        for (std::int64_t i = 0; i < count[0]; ++i, ++idx) {
          // Centred offsets (i - (n-1)/2) are exact half-integers: a lattice centred on a
          // mirror plane is mirror-symmetric bit for bit (SPEC §5).
          const std::int64_t ijk[3] = {i, j, k};
          Vec3 pos;
          for (int a = 0; a < 3; ++a) {
            const bool centred = has_center && !(has_bottom && a == 2);
            const double u =
                centred ? static_cast<double>(ijk[a]) - 0.5 * static_cast<double>(count[a] - 1)
                        : static_cast<double>(ijk[a]);
            pos[a] = anchor[a] + u * pitch[a];
          }
          if (jitter > 0.0)
            for (int a = 0; a < 3; ++a) pos[a] += jitter_rng.uniform(-jitter, jitter);
          ScenarioBody b = particle_body(particles[idx], p, gname, origin, idx, r, group);
          b.position = pos;
          b.orientation = turns[idx];
          s.bodies.push_back(std::move(b));
        }
    end_group(s, std::move(g));
  }
}

// ---- [[random_packing]] -----------------------------------------------------------------------

void read_packings(Reader& root, Scenario& s, const Context& ctx, Names& names) {
  const auto tables = tables_of(root, "random_packing");
  for (std::size_t pi = 0; pi < tables.size(); ++pi) {
    const std::string origin = fmt::format("random_packing[{}]", pi);
    Reader r(ctx, *tables[pi], origin, kPackingKeys);
    const std::string gname = r.opt_string("name").value_or(origin);
    names.claim(r, gname, origin);
    auto count = r.opt_integer("count", 1, kMaxParticles);
    if (!count) r.missing("count", "the number of particles");
    const toml::table* bt = r.opt_table("box");
    if (!bt) r.missing("box", "the region { min = [x, y, z], max = [x, y, z] } in m");
    const Aabb box = read_box(r, "box", *bt);
    const auto attempts =
        static_cast<std::size_t>(r.opt_integer("max_attempts", 1, 100'000'000).value_or(1000));
    const ParticleSpec p =
        read_particle_spec(r, s, kParticleShapes, generator_seed(ctx, 2, pi), true);
    r.finish(spec_context(p));

    const auto n = static_cast<std::size_t>(*count);
    const std::vector<double> f = size_factors(p, n, s.materials[p.material].density);
    std::vector<Particle> particles;
    std::map<double, Particle> shared;
    double r_max = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      particles.push_back(make_particle(s, p, f[i], i, fmt::format("{}#{}", gname, i), r, shared));
      r_max = std::max(r_max, particles.back().bounding_radius);
    }
    // What is already there: free bodies as bounding spheres, obstacles with their geometry.
    std::vector<scene_detail::PosedBody> obstacles;
    std::vector<std::pair<Vec3, double>> spheres;  // centre, bounding radius
    for (const ScenarioBody& b : s.bodies) {
      scene_detail::PosedBody posed = scene_detail::pose_body(s, b);
      if (b.motion == Motion::free) {
        r_max = std::max(r_max, posed.radius);
        spheres.emplace_back(posed.centre, posed.radius);
      } else {
        obstacles.push_back(std::move(posed));
      }
    }
    const double eps = ctx.contact_range;
    scene_detail::PointGrid grid(2.0 * r_max + eps);
    for (std::size_t i = 0; i < spheres.size(); ++i)
      grid.insert(static_cast<std::uint32_t>(i), spheres[i].first);

    Random rng(derive_seed(p.seed, Stream::positions));
    Random turn_rng(derive_seed(p.seed, Stream::orientation));
    ScenarioGroup g = begin_group(s, "random_packing", gname, origin, r, p.kind);
    g.max_bounding_radius = 0.0;
    for (const Particle& q : particles)
      g.max_bounding_radius = std::max(g.max_bounding_radius, q.bounding_radius);
    const auto group = static_cast<std::uint32_t>(s.groups.size());
    for (std::size_t i = 0; i < n; ++i) {
      const double R = particles[i].bounding_radius;
      // Centres are drawn so that the bounding sphere lies inside the box.
      const Vec3 lo = box.min + Vec3{R, R, R}, hi = box.max - Vec3{R, R, R};
      if (!(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z))
        r.fail("box", fmt::format("is too small for particle {} (bounding radius {} m)", i, R));
      bool placed = false;
      Vec3 c{};
      for (std::size_t attempt = 0; attempt < attempts && !placed; ++attempt) {
        c = {rng.uniform(lo.x, hi.x), rng.uniform(lo.y, hi.y), rng.uniform(lo.z, hi.z)};
        bool free_spot = true;
        grid.for_near(c, [&](std::uint32_t j) {
          if (free_spot && distance(c, spheres[j].first) < R + spheres[j].second + eps)
            free_spot = false;
        });
        if (free_spot && !obstacles.empty()) {
          const scene_detail::PosedBody probe = scene_detail::pose_sphere(c, R + eps);
          for (const scene_detail::PosedBody& o : obstacles)
            if (scene_detail::overlap(probe, o).overlapping) {
              free_spot = false;
              break;
            }
        }
        placed = free_spot;
      }
      if (!placed)
        r.fail_table(fmt::format(
            "placed {} of {} particles: particle {} (bounding radius {:.4g} m) found no free "
            "place in {} attempts; enlarge the box, lower count, or raise max_attempts",
            i, n, i, R, attempts));
      grid.insert(static_cast<std::uint32_t>(spheres.size()), c);
      spheres.emplace_back(c, R);
      ScenarioBody b = particle_body(particles[i], p, gname, origin, i, r, group);
      b.position = c;
      if (p.random_orientation && b.shape_kind != ShapeKind::sphere)
        b.orientation = random_rotation(turn_rng);
      s.bodies.push_back(std::move(b));
    }
    end_group(s, std::move(g));
  }
}

// ---- [[particle_list]] ----------------------------------------------------------------------

struct ListedParticle {
  Vec3 centre;
  double radius;
};

// "x y z r" per line, '#' comments, as gen_setup.py writes particles.txt. Locale-independent.
std::vector<ListedParticle> read_particle_file(const std::filesystem::path& path, const Reader& r) {
  std::ifstream in(path, std::ios::binary);
  if (!in) r.fail("file", fmt::format("cannot open particle file {}", path.string()));
  const std::string where = fmt::format("{}:{}:{}", r.ctx().file, r.where().line, r.where().column);
  auto fail_line = [&](std::size_t line, const std::string& message) -> void {
    throw InputError{fmt::format("{}:{}: {} (particle file of {}, {})", path.string(), line,
                                 message, r.path(), where)};
  };
  std::vector<ListedParticle> out;
  std::string text;
  std::size_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    if (auto hash = text.find('#'); hash != std::string::npos) text.resize(hash);
    std::vector<std::string_view> tokens;
    std::size_t pos = 0;
    while (pos < text.size()) {
      while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
      std::size_t end = pos;
      while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
      if (end > pos) tokens.emplace_back(text.data() + pos, end - pos);
      pos = end;
    }
    if (tokens.empty()) continue;
    if (tokens.size() != 4)
      fail_line(line, fmt::format("expected 4 numbers 'x y z r', got {} fields", tokens.size()));
    double v[4];
    for (std::size_t i = 0; i < 4; ++i) {
      std::string_view t = tokens[i];
      if (!t.empty() && t.front() == '+') t.remove_prefix(1);
      const auto res = std::from_chars(t.data(), t.data() + t.size(), v[i]);
      if (res.ec != std::errc() || res.ptr != t.data() + t.size())
        fail_line(line, fmt::format("'{}' is not a number", tokens[i]));
      if (!std::isfinite(v[i]))
        fail_line(line, fmt::format("'{}' is not a finite number", tokens[i]));
    }
    if (!(v[3] > 0.0)) fail_line(line, fmt::format("radius must be > 0, got {}", v[3]));
    if (out.size() >= static_cast<std::size_t>(kMaxParticles))
      fail_line(line, fmt::format("more than {} particles", kMaxParticles));
    out.push_back({{v[0], v[1], v[2]}, v[3]});
  }
  if (out.empty()) r.fail("file", fmt::format("{} holds no particles", path.string()));
  return out;
}

void read_lists(Reader& root, Scenario& s, const Context& ctx, Names& names) {
  const auto tables = tables_of(root, "particle_list");
  for (std::size_t li = 0; li < tables.size(); ++li) {
    const std::string origin = fmt::format("particle_list[{}]", li);
    Reader r(ctx, *tables[li], origin, kListKeys);
    const std::string gname = r.opt_string("name").value_or(origin);
    names.claim(r, gname, origin);
    auto file = r.opt_string("file");
    if (!file) r.missing("file", "a file of 'x y z r' lines, relative to the scenario's folder");
    const Vec3 offset = r.opt_vec3("offset").value_or(Vec3{0, 0, 0});
    const ParticleSpec p = read_particle_spec(r, s, kListShapes, generator_seed(ctx, 3, li), false);
    r.finish(fmt::format("here (shape '{}')", p.shape_name));
    const std::filesystem::path path = resolve(ctx, *file);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      r.fail("file",
             fmt::format("particle file '{}' not found (looked for {})", *file, path.string()));
    const std::vector<ListedParticle> listed = read_particle_file(path, r);

    Random turn_rng(derive_seed(p.seed, Stream::orientation));
    ScenarioGroup g = begin_group(s, "particle_list", gname, origin, r, p.kind);
    const auto group = static_cast<std::uint32_t>(s.groups.size());
    std::map<double, Particle> shared;  // unused: spheres and granulates are never shared
    for (std::size_t i = 0; i < listed.size(); ++i) {
      ParticleSpec pi = p;
      pi.radius = listed[i].radius;
      const Particle q = make_particle(s, pi, 1.0, i, fmt::format("{}#{}", gname, i), r, shared);
      g.max_bounding_radius = std::max(g.max_bounding_radius, q.bounding_radius);
      ScenarioBody b = particle_body(q, p, gname, origin, i, r, group);
      b.position = listed[i].centre + offset;
      if (p.random_orientation && b.shape_kind != ShapeKind::sphere)
        b.orientation = random_rotation(turn_rng);
      s.bodies.push_back(std::move(b));
    }
    end_group(s, std::move(g));
  }
}

// ---- --set KEY=VALUE --------------------------------------------------------------------------

// One segment of an override's key: a name and, for arrays, an index ("lattice[0]").
struct KeySegment {
  std::string name;
  std::optional<std::size_t> index;
};

bool bare_word(std::string_view v) {
  if (v.empty()) return false;
  for (const char c : v)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
          c == '-'))
      return false;
  return !(v[0] >= '0' && v[0] <= '9') && v != "true" && v != "false" && v != "inf" && v != "nan";
}

// Sets one key of the parsed file from "KEY=VALUE" (ScenarioOverride): KEY is a dotted path with
// indices for arrays ("lattice[0].count", "simulation.end_time", "lattice[0].count[2]"); an array
// of tables with one table may be named without its index ("lattice.count"). VALUE is a TOML
// value; a bare word (letters, digits, _ and -) is taken as a string. Missing tables on the way
// are created. The value remembers where it came from, so that any later error names the --set.
void apply_override(toml::table& root, const std::string& file, const std::string& arg) {
  const std::string origin = fmt::format("{}: --set {}", file, arg);
  auto fail = [&](const std::string& why) { throw InputError{fmt::format("{}: {}", origin, why)}; };
  const std::size_t eq = arg.find('=');
  if (eq == std::string::npos || eq == 0)
    fail("must read KEY=VALUE, e.g. lattice[0].count=[30,30,12]");
  const std::string key_text = arg.substr(0, eq), value_text = arg.substr(eq + 1);

  std::vector<KeySegment> path;
  for (std::size_t pos = 0; pos <= key_text.size();) {
    std::size_t end = key_text.find('.', pos);
    if (end == std::string::npos) end = key_text.size();
    std::string seg = key_text.substr(pos, end - pos);
    KeySegment k;
    if (const std::size_t br = seg.find('['); br != std::string::npos) {
      std::size_t idx = 0;
      const char* first = seg.data() + br + 1;
      const char* last = seg.data() + seg.size() - 1;
      const auto [ptr, ec] = std::from_chars(first, last, idx);
      if (seg.back() != ']' || ec != std::errc{} || ptr != last)
        fail(fmt::format("'{}' is not a name or name[index]", seg));
      k.index = idx;
      seg.resize(br);
    }
    if (seg.empty()) fail(fmt::format("the key '{}' has an empty part", key_text));
    k.name = seg;
    path.push_back(std::move(k));
    pos = end + 1;
  }

  toml::parse_result parsed = [&] {
    try {
      return toml::parse("value = " + value_text, std::string_view(origin));
    } catch (const toml::parse_error&) {
      if (!bare_word(value_text))
        fail(fmt::format("'{}' is not a TOML value (strings need quotes unless they are one word)",
                         value_text));
      return toml::parse("value = \"" + value_text + "\"", std::string_view(origin));
    }
  }();
  toml::node* value = parsed.get("value");

  toml::table* table = &root;
  std::string shown;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const KeySegment& k = path[i];
    shown += (shown.empty() ? "" : ".") + k.name;
    const bool last = i + 1 == path.size();
    toml::node* n = table->get(k.name);
    if (last && !k.index) {
      table->insert_or_assign(toml::key(k.name, value->source()), std::move(*value));
      return;
    }
    if (!n) {
      if (k.index) fail(fmt::format("the file has no '{}' to index", shown));
      table = table->insert_or_assign(k.name, toml::table{}).first->second.as_table();
      continue;
    }
    if (toml::array* a = n->as_array()) {
      if (!k.index && a->size() != 1)
        fail(fmt::format("'{}' has {} entries: say which, e.g. {}[0]", shown, a->size(), k.name));
      const std::size_t idx = k.index.value_or(0);
      if (idx >= a->size())
        fail(fmt::format("'{}' has {} entries, there is no [{}]", shown, a->size(), idx));
      shown += fmt::format("[{}]", idx);
      if (last) {
        a->replace(a->begin() + static_cast<std::ptrdiff_t>(idx), std::move(*value));
        return;
      }
      toml::table* t = (*a)[idx].as_table();
      if (!t) fail(fmt::format("'{}' is not a table", shown));
      table = t;
      continue;
    }
    if (k.index) fail(fmt::format("'{}' is not an array", shown));
    toml::table* t = n->as_table();
    if (!t) fail(fmt::format("'{}' is a value, not a table", shown));
    table = t;
  }
}

Result<Scenario> parse(std::string_view text, const std::string& name,
                       const std::filesystem::path& base_dir,
                       std::span<const std::string> overrides) {
  try {
    toml::table root = toml::parse(text, std::string_view(name));
    for (const std::string& o : overrides) apply_override(root, name, o);
    Context ctx{name, base_dir};
    Scenario s;
    s.name = name;
    s.base_dir = base_dir;
    Reader r(ctx, root, "", kTopKeys);
    read_simulation(r, s, ctx);
    read_materials(r, s, ctx);
    read_pairs(r, s, ctx);
    read_output(r, s, ctx);
    Names names;
    MeshFileCache cache;
    read_bodies(r, s, ctx, names, cache);
    read_lattices(r, s, ctx, names);
    read_packings(r, s, ctx, names);
    read_lists(r, s, ctx, names);
    r.finish("at the top level");
    if (s.output.hopper_every < 0) s.output.hopper_every = s.hopper ? kDefaultHopperEvery : 0.0;
    if (auto ok = check_overlaps(s); !ok) return ok.error();
    return s;
  } catch (const toml::parse_error& e) {
    return Error{fmt::format("{}:{}:{}: {}", name, e.source().begin.line, e.source().begin.column,
                             e.description())};
  } catch (const InputError& e) {
    return Error{e.message};
  }
}

}  // namespace

Result<Scenario> parse_scenario(std::string_view toml, std::string_view name,
                                std::span<const std::string> overrides) {
  const std::string n(name);
  return parse(toml, n, std::filesystem::path(n).parent_path(), overrides);
}

Result<Scenario> load_scenario(const std::filesystem::path& path,
                               std::span<const std::string> overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{fmt::format("{}: cannot open the scenario file", path.string())};
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path.string(), path.parent_path(), overrides);
}

}  // namespace tridem
