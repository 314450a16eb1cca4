// Builds LMDscandata payloads for the tests, token by token, in the layout of
// protocols.md (independent of sick-sim's encoder). Every field is a string,
// so a test can put exactly the bytes it wants into any position.
#pragma once

#include <string>
#include <vector>

namespace craned::drivers::sick::test {

struct TelegramSpec {
  std::string type = "sSN";
  std::string version = "1";
  std::string device_number = "1";
  std::string serial = "89A27F";
  std::string status = "0 0";
  std::string telegram_counter = "343";
  std::string scan_counter = "347";
  std::string time_since_startup = "27477BA9";
  std::string time_of_transmission = "2747813B";
  std::string inputs_outputs_reserved = "0 0 7 0 0";
  std::string scan_frequency = "1388";  // 5000 = 50 Hz
  std::string measurement_frequency = "168";
  std::string encoders = "0";  // "1 1A2B 0": one encoder, position, speed
  std::string channels16 = "1";
  std::string channel = "DIST1";
  std::string scale = "3F800000";        // 1.0
  std::string offset = "00000000";       // 0.0
  std::string start_angle = "FFF92230";  // -450000 = -45 deg
  std::string angle_step = "1388";       // 5000 = 0.5 deg
  std::string count;                     // "" = the number of ranges, in hex
  std::vector<std::string> ranges = {"0", "1F4", "+600", "3E8", "BB8"};
  std::string after_dist1;           // e.g. a 16-bit RSSI1 channel
  std::string tail = "0 0 0 0 0 0";  // 8-bit channels, position, name, comment, time, event
};

inline std::string hex(std::size_t v) {
  static const char* digits = "0123456789ABCDEF";
  std::string s;
  do {
    s.insert(s.begin(), digits[v % 16]);
    v /= 16;
  } while (v != 0);
  return s;
}

inline std::string build(const TelegramSpec& t) {
  std::string s = t.type + " LMDscandata " + t.version + " " + t.device_number + " " + t.serial +
                  " " + t.status + " " + t.telegram_counter + " " + t.scan_counter + " " +
                  t.time_since_startup + " " + t.time_of_transmission + " " +
                  t.inputs_outputs_reserved + " " + t.scan_frequency + " " +
                  t.measurement_frequency + " " + t.encoders + " " + t.channels16 + " " +
                  t.channel + " " + t.scale + " " + t.offset + " " + t.start_angle + " " +
                  t.angle_step + " " + (t.count.empty() ? hex(t.ranges.size()) : t.count);
  for (const auto& r : t.ranges) s += " " + r;
  if (!t.after_dist1.empty()) s += " " + t.after_dist1;
  if (!t.tail.empty()) s += " " + t.tail;
  return s;
}

}  // namespace craned::drivers::sick::test
