// libFuzzer target: craned's MCAP reader. Each input is read as a whole file
// twice: through its summary (McapReader::open, every chunk through
// for_each_message, metadata, attachments, the compressed attachments
// decoded by read_attachments(), validate()) and record by record
// (mcap::recover(), the path of a recording cut short by a crash). Every bad
// input must end in an McapError (or a recovery report that names where the
// scan stopped); a crash, a sanitizer report, another exception or a broken
// invariant below aborts.
//
//   build: CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCRANED_FUZZ=ON \
//            -DCRANED_UNIT_TESTS_ONLY=ON && cmake --build build-fuzz --target mcap_reader_fuzz
//   run:   build-fuzz/bin/mcap_reader_fuzz -max_total_time=60 -dict=tests/fuzz/mcap_reader.dict \
//            build-fuzz/corpus/mcap_reader_fuzz tests/fuzz/mcap_reader_corpus
//   seeds: build/bin/mcap_fuzz_seeds tests/fuzz/mcap_reader_corpus (rewrites them)
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "craned/record/attachment.hpp"
#include "craned/record/mcap.hpp"

using namespace craned::record::mcap;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  ReaderOptions options;
  options.max_chunk_uncompressed_bytes = std::size_t{1} << 20;  // keeps each input fast
  try {
    const McapReader r = McapReader::open(memory_source(bytes), options);
    check(r.data_end_offset() < size && r.footer().summary_start <= size);
    std::uint64_t n = 0;
    r.for_each_message([&](const MessageView& m) {
      check(m.channel != nullptr && r.channels().count(m.channel->id) == 1);
      check(m.data.size() <= options.max_chunk_uncompressed_bytes);
      ++n;
    });
    for (const MetadataIndex& mi : r.metadata_indexes()) (void)r.read_metadata(mi);
    for (const AttachmentIndex& ai : r.attachment_indexes()) {
      const Attachment a = r.read_attachment(ai);
      check(a.data.size() == ai.data_size);
    }
    for (const auto& c : craned::record::read_attachments(r, std::size_t{1} << 20)) {
      check(c.data.size() <= (std::size_t{1} << 20) && !c.name.empty() == !c.stored_name.empty());
    }
    r.validate();
    if (r.statistics()) check(r.statistics()->message_count == n);  // validate() proved it
  } catch (const McapError& e) {
    check(e.what() != nullptr && e.what()[0] == 'M');
  }
  try {
    std::uint64_t n = 0;
    const RecoveryReport rep = recover(
        *memory_source(bytes),
        [&](const MessageView& m) {
          check(m.channel != nullptr);
          ++n;
        },
        options);
    check(rep.message_count == n);
    check(rep.valid_bytes <= size && rep.stop_offset <= size);
    check(rep.reached_data_end == rep.stop_reason.empty());
    std::uint64_t in_chunks = 0;
    for (const RecoveredChunk& c : rep.chunks) {
      check(c.offset + c.length <= rep.valid_bytes);
      in_chunks += c.message_count;
    }
    check(in_chunks <= n);
  } catch (const McapError& e) {
    check(e.offset() <= 8);  // only a missing magic or Header throws
  }
  return 0;
}
