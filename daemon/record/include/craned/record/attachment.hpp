// Compressed attachments: a large attachment (the learned model, 4.8 MB of
// YAML) is stored zstd-compressed so that a recording stays small and still
// carries everything it needs to be replayed (docs/replay.md, "Attachments").
//
// A compressed attachment is an MCAP Attachment record
//   name        "<name>.zst"           (e.g. "safe-distance.yaml.zst")
//   media_type  "application/zstd"     (what the bytes are: any MCAP tool
//                                       shows it as a zstd file)
//   data        one zstd frame with its content size and XXH64 checksum
// described by a Metadata record "craned.attachment" written before it:
//   attachment  "<name>.zst"           the Attachment record it describes
//   name        "<name>"               the content's own name
//   media_type  e.g. "application/yaml"  the content's own media type
//   compression "zstd"
//   size        the content's length in bytes (decimal)
//   sha256      the content's SHA-256 (hex), when the writer gave one
// MCAP's Attachment record has no metadata field of its own; the spec's
// media type names the bytes as stored, so the inner name and type go into
// the metadata record. An attachment that is not "application/zstd" is
// stored raw (older recordings store every attachment raw) and is read as
// it is.
//
// Threads: any (no shared state).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "craned/record/mcap.hpp"

namespace craned::record {

inline constexpr const char* kZstdMediaType = "application/zstd";
inline constexpr const char* kAttachmentMetadataName = "craned.attachment";
inline constexpr const char* kCompressedSuffix = ".zst";

/// An attachment as stored in the file: its Attachment record's name, media
/// type and bytes, and (compressed only) its "craned.attachment" metadata.
struct StoredAttachment {
  std::string name;
  std::string media_type;
  std::string data;
  mcap::KeyValueMap metadata;  ///< empty: stored raw, no metadata record
};

/// The stored form of `content` compressed with zstd at `level` (1..19; a
/// checksummed frame with its content size). `sha256` (hex, may be empty)
/// goes into the metadata. Throws std::invalid_argument for a bad level,
/// std::runtime_error when zstd fails.
StoredAttachment compress_attachment(const std::string& name, const std::string& media_type,
                                     const std::string& content, int level,
                                     const std::string& sha256 = {});

/// An attachment as its content: decompressed when stored compressed.
struct AttachmentContent {
  std::string name;         ///< the content's name (without ".zst")
  std::string media_type;   ///< the content's media type
  std::string data;         ///< the content
  std::string stored_name;  ///< the Attachment record's name
  bool compressed = false;
  std::string sha256;  ///< from the metadata record ("" when none)
};

/// Every attachment of `reader`'s file, in file order, compressed ones
/// decoded. Throws McapError naming the attachment and what is wrong: a
/// frame that is not zstd, is corrupt (checksum), holds another size than
/// its metadata says or more than `max_bytes`, trailing bytes after the
/// frame, a metadata record with a bad or missing key. A compressed
/// attachment without its metadata record is named "<name>" without the
/// suffix, media type "application/octet-stream".
std::vector<AttachmentContent> read_attachments(const mcap::McapReader& reader,
                                                std::uint64_t max_bytes = std::uint64_t{256} << 20);

/// Decodes one stored attachment (the part of read_attachments() after the
/// file: the fuzz target and tests call it on bytes). `metadata` is its
/// "craned.attachment" record's map, or null. `offset` names the record in
/// errors.
AttachmentContent decode_attachment(const std::string& stored_name,
                                    const std::string& stored_media_type, const std::uint8_t* data,
                                    std::size_t size, const mcap::KeyValueMap* metadata,
                                    std::uint64_t offset,
                                    std::uint64_t max_bytes = std::uint64_t{256} << 20);

}  // namespace craned::record
