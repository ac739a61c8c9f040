#include "tdvio/frontend/aprilgrid_detector.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <opencv2/imgproc.hpp>

#include "tdvio/core/error.h"

namespace tdvio {

std::string AprilGridDetectorOptions::validate() const {
  const std::string why = tag.validate();
  if (!why.empty()) return "tag." + why;
  std::ostringstream s;
  if (max_square_passes < 0 || max_square_passes > 20)
    s << "max_square_passes must be 0..20, got " << max_square_passes;
  else if (!(square_margin_ratio >= 0.0 && square_margin_ratio <= 0.5))
    s << "square_margin_ratio must be in [0, 0.5], got " << square_margin_ratio;
  else if (!(coarse_decimate >= 1.0 && coarse_decimate <= 8.0))
    s << "coarse_decimate must be in [1, 8], got " << coarse_decimate;
  else if (!(crop_margin_tags >= 0.0 && crop_margin_tags <= 10.0))
    s << "crop_margin_tags must be in [0, 10], got " << crop_margin_tags;
  else if (!(outlier_threshold_px > 0.0))
    s << "outlier_threshold_px must be > 0, got " << outlier_threshold_px;
  else if (!(outlier_threshold_ratio >= 0.0 && outlier_threshold_ratio <= 1.0))
    s << "outlier_threshold_ratio must be in [0, 1], got " << outlier_threshold_ratio;
  else if (!(track_margin_ratio >= 0.0 && track_margin_ratio <= 10.0))
    s << "track_margin_ratio must be in [0, 10], got " << track_margin_ratio;
  else if (!(track_margin_tags >= 0.0 && track_margin_tags <= 100.0))
    s << "track_margin_tags must be in [0, 100], got " << track_margin_tags;
  else if (!(track_min_fraction >= 0.0 && track_min_fraction <= 1.0))
    s << "track_min_fraction must be in [0, 1], got " << track_min_fraction;
  return s.str();
}

namespace {

// The grid's own checks (kept here so that the frontend needs only the io header).
std::string ValidateGrid(const AprilGridTarget& g) {
  std::ostringstream s;
  if (g.tag_rows < 1 || g.tag_cols < 1)
    s << "tag_rows and tag_cols must be >= 1, got " << g.tag_rows << " x " << g.tag_cols;
  else if (g.tag_rows * g.tag_cols > 587)
    s << "more tags than tag36h11 has (587)";
  else if (!(g.tag_size_m > 0.0))
    s << "tag_size_m must be > 0, got " << g.tag_size_m;
  else if (!(g.tag_spacing_ratio > 0.0 && g.tag_spacing_ratio < 10.0))
    s << "tag_spacing_ratio must be in (0, 10), got " << g.tag_spacing_ratio;
  else if (g.tag_family != "tag36h11")
    s << "tag_family must be tag36h11, got '" << g.tag_family << "'";
  return s.str();
}

AprilTagDetectorOptions Decimated(AprilTagDetectorOptions o, double decimate) {
  o.quad_decimate = decimate;
  return o;
}

void AddNew(const std::vector<TagDetection>& found, int num_tags,
            std::map<int, TagDetection>* tags, int* added) {
  for (const TagDetection& t : found) {
    if (t.tag_id < 0 || t.tag_id >= num_tags) continue;
    auto it = tags->find(t.tag_id);
    if (it == tags->end()) {
      (*tags)[t.tag_id] = t;
      ++*added;
    } else if (it->second.decision_margin < t.decision_margin) {
      it->second = t;
    }
  }
}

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

// The temporal hint's crop for the first pass: the bounding box of the previous frame's
// tag corners grown by track_margin_ratio of its size plus track_margin_tags of its
// largest tag side, the origin moved down to a multiple of 4 * decimate px (libapriltag
// thresholds the decimated image in 4x4 tiles and samples every decimate-th pixel, so
// with this alignment a tag inside the crop meets the same pixels and tiles as in the
// whole image), clipped to the image. False when there is nothing to crop to.
bool HintRect(const AprilGridDetection& previous, const AprilGridDetectorOptions& o,
              double decimate, const cv::Size& size, cv::Rect* roi) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300, side = 0;
  for (const TagDetection& t : previous.tags) {
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d& c = t.corners_px[k];
      if (!c.allFinite()) return false;
      x0 = std::min(x0, c.x());
      y0 = std::min(y0, c.y());
      x1 = std::max(x1, c.x());
      y1 = std::max(y1, c.y());
      side = std::max(side, (c - t.corners_px[(k + 1) % 4]).norm());
    }
  }
  if (previous.tags.empty() || !(side < 1e5)) return false;
  const double gx = o.track_margin_ratio * (x1 - x0) + o.track_margin_tags * side;
  const double gy = o.track_margin_ratio * (y1 - y0) + o.track_margin_tags * side;
  const double lim = 1e6;
  if (!(x0 - gx > -lim && y0 - gy > -lim && x1 + gx < lim && y1 + gy < lim)) return false;
  const int align = std::max(1, static_cast<int>(std::lround(4.0 * std::floor(decimate))));
  const int ix0 = std::max(0, static_cast<int>(std::floor((x0 - gx) / align)) * align);
  const int iy0 = std::max(0, static_cast<int>(std::floor((y0 - gy) / align)) * align);
  const int ix1 = std::min(size.width, static_cast<int>(std::ceil(x1 + gx)) + 1);
  const int iy1 = std::min(size.height, static_cast<int>(std::ceil(y1 + gy)) + 1);
  if (ix1 - ix0 < 8 || iy1 - iy0 < 8) return false;
  *roi = cv::Rect(ix0, iy0, ix1 - ix0, iy1 - iy0);
  return true;
}

}  // namespace

AprilGridDetector::AprilGridDetector(const AprilGridTarget& grid,
                                     const AprilGridDetectorOptions& options)
    : grid_(grid),
      options_(options),
      detector_([&] {
        const std::string why_grid = ValidateGrid(grid);
        if (!why_grid.empty()) throw InputError("AprilGridDetector: grid: " + why_grid);
        const std::string why = options.validate();
        if (!why.empty()) throw InputError("AprilGridDetectorOptions: " + why);
        return options.tag;
      }()),
      decimated_detector_(Decimated(options.tag, options.coarse_decimate)) {}

void AprilGridDetector::PaintSquares(const std::map<int, TagDetection>& tags,
                                     const CornerMask& valid,
                                     const Eigen::Matrix3d& H_img_board, cv::Mat* image) const {
  // Square (I, J), I = 0..cols, J = 0..rows, sits on the gap crossing at the lower-left of
  // tag (col I, row J): centre (I p - r / 2, J p - r / 2), side r in board coordinates.
  // Each square is placed by the homography of the nearest found tag when that tag
  // touches it or is a grid neighbour of one that does (Chebyshev distance <= 1; this
  // also frees tags along the board's edge, whose outer squares belong to one row of
  // tags only), from its four checked corners when it has them (libapriltag's H comes
  // from the unrefined, possibly decimated quad). Squares further away are placed by a
  // least-squares homography of the checked corners of the found tags at most one ring
  // further than the nearest (lens distortion makes one board homography inexact far
  // from where it was fitted), else by the board homography.
  const double r = grid_.tag_spacing_ratio, p = 1.0 + r;
  const double half = 0.5 * r * (1.0 + options_.square_margin_ratio);
  struct Local {
    int id, c, w;
    bool checked;
    Eigen::Matrix3d H;  // board -> px
  };
  std::vector<Local> local;
  local.reserve(tags.size());
  for (const auto& [id, t] : tags) {
    Local l{id, id % grid_.tag_cols, id / grid_.tag_cols, false, BoardHomographyOfTag(grid_, t)};
    const auto v = valid.find(id);
    if (v != valid.end() && v->second[0] && v->second[1] && v->second[2] && v->second[3]) {
      std::vector<Eigen::Vector2d> b, q;
      for (int k = 0; k < 4; ++k) {
        b.push_back(BoardCorner(grid_, id, k));
        q.push_back(t.corners_px[k]);
      }
      Eigen::Matrix3d Hc;
      if (FitHomography(b, q, &Hc)) {
        l.H = Hc;
        l.checked = true;
      }
    }
    local.push_back(l);
  }
  std::vector<int> dist(local.size());
  std::vector<Eigen::Vector2d> fb, fq;
  for (int I = 0; I <= grid_.tag_cols; ++I) {
    for (int J = 0; J <= grid_.tag_rows; ++J) {
      int best = 1 << 20;
      const Local* pick = nullptr;
      for (size_t i = 0; i < local.size(); ++i) {
        const Local& l = local[i];
        const int dc = l.c < I - 1 ? I - 1 - l.c : (l.c > I ? l.c - I : 0);
        const int dw = l.w < J - 1 ? J - 1 - l.w : (l.w > J ? l.w - J : 0);
        dist[i] = std::max(dc, dw);
        if (dist[i] < best || (dist[i] == best && l.checked && !pick->checked)) {
          best = dist[i];
          pick = &l;
        }
      }
      Eigen::Matrix3d H = H_img_board;
      if (pick != nullptr && best <= 1) {
        H = pick->H;
      } else if (pick != nullptr) {
        fb.clear();
        fq.clear();
        for (size_t i = 0; i < local.size(); ++i) {
          if (dist[i] > best + 1) continue;
          const TagDetection& t = tags.at(local[i].id);
          const auto v = valid.find(local[i].id);
          for (int k = 0; k < 4; ++k) {
            if (v == valid.end() || !v->second[k]) continue;
            fb.push_back(BoardCorner(grid_, local[i].id, k));
            fq.push_back(t.corners_px[k]);
          }
        }
        Eigen::Matrix3d Hf;
        if (fb.size() >= 8 && FitHomography(fb, fq, &Hf)) H = Hf;
      }
      const double cx = I * p - 0.5 * r, cy = J * p - 0.5 * r;
      const double xs[4] = {-half, half, half, -half}, ys[4] = {-half, -half, half, half};
      cv::Point poly[4];
      bool ok = true;
      for (int k = 0; k < 4 && ok; ++k) {
        Eigen::Vector2d uv;
        ok = Project(H, Eigen::Vector2d(cx + xs[k], cy + ys[k]), &uv) &&
             std::abs(uv.x()) < 1e6 && std::abs(uv.y()) < 1e6;
        if (ok)
          poly[k] = cv::Point(static_cast<int>(std::lround(uv.x())),
                              static_cast<int>(std::lround(uv.y())));
      }
      if (ok) cv::fillConvexPoly(*image, poly, 4, cv::Scalar(255), cv::LINE_8);
    }
  }
}

void AprilGridDetector::CheckCorners(const cv::Mat& gray, std::map<int, TagDetection>* tags,
                                     CornerMask* keep_out, int* rerefined) const {
  // keep[id][k]: corner k of tag id goes out; usable as a neighbour when also refined.
  CornerMask& keep = *keep_out;
  for (const auto& [id, t] : *tags) keep[id] = t.corner_refined;
  if (!options_.check_outliers) {
    for (auto& [id, t] : *tags)
      for (int k = 0; k < 4; ++k) keep[id][k] = keep[id][k] || !options_.drop_unrefined;
  }
  const int width = 6 + 2 * options_.tag.black_border_bits;
  for (auto& [id, t] : *tags) {
    if (!options_.check_outliers) break;
    const int c = id % grid_.tag_cols, w = id / grid_.tag_cols;
    const double side_px = TagSidePx(t);
    const double thresh =
        std::max(options_.outlier_threshold_px, options_.outlier_threshold_ratio * side_px);
    // Neighbours' refined corners (the tag's own excluded: they must not vouch for
    // themselves, e.g. a tag placed by a wrong homography).
    std::vector<Eigen::Vector2d> board, px;
    for (int reach = 1; reach <= 2 && board.size() < 8; ++reach) {
      board.clear();
      px.clear();
      for (const auto& [nid, n] : *tags) {
        const int nc = nid % grid_.tag_cols, nw = nid / grid_.tag_cols;
        if (nid == id || std::abs(nc - c) > reach || std::abs(nw - w) > reach) continue;
        for (int k = 0; k < 4; ++k) {
          if (!keep[nid][k] || !n.corner_refined[k]) continue;
          board.push_back(BoardCorner(grid_, nid, k));
          px.push_back(n.corners_px[k]);
        }
      }
    }
    Eigen::Matrix3d H;
    bool have_h = FitHomography(board, px, &H);
    // Robust: remove the worst neighbour corner while it disagrees (up to 3).
    for (int iter = 0; have_h && iter < 3 && board.size() > 6; ++iter) {
      size_t worst = 0;
      double worst_e = -1;
      for (size_t i = 0; i < board.size(); ++i) {
        Eigen::Vector2d uv;
        const double e = Project(H, board[i], &uv) ? (uv - px[i]).norm() : 1e300;
        if (e > worst_e) {
          worst_e = e;
          worst = i;
        }
      }
      if (worst_e <= thresh) break;
      board.erase(board.begin() + static_cast<std::ptrdiff_t>(worst));
      px.erase(px.begin() + static_cast<std::ptrdiff_t>(worst));
      have_h = FitHomography(board, px, &H);
    }
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector2d pred;
      if (!have_h || !Project(H, BoardCorner(grid_, id, k), &pred)) {
        keep[id][k] = t.corner_refined[k] || !options_.drop_unrefined;  // nothing to check
        continue;
      }
      if (t.corner_refined[k] && (t.corners_px[k] - pred).norm() <= thresh) {
        keep[id][k] = true;
        continue;
      }
      // Refine again from the prediction (an unrefined or misplaced corner: libapriltag's
      // corner where the tag's outline merged with a square, or cornerSubPix pulled away).
      // The prediction carries the local homography's error (lens distortion), so the
      // refined point may be up to twice the threshold from it; when it lands back on
      // the corner as refined before, that corner stands (the prediction was off).
      Eigen::Vector2d uv = pred;
      if (detector_.RefinePoint(gray, side_px / width, 2.0 * thresh, &uv)) {
        if (!t.corner_refined[k] || (uv - t.corners_px[k]).norm() > 0.25 * thresh) {
          t.corners_px[k] = uv;
          t.corner_refined[k] = true;
          ++*rerefined;
        }
        keep[id][k] = true;
      } else {
        keep[id][k] = false;
      }
    }
  }
}

AprilGridDetection AprilGridDetector::Detect(const cv::Mat& gray,
                                             const AprilGridDetection* previous) const {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw InputError("AprilGridDetector::Detect: expected a non-empty CV_8UC1 image");
  const int num_tags = grid_.tag_rows * grid_.tag_cols;
  const cv::Rect whole(0, 0, gray.cols, gray.rows);
  AprilGridDetection out;
  std::map<int, TagDetection> tags;
  int added = 0;
  // Temporal hint: the first pass inside the previous board's grown box; when it finds
  // too few tags, forget them and run the whole-image passes below (the single-image
  // detection exactly).
  bool first_pass_done = false;
  cv::Rect hint_roi;
  if (previous != nullptr &&
      HintRect(*previous, options_, options_.decimated_pass ? options_.coarse_decimate : 1.0,
               gray.size(), &hint_roi)) {
    out.hint_used = true;
    const AprilTagDetector& first = options_.decimated_pass ? decimated_detector_ : detector_;
    AddNew(first.Detect(gray, gray, hint_roi), num_tags, &tags, &added);
    ++out.passes;
    // Compared with the previous first pass (the painted passes find many more tags).
    const size_t reference = previous->first_pass_tags > 0
                                 ? static_cast<size_t>(previous->first_pass_tags)
                                 : previous->tags.size();
    first_pass_done = !tags.empty() && static_cast<double>(tags.size()) >=
                                           options_.track_min_fraction *
                                               static_cast<double>(reference);
    if (!first_pass_done) {
      out.hint_fell_back = true;
      tags.clear();
      added = 0;
    }
  }
  // Cheapest pass first; the full resolution over the whole image only when it found none.
  if (options_.decimated_pass && !first_pass_done) {
    AddNew(decimated_detector_.Detect(gray, gray), num_tags, &tags, &added);
    ++out.passes;
  }
  if (tags.empty()) {
    AddNew(detector_.Detect(gray, gray), num_tags, &tags, &added);
    ++out.passes;
  }
  out.first_pass_tags = static_cast<int>(tags.size());
  const double m = options_.crop_margin_tags;
  cv::Mat painted;
  bool decimated = options_.decimated_pass;
  for (int pass = 0; pass < options_.max_square_passes; ++pass) {
    if (static_cast<int>(tags.size()) == num_tags || tags.empty()) break;
    // Board homography from all corners found so far (one tag: its own).
    std::vector<Eigen::Vector2d> board, px;
    for (const auto& [id, t] : tags) {
      for (int k = 0; k < 4; ++k) {
        board.push_back(BoardCorner(grid_, id, k));
        px.push_back(t.corners_px[k]);
      }
    }
    Eigen::Matrix3d H_img_board;
    if (!FitHomography(board, px, &H_img_board)) break;
    // Crop: the predicted area of the missing tags wholly inside the image (libapriltag
    // needs the whole quad), grown by the margin; the whole image when the prediction
    // fails. Nothing to do when no missing tag is wholly inside.
    std::vector<Eigen::Vector2d> outline;
    for (int id = 0; id < num_tags; ++id) {
      if (tags.count(id)) continue;
      bool inside = true;
      for (int k = 0; k < 4 && inside; ++k) {
        Eigen::Vector2d uv;
        inside = Project(H_img_board, BoardCorner(grid_, id, k), &uv) && uv.x() >= 0 &&
                 uv.y() >= 0 && uv.x() <= gray.cols - 1 && uv.y() <= gray.rows - 1;
      }
      if (!inside) continue;
      const Eigen::Vector2d o = BoardCorner(grid_, id, 0);
      AddOutline(o.x() - m, o.y() - m, o.x() + 1 + m, o.y() + 1 + m, &outline);
    }
    if (outline.empty()) break;
    cv::Rect roi;
    if (!BoundingRect(H_img_board, outline, &roi)) roi = whole;
    roi &= whole;
    if (roi.width < 8 || roi.height < 8) break;
    gray.copyTo(painted);
    CornerMask valid;
    int rerefined = 0;
    CheckCorners(gray, &tags, &valid, &rerefined);  // places the squares by checked corners
    PaintSquares(tags, valid, H_img_board, &painted);
    added = 0;
    const AprilTagDetector& det = decimated ? decimated_detector_ : detector_;
    AddNew(det.Detect(painted, gray, roi), num_tags, &tags, &added);
    ++out.passes;
    if (added == 0 && !decimated) break;
    decimated = decimated && added > 0;  // full resolution once a decimated pass adds nothing
  }
  CornerMask keep;
  CheckCorners(gray, &tags, &keep, &out.corners_rerefined);
  for (auto& [id, t] : tags) {
    out.tags.push_back(t);
    for (int k = 0; k < 4; ++k) {
      if (!keep[id][k]) {
        ++out.corners_dropped;
        continue;
      }
      FeatureObservation f;
      f.feature_id = 4 * static_cast<int64_t>(id) + k;
      f.uv_px = t.corners_px[k];
      out.corners.push_back(f);
    }
  }
  return out;
}

}  // namespace tdvio
