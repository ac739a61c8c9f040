#include "io/csv.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

#include "tdvio/core/error.h"

namespace tdvio {
namespace csv {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && IsBlank(s[b])) ++b;
  while (e > b && IsBlank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

}  // namespace

std::string ReadFileToString(const std::string& path) {
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) {
    throw InputError(path + ": cannot open for reading (" + std::strerror(errno) + ")");
  }
  std::string text;
  if (std::fseek(f.get(), 0, SEEK_END) == 0) {
    const long size = std::ftell(f.get());
    if (size > 0) text.reserve(static_cast<size_t>(size));
    std::fseek(f.get(), 0, SEEK_SET);
  }
  char buffer[1 << 16];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), f.get())) > 0) text.append(buffer, n);
  if (std::ferror(f.get())) throw InputError(path + ": read error");
  return text;
}

void WriteStringToFile(const std::string& path, const std::string& text) {
  FilePtr f(std::fopen(path.c_str(), "wb"));
  if (!f) {
    throw InputError(path + ": cannot open for writing (" + std::strerror(errno) + ")");
  }
  if (std::fwrite(text.data(), 1, text.size(), f.get()) != text.size() ||
      std::fflush(f.get()) != 0) {
    throw InputError(path + ": write error");
  }
}

bool IsRegularFile(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

bool IsDirectory(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec);
}

void MakeDirectories(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create directory (" + ec.message() + ")");
}

void MakeParentDirectories(const std::string& file_path) {
  const std::filesystem::path parent = std::filesystem::path(file_path).parent_path();
  if (!parent.empty()) MakeDirectories(parent.string());
}

bool DataLines::Next(std::string_view* line, int64_t* line_number) {
  if (pos_ == 0 && line_number_ == 0 && text_.substr(0, 3) == "\xEF\xBB\xBF") {
    pos_ = 3;  // UTF-8 byte-order mark
  }
  while (pos_ < text_.size()) {
    size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    std::string_view raw = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++line_number_;
    std::string_view trimmed = Trim(raw);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    *line = trimmed;
    *line_number = line_number_;
    return true;
  }
  return false;
}

int SplitFields(std::string_view line, char sep, std::string_view* fields, int max_fields) {
  int count = 0;
  size_t start = 0;
  while (true) {
    size_t end = line.find(sep, start);
    if (end == std::string_view::npos) end = line.size();
    if (count == max_fields) return max_fields + 1;
    fields[count++] = Trim(line.substr(start, end - start));
    if (end == line.size()) break;
    start = end + 1;
  }
  return count;
}

ParseResult ParseInt64(std::string_view field, int64_t* value) {
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return ParseResult::kMalformed;
  const char* end = field.data() + field.size();
  auto r = std::from_chars(field.data(), end, *value);
  if (r.ec != std::errc() || r.ptr != end) return ParseResult::kMalformed;
  return ParseResult::kOk;
}

ParseResult ParseDouble(std::string_view field, double* value) {
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return ParseResult::kMalformed;
  const char* end = field.data() + field.size();
  auto r = std::from_chars(field.data(), end, *value, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range) return ParseResult::kNonFinite;
  if (r.ec != std::errc() || r.ptr != end) return ParseResult::kMalformed;
  if (!std::isfinite(*value)) return ParseResult::kNonFinite;
  return ParseResult::kOk;
}

void AppendDouble(double value, std::string* out) {
  char buffer[32];
  auto r = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, r.ptr);
}

void AppendInt64(int64_t value, std::string* out) {
  char buffer[24];
  auto r = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, r.ptr);
}

}  // namespace csv
}  // namespace tdvio
