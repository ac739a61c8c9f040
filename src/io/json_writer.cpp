#include "io/json_writer.h"

#include <cmath>
#include <cstdio>

#include "io/csv.h"

namespace tdvio {

void JsonWriter::Prefix(const std::string& key) {
  if (!first_.empty()) {
    if (!first_.back()) *os_ << ",";
    first_.back() = false;
    *os_ << "\n" << std::string(indent_ * first_.size(), ' ');
  }
  if (!key.empty()) *os_ << "\"" << Escape(key) << "\": ";
}

void JsonWriter::WriteNumber(double value) {
  if (!std::isfinite(value)) {
    *os_ << "null";
    return;
  }
  // The shortest form that reads back exactly (std::to_chars), as the CSV and YAML writers.
  std::string s;
  csv::AppendDouble(value, &s);
  *os_ << s;
}

std::string JsonWriter::Escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned char>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out;
}

JsonWriter& JsonWriter::BeginObject(const std::string& key) {
  Prefix(key);
  *os_ << "{";
  first_.push_back(true);
  return *this;
}

JsonWriter& JsonWriter::EndObject() {
  const bool empty = first_.back();
  first_.pop_back();
  if (!empty) *os_ << "\n" << std::string(indent_ * first_.size(), ' ');
  *os_ << "}";
  if (first_.empty()) *os_ << "\n";
  return *this;
}

JsonWriter& JsonWriter::BeginArray(const std::string& key) {
  Prefix(key);
  *os_ << "[";
  first_.push_back(true);
  return *this;
}

JsonWriter& JsonWriter::EndArray() {
  const bool empty = first_.back();
  first_.pop_back();
  if (!empty) *os_ << "\n" << std::string(indent_ * first_.size(), ' ');
  *os_ << "]";
  return *this;
}

JsonWriter& JsonWriter::Number(const std::string& key, double value) {
  Prefix(key);
  WriteNumber(value);
  return *this;
}

JsonWriter& JsonWriter::Integer(const std::string& key, long long value) {
  Prefix(key);
  *os_ << value;
  return *this;
}

JsonWriter& JsonWriter::String(const std::string& key, const std::string& value) {
  Prefix(key);
  *os_ << "\"" << Escape(value) << "\"";
  return *this;
}

JsonWriter& JsonWriter::Bool(const std::string& key, bool value) {
  Prefix(key);
  *os_ << (value ? "true" : "false");
  return *this;
}

JsonWriter& JsonWriter::NumberArray(const std::string& key, const std::vector<double>& values) {
  Prefix(key);
  *os_ << "[";
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) *os_ << ", ";
    WriteNumber(values[i]);
  }
  *os_ << "]";
  return *this;
}

}  // namespace tdvio
