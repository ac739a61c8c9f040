// Error tiers of tdvio (docs/DESIGN.md, "Errors"):
//  - invariants: assert() (compiled out in Release);
//  - bad input (files, configs, messages, sensor values): tdvio::InputError, whose message
//    names the source (file, line, key) and what was expected; the library never exits;
//  - options: `std::string Options::validate() const` returns "" when valid, else the reason.
#pragma once

#include <stdexcept>
#include <string>

namespace tdvio {

/// Thrown for malformed or inconsistent input. what() names where and what was expected.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// Thrown when the estimator cannot continue (e.g. covariance no longer positive definite).
class FilterError : public std::runtime_error {
 public:
  explicit FilterError(const std::string& what) : std::runtime_error(what) {}
};

/// An update that would break the covariance (innovation covariance not positive definite,
/// a non-finite correction, or the updated covariance indefinite in both the short and the
/// Joseph form): the state is unchanged; the estimator rejects the update, counts it and
/// goes on.
class UpdateRejected : public FilterError {
 public:
  explicit UpdateRejected(const std::string& what) : FilterError(what) {}
};

}  // namespace tdvio
