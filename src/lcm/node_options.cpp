#include "lcm/node_options.h"

#include <set>
#include <sstream>
#include <type_traits>
#include <vector>

#include "tdvio/core/error.h"
#include "io/yaml_util.h"

namespace tdvio {

namespace {

constexpr const char* kSection = "lcm_node";

// Visitors of the node's tables (options_table.h) with t.Text() for strings: reading from
// YAML (strict), writing YAML, checking ranges.
class NodeYamlReader {
 public:
  explicit NodeYamlReader(const YamlView& view) : view_(view) {}
  template <class T>
  void Field(const char* key, T& value, const OptionRange&, const char*) {
    known_.insert(key);
    if (!view_.Has(key)) return;
    if constexpr (std::is_same_v<T, bool>) {
      value = view_.GetBool(key);
    } else if constexpr (std::is_integral_v<T>) {
      const int64_t v = view_.GetInt(key);
      if (v < INT32_MIN || v > INT32_MAX) view_.Fail(key, "a 32-bit integer", std::to_string(v));
      value = static_cast<T>(v);
    } else {
      value = view_.GetDouble(key);
    }
  }
  template <class E, class Choices>
  void Choice(const char* key, E& value, const Choices& choices, const char*) {
    known_.insert(key);
    if (!view_.Has(key)) return;
    const std::string s = view_.GetString(key);
    if (!ParseChoice(choices, s, &value)) view_.Fail(key, ChoiceList(choices), "'" + s + "'");
  }
  void Text(const char* key, std::string& value, const char*) {
    known_.insert(key);
    if (view_.Has(key)) value = view_.GetString(key);
  }
  template <class S>
  void Section(const char* key, S& sub) {
    known_.insert(key);
    if (!view_.Has(key)) return;
    NodeYamlReader inner(view_.Map(key));
    S::Fields(sub, inner);
    inner.CheckKeys();
  }
  void Require(bool, const char*, const std::string&) {}
  void CheckKeys() const {
    for (const auto& kv : view_.node()) {
      const std::string key = kv.first.as<std::string>();
      if (known_.count(key) == 0) {
        std::string list;
        for (const std::string& k : known_) list += (list.empty() ? "" : ", ") + k;
        view_.Fail(key, "one of the known keys (" + list + ")", "an unknown key");
      }
    }
  }

 private:
  YamlView view_;
  std::set<std::string> known_;
};

class NodeYamlWriter {
 public:
  NodeYamlWriter(std::ostream& os, int indent) : os_(os), indent_(indent) {}
  template <class T>
  void Field(const char* key, const T& value, const OptionRange&, const char*) {
    if constexpr (std::is_same_v<T, bool>) {
      Line(key, value ? "true" : "false");
    } else if constexpr (std::is_integral_v<T>) {
      Line(key, std::to_string(value));
    } else {
      Line(key, YamlNumber(value));
    }
  }
  template <class E, class Choices>
  void Choice(const char* key, const E& value, const Choices& choices, const char*) {
    Line(key, ChoiceName(choices, value));
  }
  void Text(const char* key, const std::string& value, const char*) { Line(key, value); }
  template <class S>
  void Section(const char* key, const S& sub) {
    os_ << std::string(indent_, ' ') << key << ":\n";
    NodeYamlWriter inner(os_, indent_ + 2);
    S::Fields(sub, inner);
  }
  void Require(bool, const char*, const std::string&) {}

 private:
  void Line(const char* key, const std::string& v) {
    os_ << std::string(indent_, ' ') << key << ": " << v << "\n";
  }
  std::ostream& os_;
  int indent_;
};

// Ranges of numbers, non-empty channel names (the first violation, with its dotted key).
class NodeCheck {
 public:
  explicit NodeCheck(std::string prefix) : prefix_(std::move(prefix)) {}
  template <class T>
  void Field(const char* key, const T& value, const OptionRange& range, const char*) {
    if constexpr (!std::is_same_v<T, bool>) {
      if (!range.Contains(static_cast<double>(value))) {
        std::ostringstream os;
        os << "must be " << range.Describe(std::is_integral_v<T>) << " (got " << value << ")";
        Fail(key, os.str());
      }
    }
  }
  template <class E, class Choices>
  void Choice(const char*, const E&, const Choices&, const char*) {}
  void Text(const char* key, const std::string& value, const char*) {
    if (value.empty()) Fail(key, "be a channel name, not empty");
    names_.push_back(value);
  }
  template <class S>
  void Section(const char* key, const S& sub) {
    NodeCheck inner(prefix_ + "." + key);
    S::Fields(sub, inner);
    if (why_.empty()) why_ = inner.why_;
    names_.insert(names_.end(), inner.names_.begin(), inner.names_.end());
  }
  void Require(bool ok, const char* key, const std::string& what) {
    if (!ok) Fail(key, "must " + what);
  }
  const std::string& why() const { return why_; }
  const std::vector<std::string>& names() const { return names_; }

 private:
  void Fail(const char* key, const std::string& what) {
    if (why_.empty()) why_ = prefix_ + "." + key + " " + what;
  }
  std::string prefix_;
  std::string why_;
  std::vector<std::string> names_;
};

LcmNodeConfig FromView(const YamlView& root) {
  LcmNodeConfig config;
  // The estimator reads the file without the node's section (its loader is strict).
  YAML::Node estimator_part = YAML::Clone(root.node());
  if (root.Has(kSection)) {
    NodeYamlReader reader(root.Map(kSection));
    LcmNodeOptions::Fields(config.node, reader);
    reader.CheckKeys();
    estimator_part.remove(kSection);
  }
  const std::string why = config.node.validate();
  if (!why.empty()) throw InputError(root.file() + ": invalid node options: " + why);
  if (estimator_part.size() > 0) {
    config.estimator = ParseEstimatorOptions(YAML::Dump(estimator_part), root.file());
  }
  return config;
}

}  // namespace

std::string LcmNodeOptions::validate() const {
  NodeCheck check(kSection);
  LcmNodeOptions::Fields(*this, check);
  if (!check.why().empty()) return check.why();
  const std::vector<std::string>& names = check.names();
  if (std::set<std::string>(names.begin(), names.end()).size() != names.size()) {
    return std::string(kSection) + ".channels must all differ";
  }
  const std::string streaming_why = streaming.validate();
  if (!streaming_why.empty()) return std::string(kSection) + ".streaming: " + streaming_why;
  return "";
}

void LcmNodeOptions::Print(std::ostream& os) const {
  os << kSection << ":\n";
  NodeYamlWriter writer(os, 2);
  LcmNodeOptions::Fields(*this, writer);
}

LcmNodeConfig LoadLcmNodeConfig(const std::string& path) {
  return FromView(YamlView::LoadFile(path));
}

LcmNodeConfig ParseLcmNodeConfig(const std::string& yaml_text, const std::string& source) {
  return FromView(YamlView::FromString(yaml_text, source));
}

}  // namespace tdvio
