#include "frontend/aprilgrid_geometry.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace tdvio {
namespace aprilgrid {

namespace {

// Similarity normalising points to centroid 0, mean distance sqrt(2) (Hartley).
Eigen::Matrix3d Normaliser(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (const auto& q : pts) m += q;
  m /= static_cast<double>(pts.size());
  double d = 0;
  for (const auto& q : pts) d += (q - m).norm();
  d /= static_cast<double>(pts.size());
  const double s = d > 1e-12 ? std::sqrt(2.0) / d : 1.0;
  Eigen::Matrix3d N;
  N << s, 0, -s * m.x(), 0, s, -s * m.y(), 0, 0, 1;
  return N;
}

}  // namespace

// Board coordinates: units of the tag side, origin at corner 0 of tag 0, x along the
// columns, y along the rows (the board's y up), pitch p = 1 + spacing ratio. Corner k of
// tag (col c, row w) is (c p, w p) + {(0,0), (1,0), (1,1), (0,1)}[k] (the layout of
// AprilGridTarget::CornerLandmarks(), scaled by 1 / tag_size_m).
Eigen::Vector2d BoardCorner(const AprilGridTarget& g, int tag_id, int k) {
  const double p = 1.0 + g.tag_spacing_ratio;
  const double dx[4] = {0, 1, 1, 0}, dy[4] = {0, 0, 1, 1};
  return Eigen::Vector2d((tag_id % g.tag_cols) * p + dx[k], (tag_id / g.tag_cols) * p + dy[k]);
}

// Board coordinates -> pixels from a tag's own homography: tag coordinates are [-1, 1]^2
// at the outer black corners, y down on the printed tag (x_tag = 2 (bx - c p) - 1,
// y_tag = 1 - 2 (by - w p)).
Eigen::Matrix3d BoardHomographyOfTag(const AprilGridTarget& g, const TagDetection& t) {
  const double p = 1.0 + g.tag_spacing_ratio;
  const int c = t.tag_id % g.tag_cols, w = t.tag_id / g.tag_cols;
  Eigen::Matrix3d T_tag_board;
  T_tag_board << 2, 0, -2.0 * c * p - 1.0, 0, -2, 1.0 + 2.0 * w * p, 0, 0, 1;
  return t.H_img_tag * T_tag_board;
}

bool Project(const Eigen::Matrix3d& H, const Eigen::Vector2d& b, Eigen::Vector2d* uv) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(b.x(), b.y(), 1.0);
  if (!(std::abs(q.z()) > 1e-12)) return false;
  *uv = q.head<2>() / q.z();
  return std::isfinite(uv->x()) && std::isfinite(uv->y());
}

// Least-squares homography px ~ H * board (>= 4 points; false when degenerate): linear
// (DLT) equations with h33 = 1 on Hartley-normalised points, solved by the 8x8 normal
// equations (several times cheaper than the 9x9 eigen decomposition; h33 = 0 would need
// the centroid of the board points to map to infinity, impossible for a visible board).
bool FitHomography(const std::vector<Eigen::Vector2d>& board,
                   const std::vector<Eigen::Vector2d>& px, Eigen::Matrix3d* H) {
  if (board.size() < 4 || board.size() != px.size()) return false;
  const Eigen::Matrix3d Nb = Normaliser(board), Np = Normaliser(px);
  Eigen::Matrix<double, 8, 8> AtA = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Matrix<double, 8, 1> Atb = Eigen::Matrix<double, 8, 1>::Zero();
  for (size_t i = 0; i < board.size(); ++i) {
    const Eigen::Vector3d b = Nb * Eigen::Vector3d(board[i].x(), board[i].y(), 1.0);
    const Eigen::Vector3d q = Np * Eigen::Vector3d(px[i].x(), px[i].y(), 1.0);
    Eigen::Matrix<double, 8, 1> r1, r2;
    r1 << b.x(), b.y(), 1, 0, 0, 0, -q.x() * b.x(), -q.x() * b.y();
    r2 << 0, 0, 0, b.x(), b.y(), 1, -q.y() * b.x(), -q.y() * b.y();
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(r1);
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(r2);
    Atb += r1 * q.x() + r2 * q.y();
  }
  const Eigen::LDLT<Eigen::Matrix<double, 8, 8>> ldlt(AtA.selfadjointView<Eigen::Lower>());
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 8, 1> h = ldlt.solve(Atb);
  const Eigen::Vector<double, 8> d = ldlt.vectorD();
  if (!(d.minCoeff() > 1e-12 * std::max(1.0, d.maxCoeff()))) return false;
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
  *H = Np.inverse() * Hn * Nb;
  return H->allFinite();
}

// Shortest side of a tag's quad [px].
double TagSidePx(const TagDetection& t) {
  double side = 1e300;
  for (int k = 0; k < 4; ++k)
    side = std::min(side, (t.corners_px[k] - t.corners_px[(k + 1) % 4]).norm());
  return side;
}

// Bounding box of board points (grown outlines) projected by H; false when a point does
// not project.
bool BoundingRect(const Eigen::Matrix3d& H, const std::vector<Eigen::Vector2d>& board,
                  cv::Rect* rect) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& b : board) {
    Eigen::Vector2d uv;
    if (!Project(H, b, &uv)) return false;
    x0 = std::min(x0, uv.x());
    y0 = std::min(y0, uv.y());
    x1 = std::max(x1, uv.x());
    y1 = std::max(y1, uv.y());
  }
  const double lim = 1e6;
  if (!(x0 > -lim && y0 > -lim && x1 < lim && y1 < lim)) return false;
  *rect = cv::Rect(cv::Point(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0))),
                   cv::Point(static_cast<int>(std::ceil(x1)) + 1,
                             static_cast<int>(std::ceil(y1)) + 1));
  return true;
}

// The outline [x0, x1] x [y0, y1] in board coordinates, sampled along its edges (the
// projection of a straight edge bows with lens distortion, but the homography keeps it
// straight; the samples only matter for a homography close to degenerate).
void AddOutline(double x0, double y0, double x1, double y1, std::vector<Eigen::Vector2d>* pts) {
  for (int i = 0; i <= 4; ++i) {
    const double a = i / 4.0;
    pts->emplace_back(x0 + a * (x1 - x0), y0);
    pts->emplace_back(x0 + a * (x1 - x0), y1);
    pts->emplace_back(x0, y0 + a * (y1 - y0));
    pts->emplace_back(x1, y0 + a * (y1 - y0));
  }
}

}  // namespace aprilgrid
}  // namespace tdvio
