// Pinhole + {none, radtan, equidistant} camera (Kalibr conventions). docs/math/camera.md.
#include "camera/camera_model.h"

#include <cmath>

#include <Eigen/LU>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"

namespace tdvio {

namespace {

// Radial-tangential (Kalibr "radtan" == OpenCV k1 k2 p1 p2):
//   r2 = x^2 + y^2, radial = 1 + k1 r2 + k2 r2^2,
//   xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2),
//   yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y.
Eigen::Vector2d DistortRadtan(const Eigen::Vector4d& k, const Eigen::Vector2d& xn,
                              Eigen::Matrix2d* dxd_dxn) {
  const double x = xn.x(), y = xn.y();
  const double k1 = k(0), k2 = k(1), p1 = k(2), p2 = k(3);
  const double x2 = x * x, y2 = y * y, xy = x * y, r2 = x2 + y2;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
  const Eigen::Vector2d xd(x * radial + 2.0 * p1 * xy + p2 * (r2 + 2.0 * x2),
                           y * radial + p1 * (r2 + 2.0 * y2) + 2.0 * p2 * xy);
  if (dxd_dxn) {
    const double dradial_dr2 = k1 + 2.0 * k2 * r2;  // d radial / d r2; d r2 / dx = 2x
    (*dxd_dxn)(0, 0) = radial + 2.0 * x2 * dradial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x;
    (*dxd_dxn)(0, 1) = 2.0 * xy * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*dxd_dxn)(1, 0) = 2.0 * xy * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*dxd_dxn)(1, 1) = radial + 2.0 * y2 * dradial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return xd;
}

// Equidistant (Kalibr "equidistant" == OpenCV fisheye k1..k4):
//   r = |xn|, theta = atan(r), theta_d = theta (1 + k1 th^2 + k2 th^4 + k3 th^6 + k4 th^8),
//   xd = (theta_d / r) xn   (-> xn as r -> 0).
Eigen::Vector2d DistortEquidistant(const Eigen::Vector4d& k, const Eigen::Vector2d& xn,
                                   Eigen::Matrix2d* dxd_dxn) {
  const double r2 = xn.squaredNorm();
  const double r = std::sqrt(r2);
  if (r < 1e-10) {
    // theta_d / r = 1 + O(r^2): identity to first order, Jacobian I.
    if (dxd_dxn) dxd_dxn->setIdentity();
    return xn;
  }
  const double th = std::atan(r);
  const double th2 = th * th, th4 = th2 * th2, th6 = th4 * th2, th8 = th4 * th4;
  const double poly = 1.0 + k(0) * th2 + k(1) * th4 + k(2) * th6 + k(3) * th8;
  const double thd = th * poly;
  const double s = thd / r;  // scale
  if (dxd_dxn) {
    // d thd / d th = 1 + 3 k1 th^2 + 5 k2 th^4 + 7 k3 th^6 + 9 k4 th^8; d th / d r = 1/(1+r^2).
    const double dthd_dth = 1.0 + 3.0 * k(0) * th2 + 5.0 * k(1) * th4 + 7.0 * k(2) * th6 +
                            9.0 * k(3) * th8;
    const double dthd_dr = dthd_dth / (1.0 + r2);
    const double ds_dr = (dthd_dr - s) / r;           // d (thd / r) / dr
    const Eigen::Vector2d dr_dxn = xn / r;
    *dxd_dxn = s * Eigen::Matrix2d::Identity() + ds_dr * xn * dr_dxn.transpose();
  }
  return s * xn;
}

}  // namespace

CameraModel::CameraModel(const CameraIntrinsics& intrinsics) : intr_(intrinsics) {
  const std::string why = intr_.validate();
  if (!why.empty()) throw InputError("CameraModel: invalid intrinsics: " + why);
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* dxd_dxn) const {
  switch (intr_.distortion) {
    case DistortionModel::kRadtan:
      return DistortRadtan(intr_.distortion_coeffs, xn, dxd_dxn);
    case DistortionModel::kEquidistant:
      return DistortEquidistant(intr_.distortion_coeffs, xn, dxd_dxn);
    case DistortionModel::kNone:
      break;
  }
  if (dxd_dxn) dxd_dxn->setIdentity();
  return xn;
}

Eigen::Vector2d CameraModel::DistortAndProject(const Eigen::Vector2d& xn,
                                               Eigen::Matrix2d* duv_dxn) const {
  Eigen::Matrix2d dxd_dxn;
  const Eigen::Vector2d xd = Distort(xn, duv_dxn ? &dxd_dxn : nullptr);
  if (duv_dxn) {
    duv_dxn->row(0) = intr_.fu_px * dxd_dxn.row(0);
    duv_dxn->row(1) = intr_.fv_px * dxd_dxn.row(1);
  }
  return Eigen::Vector2d(intr_.fu_px * xd.x() + intr_.cu_px, intr_.fv_px * xd.y() + intr_.cv_px);
}

bool CameraModel::UndistortNormalized(const Eigen::Vector2d& xd, Eigen::Vector2d* xn) const {
  if (!xd.allFinite()) return false;
  if (intr_.distortion == DistortionModel::kNone) {
    *xn = xd;
    return true;
  }
  if (intr_.distortion == DistortionModel::kEquidistant) {
    // 1-D Newton on theta_d(theta) = |xd|, then xn = tan(theta) xd / |xd|.
    const double thd = xd.norm();
    if (thd < 1e-10) {
      *xn = xd;
      return true;
    }
    const Eigen::Vector4d& k = intr_.distortion_coeffs;
    double th = thd;  // initial guess: no distortion
    bool converged = false;
    for (int it = 0; it < kMaxUndistortIterations; ++it) {
      const double th2 = th * th, th4 = th2 * th2, th6 = th4 * th2, th8 = th4 * th4;
      const double f = th * (1.0 + k(0) * th2 + k(1) * th4 + k(2) * th6 + k(3) * th8) - thd;
      const double df = 1.0 + 3.0 * k(0) * th2 + 5.0 * k(1) * th4 + 7.0 * k(2) * th6 +
                        9.0 * k(3) * th8;
      if (!(std::abs(df) > 1e-12)) return false;
      const double step = f / df;
      th -= step;
      if (std::abs(step) < 1e-15 || std::abs(f) < 1e-15) {
        converged = true;
        break;
      }
    }
    if (!converged || !(th >= 0.0) || th >= 0.5 * kPi - 1e-9) return false;
    *xn = std::tan(th) / thd * xd;
  } else {
    // Gauss-Newton (square system: Newton) on distort(xn) = xd, starting at xn = xd.
    Eigen::Vector2d x = xd;
    bool converged = false;
    for (int it = 0; it < kMaxUndistortIterations; ++it) {
      Eigen::Matrix2d J;
      const Eigen::Vector2d res = Distort(x, &J) - xd;
      if (res.norm() < 1e-14) {
        converged = true;
        break;
      }
      const double det = J.determinant();
      if (!(std::abs(det) > 1e-12)) return false;
      x -= J.inverse() * res;
      if (!x.allFinite()) return false;
    }
    if (!converged) {
      // Accept only if the last iterate reproduces xd to well below a micro-pixel.
      if ((Distort(x, nullptr) - xd).norm() > 1e-12) return false;
    }
    *xn = x;
  }
  // Final check: the solution must reproduce the input.
  return (Distort(*xn, nullptr) - xd).norm() < 1e-9;
}

bool CameraModel::Undistort(const Eigen::Vector2d& uv_px, Eigen::Vector2d* xn) const {
  if (!uv_px.allFinite()) return false;
  const Eigen::Vector2d xd((uv_px.x() - intr_.cu_px) / intr_.fu_px,
                           (uv_px.y() - intr_.cv_px) / intr_.fv_px);
  return UndistortNormalized(xd, xn);
}

bool CameraModel::Project(const Eigen::Vector3d& p_C, Eigen::Vector2d* uv_px,
                          Eigen::Matrix<double, 2, 3>* duv_dpc, double min_depth_m) const {
  if (!p_C.allFinite() || !(p_C.z() > min_depth_m)) return false;
  const double iz = 1.0 / p_C.z();
  const Eigen::Vector2d xn(p_C.x() * iz, p_C.y() * iz);
  Eigen::Matrix2d duv_dxn;
  *uv_px = DistortAndProject(xn, duv_dpc ? &duv_dxn : nullptr);
  if (duv_dpc) {
    Eigen::Matrix<double, 2, 3> dxn_dpc;
    dxn_dpc << iz, 0.0, -xn.x() * iz,
               0.0, iz, -xn.y() * iz;
    *duv_dpc = duv_dxn * dxn_dpc;
  }
  return true;
}

bool CameraModel::InImage(const Eigen::Vector2d& uv_px, double border_px) const {
  // Pixel centres at integers: the image covers [-0.5, W - 0.5) x [-0.5, H - 0.5).
  return uv_px.allFinite() && uv_px.x() >= border_px - 0.5 &&
         uv_px.x() < intr_.width_px - 0.5 - border_px && uv_px.y() >= border_px - 0.5 &&
         uv_px.y() < intr_.height_px - 0.5 - border_px;
}

}  // namespace tdvio
