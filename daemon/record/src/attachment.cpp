// Compressed attachments (attachment.hpp).
#include "craned/record/attachment.hpp"

#include <zstd.h>

#include <charconv>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>

namespace craned::record {

namespace {

std::string where(const std::string& stored_name) {
  return "Attachment record '" + stored_name + "'";
}

}  // namespace

StoredAttachment compress_attachment(const std::string& name, const std::string& media_type,
                                     const std::string& content, int level,
                                     const std::string& sha256) {
  if (level < 1 || level > 19) {
    throw std::invalid_argument("attachment " + name + ": zstd level " + std::to_string(level) +
                                " outside [1, 19]");
  }
  struct CctxFree {
    void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
  };
  std::unique_ptr<ZSTD_CCtx, CctxFree> cctx(ZSTD_createCCtx());
  if (!cctx) throw std::runtime_error("attachment " + name + ": zstd: out of memory");
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_checksumFlag, 1);
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_contentSizeFlag, 1);
  StoredAttachment s;
  s.name = name + kCompressedSuffix;
  s.media_type = kZstdMediaType;
  s.data.resize(ZSTD_compressBound(content.size()));
  const std::size_t n =
      ZSTD_compress2(cctx.get(), s.data.data(), s.data.size(), content.data(), content.size());
  if (ZSTD_isError(n) != 0u) {
    throw std::runtime_error("attachment " + name + ": zstd: " + ZSTD_getErrorName(n));
  }
  s.data.resize(n);
  s.metadata["attachment"] = s.name;
  s.metadata["name"] = name;
  s.metadata["media_type"] = media_type;
  s.metadata["compression"] = "zstd";
  s.metadata["size"] = std::to_string(content.size());
  if (!sha256.empty()) s.metadata["sha256"] = sha256;
  return s;
}

AttachmentContent decode_attachment(const std::string& stored_name,
                                    const std::string& stored_media_type, const std::uint8_t* data,
                                    std::size_t size, const mcap::KeyValueMap* metadata,
                                    std::uint64_t offset, std::uint64_t max_bytes) {
  AttachmentContent a;
  a.stored_name = stored_name;
  if (stored_media_type != kZstdMediaType) {  // raw
    a.name = stored_name;
    a.media_type = stored_media_type;
    a.data.assign(reinterpret_cast<const char*>(data), size);
    return a;
  }
  a.compressed = true;
  const std::string rec = where(stored_name);
  auto fail = [&](const std::string& what) { throw mcap::McapError(offset, rec, what); };
  std::optional<std::uint64_t> expected;
  if (metadata != nullptr) {
    auto key = [&](const char* k) -> const std::string& {
      const auto it = metadata->find(k);
      if (it == metadata->end() || it->second.empty()) {
        fail(std::string("its ") + kAttachmentMetadataName + " metadata has no '" + k + "'");
      }
      return it->second;
    };
    a.name = key("name");
    a.media_type = key("media_type");
    if (const std::string& c = key("compression"); c != "zstd") {
      fail(std::string(kAttachmentMetadataName) + " compression '" + c + "': only zstd is known");
    }
    const std::string& sz = key("size");
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(sz.data(), sz.data() + sz.size(), v);
    if (ec != std::errc() || end != sz.data() + sz.size()) {
      fail(std::string(kAttachmentMetadataName) + " size '" + sz + "': not a byte count");
    }
    expected = v;
    if (const auto it = metadata->find("sha256"); it != metadata->end()) a.sha256 = it->second;
  } else {
    a.name = stored_name;
    const std::string suffix = kCompressedSuffix;
    if (a.name.size() > suffix.size() &&
        a.name.compare(a.name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      a.name.resize(a.name.size() - suffix.size());
    }
    a.media_type = "application/octet-stream";
  }
  const unsigned long long content = ZSTD_getFrameContentSize(data, size);
  if (content == ZSTD_CONTENTSIZE_ERROR) fail("data: not a zstd frame");
  if (content == ZSTD_CONTENTSIZE_UNKNOWN) fail("data: the zstd frame does not give its size");
  if (content > max_bytes) {
    fail("data: the zstd frame holds " + std::to_string(content) + " bytes, more than the " +
         std::to_string(max_bytes) + " allowed");
  }
  if (expected && *expected != content) {
    fail("data: the zstd frame holds " + std::to_string(content) + " bytes, its metadata says " +
         std::to_string(*expected));
  }
  const std::size_t frame = ZSTD_findFrameCompressedSize(data, size);
  if (ZSTD_isError(frame) != 0u) {
    fail(std::string("data: zstd frame: ") + ZSTD_getErrorName(frame));
  }
  if (frame != size) {
    fail("data: " + std::to_string(size - frame) + " bytes after the zstd frame");
  }
  a.data.resize(static_cast<std::size_t>(content));
  const std::size_t n = ZSTD_decompress(a.data.data(), a.data.size(), data, size);
  if (ZSTD_isError(n) != 0u) fail(std::string("data: zstd: ") + ZSTD_getErrorName(n));
  if (n != content) {
    fail("data: the zstd frame decoded to " + std::to_string(n) + " bytes, not " +
         std::to_string(content));
  }
  return a;
}

std::vector<AttachmentContent> read_attachments(const mcap::McapReader& reader,
                                                std::uint64_t max_bytes) {
  std::map<std::string, mcap::KeyValueMap> described;
  for (const mcap::MetadataIndex& mi : reader.metadata_indexes()) {
    if (mi.name != kAttachmentMetadataName) continue;
    mcap::Metadata m = reader.read_metadata(mi);
    const auto it = m.metadata.find("attachment");
    if (it == m.metadata.end()) {
      throw mcap::McapError(mi.offset,
                            std::string("Metadata record '") + kAttachmentMetadataName + "'",
                            "no 'attachment' key (the Attachment record it describes)");
    }
    described[it->second] = std::move(m.metadata);
  }
  std::vector<AttachmentContent> out;
  for (const mcap::AttachmentIndex& ai : reader.attachment_indexes()) {
    const mcap::Attachment a = reader.read_attachment(ai);
    const auto it = described.find(a.name);
    out.push_back(decode_attachment(a.name, a.media_type, a.data.data(), a.data.size(),
                                    it == described.end() ? nullptr : &it->second, ai.offset,
                                    max_bytes));
  }
  return out;
}

}  // namespace craned::record
