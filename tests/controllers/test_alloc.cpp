// Every controller's start() and step() allocate nothing (craned_alloc_counter
// counts heap allocations on this thread while a scope is open).
#include <gtest/gtest.h>

#include <memory>

#include "alloc_counter.hpp"
#include "craned/model/plant.hpp"
#include "test_support.hpp"

namespace craned {
namespace {

void expect_no_allocation(Controller& c, const State& initial, bool nominal) {
  const auto& s = test::setup();
  const NonlinearPlant plant(s.crane);
  State state = initial;
  std::size_t count = 0;
  {
    testing::AllocationScope scope;
    c.start(state, 0.0);
    for (int k = 0; k < 120; ++k) {
      const double f = c.step(state, k * s.crane.period_s);
      state = plant.step(state, f, s.crane.period_s);
    }
    count = scope.count();
  }
  EXPECT_EQ(count, 0u) << c.name() << (nominal ? " (nominal)" : " (braking)");
}

TEST(Allocation, BrakingStepsAllocateNothing) {
  const auto& s = test::setup();
  for (const char* kind : {"optimal", "paper", "ua"}) {
    auto c = make_braking_controller(kind, s.crane, *s.controllers);
    expect_no_allocation(*c, make_state(0.0, 0.25, -0.01, 0.02), false);
  }
}

TEST(Allocation, NominalStepsAllocateNothing) {
  const auto& s = test::setup();
  for (const char* kind : {"fast", "mpc", "ua"}) {
    auto c = make_nominal_controller(kind, s.crane, *s.controllers);
    c->set_target(1.8);
    expect_no_allocation(*c, State::Zero(), true);
    // A new GOTO behind while moving and swinging (fast: far mode, the
    // arrival search, the hold at rest all run within the 120 steps).
    c->set_target(-0.3);
    expect_no_allocation(*c, make_state(0.0, 0.25, -0.01, 0.02), true);
  }
}

}  // namespace
}  // namespace craned
