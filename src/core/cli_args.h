// Tiny command-line parser shared by the apps: `--name value` options and `--flag` switches,
// declared up front so an unknown or missing option is an error naming it.
#pragma once

#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tdvio/core/error.h"
#include "tdvio/core/options_table.h"

namespace tdvio {

class CliArgs {
 public:
  explicit CliArgs(std::string program) : program_(std::move(program)) {}

  /// Declares `--name VALUE`. `default_value` empty and `required` -> must be given.
  CliArgs& Option(const std::string& name, const std::string& help,
                  const std::string& default_value = "", bool required = false);
  /// Declares a switch `--name`.
  CliArgs& Flag(const std::string& name, const std::string& help);

  /// Parses argv. Returns "" on success, else the reason (unknown option, missing value...).
  /// `--help` sets help_requested().
  std::string Parse(int argc, char** argv);

  bool help_requested() const { return help_; }
  std::string Usage() const;
  /// Parse() for a main(): nothing when the program goes on; else the exit code it must
  /// return, the usage printed: 0 after --help (to out), 2 for bad arguments (the reason
  /// and the usage to err).
  std::optional<int> ParseForMain(int argc, char** argv, std::ostream& out = std::cout,
                                  std::ostream& err = std::cerr);
  const std::string& program() const { return program_; }

  std::string Get(const std::string& name) const;
  bool Has(const std::string& name) const;  ///< given on the command line
  bool FlagSet(const std::string& name) const;
  /// Typed getters; throw InputError naming the option on a bad number.
  double GetDouble(const std::string& name) const;
  long long GetInt(const std::string& name) const;
  /// The choice the option names; throws InputError "--name: expected a | b, got 'x'".
  template <class E, std::size_t N>
  E GetChoice(const std::string& name, const OptionChoice<E> (&choices)[N]) const {
    E value{};
    if (!ParseChoice(choices, Get(name), &value)) {
      throw InputError("--" + name + ": expected " + ChoiceList(choices) + ", got '" + Get(name) +
                       "'");
    }
    return value;
  }

 private:
  struct Spec {
    std::string help, default_value;
    bool required = false, is_flag = false;
  };
  std::string program_;
  std::vector<std::string> order_;
  std::map<std::string, Spec> specs_;
  std::map<std::string, std::string> values_;
  bool help_ = false;
};

/// The body of a program's main() with the exit codes of docs/DESIGN.md ("Errors"): returns
/// run()'s code; an InputError is printed as "<program>: input error: <what>" (code 2), any
/// other exception as "<program>: error: <what>" (code 1).
int GuardedMain(const std::string& program, const std::function<int()>& run,
                std::ostream& err = std::cerr);

}  // namespace tdvio
