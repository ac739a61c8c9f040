#include "core/cli_args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <sstream>

#include "tdvio/core/error.h"

namespace tdvio {

CliArgs& CliArgs::Option(const std::string& name, const std::string& help,
                         const std::string& default_value, bool required) {
  order_.push_back(name);
  specs_[name] = Spec{help, default_value, required, false};
  return *this;
}

CliArgs& CliArgs::Flag(const std::string& name, const std::string& help) {
  order_.push_back(name);
  specs_[name] = Spec{help, "", false, true};
  return *this;
}

std::string CliArgs::Parse(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      help_ = true;
      return "";
    }
    if (arg.rfind("--", 0) != 0) return "unexpected argument '" + arg + "'";
    std::string name = arg.substr(2), value;
    const auto eq = name.find('=');
    bool has_inline = false;
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_inline = true;
    }
    auto it = specs_.find(name);
    if (it == specs_.end()) return "unknown option '--" + name + "'";
    if (it->second.is_flag) {
      if (has_inline) return "option '--" + name + "' takes no value";
      values_[name] = "1";
      continue;
    }
    if (!has_inline) {
      if (i + 1 >= argc) return "option '--" + name + "' needs a value";
      value = argv[++i];
    }
    values_[name] = value;
  }
  for (const auto& name : order_) {
    const Spec& s = specs_.at(name);
    if (s.required && !values_.count(name)) return "missing required option '--" + name + "'";
  }
  return "";
}

std::optional<int> CliArgs::ParseForMain(int argc, char** argv, std::ostream& out,
                                         std::ostream& err) {
  const std::string why = Parse(argc, argv);
  if (help_) {
    out << Usage();
    return 0;
  }
  if (!why.empty()) {
    err << program_ << ": " << why << "\n" << Usage();
    return 2;
  }
  return std::nullopt;
}

int GuardedMain(const std::string& program, const std::function<int()>& run, std::ostream& err) {
  try {
    return run();
  } catch (const InputError& e) {
    err << program << ": input error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << program << ": error: " << e.what() << "\n";
    return 1;
  }
}

std::string CliArgs::Usage() const {
  std::ostringstream os;
  os << "usage: " << program_ << " [options]\n";
  for (const auto& name : order_) {
    const Spec& s = specs_.at(name);
    os << "  --" << name << (s.is_flag ? "" : " VALUE") << "\n      " << s.help;
    if (s.required) os << " (required)";
    if (!s.default_value.empty()) os << " [default: " << s.default_value << "]";
    os << "\n";
  }
  return os.str();
}

std::string CliArgs::Get(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end()) return it->second;
  auto s = specs_.find(name);
  return s == specs_.end() ? "" : s->second.default_value;
}

bool CliArgs::Has(const std::string& name) const { return values_.count(name) > 0; }

bool CliArgs::FlagSet(const std::string& name) const { return values_.count(name) > 0; }

double CliArgs::GetDouble(const std::string& name) const {
  const std::string v = Get(name);
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || end == v.c_str() || *end != '\0' || errno != 0 || !std::isfinite(d)) {
    throw InputError("option '--" + name + "': expected a finite number, got '" + v + "'");
  }
  return d;
}

long long CliArgs::GetInt(const std::string& name) const {
  const std::string v = Get(name);
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || end == v.c_str() || *end != '\0' || errno != 0) {
    throw InputError("option '--" + name + "': expected an integer, got '" + v + "'");
  }
  return x;
}

}  // namespace tdvio
