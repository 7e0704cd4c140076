#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "tridem/contact/material.hpp"
#include "tridem/math/random.hpp"

namespace tridem {
namespace {

Material wood() { return Material{.name = "wood"}; }

// Bitwise equality of two parameter sets (== would call -0 and +0 equal and NaN unequal).
bool same_bits(const ContactParams& a, const ContactParams& b) {
  return std::memcmp(&a, &b, sizeof(ContactParams)) == 0;
}

TEST(Material, DefaultsAreTheStudysWood) {
  const Material m = wood();
  EXPECT_EQ(m.density, 700.0);
  EXPECT_EQ(m.stiffness, 1e4);
  EXPECT_FALSE(m.tangential_stiffness.has_value());
  EXPECT_EQ(tangential_stiffness_of(m), 1e4 * (2.0 / 7.0));
  EXPECT_EQ(m.damping, 0.1);
  EXPECT_EQ(m.tangential_damping, 0.0);
  EXPECT_EQ(m.friction, 0.5);
  EXPECT_EQ(m.rolling_friction, 0.0);
  EXPECT_TRUE(validate(m).has_value());

  Material explicit_kt = wood();
  explicit_kt.tangential_stiffness = 1234.0;
  EXPECT_EQ(tangential_stiffness_of(explicit_kt), 1234.0);
}

// Each refusal names the material, the field and the value the user wrote.
TEST(Material, ValidationMessagesNameFieldAndValue) {
  auto message = [](Material m) {
    const Result<void> r = validate(m);
    EXPECT_FALSE(r.has_value()) << m.name;
    return r.has_value() ? std::string() : r.error().message;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  Material m = wood();
  m.stiffness = -3;
  EXPECT_EQ(message(m), "material 'wood': stiffness must be > 0, got -3");
  m = wood(), m.stiffness = 0;
  EXPECT_EQ(message(m), "material 'wood': stiffness must be > 0, got 0");
  m = wood(), m.stiffness = nan;
  EXPECT_EQ(message(m), "material 'wood': stiffness must be finite, got nan");
  m = wood(), m.density = 0;
  EXPECT_EQ(message(m), "material 'wood': density must be > 0, got 0");
  m = wood(), m.density = inf;
  EXPECT_EQ(message(m), "material 'wood': density must be finite, got inf");
  m = wood(), m.tangential_stiffness = -0.5;
  EXPECT_EQ(message(m), "material 'wood': tangential_stiffness must be > 0, got -0.5");
  m = wood(), m.damping = -0.1;
  EXPECT_EQ(message(m), "material 'wood': damping must be >= 0, got -0.1");
  m = wood(), m.tangential_damping = -inf;
  EXPECT_EQ(message(m), "material 'wood': tangential_damping must be finite, got -inf");
  m = wood(), m.friction = -0.25;
  EXPECT_EQ(message(m), "material 'wood': friction must be >= 0, got -0.25");
  m = wood(), m.rolling_friction = -1e-3;
  EXPECT_EQ(message(m), "material 'wood': rolling_friction must be >= 0, got -0.001");
  m = wood(), m.name = "";
  EXPECT_EQ(message(m), "material: name must not be empty");
  // A value that needs all 17 digits is printed so that it reads back as itself.
  m = wood(), m.density = -0.1 - 1e-17 * 3;
  EXPECT_EQ(std::strtod(message(m).substr(message(m).rfind(' ') + 1).c_str(), nullptr), m.density);

  // Zero is a legal value for the coefficients that may vanish.
  m = wood(), m.damping = 0, m.friction = 0, m.rolling_friction = 0, m.tangential_damping = 0;
  EXPECT_TRUE(validate(m).has_value());
}

TEST(ContactParams, ValidationNamesThePair) {
  ContactParams p;
  EXPECT_TRUE(validate(p, "pair 'a'/'b'").has_value());
  p.k_n = 0;
  const Result<void> r = validate(p, "pair 'a'/'b'");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().message, "pair 'a'/'b': k_n must be > 0, got 0");
  p = ContactParams{}, p.mu = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(validate(p, "x").has_value());
  p = ContactParams{}, p.rolling_omega0 = -1;
  EXPECT_FALSE(validate(p, "x").has_value());
  p = ContactParams{}, p.tangential_damping_ratio = -1;
  EXPECT_FALSE(validate(p, "x").has_value());
}

// The mixing rule of material.hpp with values that are easy to check by hand.
TEST(Mixing, DocumentedRule) {
  Material a{.name = "a",
             .stiffness = 1e4,
             .tangential_stiffness = 2e3,
             .damping = 0.1,
             .tangential_damping = 0.2,
             .friction = 0.5,
             .rolling_friction = 0.01};
  Material b{.name = "b",
             .stiffness = 3e4,
             .damping = 0.3,
             .tangential_damping = 0.0,
             .friction = 0.3,
             .rolling_friction = 0.05};
  const ContactParams p = mix(a, b);
  EXPECT_DOUBLE_EQ(p.k_n, 1.5e4);  // 2·1e4·3e4/4e4
  EXPECT_DOUBLE_EQ(p.k_t, 2.0 * 2e3 * (3e4 * 2.0 / 7.0) / (2e3 + 3e4 * 2.0 / 7.0));
  EXPECT_DOUBLE_EQ(p.damping_ratio, 0.2);
  EXPECT_DOUBLE_EQ(p.tangential_damping_ratio, 0.1);
  EXPECT_EQ(p.mu, 0.3);
  EXPECT_EQ(p.mu_roll, 0.01);
  EXPECT_EQ(p.rolling_omega0, default_rolling_omega0);
  // Springs in series: softer than the stiffer one, stiffer than the softer one.
  EXPECT_LT(p.k_n, 3e4);
  EXPECT_GT(p.k_n, 1e4);
}

// Equal materials keep their own constants exactly, and mixing is symmetric bit for bit, for
// arbitrary values (so no ordering of ids can change a force).
TEST(Mixing, EqualMaterialsExactAndSymmetricBitForBit) {
  Random rng(7);
  for (int i = 0; i < 2000; ++i) {
    Material a{.name = "a",
               .density = rng.uniform(100, 9000),
               .stiffness = std::exp(rng.uniform(0, 25)),
               .damping = rng.uniform(0, 2),
               .tangential_damping = rng.uniform(0, 1),
               .friction = rng.uniform(0, 1),
               .rolling_friction = rng.uniform(0, 0.2)};
    if (i % 2) a.tangential_stiffness = std::exp(rng.uniform(0, 25));
    Material b{.name = "b",
               .stiffness = std::exp(rng.uniform(0, 25)),
               .damping = rng.uniform(0, 2),
               .tangential_damping = rng.uniform(0, 1),
               .friction = rng.uniform(0, 1),
               .rolling_friction = rng.uniform(0, 0.2)};
    if (i % 3) b.tangential_stiffness = std::exp(rng.uniform(0, 25));

    const ContactParams self = mix(a, a);
    EXPECT_EQ(self.k_n, a.stiffness);
    EXPECT_EQ(self.k_t, tangential_stiffness_of(a));
    EXPECT_EQ(self.damping_ratio, a.damping);
    EXPECT_EQ(self.tangential_damping_ratio, a.tangential_damping);
    EXPECT_EQ(self.mu, a.friction);
    EXPECT_EQ(self.mu_roll, a.rolling_friction);

    EXPECT_TRUE(same_bits(mix(a, b), mix(b, a)));
  }
}

TEST(MaterialTable, AddFindAndRefuseDuplicates) {
  MaterialTable table;
  const Result<std::uint32_t> w = table.add(wood());
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(*w, 0u);
  const Result<std::uint32_t> s = table.add(Material{.name = "steel", .density = 7800});
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(*s, 1u);
  EXPECT_EQ(table.size(), 2u);
  EXPECT_EQ(table.find("steel"), std::optional<std::uint32_t>(1));
  EXPECT_EQ(table.find("glass"), std::nullopt);
  EXPECT_EQ(table.material(1).density, 7800.0);

  const Result<std::uint32_t> again = table.add(Material{.name = "wood", .density = 500});
  ASSERT_FALSE(again.has_value());
  EXPECT_EQ(again.error().message, "material 'wood' is defined twice");

  const Result<std::uint32_t> bad = table.add(Material{.name = "mud", .friction = -1});
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().message, "material 'mud': friction must be >= 0, got -1");
  EXPECT_EQ(table.size(), 2u);  // nothing half-added
}

TEST(MaterialTable, PairIsMixedSymmetricAndOneObject) {
  MaterialTable table;
  Random rng(3);
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(table
                    .add(Material{.name = "m" + std::to_string(i),
                                  .stiffness = rng.uniform(1e3, 1e5),
                                  .damping = rng.uniform(0, 0.5),
                                  .friction = rng.uniform(0, 1)})
                    .has_value());
  }
  for (std::uint32_t a = 0; a < table.size(); ++a) {
    for (std::uint32_t b = 0; b < table.size(); ++b) {
      EXPECT_EQ(&table.pair(a, b), &table.pair(b, a));
      EXPECT_TRUE(same_bits(table.pair(a, b), mix(table.material(a), table.material(b))));
      EXPECT_FALSE(table.is_override(a, b));
    }
    EXPECT_EQ(table.pair(a, a).k_n, table.material(a).stiffness);
  }
}

TEST(MaterialTable, OverrideWinsAndSurvivesLaterMaterials) {
  MaterialTable table;
  const std::uint32_t w = *table.add(wood());
  const std::uint32_t s = *table.add(Material{.name = "steel", .stiffness = 1e5});
  const ContactParams custom{.k_n = 123.0,
                             .k_t = 45.0,
                             .damping_ratio = 0.7,
                             .tangential_damping_ratio = 0.05,
                             .mu = 0.9,
                             .mu_roll = 0.02,
                             .rolling_omega0 = 0.5};
  ASSERT_TRUE(table.set_pair(s, w, custom).has_value());
  EXPECT_EQ(table.pair(w, s), custom);
  EXPECT_EQ(table.pair(s, w), custom);
  EXPECT_TRUE(table.is_override(w, s));
  EXPECT_FALSE(table.is_override(w, w));
  EXPECT_EQ(table.pair(w, w).k_n, 1e4);  // untouched

  const std::uint32_t g = *table.add(Material{.name = "glass", .stiffness = 5e4});
  EXPECT_EQ(table.pair(w, s), custom);  // still the override
  EXPECT_TRUE(same_bits(table.pair(g, w), mix(table.material(g), table.material(w))));

  // A self-contact override.
  ASSERT_TRUE(table.set_pair(g, g, custom).has_value());
  EXPECT_EQ(table.pair(g, g), custom);

  // Refusals: unknown id, invalid constants; the table is unchanged.
  const Result<void> unknown = table.set_pair(w, 7, custom);
  ASSERT_FALSE(unknown.has_value());
  EXPECT_EQ(unknown.error().message, "material pair (0, 7): unknown material id (3 materials)");
  ContactParams broken = custom;
  broken.k_t = -1;
  const Result<void> invalid = table.set_pair(w, g, broken);
  ASSERT_FALSE(invalid.has_value());
  EXPECT_EQ(invalid.error().message, "pair 'wood'/'glass': k_t must be > 0, got -1");
  EXPECT_FALSE(table.is_override(w, g));
}

}  // namespace
}  // namespace tridem
