#include "io/yaml_util.h"

#include <cctype>
#include <utility>

#include "tdvio/core/error.h"
#include "io/csv.h"

namespace tdvio {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Element(const std::string& path, size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

[[noreturn]] void FailAt(const std::string& file, const std::string& path,
                         const std::string& expected, const std::string& got) {
  throw InputError(file + ": key '" + path + "': expected " + expected + ", got " + got);
}

}  // namespace

std::string YamlNumber(double value) {
  std::string s;
  csv::AppendDouble(value, &s);
  return s;
}

void EmitFlowSequence(YAML::Emitter& out, const double* values, int n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << YamlNumber(values[i]);
  out << YAML::EndSeq;
}

std::string DescribeYamlNode(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing (the key is missing)";
  switch (node.Type()) {
    case YAML::NodeType::Null: return "null (no value)";
    case YAML::NodeType::Scalar: {
      // A long scalar (e.g. a CSV file given where a YAML file belongs) is cut.
      const std::string& v = node.Scalar();
      return v.size() <= 80 ? "'" + v + "'"
                            : "'" + v.substr(0, 60) + "...' (" + std::to_string(v.size()) +
                                  " characters; is this a YAML file?)";
    }
    case YAML::NodeType::Sequence: return "a sequence of " + std::to_string(node.size());
    case YAML::NodeType::Map: return "a map";
    case YAML::NodeType::Undefined: break;
  }
  return "nothing (the key is missing)";
}

YamlView YamlView::FromString(const std::string& text_in, const std::string& name) {
  std::string text = text_in;
  // OpenCV FileStorage writes "%YAML:1.0", which is not a YAML directive; comment it out
  // (keeping the line count, so that error lines stay right).
  if (text.compare(0, 6, "%YAML:") == 0) text[0] = '#';
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(name + ":" + std::to_string(e.mark.line + 1) + ":" +
                     std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  }
  if (!root.IsMap()) {
    throw InputError(name + ": expected a YAML map at the top level, got " +
                     DescribeYamlNode(root));
  }
  return YamlView(root, name, "");
}

YamlView YamlView::LoadFile(const std::string& path) {
  return FromString(csv::ReadFileToString(path), path);
}

YamlView::YamlView(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

std::string YamlView::KeyPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void YamlView::Fail(const std::string& key, const std::string& expected,
                    const std::string& got) const {
  FailAt(file_, KeyPath(key), expected, got);
}

bool YamlView::Has(const std::string& key) const {
  if (!node_.IsMap()) return false;
  const YAML::Node n = node_[key];
  return n.IsDefined() && !n.IsNull();
}

YAML::Node YamlView::Require(const std::string& key, const char* what) const {
  if (!node_.IsMap()) {
    FailAt(file_, path_.empty() ? "<root>" : path_, "a map containing '" + key + "'",
           DescribeYamlNode(node_));
  }
  const YAML::Node n = node_[key];
  if (!n.IsDefined() || n.IsNull()) Fail(key, what, DescribeYamlNode(n));
  return n;
}

YamlView YamlView::Child(const std::string& key) const {
  return YamlView(Require(key, "a value"), file_, KeyPath(key));
}

YamlView YamlView::Map(const std::string& key) const {
  const YAML::Node n = Require(key, "a map");
  if (!n.IsMap()) Fail(key, "a map", DescribeYamlNode(n));
  return YamlView(n, file_, KeyPath(key));
}

double YamlView::ToDouble(const YAML::Node& n, const std::string& path) const {
  if (!n.IsScalar()) FailAt(file_, path, "a number", DescribeYamlNode(n));
  const std::string& s = n.Scalar();
  double v = 0;
  const csv::ParseResult r = csv::ParseDouble(s, &v);
  if (r == csv::ParseResult::kOk) return v;
  const std::string l = Lower(s);
  if (r == csv::ParseResult::kNonFinite || l.find("inf") != std::string::npos ||
      l.find("nan") != std::string::npos) {
    FailAt(file_, path, "a finite number", "'" + s + "'");
  }
  FailAt(file_, path, "a number", "'" + s + "'");
}

int64_t YamlView::ToInt(const YAML::Node& n, const std::string& path) const {
  if (!n.IsScalar()) FailAt(file_, path, "an integer", DescribeYamlNode(n));
  int64_t v = 0;
  if (csv::ParseInt64(n.Scalar(), &v) != csv::ParseResult::kOk) {
    FailAt(file_, path, "an integer", "'" + n.Scalar() + "'");
  }
  return v;
}

double YamlView::GetDouble(const std::string& key) const {
  return ToDouble(Require(key, "a number"), KeyPath(key));
}

double YamlView::GetDouble(const std::string& key, double default_value) const {
  return Has(key) ? GetDouble(key) : default_value;
}

int64_t YamlView::GetInt(const std::string& key) const {
  return ToInt(Require(key, "an integer"), KeyPath(key));
}

int64_t YamlView::GetInt(const std::string& key, int64_t default_value) const {
  return Has(key) ? GetInt(key) : default_value;
}

bool YamlView::GetBool(const std::string& key) const {
  const YAML::Node n = Require(key, "true or false");
  if (n.IsScalar()) {
    const std::string l = Lower(n.Scalar());
    if (l == "true" || l == "yes" || l == "on") return true;
    if (l == "false" || l == "no" || l == "off") return false;
  }
  Fail(key, "true or false", DescribeYamlNode(n));
}

bool YamlView::GetBool(const std::string& key, bool default_value) const {
  return Has(key) ? GetBool(key) : default_value;
}

std::string YamlView::GetString(const std::string& key) const {
  const YAML::Node n = Require(key, "a string");
  if (!n.IsScalar()) Fail(key, "a string", DescribeYamlNode(n));
  return n.Scalar();
}

std::string YamlView::GetString(const std::string& key,
                                const std::string& default_value) const {
  return Has(key) ? GetString(key) : default_value;
}

std::vector<double> YamlView::GetDoubles(const std::string& key, int expected_size) const {
  const std::string what = expected_size < 0
                               ? std::string("a sequence of numbers")
                               : "a sequence of " + std::to_string(expected_size) + " numbers";
  const YAML::Node n = Require(key, what.c_str());
  if (!n.IsSequence() || (expected_size >= 0 && n.size() != static_cast<size_t>(expected_size))) {
    Fail(key, what, DescribeYamlNode(n));
  }
  std::vector<double> out(n.size());
  for (size_t i = 0; i < n.size(); ++i) out[i] = ToDouble(n[i], Element(KeyPath(key), i));
  return out;
}

std::vector<int64_t> YamlView::GetInts(const std::string& key, int expected_size) const {
  const std::string what = expected_size < 0
                               ? std::string("a sequence of integers")
                               : "a sequence of " + std::to_string(expected_size) + " integers";
  const YAML::Node n = Require(key, what.c_str());
  if (!n.IsSequence() || (expected_size >= 0 && n.size() != static_cast<size_t>(expected_size))) {
    Fail(key, what, DescribeYamlNode(n));
  }
  std::vector<int64_t> out(n.size());
  for (size_t i = 0; i < n.size(); ++i) out[i] = ToInt(n[i], Element(KeyPath(key), i));
  return out;
}

Eigen::MatrixXd YamlView::GetMatrix(const std::string& key, int rows, int cols) const {
  const std::string shape = std::to_string(rows) + "x" + std::to_string(cols);
  const std::string what = "a " + shape + " matrix (a sequence of " + std::to_string(rows) +
                           " rows of " + std::to_string(cols) +
                           " numbers, or a map {rows, cols, data})";
  const YAML::Node n = Require(key, what.c_str());
  Eigen::MatrixXd m(rows, cols);
  if (n.IsMap()) {
    const YamlView map(n, file_, KeyPath(key));
    const int64_t r = map.GetInt("rows"), c = map.GetInt("cols");
    if (r != rows || c != cols) {
      Fail(key, "a " + shape + " matrix",
           "rows: " + std::to_string(r) + ", cols: " + std::to_string(c));
    }
    const std::vector<double> data = map.GetDoubles("data", rows * cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) m(i, j) = data[static_cast<size_t>(i * cols + j)];
    return m;
  }
  if (!n.IsSequence() || n.size() != static_cast<size_t>(rows)) {
    Fail(key, what, DescribeYamlNode(n));
  }
  for (int i = 0; i < rows; ++i) {
    const YAML::Node row = n[static_cast<size_t>(i)];
    const std::string row_path = Element(KeyPath(key), static_cast<size_t>(i));
    if (!row.IsSequence() || row.size() != static_cast<size_t>(cols)) {
      FailAt(file_, row_path, "a row of " + std::to_string(cols) + " numbers",
             DescribeYamlNode(row));
    }
    for (int j = 0; j < cols; ++j) {
      m(i, j) = ToDouble(row[static_cast<size_t>(j)], Element(row_path, static_cast<size_t>(j)));
    }
  }
  return m;
}

Eigen::Isometry3d YamlView::GetRigidTransform(const std::string& key, double tolerance) const {
  const Eigen::Matrix4d m = GetMatrix(key, 4, 4);
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double ortho = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(ortho <= tolerance) || r.determinant() < 0) {
    Fail(key, "a rigid transform (rotation block orthonormal within " +
                  std::to_string(tolerance) + ", determinant +1)",
         "max |R^T R - I| = " + std::to_string(ortho) +
             ", det = " + std::to_string(r.determinant()));
  }
  const Eigen::RowVector4d last = m.row(3);
  if (last != Eigen::RowVector4d(0, 0, 0, 1)) {
    Fail(key, "last row 0 0 0 1 of a rigid transform",
         "[" + std::to_string(last[0]) + ", " + std::to_string(last[1]) + ", " +
             std::to_string(last[2]) + ", " + std::to_string(last[3]) + "]");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

}  // namespace tdvio
