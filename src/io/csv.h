// Small, fast helpers for the comma-separated files of the dataset layout (docs/DESIGN.md,
// "Formats"): read a whole file at once, walk its data lines, split fields and parse them
// with std::from_chars (no iostreams per field), and print numbers so that they read back
// bit-exactly (std::to_chars, shortest round-trip form).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace tdvio {
namespace csv {

/// Whole contents of a file. Throws InputError("<path>: cannot open ...") when unreadable.
std::string ReadFileToString(const std::string& path);

/// Writes text to path (truncating). Throws InputError("<path>: cannot write ...").
void WriteStringToFile(const std::string& path, const std::string& text);

/// True when path names an existing regular file / directory.
bool IsRegularFile(const std::string& path);
bool IsDirectory(const std::string& path);

/// Creates the directory dir and its parents (nothing when they exist); the folder of the
/// file path (nothing when it has none). Throw InputError("<dir>: cannot create directory (...)").
void MakeDirectories(const std::string& dir);
void MakeParentDirectories(const std::string& file_path);

/// Walks the lines of a text buffer: yields each line without its '\n' (and '\r'),
/// with its 1-based line number. Lines that are empty (after trimming) or whose first
/// non-blank character is '#' are passed over; a UTF-8 byte-order mark is ignored.
class DataLines {
 public:
  explicit DataLines(std::string_view text) : text_(text) {}
  /// Next data line; false at the end of the text.
  bool Next(std::string_view* line, int64_t* line_number);

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int64_t line_number_ = 0;
};

/// Splits `line` at `sep` into at most `max_fields` fields, each trimmed of blanks.
/// Returns the number of fields found; max_fields + 1 when there are more.
int SplitFields(std::string_view line, char sep, std::string_view* fields, int max_fields);

enum class ParseResult { kOk, kMalformed, kNonFinite };

/// The whole field must be a decimal integer (optional sign).
ParseResult ParseInt64(std::string_view field, int64_t* value);
/// The whole field must be a floating-point number; "nan"/"inf" parse to kNonFinite.
ParseResult ParseDouble(std::string_view field, double* value);

/// Appends the shortest decimal form that reads back to exactly `value`.
void AppendDouble(double value, std::string* out);
void AppendInt64(int64_t value, std::string* out);

}  // namespace csv
}  // namespace tdvio
