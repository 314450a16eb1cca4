// Compressed attachments (craned/record/attachment.hpp): a large attachment
// is stored as one checksummed zstd frame ("<name>.zst", application/zstd)
// described by a "craned.attachment" metadata record, and read back as its
// content; raw attachments (every older recording) read as they are; a
// corrupt or inconsistent compressed attachment is an McapError naming it.
#include "craned/record/attachment.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "craned/record/recorder.hpp"

namespace craned::record {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string model_like_text() {  // repetitive YAML, like a learned table
  std::string t = "sections:\n";
  for (int i = 0; i < 20000; ++i) {
    t +=
        "  - {v_mps: " + std::to_string(0.001 * i) + ", x_d_m: " + std::to_string(0.37 * i) + "}\n";
  }
  return t;
}

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

/// A file with one stored attachment (and its metadata record when it has one).
std::vector<std::uint8_t> file_with(const StoredAttachment& a) {
  std::vector<std::uint8_t> out;
  mcap::McapWriter w;
  w.open_memory(&out);
  if (!a.metadata.empty()) w.write_metadata(kAttachmentMetadataName, a.metadata);
  w.write_attachment(a.name, a.media_type, 0, 1, bytes(a.data));
  w.close();
  return out;
}

std::vector<AttachmentContent> read_back(const std::vector<std::uint8_t>& file) {
  return read_attachments(mcap::McapReader::open(mcap::memory_source(file)));
}

std::string error_of(const std::vector<std::uint8_t>& file) {
  try {
    read_back(file);
  } catch (const mcap::McapError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CompressedAttachment, RoundTripsThroughTheRecorderAndIsSmaller) {
  const std::string text = model_like_text();
  RecorderOptions o;
  o.file = fs::path(::testing::TempDir()) / "attachment_roundtrip.mcap";
  o.attachments.push_back({"craned.yaml", "application/yaml", "loop: {period_s: 0.05}\n"});
  AttachmentSpec big{"safe-distance.yaml", "application/yaml", text};
  big.compress = true;
  big.sha256 = "00ff";
  o.attachments.push_back(big);
  {
    Recorder rec(o);
    rec.start();
    rec.stop();
  }
  const mcap::McapReader r = mcap::McapReader::open(o.file);
  ASSERT_EQ(r.attachment_indexes().size(), 2u);
  EXPECT_EQ(r.attachment_indexes()[1].name, "safe-distance.yaml.zst");
  EXPECT_EQ(r.attachment_indexes()[1].media_type, "application/zstd");
  EXPECT_LT(r.attachment_indexes()[1].data_size * 4, text.size()) << "compressed at least 4:1";
  const std::vector<AttachmentContent> a = read_attachments(r);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_FALSE(a[0].compressed);
  EXPECT_EQ(a[0].name, "craned.yaml");
  EXPECT_EQ(a[0].data, o.attachments[0].data);
  EXPECT_TRUE(a[1].compressed);
  EXPECT_EQ(a[1].name, "safe-distance.yaml");
  EXPECT_EQ(a[1].stored_name, "safe-distance.yaml.zst");
  EXPECT_EQ(a[1].media_type, "application/yaml");
  EXPECT_EQ(a[1].sha256, "00ff");
  EXPECT_EQ(a[1].data, text);
  fs::remove(o.file);
}

TEST(CompressedAttachment, ARawAttachmentOfAnOlderRecordingReadsAsItIs) {
  const std::string text = model_like_text();
  const auto a = read_back(file_with({"safe-distance.yaml", "application/yaml", text, {}}));
  ASSERT_EQ(a.size(), 1u);
  EXPECT_FALSE(a[0].compressed);
  EXPECT_EQ(a[0].name, "safe-distance.yaml");
  EXPECT_EQ(a[0].media_type, "application/yaml");
  EXPECT_EQ(a[0].data, text);
}

TEST(CompressedAttachment, WithoutItsMetadataRecordTheSuffixIsDropped) {
  StoredAttachment s = compress_attachment("model.yaml", "application/yaml", "a: 1\n", 3);
  s.metadata.clear();
  const auto a = read_back(file_with(s));
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].name, "model.yaml");
  EXPECT_EQ(a[0].media_type, "application/octet-stream");
  EXPECT_EQ(a[0].data, "a: 1\n");
}

TEST(CompressedAttachment, ACorruptFrameIsAnErrorNamingTheAttachment) {
  StoredAttachment s =
      compress_attachment("safe-distance.yaml", "application/yaml", model_like_text(), 3);
  s.data[s.data.size() / 2] ^= 0x5A;  // the record's CRC is right: only zstd can tell
  const std::string e = error_of(file_with(s));
  EXPECT_THAT(e, HasSubstr("Attachment record 'safe-distance.yaml.zst'"));
  EXPECT_THAT(e, HasSubstr("zstd"));
}

TEST(CompressedAttachment, EveryInconsistencyIsAnErrorNamingTheAttachmentAndTheField) {
  const std::string text = "x: 1\ny: 2\n";
  const StoredAttachment good = compress_attachment("m.yaml", "application/yaml", text, 3);
  {
    StoredAttachment s = good;
    s.metadata["size"] = std::to_string(text.size() + 1);
    EXPECT_THAT(error_of(file_with(s)), HasSubstr("holds 10 bytes, its metadata says 11"));
  }
  {
    StoredAttachment s = good;
    s.metadata["size"] = "ten";
    EXPECT_THAT(error_of(file_with(s)), HasSubstr("size 'ten': not a byte count"));
  }
  {
    StoredAttachment s = good;
    s.metadata.erase("media_type");
    EXPECT_THAT(error_of(file_with(s)), HasSubstr("metadata has no 'media_type'"));
  }
  {
    StoredAttachment s = good;
    s.metadata["compression"] = "lz4";
    EXPECT_THAT(error_of(file_with(s)), HasSubstr("compression 'lz4'"));
  }
  {
    StoredAttachment s = good;
    s.data += "trailing";
    EXPECT_THAT(error_of(file_with(s)), HasSubstr("8 bytes after the zstd frame"));
  }
  {
    StoredAttachment s = good;
    s.data = "this is not zstd";
    EXPECT_THAT(error_of(file_with(s)), HasSubstr("not a zstd frame"));
  }
  {
    StoredAttachment s = good;
    s.data.resize(s.data.size() - 3);  // cut short
    const std::string e = error_of(file_with(s));
    EXPECT_THAT(e, HasSubstr("'m.yaml.zst'"));
  }
  const auto file = file_with(good);
  EXPECT_THROW(read_attachments(mcap::McapReader::open(mcap::memory_source(file)), 4),
               mcap::McapError)
      << "more than max_bytes is refused before it is allocated";
  EXPECT_EQ(read_back(file).at(0).data, text);
}

TEST(CompressedAttachment, ABadLevelIsRefused) {
  EXPECT_THROW(compress_attachment("a", "b", "c", 0), std::invalid_argument);
  EXPECT_THROW(compress_attachment("a", "b", "c", 20), std::invalid_argument);
  RecorderOptions o;
  o.file = "x.mcap";
  o.attachment_zstd_level = 25;
  EXPECT_THROW(validate(o), std::invalid_argument);
}

}  // namespace
}  // namespace craned::record
