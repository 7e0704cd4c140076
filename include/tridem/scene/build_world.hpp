// A World from a Scenario (scenario.hpp): materials, pair overrides, shapes and bodies, in the
// scenario's order, so that Scenario::bodies[i] is BodyId i.
#pragma once

#include "tridem/core/result.hpp"
#include "tridem/scene/scenario.hpp"
#include "tridem/world/world.hpp"

namespace tridem {

// Builds the world of a loaded scenario. Errors (the World refusing a material, a shape or a
// body; should not happen for a scenario from load_scenario, which checks the same things
// first) name where the item was declared.
Result<World> build_world(const Scenario& scenario);

}  // namespace tridem
