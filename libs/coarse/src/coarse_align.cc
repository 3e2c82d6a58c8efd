#include "hoi/coarse/coarse_align.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"

namespace hoi::coarse {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using geometry::Points;

Points Rows(const std::vector<Vector3d>& v) {
  Points p(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) p.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  return p;
}

Vector3d Mean(const Points& p) { return p.colwise().mean().transpose(); }

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  return v[mid];
}

bool InImage(const cv::Mat& m, int u, int v) { return u >= 0 && v >= 0 && u < m.cols && v < m.rows; }

// Fits metric = s·S + t from the pairs (S_h[i], H[i]).
void FitScaleTranslation(const Points& depth_points, const Points& mesh_points, const CoarseOptions& options, double* s,
                         Vector3d* t) {
  const double spread_depth = Spread(depth_points, options.statistic, options.max_pairwise_points);
  const double spread_mesh = Spread(mesh_points, options.statistic, options.max_pairwise_points);
  HOI_CHECK(spread_depth > 0 && std::isfinite(spread_depth),
            "coarse: the human depth points have no spread (all at one point)");
  *s = spread_mesh / spread_depth;
  *t = Mean(mesh_points) - *s * Mean(depth_points);
}

}  // namespace

double Spread(const Points& points, ScaleStatistic statistic, int max_points) {
  const Eigen::Index n = points.rows();
  if (n < 2) return 0;
  if (statistic == ScaleStatistic::kRms) {
    const Vector3d c = Mean(points);
    return std::sqrt((points.rowwise() - c.transpose()).rowwise().squaredNorm().mean());
  }
  // Deterministic stride subsample, then the full double sum (the diagonal contributes 0).
  const Eigen::Index m = std::min<Eigen::Index>(n, std::max(2, max_points));
  std::vector<Eigen::Index> idx(static_cast<size_t>(m));
  for (Eigen::Index k = 0; k < m; ++k) idx[static_cast<size_t>(k)] = k * n / m;
  double sum = 0;
  for (Eigen::Index a = 0; a < m; ++a)
    for (Eigen::Index b = a + 1; b < m; ++b)
      sum += (points.row(idx[static_cast<size_t>(a)]) - points.row(idx[static_cast<size_t>(b)])).norm();
  return 2.0 * sum / (static_cast<double>(m) * static_cast<double>(m));
}

CoarseResult CoarseAlign(const CoarseInput& in, const CoarseOptions& options) {
  const camera::PinholeCamera& cam = in.camera;
  cam.Validate("coarse: camera");
  const int W = cam.width, H = cam.height;
  HOI_CHECK(in.depth.type() == CV_32FC1 && in.depth.cols == W && in.depth.rows == H,
            "coarse: depth map must be CV_32FC1 of the camera size {}x{} (got {}x{})", W, H, in.depth.cols,
            in.depth.rows);
  HOI_CHECK(in.person_mask.type() == CV_8UC1 && in.person_mask.cols == W && in.person_mask.rows == H,
            "coarse: person mask must be CV_8UC1 of size {}x{}", W, H);
  HOI_CHECK(in.object_mask.type() == CV_8UC1 && in.object_mask.cols == W && in.object_mask.rows == H,
            "coarse: object mask must be CV_8UC1 of size {}x{}", W, H);
  HOI_CHECK(in.human.NumVertices() > 0 && in.object.NumVertices() > 0, "coarse: empty human or object mesh");

  camera::RasterOptions ropt;
  ropt.num_threads = 1;

  // 1. Human pairs (depth point, mesh vertex).
  std::vector<int> candidates;
  const camera::RasterBuffers human_buf = camera::Rasterize(cam, in.human, ropt);
  std::vector<double> vertex_z(static_cast<size_t>(in.human.NumVertices()));
  std::vector<Vector2d> vertex_px(vertex_z.size());
  for (int i = 0; i < in.human.NumVertices(); ++i) {
    double z = 0;
    vertex_px[static_cast<size_t>(i)] = cam.Project(in.human.vertices.row(i).transpose(), &z);
    vertex_z[static_cast<size_t>(i)] = z;
  }
  if (options.human_points == HumanPoints::kFrontHalf) {
    std::vector<int> order(vertex_z.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return vertex_z[a] < vertex_z[b]; });
    candidates.assign(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(order.size() / 2));
    std::sort(candidates.begin(), candidates.end());
  } else {
    for (int i = 0; i < in.human.NumVertices(); ++i) candidates.push_back(i);
  }
  std::vector<Vector3d> depth_pts, mesh_pts;
  for (int i : candidates) {
    const Vector2d px = vertex_px[static_cast<size_t>(i)];
    const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
    if (!InImage(in.depth, u, v) || vertex_z[static_cast<size_t>(i)] <= 0) continue;
    if (in.person_mask.at<uchar>(v, u) <= 127) continue;
    const float d = in.depth.at<float>(v, u);
    if (!(d > 0) || !std::isfinite(d)) continue;
    if (options.human_points == HumanPoints::kVisible) {
      const float zb = human_buf.depth.at<float>(v, u);
      if (!(zb > 0) || vertex_z[static_cast<size_t>(i)] > zb + options.visibility_tolerance_m) continue;
    }
    depth_pts.push_back(cam.Unproject(Vector2d(u, v), d));
    mesh_pts.push_back(in.human.vertices.row(i).transpose());
  }
  HOI_CHECK(static_cast<int>(depth_pts.size()) >= options.min_points,
            "coarse: only {} human vertices project onto the person mask with depth (need {})", depth_pts.size(),
            options.min_points);

  CoarseResult r;
  Points S = Rows(depth_pts), Hm = Rows(mesh_pts);
  double s = 1;
  Vector3d t;
  FitScaleTranslation(S, Hm, options, &s, &t);
  // One trimming pass against outliers (mask edges, depth bleeding).
  if (options.trim_factor > 0) {
    std::vector<double> res(static_cast<size_t>(S.rows()));
    for (Eigen::Index i = 0; i < S.rows(); ++i)
      res[static_cast<size_t>(i)] = (s * S.row(i).transpose() + t - Hm.row(i).transpose()).norm();
    const double limit = options.trim_factor * std::max(Median(res), 1e-6);
    std::vector<Vector3d> ks, km;
    for (Eigen::Index i = 0; i < S.rows(); ++i)
      if (res[static_cast<size_t>(i)] <= limit) {
        ks.push_back(S.row(i).transpose());
        km.push_back(Hm.row(i).transpose());
      }
    if (static_cast<int>(ks.size()) >= options.min_points) {
      S = Rows(ks), Hm = Rows(km);
      FitScaleTranslation(S, Hm, options, &s, &t);
    }
  }
  r.depth_scale = s;
  r.depth_translation = t;
  r.human_pairs = static_cast<int>(S.rows());
  double sq = 0;
  for (Eigen::Index i = 0; i < S.rows(); ++i)
    sq += (s * S.row(i).transpose() + t - Hm.row(i).transpose()).squaredNorm();
  r.human_residual_m = std::sqrt(sq / static_cast<double>(S.rows()));

  // 2. Object depth points, mapped to metric.
  std::vector<Vector3d> obj_pts;
  std::vector<cv::Point> obj_px;
  cv::Mat metric(H, W, CV_64FC3, cv::Scalar(0, 0, 0));
  double mask_u = 0, mask_v = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      if (in.object_mask.at<uchar>(v, u) <= 127) continue;
      const float d = in.depth.at<float>(v, u);
      if (!(d > 0) || !std::isfinite(d)) continue;
      const Vector3d p = s * cam.Unproject(Vector2d(u, v), d) + t;
      obj_pts.push_back(p);
      obj_px.emplace_back(u, v);
      metric.at<cv::Vec3d>(v, u) = cv::Vec3d(p.x(), p.y(), p.z());
      mask_u += u, mask_v += v;
    }
  // The silhouette centroid is the mask's (over every pixel with depth), outliers included.
  const double mask_pixels = static_cast<double>(obj_pts.size());
  if (options.object_depth_band > 0 && obj_pts.size() >= 3) {
    // A band on the camera depth of the object points, as wide as the object could be deep.
    std::vector<double> z;
    z.reserve(obj_pts.size());
    for (const auto& p : obj_pts) z.push_back(cam.ToCamera(p).z());
    auto median_of = [](std::vector<double> x) {
      std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
      return x[x.size() / 2];
    };
    const double med = median_of(z);
    std::vector<double> dev(z.size());
    for (size_t i = 0; i < z.size(); ++i) dev[i] = std::fabs(z[i] - med);
    const Vector3d extent = in.object.vertices.colwise().maxCoeff() - in.object.vertices.colwise().minCoeff();
    const double band = options.object_depth_band * extent.norm();
    std::vector<Vector3d> kept;
    for (size_t i = 0; i < z.size(); ++i) {
      if (dev[i] > band) {
        metric.at<cv::Vec3d>(obj_px[i]) = cv::Vec3d(0, 0, 0);
        ++r.object_outliers;
        continue;
      }
      kept.push_back(obj_pts[i]);
    }
    obj_pts.swap(kept);
  }
  HOI_CHECK(static_cast<int>(obj_pts.size()) >= options.min_points,
            "coarse: only {} object-mask pixels have depth (need {})", obj_pts.size(), options.min_points);
  r.object_points = static_cast<int>(obj_pts.size());
  mask_u /= mask_pixels;
  mask_v /= mask_pixels;
  const Points P = Rows(obj_pts);
  const Vector3d cloud_centre = Mean(P);

  // 3. Place the object: first its centroid at the cloud centre (the paper's Obj_init), then
  // refine with the visible surface.
  const Vector3d c0 = in.object.VertexCentroid();
  double k = 1.0;                  // scale about the (moving) centroid
  Vector3d centre = cloud_centre;  // current object centroid
  auto current = [&]() {
    mesh::TriangleMesh m = in.object;
    m.vertices = ((in.object.vertices.rowwise() - c0.transpose()) * k).rowwise() + centre.transpose();
    return m;
  };
  for (int pass = 0; pass < (options.object_scale == ObjectScale::kDepth ? 2 : 1); ++pass) {
    for (int it = 0; it < options.refine_iterations; ++it) {
      const mesh::TriangleMesh obj = current();
      const camera::MultiRasterBuffers buf = camera::RasterizeMany(cam, {&in.human, &obj}, ropt);
      double ru = 0, rv = 0, dz = 0;
      int n_sil = 0, n_both = 0;
      for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
          if (buf.mesh_id.at<int>(v, u) != 1) continue;
          ru += u, rv += v, ++n_sil;
          const cv::Vec3d m = metric.at<cv::Vec3d>(v, u);
          if (m[2] == 0) continue;
          const Vector3d model = cam.Unproject(Vector2d(u, v), buf.depth.at<float>(v, u));
          const Vector3d data(m[0], m[1], m[2]);
          dz += cam.ToCamera(data).z() - cam.ToCamera(model).z();
          ++n_both;
        }
      if (n_sil == 0) break;  // fully hidden: keep the cloud-centre placement
      ru /= n_sil, rv /= n_sil;
      const double z = cam.ToCamera(centre).z();
      Vector3d delta_cam(0, 0, n_both > 0 ? dz / n_both : 0.0);
      delta_cam.x() = (mask_u - ru) * z / cam.fx;
      delta_cam.y() = (mask_v - rv) * z / cam.fy;
      // Camera-frame step → world frame.
      const Vector3d step = cam.cam_from_world_rotation.transpose() * delta_cam;
      centre += step;
      ++r.refine_steps;
      if (step.norm() < 5e-4) break;
    }
    if (options.object_scale == ObjectScale::kDepth && pass == 0) {
      // Spread of the data points vs the rendered visible model points at the same stage.
      const mesh::TriangleMesh obj = current();
      const camera::MultiRasterBuffers buf = camera::RasterizeMany(cam, {&in.human, &obj}, ropt);
      std::vector<Vector3d> model_pts;
      for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u)
          if (buf.mesh_id.at<int>(v, u) == 1)
            model_pts.push_back(cam.Unproject(Vector2d(u, v), buf.depth.at<float>(v, u)));
      if (static_cast<int>(model_pts.size()) >= options.min_points) {
        const double sm = Spread(Rows(model_pts), options.statistic, options.max_pairwise_points);
        const double sd = Spread(P, options.statistic, options.max_pairwise_points);
        if (sm > 0 && sd > 0) k *= sd / sm;
      }
    }
  }
  r.object_scale = k;
  // coarse = k·(x − c0) + centre.
  r.object_delta.rotation.setIdentity();
  r.object_delta.scale = k;
  r.object_delta.translation = centre - k * c0;
  return r;
}

HumanPoints ParseHumanPoints(const std::string& text) {
  if (text == "visible") return HumanPoints::kVisible;
  if (text == "front_half") return HumanPoints::kFrontHalf;
  HOI_THROW("unknown human point selection '{}' (expected visible or front_half)", text);
}
ObjectScale ParseObjectScale(const std::string& text) {
  if (text == "keep") return ObjectScale::kKeep;
  if (text == "depth") return ObjectScale::kDepth;
  HOI_THROW("unknown object scale mode '{}' (expected keep or depth)", text);
}
ScaleStatistic ParseScaleStatistic(const std::string& text) {
  if (text == "mean_pairwise") return ScaleStatistic::kMeanPairwise;
  if (text == "rms") return ScaleStatistic::kRms;
  HOI_THROW("unknown scale statistic '{}' (expected mean_pairwise or rms)", text);
}
std::string ToString(HumanPoints v) { return v == HumanPoints::kVisible ? "visible" : "front_half"; }
std::string ToString(ObjectScale v) { return v == ObjectScale::kKeep ? "keep" : "depth"; }
std::string ToString(ScaleStatistic v) { return v == ScaleStatistic::kMeanPairwise ? "mean_pairwise" : "rms"; }

}  // namespace hoi::coarse
