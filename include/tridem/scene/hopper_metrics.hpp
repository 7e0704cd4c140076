// The hopper experiment's measurements (SPEC §6): how much of the charge went through the outlet,
// how symmetric the pile is, how big it is, and the energy budget. Computed from a World built
// from a Scenario that has a hopper (Scenario::hopper); pure functions, no state.
//
// Conventions. x_n is a particle's centre of mass relative to the hopper's axis along the world x
// axis (horizontal), m_n its mass. "Below": the centre lies below the outlet plane (along the
// hopper axis), whether the particle is still in the domain or was removed after leaving it
// (removed bodies keep their last position). "Discharged": went below it through the outlet, i.e.
// its centre first reached the plane inside the funnel's footprint (DischargeTracker; a particle
// that bounces back up stays counted, so the discharge curve never decreases). "Spilled": went
// below it outside the footprint — it fell past the funnel (a lattice wider than the funnel's top,
// or a particle thrown over the rim). The symmetry metrics and the pile are over the particles
// still in the domain; the pile is those of them below the outlet now.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "tridem/scene/scenario.hpp"
#include "tridem/world/world.hpp"

namespace tridem {

// SPEC §6, as written there, over N positions x_n with masses m_n:
//   IE_x = Σ x_n / N             IE_m = Σ x_n m_n / Σ m_n
//   M_x  = max |IE_x − x_n|      M_m  = max |IE_m − x_n|
//   Var_x = Σ (x_n − IE_x)² / N  Var_m = Σ (x_n − IE_m)² / N
// (The study's Table 3.1 evidently computed M_m and Var_m from mass-weighted positions; these
// are the formulas as written.) Sums run in index order; all zero for N = 0.
struct SymmetryMetrics {
  double ie_x = 0, ie_m = 0, m_x = 0, m_m = 0, var_x = 0, var_m = 0;
};
SymmetryMetrics symmetry_metrics(std::span<const double> x, std::span<const double> mass);

struct HopperMetrics {
  double time = 0;                 // s
  std::size_t particles = 0;       // free bodies of the scenario
  std::size_t in_domain = 0;       // of them still active
  std::size_t removed = 0;         // left the domain (and were removed)
  std::size_t discharged = 0;      // through the outlet (DischargeTracker), else below it now
  std::size_t spilled = 0;         // past the funnel, outside the outlet
  std::size_t below_outlet = 0;    // below the outlet plane now, active or removed
  double discharged_fraction = 0;  // discharged / particles
  SymmetryMetrics symmetry;        // over the active particles
  // Their x relative to the axis [m] and masses [kg], in body order: what `symmetry` is of.
  std::vector<double> x, mass;
  // The pile (active discharged particles): extent of their centres, m. Height along the hopper
  // axis, width along x: max − min of the centres (0 for fewer than two particles).
  std::size_t pile_particles = 0;
  double pile_height = 0, pile_width = 0;
  // Energy budget [J]: kinetic (translation + rotation) and translational kinetic energy of the
  // active particles, the energy dissipated by contacts so far, and the potential energy
  // −Σ m g·x of the active particles (its drop since t = 0 is what gravity has released).
  double kinetic_energy = 0, translational_kinetic_energy = 0, dissipated_energy = 0;
  double potential_energy = 0;
};
// Remembers which particles have passed the outlet: update() after every step.
class DischargeTracker {
 public:
  void update(const Scenario& scenario, const World& world);
  // Per body id: 0 while its centre has stayed above the outlet plane, then 1 if it first went
  // below it through the outlet, 2 if outside the funnel's footprint.
  std::vector<std::uint8_t>& passed() { return passed_; }
  const std::vector<std::uint8_t>& passed() const { return passed_; }

 private:
  std::vector<std::uint8_t> passed_;
};

// `tracker`: the run's tracker (discharged = the bodies it saw pass); null: discharged = below
// the outlet now.
HopperMetrics hopper_metrics(const Scenario& scenario, const World& world,
                             const DischargeTracker* tracker = nullptr);

// The outlet width over the particles' longest extent (SPEC §6: jamming is expected below ~5):
// over the largest extent of any particle, and over the mean extent. A particle's extent is its
// diameter for a sphere, the largest distance between two of its vertices for a mesh.
struct OutletRatios {
  double over_max_extent = 0, over_mean_extent = 0;
  double max_extent = 0, mean_extent = 0;  // m
};
OutletRatios outlet_ratios(const Scenario& scenario);

// The CSV series a hopper run writes (discharge curve and energy budget), one row per call of
// hopper_row: the header and the row's values in its order.
inline constexpr const char* kHopperSeriesHeader =
    "time,discharged,discharged_fraction,spilled,removed,kinetic_energy,"
    "translational_kinetic_energy,dissipated_energy,potential_energy";
inline constexpr std::size_t kHopperSeriesColumns = 9;
void hopper_row(const HopperMetrics& m, std::vector<double>& out);

}  // namespace tridem
