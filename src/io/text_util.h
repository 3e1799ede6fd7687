// Small text helpers of the header parsers.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace tangled::io::internal {

inline bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
inline bool IsSpace(char c) { return IsBlank(c) || c == '\n'; }

// Whitespace-separated words of one line.
inline std::vector<std::string_view> Words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// `text` for an error message: at most `max_chars`, non-printable bytes as '?', so that
// a message stays one readable line whatever the file holds.
inline std::string Printable(std::string_view text, std::size_t max_chars = 40) {
  std::string out;
  for (char c : text.substr(0, max_chars)) {
    out += (c >= ' ' && c < 127) ? c : '?';
  }
  if (text.size() > max_chars) out += "...";
  return out;
}

// Parses all of `text` as a number of type T; false on garbage or overflow.
template <typename T>
bool ParseWhole(std::string_view text, T& value) {
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (begin != end && *begin == '+') ++begin;
  const auto [p, ec] = std::from_chars(begin, end, value);
  return ec == std::errc() && p == end && begin != end;
}

// One line of a text header starting at `pos`: returns it without the line break and
// moves `pos` past the break. Returns false at the end of `bytes`.
inline bool NextLine(std::string_view bytes, std::size_t& pos, std::string_view& line) {
  if (pos >= bytes.size()) return false;
  std::size_t eol = bytes.find('\n', pos);
  std::size_t next = eol == std::string_view::npos ? bytes.size() : eol + 1;
  if (eol == std::string_view::npos) eol = bytes.size();
  line = bytes.substr(pos, eol - pos);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  pos = next;
  return true;
}

}  // namespace tangled::io::internal
