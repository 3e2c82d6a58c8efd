#include "hoi/synth/realistic.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>
#include <vector>

#include "hoi/core/error.h"

namespace hoi::synth {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

double Sign(Rng& rng) { return rng.Uniform() < 0.5 ? -1.0 : 1.0; }

// Smooth value noise in [-1, 1]: a random lattice every `cell` pixels, bilinearly interpolated.
cv::Mat ValueNoise(int width, int height, double cell, Rng& rng) {
  const int gw = static_cast<int>(width / cell) + 2, gh = static_cast<int>(height / cell) + 2;
  std::vector<double> lattice(static_cast<size_t>(gw) * gh);
  for (auto& v : lattice) v = rng.Uniform(-1.0, 1.0);
  cv::Mat out(height, width, CV_32FC1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double fx = x / cell, fy = y / cell;
      const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
      const double ax = fx - ix, ay = fy - iy;
      const double n = (1 - ay) * ((1 - ax) * lattice[iy * gw + ix] + ax * lattice[iy * gw + ix + 1]) +
                       ay * ((1 - ax) * lattice[(iy + 1) * gw + ix] + ax * lattice[(iy + 1) * gw + ix + 1]);
      out.at<float>(y, x) = static_cast<float>(n);
    }
  return out;
}

// Signed distance to the mask boundary, pixels: > 0 inside, < 0 outside.
cv::Mat SignedDistance(const cv::Mat& mask) {
  cv::Mat inside, outside, inv;
  cv::distanceTransform(mask, inside, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::bitwise_not(mask, inv);
  cv::distanceTransform(inv, outside, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  return inside - outside;
}

cv::Mat Disk(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

// One segmenter-style mask; counts go into `truth`.
cv::Mat PerturbMask(const cv::Mat& mask, const RealisticOptions& o, Rng& rng, nlohmann::json& truth) {
  cv::Mat out = mask.clone();
  if (cv::countNonZero(mask) == 0) return out;
  if (o.mask_boundary_px > 0) {
    const cv::Mat sd = SignedDistance(mask);
    const cv::Mat noise = ValueNoise(mask.cols, mask.rows, 12.0, rng);
    // The noise's extremes are the lattice values (|v| < 1): scale by its own peak so that the
    // largest offset is exactly mask_boundary_px.
    double lo = 0, hi = 0;
    cv::minMaxLoc(noise, &lo, &hi);
    const double peak = std::max({std::fabs(lo), std::fabs(hi), 1e-9});
    const cv::Mat shifted = sd + noise * (o.mask_boundary_px / peak);
    out = shifted > 0;
  }
  int holes = 0;
  if (o.mask_holes > 0 && o.mask_hole_px > 0) {
    const cv::Mat sd = SignedDistance(out);
    std::vector<cv::Point> deep;
    for (int y = 0; y < sd.rows; ++y)
      for (int x = 0; x < sd.cols; ++x)
        if (sd.at<float>(y, x) >= o.mask_hole_px + 2) deep.emplace_back(x, y);
    // Holes never touch each other (centres more than two diameters apart).
    std::vector<cv::Point> centres;
    for (int h = 0; h < o.mask_holes && !deep.empty(); ++h) {
      const cv::Point c = deep[rng.UniformInt(static_cast<int>(deep.size()))];
      cv::circle(out, c, static_cast<int>(std::lround(o.mask_hole_px)), cv::Scalar(0), cv::FILLED, cv::LINE_8);
      ++holes;
      const double keep_out = 4 * o.mask_hole_px + 2;
      std::erase_if(deep, [&](const cv::Point& p) { return cv::norm(p - c) <= keep_out; });
    }
  }
  int spurs = 0;
  if (o.mask_spurs > 0 && o.mask_spur_px > 0) {
    // Outward normals from the smoothed signed distance; a spur is kept only where its tip
    // lands mask_spur_px - 1 outside the mask (not back across a concave part).
    cv::Mat sd = SignedDistance(out), smooth, gx, gy;
    cv::GaussianBlur(sd, smooth, cv::Size(0, 0), 2.0);
    cv::Sobel(smooth, gx, CV_32F, 1, 0);
    cv::Sobel(smooth, gy, CV_32F, 0, 1);
    std::vector<cv::Point> edge;
    for (int y = 1; y + 1 < out.rows; ++y)
      for (int x = 1; x + 1 < out.cols; ++x)
        if (out.at<uchar>(y, x) && (!out.at<uchar>(y - 1, x) || !out.at<uchar>(y + 1, x) || !out.at<uchar>(y, x - 1) ||
                                    !out.at<uchar>(y, x + 1)))
          edge.emplace_back(x, y);
    const cv::Mat before = out.clone();
    for (int k = 0; k < o.mask_spurs && !edge.empty(); ++k) {
      for (int attempt = 0; attempt < 30 && !edge.empty(); ++attempt) {
        const cv::Point p = edge[rng.UniformInt(static_cast<int>(edge.size()))];
        Eigen::Vector2d n(-gx.at<float>(p), -gy.at<float>(p));
        if (n.norm() < 1e-6) continue;
        n.normalize();
        const cv::Point q(static_cast<int>(std::lround(p.x + o.mask_spur_px * n.x())),
                          static_cast<int>(std::lround(p.y + o.mask_spur_px * n.y())));
        if (q.x < 0 || q.y < 0 || q.x >= out.cols || q.y >= out.rows || -sd.at<float>(q) < o.mask_spur_px - 1) continue;
        cv::line(out, p, q, cv::Scalar(255), 2, cv::LINE_8);
        ++spurs;
        const double keep_out = 2 * o.mask_spur_px + 4;  // strokes never touch each other
        std::erase_if(edge, [&](const cv::Point& e) { return cv::norm(e - p) <= keep_out; });
        break;
      }
    }
  }
  truth["holes"] = holes;
  truth["spurs"] = spurs;
  return out;
}

}  // namespace

Profile ParseProfile(const std::string& text) {
  if (text == "ideal") return Profile::kIdeal;
  if (text == "realistic") return Profile::kRealistic;
  HOI_THROW("unknown profile '{}' (expected ideal or realistic)", text);
}

const char* ProfileName(Profile p) { return p == Profile::kIdeal ? "ideal" : "realistic"; }

RealisticOptions RealisticOptions::None() {
  RealisticOptions o;
  o.depth_scale_error = o.depth_shift_m = o.depth_warp = o.object_depth_bias_m = 0;
  o.edge_blur_px = o.flying_fraction = 0;
  o.mask_boundary_px = o.mask_hole_px = o.mask_spur_px = o.mask_bleed_probability = o.mask_bleed_px = 0;
  o.mask_holes = o.mask_spurs = 0;
  o.mesh_smooth_iterations = 0;
  o.mesh_anisotropy = o.mesh_back_flatten = o.mesh_rotation_deg = 0;
  o.body_pose_deg = o.body_shape = 0;
  o.assumed_focal_px = 0;
  return o;
}

nlohmann::json RealisticOptions::ToJson() const {
  return {{"depth_scale_error", depth_scale_error},
          {"depth_shift_m", depth_shift_m},
          {"depth_warp", depth_warp},
          {"object_depth_bias_m", object_depth_bias_m},
          {"thin_reference_m", thin_reference_m},
          {"edge_blur_px", edge_blur_px},
          {"flying_fraction", flying_fraction},
          {"mask_boundary_px", mask_boundary_px},
          {"mask_holes", mask_holes},
          {"mask_hole_px", mask_hole_px},
          {"mask_spurs", mask_spurs},
          {"mask_spur_px", mask_spur_px},
          {"mask_bleed_probability", mask_bleed_probability},
          {"mask_bleed_px", mask_bleed_px},
          {"mesh_smooth_iterations", mesh_smooth_iterations},
          {"mesh_anisotropy", mesh_anisotropy},
          {"mesh_back_flatten", mesh_back_flatten},
          {"mesh_rotation_deg", mesh_rotation_deg},
          {"body_pose_deg", body_pose_deg},
          {"body_shape", body_shape},
          {"assumed_focal_px", assumed_focal_px}};
}

void RealisticOptions::Set(const std::string& assignment) {
  const auto eq = assignment.find('=');
  HOI_CHECK(eq != std::string::npos && eq > 0, "realistic profile: expected NAME=VALUE, got '{}'", assignment);
  const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  double v = 0;
  try {
    size_t used = 0;
    v = std::stod(text, &used);
    HOI_CHECK(used == text.size(), "trailing characters");
  } catch (const std::exception&) {
    HOI_THROW("realistic profile: '{}' is not a number (in '{}')", text, assignment);
  }
  HOI_CHECK(std::isfinite(v) && v >= 0, "realistic profile: {} must be a finite value >= 0, got {}", key, text);
  double* doubles[] = {
      &depth_scale_error,      &depth_shift_m,   &depth_warp,       &object_depth_bias_m, &thin_reference_m,
      &edge_blur_px,           &flying_fraction, &mask_boundary_px, &mask_hole_px,        &mask_spur_px,
      &mask_bleed_probability, &mask_bleed_px,   &mesh_anisotropy,  &mesh_back_flatten,   &mesh_rotation_deg,
      &body_pose_deg,          &body_shape,      &assumed_focal_px};
  const char* double_names[] = {
      "depth_scale_error",      "depth_shift_m",   "depth_warp",       "object_depth_bias_m", "thin_reference_m",
      "edge_blur_px",           "flying_fraction", "mask_boundary_px", "mask_hole_px",        "mask_spur_px",
      "mask_bleed_probability", "mask_bleed_px",   "mesh_anisotropy",  "mesh_back_flatten",   "mesh_rotation_deg",
      "body_pose_deg",          "body_shape",      "assumed_focal_px"};
  for (size_t i = 0; i < std::size(doubles); ++i)
    if (key == double_names[i]) {
      *doubles[i] = v;
      HOI_CHECK(!(key == "flying_fraction" || key == "mask_bleed_probability" || key == "mesh_back_flatten") || v <= 1,
                "realistic profile: {} must lie in [0, 1], got {}", key, text);
      return;
    }
  int* ints[] = {&mask_holes, &mask_spurs, &mesh_smooth_iterations};
  const char* int_names[] = {"mask_holes", "mask_spurs", "mesh_smooth_iterations"};
  for (size_t i = 0; i < std::size(ints); ++i)
    if (key == int_names[i]) {
      HOI_CHECK(v == std::floor(v) && v <= 1000, "realistic profile: {} must be a whole number <= 1000, got {}", key,
                text);
      *ints[i] = static_cast<int>(v);
      return;
    }
  HOI_THROW("realistic profile: unknown parameter '{}' (see docs/synth.md)", key);
}

cv::Mat RealisticDepth(const cv::Mat& ideal_depth, const cv::Mat& labels, double object_thickness_m,
                       const RealisticOptions& o, Rng& rng, nlohmann::json& truth) {
  HOI_CHECK(ideal_depth.type() == CV_32FC1 && labels.type() == CV_32SC1 && ideal_depth.size() == labels.size(),
            "RealisticDepth: expected a CV_32F depth and a CV_32S label image of one size");
  const int W = ideal_depth.cols, H = ideal_depth.rows;
  const double a = 1.0 + Sign(rng) * o.depth_scale_error;
  const double b = Sign(rng) * o.depth_shift_m;
  const double theta = rng.Uniform(0.0, 2 * M_PI), phase = rng.Uniform(0.0, 2 * M_PI);
  const double period = std::min(W, H);  // a full period fits in every direction
  const double thin = std::clamp(o.thin_reference_m / std::max(object_thickness_m, 1e-3), 1.0, 3.0);
  const double bias = Sign(rng) * o.object_depth_bias_m * thin;
  cv::Mat d(H, W, CV_32FC1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double w = o.depth_warp * std::cos(2 * M_PI * (x * std::cos(theta) + y * std::sin(theta)) / period + phase);
      double z = a * ideal_depth.at<float>(y, x) * (1.0 + w) + b;
      if (labels.at<int>(y, x) == 1) z += bias;
      d.at<float>(y, x) = static_cast<float>(z);
    }
  // Edges: where the label changes (human, object, background), the depth jumps.
  auto lab = [&](int y, int x) {
    const int l = labels.at<int>(y, x);
    return l == 0 || l == 1 ? l : -1;
  };
  cv::Mat edge(H, W, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (x + 1 < W && lab(y, x) != lab(y, x + 1)) edge.at<uchar>(y, x) = edge.at<uchar>(y, x + 1) = 255;
      if (y + 1 < H && lab(y, x) != lab(y + 1, x)) edge.at<uchar>(y, x) = edge.at<uchar>(y + 1, x) = 255;
    }
  int blurred = 0, flying = 0;
  cv::Mat out = d.clone();
  if (o.edge_blur_px > 0) {
    cv::Mat blur, band;
    cv::GaussianBlur(d, blur, cv::Size(0, 0), o.edge_blur_px, o.edge_blur_px, cv::BORDER_REPLICATE);
    cv::dilate(edge, band, Disk(static_cast<int>(std::ceil(2 * o.edge_blur_px))));
    blur.copyTo(out, band);
    blurred = cv::countNonZero(band);
  }
  if (o.flying_fraction > 0) {
    cv::Mat band, lo, hi;
    cv::dilate(edge, band, cv::Mat::ones(3, 3, CV_8U));
    cv::erode(d, lo, cv::Mat::ones(5, 5, CV_8U));
    cv::dilate(d, hi, cv::Mat::ones(5, 5, CV_8U));
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (band.at<uchar>(y, x) && rng.Uniform() < o.flying_fraction) {
          const double t = rng.Uniform();
          out.at<float>(y, x) = static_cast<float>((1 - t) * lo.at<float>(y, x) + t * hi.at<float>(y, x));
          ++flying;
        }
  }
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) out.at<float>(y, x) = std::clamp(out.at<float>(y, x), 0.001f, 65.0f);
  truth["affine_scale"] = a;
  truth["affine_shift_m"] = b;
  truth["warp_direction_rad"] = theta;
  truth["warp_phase_rad"] = phase;
  truth["object_thickness_m"] = object_thickness_m;
  truth["object_bias_m"] = bias;
  truth["blurred_pixels"] = blurred;
  truth["flying_pixels"] = flying;
  return out;
}

void RealisticMasks(cv::Mat& person_mask, cv::Mat& object_mask, const RealisticOptions& o, Rng& rng,
                    nlohmann::json& truth) {
  nlohmann::json person, object;
  const cv::Mat person_truth = person_mask.clone(), object_truth = object_mask.clone();
  person_mask = PerturbMask(person_truth, o, rng, person);
  object_mask = PerturbMask(object_truth, o, rng, object);
  // Bleed: the object mask runs into the person where the two touch.
  bool bleed = false;
  if (o.mask_bleed_px > 0 && rng.Uniform() < o.mask_bleed_probability) {
    cv::Mat grown, into;
    cv::dilate(object_truth, grown, Disk(static_cast<int>(std::lround(o.mask_bleed_px))));
    cv::bitwise_and(grown, person_truth, into);
    if (cv::countNonZero(into) > 0) {
      cv::bitwise_or(object_mask, into, object_mask);
      bleed = true;
    }
  }
  object["bleed"] = bleed;
  truth["person"] = person;
  truth["object"] = object;
}

geometry::Points TaubinSmooth(const mesh::TriangleMesh& m, int iterations) {
  const int n = m.NumVertices();
  std::vector<std::set<int>> nb(n);
  for (int f = 0; f < m.NumFaces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = m.faces(f, k), b = m.faces(f, (k + 1) % 3);
      nb[a].insert(b), nb[b].insert(a);
    }
  geometry::Points v = m.vertices;
  auto step = [&](double factor) {
    geometry::Points next = v;
    for (int i = 0; i < n; ++i) {
      if (nb[i].empty()) continue;
      Vector3d mean = Vector3d::Zero();
      for (int j : nb[i]) mean += v.row(j).transpose();
      mean /= static_cast<double>(nb[i].size());
      next.row(i) += factor * (mean.transpose() - v.row(i));
    }
    v = next;
  };
  for (int it = 0; it < iterations; ++it) {
    step(0.5);
    step(-0.53);
  }
  return v;
}

mesh::TriangleMesh ReconstructedObject(const mesh::TriangleMesh& truth_mesh, const Vector3d& view_dir,
                                       const RealisticOptions& o, Rng& rng, nlohmann::json& truth) {
  mesh::TriangleMesh out = truth_mesh;
  const Vector3d c = truth_mesh.VertexCentroid();
  if (o.mesh_smooth_iterations > 0) out.vertices = TaubinSmooth(truth_mesh, o.mesh_smooth_iterations);
  // Back side: depth along the view direction beyond front + (1 − f)·extent is clamped there.
  const Eigen::VectorXd depth = out.vertices * view_dir;
  const double front = depth.minCoeff(), extent = depth.maxCoeff() - front;
  const double limit = front + (1.0 - o.mesh_back_flatten) * extent;
  for (int i = 0; i < out.NumVertices(); ++i)
    if (depth[i] > limit) out.vertices.row(i) -= (depth[i] - limit) * view_dir.transpose();
  // Anisotropic scale about the true centroid along a drawn orthonormal frame.
  const Vector3d u = rng.UnitVector();
  Vector3d v = rng.UnitVector();
  v = (v - v.dot(u) * u).normalized();
  const Vector3d w = u.cross(v);
  Matrix3d Q;
  Q << u, v, w;
  const double k = 1.0 + o.mesh_anisotropy;
  const Matrix3d A = Q * Eigen::Vector3d(k, 1.0 / k, 1.0).asDiagonal() * Q.transpose();
  if (o.mesh_anisotropy > 0)
    for (int i = 0; i < out.NumVertices(); ++i)
      out.vertices.row(i) = (c + A * (out.vertices.row(i).transpose() - c)).transpose();
  truth["anisotropy_axes"] = {{u.x(), u.y(), u.z()}, {v.x(), v.y(), v.z()}, {w.x(), w.y(), w.z()}};
  truth["anisotropy_factors"] = {k, 1.0 / k, 1.0};
  truth["view_direction"] = {view_dir.x(), view_dir.y(), view_dir.z()};
  truth["back_flatten"] = o.mesh_back_flatten;
  truth["smooth_iterations"] = o.mesh_smooth_iterations;
  return out;
}

Matrix3d CanonicalRotationError(const RealisticOptions& o, Rng& rng, nlohmann::json& truth) {
  const Vector3d axis = rng.UnitVector();
  const double angle = o.mesh_rotation_deg * M_PI / 180.0;
  truth["rotation_error_axis"] = {axis.x(), axis.y(), axis.z()};
  truth["rotation_error_deg"] = o.mesh_rotation_deg;
  return geometry::RotationFromAxisAngle(axis * angle);
}

body::SmplxParams FittedParams(const body::SmplxParams& truth_params, const RealisticOptions& o, Rng& rng,
                               nlohmann::json& truth) {
  body::SmplxParams p = truth_params;
  const double angle = o.body_pose_deg * M_PI / 180.0;
  const int joints = static_cast<int>(p.body_pose.size() / 3);
  for (int j = 0; j < joints && angle > 0; ++j) {
    const Matrix3d r = geometry::RotationFromAxisAngle(p.body_pose.segment<3>(3 * j));
    const Matrix3d noise = geometry::RotationFromAxisAngle(rng.UnitVector() * angle);
    p.body_pose.segment<3>(3 * j) = geometry::AxisAngleFromRotation(noise * r);
  }
  for (int i = 0; i < p.betas.size(); ++i) p.betas[i] += Sign(rng) * o.body_shape;
  truth["body_pose_deg"] = o.body_pose_deg;
  truth["body_shape"] = o.body_shape;
  return p;
}

}  // namespace hoi::synth
