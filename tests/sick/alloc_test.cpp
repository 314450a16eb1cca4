// Allocation checks: the codec allocates nothing per telegram (it runs on the
// I/O thread once per scan), and read() allocates nothing (it runs in the RT
// cycle), measured with the test allocation counter.
#include <gtest/gtest.h>

#include <chrono>
#include <span>
#include <string>
#include <thread>

#include "alloc_counter.hpp"
#include "craned/config/config_reader.hpp"
#include "craned/drivers/sick/cola.hpp"
#include "craned/drivers/sick/cola_scanner.hpp"
#include "telegram_builder.hpp"

namespace craned::drivers::sick {
namespace {

constexpr TimeNs kMsNs = 1'000'000;

TEST(SickAlloc, FramerAndParserAllocateNothingPerTelegram) {
  test::TelegramSpec spec;
  spec.ranges.assign(541, "BB8");
  const std::string telegram = std::string(1, kStx) + test::build(spec) + std::string(1, kEtx);
  Framer framer;
  static RangeScan scan;
  ScanTelegram meta;
  int parsed = 0;
  {
    craned::testing::AllocationScope scope;
    for (int i = 0; i < 10; ++i) {
      framer.feed(
          std::span<const char>(telegram.data(), telegram.size()),
          [&](std::string_view payload) { parsed += !parse_scandata(payload, {}, meta, scan); });
    }
    EXPECT_EQ(scope.count(), 0u);
  }
  EXPECT_EQ(parsed, 10);
  EXPECT_EQ(scan.count, 541);
}

TEST(SickAlloc, ReadBeforeAnyScanAllocatesNothing) {
  ColaScanner scanner;
  const auto params = DriverParameters::from_text("host: 127.0.0.1\n", "scanner.yaml");
  scanner.configure(params);
  static RangeScan scan;
  craned::testing::AllocationScope scope;
  for (TimeNs t = 0; t < 100 * 50 * kMsNs; t += 50 * kMsNs) scanner.read(t, scan);
  EXPECT_EQ(scope.count(), 0u);
}

}  // namespace
}  // namespace craned::drivers::sick
