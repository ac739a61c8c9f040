// A minimal streaming JSON writer for summaries and Monte Carlo results (objects, arrays,
// numbers, strings, booleans). Non-finite numbers are written as null (JSON has no NaN).
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace tdvio {

class JsonWriter {
 public:
  explicit JsonWriter(std::ostream* os, int indent = 2) : os_(os), indent_(indent) {}

  JsonWriter& BeginObject(const std::string& key = "");
  JsonWriter& EndObject();
  JsonWriter& BeginArray(const std::string& key = "");
  JsonWriter& EndArray();

  JsonWriter& Number(const std::string& key, double value);
  JsonWriter& Integer(const std::string& key, long long value);
  JsonWriter& String(const std::string& key, const std::string& value);
  JsonWriter& Bool(const std::string& key, bool value);
  JsonWriter& NumberArray(const std::string& key, const std::vector<double>& values);

  /// Array elements (no key).
  JsonWriter& Number(double value) { return Number("", value); }
  JsonWriter& String(const std::string& value) { return String("", value); }

 private:
  void Prefix(const std::string& key);
  void WriteNumber(double value);
  static std::string Escape(const std::string& s);

  std::ostream* os_;
  int indent_;
  std::vector<bool> first_;  ///< per open container: no element written yet
};

}  // namespace tdvio
