// CoLa A framer, tokenizer and LMDscandata parser. See cola.hpp.
#include "craned/drivers/sick/cola.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <numbers>

namespace craned::drivers::sick {

// ---------------------------------------------------------------------------
// Framer

Framer::Framer(std::size_t max_bytes) : buffer_(max_bytes == 0 ? 1 : max_bytes) {}

void Framer::reset() {
  state_ = State::kIdle;
  length_ = 0;
}

bool Framer::push(char c) {
  switch (state_) {
    case State::kIdle:
      if (c == kStx) {
        state_ = State::kInFrame;
        length_ = 0;
      } else {
        ++stats_.junk_bytes;
      }
      return false;
    case State::kInFrame:
      if (c == kEtx) {
        state_ = State::kIdle;
        ++stats_.frames;
        return true;
      }
      if (c == kStx) {  // the previous frame lost its ETX: drop it, start anew
        ++stats_.truncated_frames;
        length_ = 0;
        return false;
      }
      if (length_ == buffer_.size()) {
        ++stats_.oversized_frames;
        state_ = State::kSkipping;
        return false;
      }
      buffer_[length_++] = c;
      return false;
    case State::kSkipping:  // the rest of an oversized frame
      if (c == kEtx) {
        state_ = State::kIdle;
      } else if (c == kStx) {
        state_ = State::kInFrame;
        length_ = 0;
      }
      return false;
  }
  return false;
}

// ---------------------------------------------------------------------------
// Tokens and numbers

std::optional<std::string_view> Tokens::next() {
  std::size_t begin = 0;
  while (begin < rest_.size() && rest_[begin] == ' ') ++begin;
  if (begin == rest_.size()) {
    rest_ = {};
    return std::nullopt;
  }
  std::size_t end = begin;
  while (end < rest_.size() && rest_[end] != ' ') ++end;
  const std::string_view token = rest_.substr(begin, end - begin);
  rest_.remove_prefix(end);
  return token;
}

bool Tokens::at_end() {
  while (!rest_.empty() && rest_.front() == ' ') rest_.remove_prefix(1);
  return rest_.empty();
}

namespace {

/// Parses all of `digits` in `base` into a uint64; nullopt on any stray char.
std::optional<std::uint64_t> parse_digits(std::string_view digits, int base) {
  if (digits.empty() || digits.size() > 20) return std::nullopt;
  std::uint64_t v = 0;
  const char* end = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(digits.data(), end, v, base);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return v;
}

}  // namespace

std::optional<std::uint32_t> parse_uint(std::string_view token) {
  if (token.empty()) return std::nullopt;
  if (token.front() == '-') {
    const auto v = parse_digits(token.substr(1), 10);
    if (!v || *v != 0) return std::nullopt;
    return 0u;
  }
  const bool decimal = token.front() == '+';
  const auto v = decimal ? parse_digits(token.substr(1), 10) : parse_digits(token, 16);
  if (!v || *v > 0xFFFF'FFFFull) return std::nullopt;
  return static_cast<std::uint32_t>(*v);
}

std::optional<std::int32_t> parse_int(std::string_view token) {
  if (token.empty()) return std::nullopt;
  if (token.front() == '+' || token.front() == '-') {
    const auto v = parse_digits(token.substr(1), 10);
    if (!v) return std::nullopt;
    const bool negative = token.front() == '-';
    if (!negative && *v > 0x7FFF'FFFFull) return std::nullopt;
    if (negative && *v > 0x8000'0000ull) return std::nullopt;
    const auto magnitude = static_cast<std::int64_t>(*v);
    return static_cast<std::int32_t>(negative ? -magnitude : magnitude);
  }
  const auto v = parse_digits(token, 16);
  if (!v || *v > 0xFFFF'FFFFull) return std::nullopt;
  return std::bit_cast<std::int32_t>(static_cast<std::uint32_t>(*v));
}

std::optional<float> parse_float_hex(std::string_view token) {
  if (token.empty() || token.size() > 8 || token.front() == '+' || token.front() == '-') {
    return std::nullopt;
  }
  const auto v = parse_digits(token, 16);
  if (!v) return std::nullopt;
  return std::bit_cast<float>(static_cast<std::uint32_t>(*v));
}

// ---------------------------------------------------------------------------
// LMDscandata

const char* to_string(ScanError e) {
  switch (e) {
    case ScanError::kNone:
      return "ok";
    case ScanError::kNotScanData:
      return "not LMDscandata";
    case ScanError::kMissingField:
      return "missing field";
    case ScanError::kBadNumber:
      return "bad number";
    case ScanError::kBadChannel:
      return "bad channel";
    case ScanError::kBadValue:
      return "value out of range";
    case ScanError::kTooManyBeams:
      return "too many beams";
    case ScanError::kCountMismatch:
      return "count does not match the tokens";
  }
  return "unknown";
}

bool is_scandata(std::string_view payload) {
  Tokens t(payload);
  const auto type = t.next();
  const auto name = t.next();
  return type && name && (*type == "sSN" || *type == "sRA") && *name == "LMDscandata";
}

std::optional<Reply> parse_reply(std::string_view payload) {
  Tokens t(payload);
  const auto type = t.next();
  if (!type || type->size() != 3 || type->front() != 's') return std::nullopt;
  Reply r;
  r.type = *type;
  if (r.type == "sFA") {
    if (const auto code = t.next()) r.value = parse_uint(*code);
    return r;
  }
  const auto name = t.next();
  if (!name) return std::nullopt;
  r.name = *name;
  if (const auto value = t.next()) r.value = parse_uint(*value);
  return r;
}

namespace {

constexpr std::uint32_t kMaxEncoders = 8;
constexpr std::uint32_t kMaxChannels = 10;
constexpr double kDegToRad = std::numbers::pi / 180.0;

/// A small cursor over the tokens that turns every failure into a ScanParseError
/// naming the field.
class Reader {
 public:
  explicit Reader(std::string_view payload) : tokens_(payload) {}

  ScanParseError error;
  bool failed() const { return static_cast<bool>(error); }

  std::optional<std::string_view> token(const char* field, ScanError if_missing) {
    if (failed()) return std::nullopt;
    const auto t = tokens_.next();
    if (!t) fail(if_missing, field);
    return t;
  }
  std::uint32_t u32(const char* field, ScanError if_missing = ScanError::kMissingField) {
    const auto t = token(field, if_missing);
    if (!t) return 0;
    const auto v = parse_uint(*t);
    if (!v) return fail(ScanError::kBadNumber, field), 0u;
    return *v;
  }
  std::int32_t i32(const char* field) {
    const auto t = token(field, ScanError::kMissingField);
    if (!t) return 0;
    const auto v = parse_int(*t);
    if (!v) return fail(ScanError::kBadNumber, field), 0;
    return *v;
  }
  float f32(const char* field) {
    const auto t = token(field, ScanError::kMissingField);
    if (!t) return 0.0f;
    const auto v = parse_float_hex(*t);
    if (!v) return fail(ScanError::kBadNumber, field), 0.0f;
    return *v;
  }
  void skip(std::uint32_t n, const char* field, ScanError if_missing) {
    for (std::uint32_t i = 0; i < n && !failed(); ++i) token(field, if_missing);
  }
  bool at_end() { return tokens_.at_end(); }
  void fail(ScanError code, const char* field) {
    if (!failed()) error = {code, field};
  }

 private:
  Tokens tokens_;
};

/// Reads one channel block (name, scale, offset, start, step, count, values).
/// DIST1 goes into `scan`; other known channels are checked and skipped.
void read_channel(Reader& r, const ScanParseOptions& options, ScanTelegram& meta, RangeScan& scan,
                  bool& have_dist1) {
  const auto name = r.token("channel name", ScanError::kMissingField);
  if (!name) return;
  const bool is_dist1 = *name == "DIST1";
  const bool is_other_dist = name->size() == 5 && name->starts_with("DIST") && !is_dist1;
  const bool is_rssi = name->size() == 5 && name->starts_with("RSSI");
  if (!is_dist1 && !is_other_dist && !is_rssi)
    return r.fail(ScanError::kBadChannel, "channel name");
  if (is_dist1 && have_dist1) return r.fail(ScanError::kBadChannel, "second DIST1");

  const float scale = r.f32("scale factor");
  const float offset = r.f32("scale offset");
  const std::int32_t start = r.i32("start angle");
  const std::uint32_t step = r.u32("angular step");
  const std::uint32_t count = r.u32("count");
  if (r.failed()) return;
  if (!std::isfinite(scale) || scale <= 0.0f) return r.fail(ScanError::kBadValue, "scale factor");
  if (!std::isfinite(offset)) return r.fail(ScanError::kBadValue, "scale offset");

  if (!is_dist1) {  // checked for well-formed numbers, then dropped
    if (is_rssi) meta.has_rssi = true;
    if (count > 0xFFFF) return r.fail(ScanError::kBadValue, "count");
    for (std::uint32_t i = 0; i < count && !r.failed(); ++i) {
      r.u32("channel value", ScanError::kCountMismatch);
    }
    return;
  }

  if (step == 0) return r.fail(ScanError::kBadValue, "angular step");
  if (count == 0) return r.fail(ScanError::kBadValue, "count");
  if (count > static_cast<std::uint32_t>(RangeScan::kMaxBeams)) {
    return r.fail(ScanError::kTooManyBeams, "count");
  }
  have_dist1 = true;
  meta.start_angle_e4deg = start;
  meta.angle_step_e4deg = step;
  meta.count = static_cast<int>(count);
  scan.count = static_cast<int>(count);
  scan.angle_start_rad = static_cast<float>(
      (static_cast<double>(start) * 1e-4 - options.x_axis_angle_deg) * kDegToRad);
  scan.angle_step_rad = static_cast<float>(static_cast<double>(step) * 1e-4 * kDegToRad);
  const double scale_mm = static_cast<double>(scale);
  const double offset_mm = static_cast<double>(offset);
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint32_t raw = r.u32("range value", ScanError::kCountMismatch);
    if (r.failed()) return;
    // A raw 0 is "no echo" whatever the offset: it stays 0 (invalid).
    scan.range_m[i] =
        raw == 0 ? 0.0f
                 : static_cast<float>((static_cast<double>(raw) * scale_mm + offset_mm) * 1e-3);
  }
}

/// A CoLa A string field: a length (chars) and text that may contain spaces.
void skip_string(Reader& r, const char* field) {
  const std::uint32_t length = r.u32(field, ScanError::kCountMismatch);
  std::uint32_t seen = 0;
  while (!r.failed() && seen < length) {
    const auto t = r.token(field, ScanError::kCountMismatch);
    if (!t) return;
    seen += static_cast<std::uint32_t>(t->size()) + (seen == 0 ? 0 : 1);
  }
  if (seen != length) r.fail(ScanError::kCountMismatch, field);
}

/// An optional block: a 0/1 flag, then `n` tokens when 1.
void skip_flagged(Reader& r, const char* field, std::uint32_t n) {
  const std::uint32_t flag = r.u32(field, ScanError::kCountMismatch);
  if (r.failed()) return;
  if (flag > 1) return r.fail(ScanError::kCountMismatch, field);
  if (flag == 1) r.skip(n, field, ScanError::kCountMismatch);
}

}  // namespace

ScanParseError parse_scandata(std::string_view payload, const ScanParseOptions& options,
                              ScanTelegram& meta, RangeScan& scan) {
  meta = ScanTelegram{};
  Reader r(payload);
  const auto type = r.token("command type", ScanError::kNotScanData);
  const auto name = r.token("command name", ScanError::kNotScanData);
  if (r.failed()) return r.error;
  if ((*type != "sSN" && *type != "sRA") || *name != "LMDscandata") {
    return {ScanError::kNotScanData, "command"};
  }

  meta.version = r.u32("version");
  meta.device_number = r.u32("device number");
  meta.serial_number = r.u32("serial number");
  meta.device_status[0] = r.u32("device status");
  meta.device_status[1] = r.u32("device status");
  meta.telegram_counter = r.u32("telegram counter");
  meta.scan_counter = r.u32("scan counter");
  meta.time_since_startup_us = r.u32("time since start-up");
  meta.time_of_transmission_us = r.u32("time of transmission");
  r.skip(2, "inputs", ScanError::kMissingField);
  r.skip(2, "outputs", ScanError::kMissingField);
  r.skip(1, "reserved", ScanError::kMissingField);
  meta.scan_frequency_hz = r.u32("scan frequency") * 0.01;
  meta.measurement_frequency_hz = r.u32("measurement frequency") * 100.0;  // 100 Hz units
  meta.encoders = r.u32("number of encoders");
  if (r.failed()) return r.error;
  if (meta.encoders > kMaxEncoders) return {ScanError::kBadValue, "number of encoders"};
  for (std::uint32_t i = 0; i < meta.encoders && !r.failed(); ++i) {
    r.u32("encoder position");
    r.u32("encoder speed");
  }
  const std::uint32_t channels16 = r.u32("number of 16-bit channels");
  if (r.failed()) return r.error;
  if (channels16 == 0 || channels16 > kMaxChannels) {
    return {ScanError::kBadChannel, "number of 16-bit channels"};
  }
  bool have_dist1 = false;
  for (std::uint32_t i = 0; i < channels16 && !r.failed(); ++i) {
    read_channel(r, options, meta, scan, have_dist1);
  }
  if (r.failed()) return r.error;

  // What follows the 16-bit channels: either nothing, or the whole standard
  // tail (8-bit channels, position, name, comment, time, event). A tail that
  // does not fit means a count was wrong.
  if (!r.at_end()) {
    const std::uint32_t channels8 = r.u32("number of 8-bit channels", ScanError::kCountMismatch);
    if (!r.failed() && channels8 > kMaxChannels) {
      r.fail(ScanError::kCountMismatch, "number of 8-bit channels");
    }
    for (std::uint32_t i = 0; i < channels8 && !r.failed(); ++i) {
      read_channel(r, options, meta, scan, have_dist1);
    }
    skip_flagged(r, "position block", 7);
    const std::uint32_t has_name = r.u32("name block", ScanError::kCountMismatch);
    if (!r.failed() && has_name > 1) r.fail(ScanError::kCountMismatch, "name block");
    if (!r.failed() && has_name == 1) skip_string(r, "device name");
    const std::uint32_t has_comment = r.u32("comment block", ScanError::kCountMismatch);
    if (!r.failed() && has_comment > 1) r.fail(ScanError::kCountMismatch, "comment block");
    if (!r.failed() && has_comment == 1) skip_string(r, "comment");
    skip_flagged(r, "time block", 7);
    skip_flagged(r, "event block", 4);
    if (!r.failed() && !r.at_end()) r.fail(ScanError::kCountMismatch, "trailing tokens");
  }
  if (r.failed()) return r.error;
  if (!have_dist1) return {ScanError::kBadChannel, "no DIST1 channel"};

  scan.header.valid = meta.status_ok();
  return {};
}

}  // namespace craned::drivers::sick
