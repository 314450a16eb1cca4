// RecordChannel::push, the real-time side of the recorder, allocates nothing:
// accepted, dropped (queue full) and refused (negative stamp) alike.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>

#include "alloc_counter.hpp"
#include "craned/record/recorder.hpp"

namespace craned::record {
namespace {

struct Big {
  std::int64_t stamp_ns;
  std::array<float, 1441> range_m;
};

TEST(RecorderAlloc, PushAllocatesNothing) {
  RecorderOptions o;
  o.file = std::filesystem::path(::testing::TempDir()) / "recorder_alloc.mcap";
  Recorder rec(o);
  auto& small =
      rec.add_channel<std::int64_t, 8>({"/a", "s", "{}", [](const std::int64_t& v, JsonWriter& w) {
                                          w.begin_object().field("v", v).end_object();
                                        }});
  auto& big = rec.add_channel<Big, 4>({"/b", "s", "{}", [](const Big& v, JsonWriter& w) {
                                         w.begin_object().field("t", v.stamp_ns).end_object();
                                       }});
  rec.open();
  Big scan{};
  std::size_t accepted = 0;
  {
    craned::testing::AllocationScope scope;
    for (int i = 0; i < 20; ++i) {  // past the capacities: drops too
      accepted += small.push(i, i) ? 1 : 0;
      scan.stamp_ns = i;
      accepted += big.push(i, scan) ? 1 : 0;
    }
    (void)small.push(-1, 0);
    EXPECT_EQ(scope.count(), 0u);
  }
  EXPECT_EQ(accepted, 8u + 4u);
  EXPECT_EQ(small.dropped() + big.dropped(), 40u - 12u);
  rec.close();
  std::filesystem::remove(o.file);
}

}  // namespace
}  // namespace craned::record
