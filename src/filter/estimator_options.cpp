#include "tdvio/filter/estimator_options.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

#include "tdvio/core/error.h"
#include "core/option_check.h"
#include "io/yaml_util.h"

namespace tdvio {

namespace {

constexpr double kDeg = kDegToRad;

// Keys of earlier versions, and where they are now: a file that still has one gets an error
// that says so, not a silent default.
const std::pair<const char*, const char*> kMovedKeys[] = {
    {"td_model", "propagation.td_model"},
    {"td_random_walk_sigma", "propagation.td_random_walk_sigma"},
    {"check_covariance_pd", "update.check_covariance_pd"},
    {"msckf.min_parallax_deg", "msckf.triangulation.min_parallax_deg"},
    {"msckf.max_reprojection_error", "msckf.triangulation.max_reprojection_error"},
    {"msckf.min_depth_m", "msckf.triangulation.min_depth_m"},
    {"msckf.max_depth_m", "msckf.triangulation.max_depth_m"},
};

// Reads the keys of one YAML map into the fields of a table; unknown keys are errors.
class YamlReader {
 public:
  explicit YamlReader(const YamlView& view) : view_(view) {}

  template <class T>
  void Field(const char* key, T& value, const OptionRange& /*range*/, const char* /*doc*/) {
    known_.push_back(key);
    if (!view_.Has(key)) return;
    if constexpr (std::is_same_v<T, bool>) {
      value = view_.GetBool(key);
    } else if constexpr (std::is_integral_v<T>) {
      const int64_t v = view_.GetInt(key);
      if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) {
        view_.Fail(key, "an integer that fits", std::to_string(v));
      }
      value = static_cast<T>(v);
    } else {
      value = view_.GetDouble(key);
    }
  }
  void Angle(const char* key_deg, double& value_rad, const OptionRange& /*range*/,
             const char* /*doc*/) {
    known_.push_back(key_deg);
    if (view_.Has(key_deg)) value_rad = kDeg * view_.GetDouble(key_deg);
  }
  template <class E, class Choices>
  void Choice(const char* key, E& value, const Choices& choices, const char* /*doc*/) {
    known_.push_back(key);
    if (!view_.Has(key)) return;
    const std::string s = view_.GetString(key);
    if (!ParseChoice(choices, s, &value)) view_.Fail(key, ChoiceList(choices), "'" + s + "'");
  }
  template <class S>
  void Section(const char* key, S& sub) {
    known_.push_back(key);
    if (!view_.Has(key)) return;
    YamlReader inner(view_.Map(key));
    S::Fields(sub, inner);
    inner.CheckKeys();
  }
  void Require(bool, const char*, const std::string&) {}

  /// Throws naming the first key of the map that the table does not have.
  void CheckKeys() const {
    if (!view_.node().IsMap()) return;
    for (const auto& kv : view_.node()) {
      const std::string key = kv.first.as<std::string>();
      bool ok = false;
      for (const char* k : known_) ok = ok || key == k;
      if (ok) continue;
      const std::string path = view_.KeyPath(key);
      for (const auto& moved : kMovedKeys) {
        if (path == moved.first) {
          view_.Fail(key, std::string("the key ") + moved.second,
                     "'" + path + "', which has moved there");
        }
      }
      std::string list;
      for (const char* k : known_) list += (list.empty() ? "" : ", ") + std::string(k);
      view_.Fail(key, "one of the known keys (" + list + ")", "an unknown key");
    }
  }

 private:
  YamlView view_;
  std::vector<const char*> known_;
};

// Writes a table as YAML: "key: value", sections indented; with docs, a comment per key.
class YamlWriter {
 public:
  YamlWriter(std::ostream& os, bool docs, int indent = 0) : os_(os), docs_(docs), indent_(indent) {}

  template <class T>
  void Field(const char* key, const T& value, const OptionRange& range, const char* doc) {
    if constexpr (std::is_same_v<T, bool>) {
      Line(key, value ? "true" : "false", doc, "true | false");
    } else if constexpr (std::is_integral_v<T>) {
      Line(key, std::to_string(value), doc, Allowed(range, true));
    } else {
      Line(key, YamlNumber(value), doc, Allowed(range));
    }
  }
  void Angle(const char* key_deg, const double& value_rad, const OptionRange& range_deg,
             const char* doc) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.15g", value_rad / kDeg);
    Line(key_deg, buf, doc, Allowed(range_deg));
  }
  template <class E, class Choices>
  void Choice(const char* key, const E& value, const Choices& choices, const char* doc) {
    Line(key, ChoiceName(choices, value), doc, ChoiceList(choices));
  }
  template <class S>
  void Section(const char* key, const S& sub) {
    os_ << std::string(indent_, ' ') << key << ":\n";
    YamlWriter inner(os_, docs_, indent_ + 2);
    S::Fields(sub, inner);
  }
  void Require(bool, const char*, const std::string&) {}

 private:
  static std::string Allowed(const OptionRange& r, bool integer = false) {
    return std::isinf(r.lo) && std::isinf(r.hi) ? "" : r.Describe(integer);
  }
  void Line(const char* key, const std::string& value, const char* doc,
            const std::string& allowed) {
    os_ << std::string(indent_, ' ') << key << ": " << value;
    if (docs_) {
      os_ << "  # " << doc;
      if (!allowed.empty()) os_ << " (" << allowed << ")";
    }
    os_ << "\n";
  }
  std::ostream& os_;
  bool docs_;
  int indent_;
};

EstimatorOptions FromView(const YamlView& root, const EstimatorOptions& base) {
  EstimatorOptions o = base;
  YamlReader reader(root);
  EstimatorOptions::Fields(o, reader);
  reader.CheckKeys();
  const std::string why = o.validate();
  if (!why.empty()) throw InputError(root.file() + ": invalid estimator options: " + why);
  return o;
}

}  // namespace

Eigen::Matrix<double, 15, 1> InitOptions::PriorSigmas(bool ground_truth, bool has_velocity,
                                                      bool has_biases) const {
  Eigen::Matrix<double, 15, 1> sig;
  sig << sigma_roll_pitch_rad, sigma_roll_pitch_rad, sigma_yaw_rad,
      Eigen::Vector3d::Constant(sigma_position_m), Eigen::Vector3d::Constant(sigma_velocity_mps),
      Eigen::Vector3d::Constant(sigma_gyro_bias_rad_s), Eigen::Vector3d::Constant(sigma_accel_bias_mps2);
  if (!ground_truth) return sig;
  sig.head<3>().setConstant(groundtruth_sigma_attitude_rad);
  sig.segment<3>(3).setConstant(groundtruth_sigma_position_m);
  if (has_velocity) sig.segment<3>(6).setConstant(groundtruth_sigma_velocity_mps);
  if (has_biases) {
    sig.segment<3>(9).setConstant(groundtruth_sigma_gyro_bias_rad_s);
    sig.segment<3>(12).setConstant(groundtruth_sigma_accel_bias_mps2);
  }
  return sig;
}

std::string InitOptions::validate() const { return CheckOptions(*this, "init"); }
std::string MsckfModeOptions::validate() const { return CheckOptions(*this, "msckf"); }
std::string SlamOptions::validate() const { return CheckOptions(*this, "slam"); }
std::string EstimatorOptions::validate() const { return CheckOptions(*this); }

void EstimatorOptions::Print(std::ostream& os) const {
  YamlWriter writer(os, false);
  EstimatorOptions::Fields(*this, writer);
}

void WriteEstimatorOptionsYaml(std::ostream& os, const EstimatorOptions& options) {
  os << "# tdvio estimator options: every key, with its value, meaning and allowed values.\n"
        "# Generated by `tdvio_config` (these are the defaults); a file given to --config\n"
        "# needs only the keys it changes. Layout: tdvio/filter/estimator_options.h.\n";
  YamlWriter writer(os, true);
  EstimatorOptions::Fields(options, writer);
}

EstimatorOptions LoadEstimatorOptions(const std::string& path, const EstimatorOptions& base) {
  return FromView(YamlView::LoadFile(path), base);
}

EstimatorOptions ParseEstimatorOptions(const std::string& yaml_text, const std::string& source,
                                       const EstimatorOptions& base) {
  return FromView(YamlView::FromString(yaml_text, source), base);
}

}  // namespace tdvio
