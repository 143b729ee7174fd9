#include "cursor.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <system_error>

namespace rigidsweep::io_detail {

namespace {

bool is_space(char c) noexcept {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

}  // namespace

std::optional<std::int64_t> parse_int(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return std::nullopt;
  std::int64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<double> parse_real(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty() || s.size() > 400) return std::nullopt;
  double v = 0.0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range) return std::nullopt;
  if (ec == std::errc() && p == s.data() + s.size()) return v;
  // Fortran-style exponent (1.0D+03) as some Abaqus/Nastran-era tools write.
  if (s.find_first_of("dD") == std::string_view::npos) return std::nullopt;
  std::string t(s);
  std::replace_if(
      t.begin(), t.end(), [](char c) { return c == 'd' || c == 'D'; }, 'e');
  auto [q, ec2] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec2 != std::errc() || q != t.data() + t.size()) return std::nullopt;
  return v;
}

std::string lower(std::string_view s) {
  std::string r(s);
  for (char& c : r) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return r;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

std::string shown(std::string_view s) {
  std::string r;
  const std::size_t n = std::min<std::size_t>(s.size(), 40);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c >= 0x7f) {
      r += fmt::format("\\x{:02x}", c);
    } else {
      r += static_cast<char>(c);
    }
  }
  if (s.size() > n) r += "...";
  return "'" + r + "'";
}

Cursor Cursor::open(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
      throw IoError(fmt::format("cannot read '{}': no such file", path.string()));
    throw IoError(fmt::format("cannot open '{}' for reading", path.string()));
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw IoError(fmt::format("cannot read '{}': it is a folder", path.string()));
  }
  // /dev/zero or /dev/urandom would be read forever; pipes (a shell's <(...)) stay readable.
  if (std::filesystem::is_character_file(path, ec) || std::filesystem::is_block_file(path, ec)) {
    throw IoError(fmt::format("cannot read '{}': it is a device, not a file", path.string()));
  }
  // One read of the whole file (istreambuf_iterator goes byte by byte).
  std::string data;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size > 0) {
    data.resize(static_cast<std::size_t>(size));
    in.read(data.data(), size);
    data.resize(static_cast<std::size_t>(in.gcount()));
  } else {
    data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());  // pipes, /proc
  }
  if (in.bad()) throw IoError(fmt::format("error while reading '{}'", path.string()));
  Cursor c(path.string(), std::move(data));
  if (c.at_end()) throw ParseError(path.string(), 0, "the file is empty");
  // Classic Mac OS line ends would make the whole file one line: say so instead of a misleading
  // message about that line.
  if (c.data().find('\n') == std::string::npos && c.data().find('\r') != std::string::npos)
    throw ParseError(path.string(), 0,
                     "the lines end in CR only (classic Mac OS); only LF and CR LF line ends are read");
  return c;
}

Cursor::Cursor(std::string label, std::string data) : label_(std::move(label)), data_(std::move(data)) {
  // A UTF-8 byte order mark is tolerated (editors on Windows add one).
  if (data_.size() >= 3 && static_cast<unsigned char>(data_[0]) == 0xEF &&
      static_cast<unsigned char>(data_[1]) == 0xBB && static_cast<unsigned char>(data_[2]) == 0xBF) {
    pos_ = 3;
    line_cache_pos_ = 3;
  }
}

std::int64_t Cursor::line_at(std::size_t p) {
  p = std::min(p, data_.size());
  if (p < line_cache_pos_) {
    line_cache_pos_ = 0;
    line_cache_count_ = 0;
  }
  line_cache_count_ += std::count(data_.begin() + static_cast<std::ptrdiff_t>(line_cache_pos_),
                                  data_.begin() + static_cast<std::ptrdiff_t>(p), '\n');
  line_cache_pos_ = p;
  return line_cache_count_ + 1;
}

std::int64_t Cursor::last_line() {
  std::size_t p = data_.size();
  while (p > 0 && is_space(data_[p - 1])) --p;
  return line_at(p == 0 ? 0 : p - 1);
}

bool Cursor::skip_space() {
  while (pos_ < data_.size() && is_space(data_[pos_])) ++pos_;
  return pos_ < data_.size();
}

std::optional<std::string_view> Cursor::try_token() {
  if (!skip_space()) return std::nullopt;
  const std::size_t b = pos_;
  while (pos_ < data_.size() && !is_space(data_[pos_])) ++pos_;
  token_pos_ = b;
  return std::string_view(data_).substr(b, pos_ - b);
}

std::string_view Cursor::token(std::string_view what) {
  auto t = try_token();
  if (!t) fail_eof(what);
  return *t;
}

std::int64_t Cursor::int_token(std::string_view what) {
  const std::string_view t = token(what);
  auto v = parse_int(t);
  if (!v) fail_token(fmt::format("expected an integer ({}), found {}", what, shown(t)));
  return *v;
}

std::int64_t Cursor::int_token(std::string_view what, std::int64_t lo, std::int64_t hi) {
  const std::int64_t v = int_token(what);
  if (v < lo || v > hi) fail_token(fmt::format("{} is {}, expected a value in [{}, {}]", what, v, lo, hi));
  return v;
}

double Cursor::real_token(std::string_view what) {
  const std::string_view t = token(what);
  auto v = parse_real(t);
  if (!v) fail_token(fmt::format("expected a number ({}), found {}", what, shown(t)));
  if (!std::isfinite(*v)) fail_token(fmt::format("{} is not finite ({})", what, shown(t)));
  return *v;
}

void Cursor::expect_token(std::string_view expected) {
  auto t = try_token();
  if (!t) fail_eof(expected);
  if (*t != expected) fail_token(fmt::format("expected '{}', found {}", expected, shown(*t)));
}

bool Cursor::next_line(std::string_view& line) {
  if (pos_ >= data_.size()) return false;
  const std::size_t b = pos_;
  const std::size_t e = data_.find('\n', b);
  std::size_t end = e == std::string::npos ? data_.size() : e;
  pos_ = e == std::string::npos ? data_.size() : e + 1;
  if (end > b && data_[end - 1] == '\r') --end;
  token_pos_ = b;
  line = std::string_view(data_).substr(b, end - b);
  return true;
}

void Cursor::skip_line() {
  const std::size_t e = data_.find('\n', pos_);
  pos_ = e == std::string::npos ? data_.size() : e + 1;
}

void Cursor::need(std::size_t n, std::string_view what) {
  if (remaining() < n) {
    fail(binary_line_ > 0 ? binary_line_ : last_line(),
         fmt::format("the file ends inside binary data ({}: {} more bytes needed, {} left)", what, n,
                     remaining()));
  }
}

void Cursor::fail(std::int64_t line, const std::string& what) const {
  throw ParseError(label_, line, what);
}

void Cursor::fail_eof(std::string_view what) {
  fail(last_line(), fmt::format("unexpected end of file while reading {}", what));
}

std::size_t Cursor::reserve_hint(std::int64_t count, std::size_t min_bytes) const noexcept {
  if (count <= 0) return 0;
  const std::size_t by_data = remaining() / std::max<std::size_t>(min_bytes, 1) + 1;
  return std::min({static_cast<std::size_t>(count), by_data, kReserveCap});
}

}  // namespace rigidsweep::io_detail
