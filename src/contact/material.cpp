#include "tridem/contact/material.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace tridem {
namespace {

// Shortest text that reads back as the same double, so a message shows the value the user gave.
std::string format_value(double v) {
  std::string text;
  for (int digits = 1; digits <= 17; ++digits) {
    std::ostringstream s;
    s.precision(digits);
    s << v;
    text = s.str();
    if (std::isnan(v) || std::strtod(text.c_str(), nullptr) == v) break;
  }
  return text;
}

enum class Bound { positive, non_negative };

// "<what>: <field> must be > 0, got <value>" (or ">= 0", or "finite").
Result<void> check(std::string_view what, const char* field, double value, Bound bound) {
  if (!std::isfinite(value)) {
    return Error{std::string(what) + ": " + field + " must be finite, got " + format_value(value)};
  }
  const bool ok = bound == Bound::positive ? value > 0.0 : value >= 0.0;
  if (!ok) {
    return Error{std::string(what) + ": " + field +
                 (bound == Bound::positive ? " must be > 0, got " : " must be >= 0, got ") +
                 format_value(value)};
  }
  return {};
}

// Springs in series, normalised: H(k, k) = k. Equal inputs return the input itself so the
// identity holds bit for bit (2 k k / (2 k) is not always k in floating point); the product and
// the sum are commutative, so H(a, b) and H(b, a) have the same bits.
double series_stiffness(double a, double b) {
  if (a == b) return a;
  return 2.0 * (a * b) / (a + b);
}

double mean(double a, double b) { return 0.5 * (a + b); }  // exact for a == b

}  // namespace

Result<void> validate(const Material& m) {
  if (m.name.empty()) return Error{"material: name must not be empty"};
  const std::string what = "material '" + m.name + "'";
  if (auto r = check(what, "density", m.density, Bound::positive); !r) return r;
  if (auto r = check(what, "stiffness", m.stiffness, Bound::positive); !r) return r;
  if (m.tangential_stiffness) {
    if (auto r = check(what, "tangential_stiffness", *m.tangential_stiffness, Bound::positive); !r)
      return r;
  }
  if (auto r = check(what, "damping", m.damping, Bound::non_negative); !r) return r;
  if (auto r = check(what, "tangential_damping", m.tangential_damping, Bound::non_negative); !r)
    return r;
  if (auto r = check(what, "friction", m.friction, Bound::non_negative); !r) return r;
  if (auto r = check(what, "rolling_friction", m.rolling_friction, Bound::non_negative); !r)
    return r;
  return {};
}

Result<void> validate(const ContactParams& p, std::string_view what) {
  if (auto r = check(what, "k_n", p.k_n, Bound::positive); !r) return r;
  if (auto r = check(what, "k_t", p.k_t, Bound::positive); !r) return r;
  if (auto r = check(what, "damping_ratio", p.damping_ratio, Bound::non_negative); !r) return r;
  if (auto r =
          check(what, "tangential_damping_ratio", p.tangential_damping_ratio, Bound::non_negative);
      !r)
    return r;
  if (auto r = check(what, "mu", p.mu, Bound::non_negative); !r) return r;
  if (auto r = check(what, "mu_roll", p.mu_roll, Bound::non_negative); !r) return r;
  if (auto r = check(what, "rolling_omega0", p.rolling_omega0, Bound::non_negative); !r) return r;
  return {};
}

ContactParams mix(const Material& a, const Material& b) {
  ContactParams p;
  p.k_n = series_stiffness(a.stiffness, b.stiffness);
  p.k_t = series_stiffness(tangential_stiffness_of(a), tangential_stiffness_of(b));
  p.damping_ratio = mean(a.damping, b.damping);
  p.tangential_damping_ratio = mean(a.tangential_damping, b.tangential_damping);
  p.mu = std::min(a.friction, b.friction);
  p.mu_roll = std::min(a.rolling_friction, b.rolling_friction);
  p.rolling_omega0 = default_rolling_omega0;
  return p;
}

Result<std::uint32_t> MaterialTable::add(Material material) {
  if (auto r = validate(material); !r) return r.error();
  if (find(material.name)) {
    return Error{"material '" + material.name + "' is defined twice"};
  }
  const auto id = static_cast<std::uint32_t>(materials_.size());
  materials_.push_back(std::move(material));
  // The packed lower triangle grows by one row (id, 0..id); existing slots do not move.
  for (std::uint32_t other = 0; other <= id; ++other) {
    pairs_.push_back(mix(materials_[other], materials_[id]));
    overridden_.push_back(false);
  }
  assert(pairs_.size() == slot(id, id) + 1);
  return id;
}

Result<void> MaterialTable::set_pair(std::uint32_t a, std::uint32_t b,
                                     const ContactParams& params) {
  if (a >= size() || b >= size()) {
    return Error{"material pair (" + std::to_string(a) + ", " + std::to_string(b) +
                 "): unknown material id (" + std::to_string(size()) + " materials)"};
  }
  const std::string what = "pair '" + materials_[a].name + "'/'" + materials_[b].name + "'";
  if (auto r = validate(params, what); !r) return r;
  pairs_[slot(a, b)] = params;
  overridden_[slot(a, b)] = true;
  return {};
}

bool MaterialTable::is_override(std::uint32_t a, std::uint32_t b) const {
  assert(a < size() && b < size());
  return overridden_[slot(a, b)];
}

std::optional<std::uint32_t> MaterialTable::find(std::string_view name) const {
  for (std::uint32_t i = 0; i < size(); ++i) {
    if (materials_[i].name == name) return i;
  }
  return std::nullopt;
}

const Material& MaterialTable::material(std::uint32_t id) const {
  assert(id < size());
  return materials_[id];
}

}  // namespace tridem
