// Text in fixed-size char arrays (the bounded strings of the DDS records):
// copy, append and view without allocating. Real-time safe.
#pragma once

#include <cstddef>
#include <string_view>

namespace craned::rt {

/// Copies `text` into a fixed char array, truncating, always NUL-terminated.
template <std::size_t N>
void set_text(char (&dst)[N], std::string_view text) noexcept {
  static_assert(N > 0);
  const std::size_t n = text.size() < N - 1 ? text.size() : N - 1;
  for (std::size_t i = 0; i < n; ++i) dst[i] = text[i];
  dst[n] = '\0';
}

/// Appends `text` to the NUL-terminated text in `dst` (truncates, keeps the NUL).
template <std::size_t N>
void append_text(char (&dst)[N], std::string_view text) noexcept {
  static_assert(N > 0);
  std::size_t len = 0;
  while (len < N - 1 && dst[len] != '\0') ++len;
  for (char c : text) {
    if (len >= N - 1) break;
    dst[len++] = c;
  }
  dst[len] = '\0';
}

/// The text in a fixed char array: up to its first NUL, or all of it when
/// there is none (a sample from the wire).
template <std::size_t N>
std::string_view text_view(const char (&s)[N]) noexcept {
  std::size_t n = 0;
  while (n < N && s[n] != '\0') ++n;
  return std::string_view(s, n);
}

}  // namespace craned::rt
