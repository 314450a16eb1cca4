// The real-time primitives: SpscQueue, History, fixed-size text.
#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

#include "craned/rt/fixed_text.hpp"
#include "craned/rt/history.hpp"
#include "craned/rt/spsc_queue.hpp"

namespace {

using craned::rt::append_text;
using craned::rt::History;
using craned::rt::set_text;
using craned::rt::SpscQueue;
using craned::rt::text_view;

TEST(SpscQueue, FullRejectsEmptyFailsOrderKept) {
  SpscQueue<int, 4> q;
  int out = -1;
  EXPECT_FALSE(q.try_pop(out));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.try_push(i));
  EXPECT_FALSE(q.try_push(99));  // full: dropped, the caller counts it
  EXPECT_EQ(q.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.try_pop(out));
    EXPECT_EQ(out, i);
  }
  EXPECT_FALSE(q.try_pop(out));
  // Wraps around its storage many times.
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(q.try_push(i));
    ASSERT_TRUE(q.try_pop(out));
    ASSERT_EQ(out, i);
  }
}

TEST(SpscQueue, TwoThreadsSeeEveryItemInOrder) {
  SpscQueue<std::uint64_t, 64> q;
  constexpr std::uint64_t kItems = 200000;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kItems;) {
      if (q.try_push(i)) ++i;
    }
  });
  std::uint64_t expected = 0;
  std::uint64_t v = 0;
  while (expected < kItems) {
    if (q.try_pop(v)) {
      ASSERT_EQ(v, expected);
      ++expected;
    }
  }
  producer.join();
  EXPECT_EQ(q.size(), 0u);
}

TEST(History, KeepsTheNewestN) {
  History<int, 3> h;
  EXPECT_EQ(h.size(), 0);
  h.push(1);
  h.push(2);
  EXPECT_EQ(h.size(), 2);
  EXPECT_FALSE(h.full());
  EXPECT_EQ(h.at(0), 2);
  EXPECT_EQ(h.at(1), 1);
  h.push(3);
  h.push(4);
  EXPECT_TRUE(h.full());
  EXPECT_EQ(h.at(0), 4);
  EXPECT_EQ(h.at(1), 3);
  EXPECT_EQ(h.at(2), 2);
  h.clear();
  EXPECT_EQ(h.size(), 0);
  h.push(7);
  EXPECT_EQ(h.at(0), 7);
}

TEST(FixedText, TruncatesAppendsAndViews) {
  char buf[6];
  set_text(buf, "abcdefgh");
  EXPECT_EQ(text_view(buf), "abcde");  // truncated, NUL kept
  set_text(buf, "ab");
  append_text(buf, "cd");
  EXPECT_EQ(text_view(buf), "abcd");
  append_text(buf, "xyz");
  EXPECT_EQ(text_view(buf), "abcdx");
  set_text(buf, "");
  EXPECT_EQ(text_view(buf), "");
  // A wire sample without a NUL: the whole array.
  const char raw[3] = {'a', 'b', 'c'};
  EXPECT_EQ(text_view(raw), "abc");
}

}  // namespace
