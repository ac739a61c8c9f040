// The one table of an options struct. Each struct lists its fields once, in
//
//   template <class Self, class Table> static void Fields(Self& self, Table& t);
//
// (Self is the struct or the const struct), calling for each field one of
//   t.Field(key, self.x, range, doc)             number or bool, YAML value as stored
//   t.Angle(key_deg, self.x_rad, range_deg, doc) stored in rad, written in degrees
//   t.Choice(key, self.e, choices, doc)           enum, written by name
//   t.Section(key, self.sub)                      nested struct, a YAML map of its own
// and, for conditions between fields, t.Require(ok, key, what) ("<key> must <what>").
// Loading from YAML with unknown-key errors, printing the effective configuration, the
// generated complete config/estimator.yaml and validate() are all visitors of that table
// (src/core/option_check.h, src/filter/options_yaml.cpp), so a key is written once.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

namespace tdvio {

/// The values an option accepts: finite and within [lo, hi] (ends open where asked).
struct OptionRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static OptionRange Any() { return {}; }
  static OptionRange Positive() { return {0.0, Inf(), true, false}; }
  static OptionRange NonNegative() { return {0.0, Inf(), false, false}; }
  static OptionRange AtLeast(double lo) { return {lo, Inf(), false, false}; }
  static OptionRange Closed(double lo, double hi) { return {lo, hi, false, false}; }
  /// (0, 1): a probability that is neither 0 nor 1.
  static OptionRange Probability() { return {0.0, 1.0, true, true}; }
  /// (0, 1]: a probability, 1 meaning "off" where the option says so.
  static OptionRange ProbabilityOrOne() { return {0.0, 1.0, true, false}; }

  bool Contains(double v) const {
    if (!std::isfinite(v)) return false;
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
  /// "finite and > 0", "in (0, 1)", "in [1, 20]", ... as in "<key> must be <Describe()>";
  /// for an integer option ">= 1" rather than "finite and >= 1".
  std::string Describe(bool integer = false) const;

 private:
  static double Inf() { return std::numeric_limits<double>::infinity(); }
};

/// One named value of an enum option.
template <class E>
struct OptionChoice {
  E value;
  const char* name;
};

/// The name of `value` in `choices` ("?" when absent).
template <class E, std::size_t N>
const char* ChoiceName(const OptionChoice<E> (&choices)[N], E value) {
  for (const OptionChoice<E>& c : choices) {
    if (c.value == value) return c.name;
  }
  return "?";
}

/// Sets *value to the choice called `name`; false when there is none.
template <class E, std::size_t N>
bool ParseChoice(const OptionChoice<E> (&choices)[N], const std::string& name, E* value) {
  for (const OptionChoice<E>& c : choices) {
    if (name == c.name) {
      *value = c.value;
      return true;
    }
  }
  return false;
}

/// "a | b | c", for messages and the generated configuration's comments.
template <class E, std::size_t N>
std::string ChoiceList(const OptionChoice<E> (&choices)[N]) {
  std::string s;
  for (const OptionChoice<E>& c : choices) s += (s.empty() ? "" : " | ") + std::string(c.name);
  return s;
}

}  // namespace tdvio
