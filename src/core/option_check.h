// validate() of an options struct from its table (tdvio/core/options_table.h): every field
// within its range and every Require() of the table met, sections included. The first
// violation is returned as "<dotted key> must be <range> (got <value>)" or
// "<dotted key> must <what>"; "" when the options are valid.
#pragma once

#include <sstream>
#include <string>
#include <type_traits>

#include "tdvio/core/constants.h"
#include "tdvio/core/options_table.h"

namespace tdvio {

class OptionCheck {
 public:
  explicit OptionCheck(std::string prefix = "") : prefix_(std::move(prefix)) {}

  template <class T>
  void Field(const char* key, const T& value, const OptionRange& range, const char* /*doc*/) {
    if constexpr (!std::is_same_v<T, bool>) {
      if (why_.empty() && !range.Contains(static_cast<double>(value))) {
        std::ostringstream os;
        os << Path(key) << " must be " << range.Describe(std::is_integral_v<T>) << " (got "
           << value << ")";
        why_ = os.str();
      }
    }
  }
  void Angle(const char* key_deg, const double& value_rad, const OptionRange& range_deg,
             const char* doc) {
    Field(key_deg, value_rad * kRadToDeg, range_deg, doc);
  }
  template <class E, class Choices>
  void Choice(const char* /*key*/, const E& /*value*/, const Choices& /*choices*/,
              const char* /*doc*/) {}
  template <class S>
  void Section(const char* key, const S& sub) {
    if (!why_.empty()) return;
    OptionCheck inner(Path(key));
    S::Fields(sub, inner);
    why_ = inner.why_;
  }
  void Require(bool ok, const char* key, const std::string& what) {
    if (why_.empty() && !ok) why_ = Path(key) + " must " + what;
  }

  const std::string& why() const { return why_; }

 private:
  std::string Path(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  std::string prefix_;
  std::string why_;
};

/// "" when `options` meet their table, else the first reason (keys prefixed by `prefix`).
template <class S>
std::string CheckOptions(const S& options, const std::string& prefix = "") {
  OptionCheck check(prefix);
  S::Fields(options, check);
  return check.why();
}

}  // namespace tdvio
