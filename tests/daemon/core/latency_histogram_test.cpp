#include "craned/daemon/latency_histogram.hpp"

#include <gtest/gtest.h>

#include <memory>

namespace craned::daemon {
namespace {

TEST(LatencyHistogram, EmptyReportsZero) {
  auto h = std::make_unique<LatencyHistogram>();
  EXPECT_EQ(h->count(), 0u);
  EXPECT_EQ(h->percentile_us(0.5), 0.0);
  EXPECT_EQ(h->max_us(), 0.0);
}

TEST(LatencyHistogram, PercentilesOfAUniformSpreadAreTheBinUpperEdges) {
  auto h = std::make_unique<LatencyHistogram>();
  for (int us = 0; us < 100; ++us) h->add(us * 1000 + 500);  // 0.5 us .. 99.5 us
  EXPECT_EQ(h->count(), 100u);
  EXPECT_DOUBLE_EQ(h->percentile_us(0.5), 50.0);  // 50th sample is 49.5 us, bin [49, 50)
  EXPECT_DOUBLE_EQ(h->percentile_us(0.99), 99.0);
  EXPECT_DOUBLE_EQ(h->max_us(), 99.5);
  EXPECT_DOUBLE_EQ(h->percentile_us(1.0), 99.5);  // capped at the exact max
}

TEST(LatencyHistogram, OneOutlierShowsInMaxAndP99ButNotP50) {
  auto h = std::make_unique<LatencyHistogram>();
  for (int i = 0; i < 999; ++i) h->add(20'000);  // 20 us
  h->add(35'000'000);                            // 35 ms
  EXPECT_DOUBLE_EQ(h->percentile_us(0.5), 21.0);
  EXPECT_DOUBLE_EQ(h->percentile_us(0.99), 21.0);
  EXPECT_DOUBLE_EQ(h->max_us(), 35'000.0);
  EXPECT_DOUBLE_EQ(h->percentile_us(0.9995), 35'000.0);  // coarse bin [35, 36) ms, capped at max
}

TEST(LatencyHistogram, NegativeAndHugeDurationsAreKept) {
  auto h = std::make_unique<LatencyHistogram>();
  h->add(-5);
  h->add(5'000'000'000);  // 5 s: overflow bin
  EXPECT_EQ(h->count(), 2u);
  EXPECT_DOUBLE_EQ(h->percentile_us(0.5), 1.0);
  EXPECT_DOUBLE_EQ(h->max_us(), 5e6);
  EXPECT_DOUBLE_EQ(h->percentile_us(1.0), 5e6);
  h->clear();
  EXPECT_EQ(h->count(), 0u);
}

}  // namespace
}  // namespace craned::daemon
