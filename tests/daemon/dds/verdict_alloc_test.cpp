// The loop's verdicts (CycleCommands) allocate nothing: they run in the
// real-time cycle (the counter replaces the allocator in this executable).
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "craned/dds/verdicts.hpp"

namespace craned::dds {
namespace {

TEST(CycleCommandsAllocations, AFullCycleOfVerdictsAllocatesNothing) {
  CycleCommands cycle;
  StateRecord at;
  std::size_t pushed = 0;
  std::size_t allocations = 0;
  {
    craned::testing::AllocationScope scope;
    for (int round = 0; round < 100; ++round) {
      cycle.clear();
      for (std::size_t i = 0; i < CycleCommands::kCapacity; ++i) {
        CommandRecord r;
        r.kind = static_cast<CommandKind>(i % 5);
        r.sequence = static_cast<std::uint32_t>(i);
        r.target_m = 1.0 / static_cast<double>(i + 3);
        set_text(r.sender, "operator-7");
        cycle.add(r);
      }
      cycle.refuse(CommandKind::kResume, "RESUME refused: corridor clear for 0.4 s of 2.0 s");
      cycle.finish(1, Mode::kMoving, Mode::kBraking, at, [&](const EventRecord&) { ++pushed; });
    }
    allocations = scope.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(pushed, 100 * CycleCommands::kCapacity);
}

}  // namespace
}  // namespace craned::dds
