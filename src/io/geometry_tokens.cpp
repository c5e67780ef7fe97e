// The geometry readers' one tokenizer and number parser (see geometry_parse.hpp).
#include <fmt/format.h>

#include <charconv>
#include <system_error>

#include "geometry_parse.hpp"

namespace bbn::io::detail {

bool Lines::next(std::string_view& line) {
  while (pos_ < s_.size()) {
    const std::size_t nl = s_.find('\n', pos_);
    const std::size_t e = nl == std::string_view::npos ? s_.size() : nl;
    std::string_view l = s_.substr(pos_, e - pos_);
    pos_ = e == s_.size() ? e : e + 1;
    ++number_;
    if (const std::size_t h = l.find('#'); h != std::string_view::npos) l = l.substr(0, h);
    std::size_t b = 0;
    while (b < l.size() && is_space(l[b])) ++b;
    std::size_t t = l.size();
    while (t > b && is_space(l[t - 1])) --t;
    if (t > b) {
      line = l.substr(b, t - b);
      return true;
    }
  }
  return false;
}

namespace {
// from_chars takes no leading '+'; files written by some tools have one ("+1.5e+00").
std::string_view drop_plus(std::string_view t) {
  if (t.size() > 1 && t[0] == '+' && t[1] != '-' && t[1] != '+') t.remove_prefix(1);
  return t;
}

template <class T>
bool whole(std::string_view t, T& v) {
  t = drop_plus(t);
  const char* e = t.data() + t.size();
  const auto [p, ec] = std::from_chars(t.data(), e, v);
  return ec == std::errc() && p == e;
}
}  // namespace

bool to_double(std::string_view t, double& v) {
  return !t.empty() && whole(t, v);
}
bool to_int(std::string_view t, std::int64_t& v) {
  return !t.empty() && whole(t, v);
}
bool to_uint(std::string_view t, std::uint64_t& v) {
  return !t.empty() && whole(t, v);
}

std::string printable(std::string_view s) {
  std::string out;
  for (unsigned char c : s.substr(0, 40)) {
    if (c >= 0x20 && c < 0x7f)
      out.push_back(char(c));
    else
      out += fmt::format("\\x{:02x}", c);
  }
  if (s.size() > 40) out += "...";
  return out;
}

std::string count_of(std::uint64_t n, std::string_view element) {
  if (element == "vertex") return fmt::format("{} {}", n, n == 1 ? "vertex" : "vertices");
  if (element == "face") return fmt::format("{} {}", n, n == 1 ? "face" : "faces");
  return fmt::format("{} '{}' element{}", n, printable(element), n == 1 ? "" : "s");
}

bool is_off_keyword(std::string_view w) {
  // [ST][C][N][4][n]OFF (Geomview's OFF prefixes): texture, colour, normal, 4-D, n-D.
  if (w.size() < 3 || w.substr(w.size() - 3) != "OFF") return false;
  w.remove_suffix(3);
  if (w.substr(0, 2) == "ST") w.remove_prefix(2);
  for (char c : {'C', 'N', '4', 'n'})
    if (!w.empty() && w[0] == c) w.remove_prefix(1);
  return w.empty();
}

}  // namespace bbn::io::detail
