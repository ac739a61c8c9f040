#include "tdvio/io/true_calibration.h"

#include "tdvio/core/error.h"
#include "tdvio/io/kalibr.h"
#include "io/yaml_util.h"

namespace tdvio {

CameraImuCalibration LoadTrueCalibration(const std::string& path) {
  const YamlView yaml = YamlView::LoadFile(path);
  if (yaml.Has("cam0")) {
    // A Kalibr camchain, or tdvio_sim's truth.yaml (which carries a cam0 block as well as
    // the top-level keys; the top-level T_cam_imu / timeshift win below when present).
    CameraImuCalibration calib;
    bool has_T = false;
    try {
      calib = LoadKalibrCamchain(path, "cam0", &has_T);
    } catch (const InputError&) {
      if (!yaml.Has("T_cam_imu")) throw;
    }
    if (!yaml.Has("T_cam_imu")) {
      if (!has_T) yaml.Fail("cam0.T_cam_imu", "a 4x4 transform", "nothing");
      return calib;
    }
    calib.set_T_C_I(yaml.GetRigidTransform("T_cam_imu"));
    calib.td_s = yaml.GetDouble("timeshift_cam_imu", calib.td_s);
    return calib;
  }
  CameraImuCalibration calib;
  calib.set_T_C_I(yaml.GetRigidTransform("T_cam_imu"));
  calib.td_s = yaml.GetDouble("timeshift_cam_imu");
  return calib;
}

}  // namespace tdvio
