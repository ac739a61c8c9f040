// Tests of the typed YAML getters: values, defaults, and the exact error messages for a
// missing key, a wrong type, a non-finite number and a wrong sequence length.
#include "io/yaml_util.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "tdvio/core/error.h"
#include "io/temp_dir.h"

namespace tdvio {
namespace {

const char* kText = R"(
rate: 200
ratio: 0.3
tiny: 1.0e-05
name: cam0
flag: yes
vec: [1, 2.5, -3e2]
ints: [752, 480]
not_finite: .nan
inf_value: -.inf
text_number: abc
empty:
nested:
  inner:
    value: 4.5
    list: [1, x, 3]
rows:
  - [1, 0, 0, 1]
  - [0, 1, 0, 2]
  - [0, 0, 1, 3]
  - [0, 0, 0, 1]
opencv:
  rows: 2
  cols: 3
  data: [1, 2, 3, 4, 5, 6]
)";

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError>";
}

TEST(YamlView, ReadsTypedValues) {
  const YamlView y = YamlView::FromString(kText, "test.yaml");
  EXPECT_EQ(y.GetInt("rate"), 200);
  EXPECT_EQ(y.GetDouble("rate"), 200.0);
  EXPECT_EQ(y.GetDouble("ratio"), 0.3);
  EXPECT_EQ(y.GetDouble("tiny"), 1.0e-05);
  EXPECT_EQ(y.GetString("name"), "cam0");
  EXPECT_TRUE(y.GetBool("flag"));
  EXPECT_EQ(y.GetDoubles("vec", 3), (std::vector<double>{1, 2.5, -300}));
  EXPECT_EQ(y.GetDoubles("vec").size(), 3u);
  EXPECT_EQ(y.GetInts("ints", 2), (std::vector<int64_t>{752, 480}));
  EXPECT_EQ(y.Map("nested").Map("inner").GetDouble("value"), 4.5);
  EXPECT_EQ(y.Map("nested").Map("inner").path(), "nested.inner");
}

TEST(YamlView, DefaultsOnlyWhenAbsent) {
  const YamlView y = YamlView::FromString(kText, "test.yaml");
  EXPECT_EQ(y.GetDouble("missing", 7.5), 7.5);
  EXPECT_EQ(y.GetDouble("empty", 7.5), 7.5);  // a null value counts as absent
  EXPECT_EQ(y.GetInt("missing", 3), 3);
  EXPECT_EQ(y.GetString("missing", "d"), "d");
  EXPECT_FALSE(y.GetBool("missing", false));
  EXPECT_EQ(y.GetDouble("ratio", 7.5), 0.3);
  // A present but bad value is an error, not the default.
  EXPECT_EQ(ErrorOf([&] { y.GetDouble("text_number", 1.0); }),
            "test.yaml: key 'text_number': expected a number, got 'abc'");
  EXPECT_FALSE(y.Has("missing"));
  EXPECT_FALSE(y.Has("empty"));
  EXPECT_TRUE(y.Has("rate"));
}

TEST(YamlView, ErrorMessagesNameFileKeyAndWhatWasExpected) {
  const YamlView y = YamlView::FromString(kText, "test.yaml");
  EXPECT_EQ(ErrorOf([&] { y.GetDouble("missing"); }),
            "test.yaml: key 'missing': expected a number, got nothing (the key is missing)");
  EXPECT_EQ(ErrorOf([&] { y.GetDouble("empty"); }),
            "test.yaml: key 'empty': expected a number, got null (no value)");
  EXPECT_EQ(ErrorOf([&] { y.GetDouble("vec"); }),
            "test.yaml: key 'vec': expected a number, got a sequence of 3");
  EXPECT_EQ(ErrorOf([&] { y.GetDouble("nested"); }),
            "test.yaml: key 'nested': expected a number, got a map");
  EXPECT_EQ(ErrorOf([&] { y.GetDouble("not_finite"); }),
            "test.yaml: key 'not_finite': expected a finite number, got '.nan'");
  EXPECT_EQ(ErrorOf([&] { y.GetDouble("inf_value"); }),
            "test.yaml: key 'inf_value': expected a finite number, got '-.inf'");
  EXPECT_EQ(ErrorOf([&] { y.GetInt("ratio"); }),
            "test.yaml: key 'ratio': expected an integer, got '0.3'");
  EXPECT_EQ(ErrorOf([&] { y.GetBool("name"); }),
            "test.yaml: key 'name': expected true or false, got 'cam0'");
  EXPECT_EQ(ErrorOf([&] { y.GetString("vec"); }),
            "test.yaml: key 'vec': expected a string, got a sequence of 3");
  EXPECT_EQ(ErrorOf([&] { y.GetDoubles("vec", 4); }),
            "test.yaml: key 'vec': expected a sequence of 4 numbers, got a sequence of 3");
  EXPECT_EQ(ErrorOf([&] { y.GetDoubles("rate"); }),
            "test.yaml: key 'rate': expected a sequence of numbers, got '200'");
  EXPECT_EQ(ErrorOf([&] { y.Map("nested").Map("inner").GetDoubles("list", 3); }),
            "test.yaml: key 'nested.inner.list[1]': expected a number, got 'x'");
  EXPECT_EQ(ErrorOf([&] { y.Map("rate"); }),
            "test.yaml: key 'rate': expected a map, got '200'");
  EXPECT_EQ(ErrorOf([&] { y.Map("nested").Map("inner").Map("value").GetInt("x"); }),
            "test.yaml: key 'nested.inner.value': expected a map, got '4.5'");
}

TEST(YamlView, MatricesAsRowsOrOpenCvMaps) {
  const YamlView y = YamlView::FromString(kText, "test.yaml");
  const Eigen::MatrixXd m = y.GetMatrix("rows", 4, 4);
  EXPECT_EQ(m(1, 3), 2.0);
  EXPECT_EQ(m(2, 2), 1.0);
  const Eigen::MatrixXd c = y.GetMatrix("opencv", 2, 3);
  EXPECT_EQ(c(0, 2), 3.0);
  EXPECT_EQ(c(1, 0), 4.0);
  const Eigen::Isometry3d t = y.GetRigidTransform("rows");
  EXPECT_EQ(t.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(ErrorOf([&] { y.GetMatrix("rows", 3, 4); }).rfind("test.yaml: key 'rows': expected a 3x4 matrix", 0),
            0u);
  EXPECT_EQ(ErrorOf([&] { y.GetMatrix("opencv", 3, 2); }),
            "test.yaml: key 'opencv': expected a 3x2 matrix, got rows: 2, cols: 3");
  EXPECT_EQ(ErrorOf([&] { y.GetMatrix("vec", 3, 1); }),
            "test.yaml: key 'vec[0]': expected a row of 1 numbers, got '1'");
}

TEST(YamlView, RigidTransformIsChecked) {
  const YamlView y = YamlView::FromString(
      "scaled: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n"
      "mirror: [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n"
      "lastrow: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]\n",
      "t.yaml");
  EXPECT_NE(ErrorOf([&] { y.GetRigidTransform("scaled"); })
                .find("t.yaml: key 'scaled': expected a rigid transform"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { y.GetRigidTransform("mirror"); }).find("det = -1"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { y.GetRigidTransform("lastrow"); })
                .find("t.yaml: key 'lastrow': expected last row 0 0 0 1"),
            std::string::npos);
}

TEST(YamlView, FilesSyntaxErrorsAndOpenCvHeader) {
  testing::TempDir tmp;
  const std::string good = tmp.Write("good.yaml", "%YAML:1.0\n# comment\nrate_hz: 20\n");
  EXPECT_EQ(YamlView::LoadFile(good).GetInt("rate_hz"), 20);
  EXPECT_EQ(YamlView::LoadFile(good).file(), good);

  const std::string bad = tmp.Write("bad.yaml", "a: 1\nb: [1, 2\nc: 3\n");
  const std::string e = ErrorOf([&] { YamlView::LoadFile(bad); });
  EXPECT_EQ(e.rfind(bad + ":", 0), 0u) << e;
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;

  const std::string missing = tmp.File("none.yaml");
  EXPECT_EQ(ErrorOf([&] { YamlView::LoadFile(missing); }).rfind(missing + ": cannot open", 0),
            0u);

  const std::string list = tmp.Write("list.yaml", "- 1\n- 2\n");
  EXPECT_EQ(ErrorOf([&] { YamlView::LoadFile(list); }),
            list + ": expected a YAML map at the top level, got a sequence of 2");

  // A CSV given where a YAML file belongs: one long scalar, quoted only in part.
  std::string csv_text;
  for (int i = 0; i < 1000; ++i) csv_text += std::to_string(1000 + i) + ",0.1,0.2,9.81\n";
  const std::string csv = tmp.Write("data.csv", csv_text);
  const std::string ce = ErrorOf([&] { YamlView::LoadFile(csv); });
  EXPECT_LT(ce.size(), csv.size() + 200) << ce.substr(0, 300);
  EXPECT_NE(ce.find("is this a YAML file?"), std::string::npos) << ce.substr(0, 300);
}

}  // namespace
}  // namespace tdvio
