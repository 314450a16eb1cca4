// libFuzzer target: CoLa A framer + LMDscandata parser + start-up replies.
// The first byte chooses how the rest is cut into "TCP reads"; every frame
// goes through the parser, the reply parser and the start-up state machine.
// Besides crashes and sanitizer reports, a parsed scan that breaks the
// RangeScan contract aborts.
//
//   build: CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCRANED_FUZZ=ON && cmake --build
//   build-fuzz --target cola_fuzz
//   run:   build-fuzz/bin/cola_fuzz -max_total_time=60 -dict=tests/fuzz/cola.dict \
//            build-fuzz/tests/sick/cola_corpus tests/fuzz/cola_corpus
//          (new inputs go to the first directory, the seeds stay untouched)
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "craned/drivers/sick/cola.hpp"
#include "craned/drivers/sick/session.hpp"

using namespace craned::drivers;
using namespace craned::drivers::sick;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

RangeScan g_scan;  // large: keep it off the stack

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 64;  // 1..64 bytes per read
  const auto* bytes = reinterpret_cast<const char*>(data + 1);
  const std::size_t n = size - 1;

  Framer framer(4096);
  StartupSequence startup({1000, 100, 10'000});
  startup.start(0);
  ScanParseOptions options;
  std::int64_t now = 0;

  for (std::size_t at = 0; at < n; at += chunk) {
    const std::size_t len = at + chunk <= n ? chunk : n - at;
    framer.feed(std::span<const char>(bytes + at, len), [&](std::string_view payload) {
      check(payload.size() <= 4096);
      ScanTelegram meta;
      const ScanParseError err = parse_scandata(payload, options, meta, g_scan);
      if (!err) {
        check(is_scandata(payload));
        check(g_scan.count >= 1 && g_scan.count <= RangeScan::kMaxBeams);
        check(meta.count == g_scan.count);
        check(std::isfinite(g_scan.angle_start_rad) && std::isfinite(g_scan.angle_step_rad));
        check(g_scan.angle_step_rad > 0.0f);
        check(g_scan.header.valid == meta.status_ok());
      } else {
        check(to_string(err.code) != nullptr && err.field != nullptr);
      }
      (void)parse_reply(payload);
      startup.poll(now);
      startup.on_telegram(payload, now);
      now += 10;
    });
  }
  const FramerStats& s = framer.stats();
  check(s.junk_bytes <= n);
  return 0;
}
