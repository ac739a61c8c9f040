// Typed getters over yaml-cpp for the config and calibration loaders of tdvio. Every
// failure throws tdvio::InputError with the message
//   "<file>: key '<path>': expected <what>, got <what was there>"
// for a missing key, a wrong type, a non-finite number or a sequence of the wrong length
// (the path is dotted, with [i] for sequence elements: "cam0.intrinsics[2]").
//
// yaml-cpp is a private dependency of the tdvio library: this header is for the loaders
// inside the library (and its tests); programs using tdvio call the loaders instead.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

namespace tdvio {

/// A YAML node together with the file it came from and its key path, for messages.
class YamlView {
 public:
  /// Parses a file. OpenCV's "%YAML:1.0" first line (EuRoC sensor.yaml) is accepted.
  /// Throws InputError("<file>: cannot open ...") or ("<file>:<line>:<col>: YAML syntax
  /// error: ..."). The root must be a map.
  static YamlView LoadFile(const std::string& path);
  /// Same, from text; `name` stands for the file in messages.
  static YamlView FromString(const std::string& text, const std::string& name);

  YamlView(YAML::Node node, std::string file, std::string path);

  const std::string& file() const { return file_; }
  /// Dotted path of this node ("" for the root).
  const std::string& path() const { return path_; }
  /// Dotted path of a child key of this node.
  std::string KeyPath(const std::string& key) const;
  const YAML::Node& node() const { return node_; }

  /// True when this node is a map with the key (a null value counts as absent).
  bool Has(const std::string& key) const;
  /// The child map or value; throws when missing. The Map variant also checks the type.
  YamlView Child(const std::string& key) const;
  YamlView Map(const std::string& key) const;

  double GetDouble(const std::string& key) const;  ///< finite number (integers accepted)
  double GetDouble(const std::string& key, double default_value) const;
  int64_t GetInt(const std::string& key) const;    ///< integer, no fraction
  int64_t GetInt(const std::string& key, int64_t default_value) const;
  bool GetBool(const std::string& key) const;      ///< true/false (yes/no, on/off)
  bool GetBool(const std::string& key, bool default_value) const;
  std::string GetString(const std::string& key) const;  ///< any scalar, as written
  std::string GetString(const std::string& key, const std::string& default_value) const;

  /// Sequence of finite numbers; expected_size < 0 accepts any length.
  std::vector<double> GetDoubles(const std::string& key, int expected_size = -1) const;
  /// Sequence of integers; expected_size < 0 accepts any length.
  std::vector<int64_t> GetInts(const std::string& key, int expected_size = -1) const;
  /// A rows x cols matrix written either as a sequence of rows (Kalibr: T_cam_imu) or as
  /// a map {rows, cols, data: [row-major]} (EuRoC / OpenCV: T_BS).
  Eigen::MatrixXd GetMatrix(const std::string& key, int rows, int cols) const;
  /// A 4x4 rigid transform (as GetMatrix): rotation block orthonormal with determinant +1
  /// within `tolerance` (max abs entry of R^T R - I), last row 0 0 0 1.
  Eigen::Isometry3d GetRigidTransform(const std::string& key, double tolerance = 1e-6) const;

  /// Throws InputError("<file>: key '<path of key>': expected <expected>, got <got>").
  [[noreturn]] void Fail(const std::string& key, const std::string& expected,
                         const std::string& got) const;

 private:
  YAML::Node Require(const std::string& key, const char* what) const;
  double ToDouble(const YAML::Node& n, const std::string& path) const;
  int64_t ToInt(const YAML::Node& n, const std::string& path) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
};

/// A short description of what a node holds, for "got ..." ("a sequence of 3", "'abc'").
std::string DescribeYamlNode(const YAML::Node& node);

/// A double in its shortest form that reads back exactly (std::to_chars), for emitters.
std::string YamlNumber(double value);

/// Emits `n` doubles as a flow sequence ([a, b, c]) of YamlNumber()s.
void EmitFlowSequence(YAML::Emitter& out, const double* values, int n);

}  // namespace tdvio
