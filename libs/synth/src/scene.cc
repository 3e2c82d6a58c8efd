#include "hoi/synth/scene.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>

#include "hoi/body/mannequin.h"
#include "hoi/body/part_map.h"
#include "hoi/body/smplx_joints.h"
#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/dataset_layout.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/thread_pool.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/geometry/sim3.h"
#include "hoi/image/image.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/synth/random.h"
#include "hoi/synth/shapes.h"

namespace hoi::synth {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using geometry::Points;
using geometry::Sim3;
using mesh::TriangleMesh;

constexpr double kPenetrationLimit = 0.01;  // metres
constexpr double kContactDistance = 0.025;  // metres: a vertex this close touches

Matrix3d Rx(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }
Matrix3d Ry(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }
Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

using namespace body::smplx_joint;  // joint indices

void SetJoint(body::SmplxParams& p, int joint, const Matrix3d& r) {
  p.body_pose.segment<3>(3 * (joint - 1)) = geometry::AxisAngleFromRotation(r);
}

enum class Interaction { kHold, kCarry, kSitOn, kTouch };

const char* InteractionName(Interaction i) {
  switch (i) {
    case Interaction::kHold:
      return "hold";
    case Interaction::kCarry:
      return "carry";
    case Interaction::kSitOn:
      return "sit_on";
    case Interaction::kTouch:
      return "touch";
  }
  return "?";
}

// Arm pose in the rest (T-pose) frame: lowered by `down` from horizontal, swung forward by
// `forward`, elbow flexed by `elbow` (radians). Left arm points +x at rest, right arm -x.
void SetArm(body::SmplxParams& p, bool left, double down, double forward, double elbow) {
  const double s = left ? -1.0 : 1.0;
  SetJoint(p, left ? kLShoulder : kRShoulder, Ry(s * forward) * Rz(s * down));
  SetJoint(p, left ? kLElbow : kRElbow, Ry(s * elbow));
}

// A random pose for the interaction; `left` picks the active hand.
body::SmplxParams RandomPose(Interaction kind, bool left, double yaw, Rng& rng) {
  body::SmplxParams p;
  p.root_pose = geometry::AxisAngleFromRotation(Rx(M_PI + rng.Uniform(-0.08, 0.08)) * Ry(yaw));
  // Trunk, neck and head: small bends.
  for (int j : {kSpine1, kSpine2, kSpine3})
    SetJoint(p, j, Rx(rng.Uniform(-0.06, 0.1)) * Ry(rng.Uniform(-0.08, 0.08)) * Rz(rng.Uniform(-0.05, 0.05)));
  SetJoint(p, kNeck, Rx(rng.Uniform(-0.15, 0.2)) * Ry(rng.Uniform(-0.25, 0.25)));
  SetJoint(p, kHead, Rx(rng.Uniform(-0.1, 0.15)) * Ry(rng.Uniform(-0.2, 0.2)));
  if (kind == Interaction::kSitOn) {
    for (int side = 0; side < 2; ++side) {
      const double s = side == 0 ? 1.0 : -1.0;
      SetJoint(p, side == 0 ? kLHip : kRHip, Rz(s * rng.Uniform(0.0, 0.15)) * Rx(-rng.Uniform(1.35, 1.65)));
      SetJoint(p, side == 0 ? kLKnee : kRKnee, Rx(rng.Uniform(1.3, 1.75)));
      SetJoint(p, side == 0 ? kLAnkle : kRAnkle, Rx(rng.Uniform(-0.2, 0.2)));
    }
    SetArm(p, true, rng.Uniform(1.0, 1.35), rng.Uniform(0.3, 0.8), rng.Uniform(0.3, 1.0));
    SetArm(p, false, rng.Uniform(1.0, 1.35), rng.Uniform(0.3, 0.8), rng.Uniform(0.3, 1.0));
    return p;
  }
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;
    SetJoint(p, side == 0 ? kLHip : kRHip, Rz(s * rng.Uniform(0.0, 0.1)) * Rx(rng.Uniform(-0.2, 0.08)));
    SetJoint(p, side == 0 ? kLKnee : kRKnee, Rx(rng.Uniform(0.0, 0.3)));
    SetJoint(p, side == 0 ? kLAnkle : kRAnkle, Rx(rng.Uniform(-0.15, 0.15)));
  }
  // The passive arm hangs down.
  SetArm(p, !left, rng.Uniform(1.1, 1.4), rng.Uniform(0.0, 0.35), rng.Uniform(0.0, 0.5));
  switch (kind) {
    case Interaction::kHold:
      SetArm(p, left, rng.Uniform(0.6, 1.2), rng.Uniform(0.5, 1.2), rng.Uniform(0.3, 1.2));
      break;
    case Interaction::kTouch:
      SetArm(p, left, rng.Uniform(0.1, 0.8), rng.Uniform(0.4, 1.3), rng.Uniform(0.0, 0.5));
      break;
    case Interaction::kCarry:
      SetArm(p, left, rng.Uniform(0.95, 1.2), rng.Uniform(0.0, 0.25), rng.Uniform(0.0, 0.2));
      break;
    case Interaction::kSitOn:
      break;
  }
  return p;
}

struct Placement {
  Sim3 body_from_object;  // rigid, scale 1
  double penetration = 0;
};

// Moves the object (canonical frame, rotation R) along `dir` from the body anchor point until
// it just touches: the smallest offset whose penetration is <= kPenetrationLimit.
std::optional<Placement> PlaceInContact(const TriangleMesh& human, const geometry::MeshQuery& human_query,
                                        const TriangleMesh& object, const geometry::MeshQuery& object_query,
                                        const Matrix3d& rotation, const Vector3d& object_anchor,
                                        const Vector3d& body_anchor, const Vector3d& dir) {
  const double radius = object.vertices.rowwise().norm().maxCoeff() + object_anchor.norm();
  auto pose_at = [&](double lambda) {
    Sim3 t;
    t.rotation = rotation;
    t.translation = body_anchor + lambda * dir - rotation * object_anchor;
    return t;
  };
  auto penetration_at = [&](double lambda) {
    const Sim3 t = pose_at(lambda);
    // Human vertices in the object frame; object vertices in the body frame.
    const Points human_in_object = t.Inverse().Apply(human.vertices);
    const Points object_in_body = t.Apply(object.vertices);
    double worst = 0;
    const Eigen::VectorXd w_obj = human_query.WindingNumbers(object_in_body);
    for (int i = 0; i < w_obj.size(); ++i)
      if (w_obj[i] > 0.5) worst = std::max(worst, human_query.Closest(object_in_body.row(i).transpose()).distance);
    const Eigen::VectorXd w_h = object_query.WindingNumbers(human_in_object);
    for (int i = 0; i < w_h.size(); ++i)
      if (w_h[i] > 0.5) worst = std::max(worst, object_query.Closest(human_in_object.row(i).transpose()).distance);
    return worst;
  };
  double lo = -0.5 * radius, hi = radius + 0.05;
  if (penetration_at(hi) > kPenetrationLimit) return std::nullopt;
  if (penetration_at(lo) <= kPenetrationLimit) return std::nullopt;  // no contact along dir
  for (int it = 0; it < 16; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (penetration_at(mid) > kPenetrationLimit)
      lo = mid;
    else
      hi = mid;
  }
  Placement out;
  out.body_from_object = pose_at(hi);
  out.penetration = penetration_at(hi);
  return out;
}

Vector3d ExtremeVertex(const Points& v, const std::vector<int>& ids, const Vector3d& dir) {
  HOI_CHECK(!ids.empty(), "synth: an anchor body part has no vertices");
  int best = ids[0];
  for (int i : ids)
    if (v.row(i).dot(dir) > v.row(best).dot(dir)) best = i;
  return v.row(best).transpose();
}

std::vector<int> PartVertices(const body::PartMap& map, const std::vector<std::string>& names) {
  std::vector<int> out;
  std::set<int> ids;
  for (const auto& n : names) {
    const int id = body::PartId(n);
    HOI_CHECK(id >= 0, "synth: unknown body part '{}'", n);
    ids.insert(id);
  }
  for (int i = 0; i < map.part_of_vertex.size(); ++i)
    if (ids.count(map.part_of_vertex[i])) out.push_back(i);
  return out;
}

// Per-vertex clothing colours from the part map.
mesh::Colors HumanColors(const body::PartMap& map, Rng& rng) {
  const auto& names = body::PartNames();
  auto tone = [&](double r, double g, double b, double jitter) {
    return Eigen::Vector3f(static_cast<float>(std::clamp(r + rng.Uniform(-jitter, jitter), 0.0, 1.0)),
                           static_cast<float>(std::clamp(g + rng.Uniform(-jitter, jitter), 0.0, 1.0)),
                           static_cast<float>(std::clamp(b + rng.Uniform(-jitter, jitter), 0.0, 1.0)));
  };
  const Eigen::Vector3f skin = tone(0.86, 0.68, 0.56, 0.1);
  const Eigen::Vector3f shirt = tone(rng.Uniform(0.1, 0.9), rng.Uniform(0.1, 0.9), rng.Uniform(0.1, 0.9), 0.0);
  const Eigen::Vector3f trousers = tone(rng.Uniform(0.1, 0.5), rng.Uniform(0.1, 0.5), rng.Uniform(0.2, 0.6), 0.0);
  const Eigen::Vector3f shoes = tone(0.15, 0.12, 0.1, 0.05);
  std::vector<Eigen::Vector3f> part_color(names.size(), skin);
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    auto has = [&](const char* s) { return n.find(s) != std::string::npos; };
    if (has("torso") || has("back") || has("shoulder") || has("upper_arm") || has("elbow"))
      part_color[i] = shirt;
    else if (has("bottom") || has("hip") || has("upper_leg") || has("knee") || has("lower_leg"))
      part_color[i] = trousers;
    else if (has("foot"))
      part_color[i] = shoes;
  }
  mesh::Colors c(map.part_of_vertex.size(), 3);
  for (int i = 0; i < map.part_of_vertex.size(); ++i) c.row(i) = part_color[map.part_of_vertex[i]].transpose();
  return c;
}

cv::Mat Background(int width, int height, Rng& rng) {
  cv::Mat img(height, width, CV_8UC3);
  const double horizon = rng.Uniform(0.3, 0.6) * height;
  const cv::Vec3d sky(rng.Uniform(120, 200), rng.Uniform(150, 220), rng.Uniform(190, 250));
  const cv::Vec3d wall(rng.Uniform(90, 200), rng.Uniform(90, 200), rng.Uniform(90, 200));
  const cv::Vec3d floor(rng.Uniform(60, 150), rng.Uniform(60, 140), rng.Uniform(40, 120));
  const double tile = rng.Uniform(18, 48);
  const bool indoor = rng.Uniform() < 0.5;
  // Value noise on a coarse lattice, bilinearly interpolated (deterministic).
  const int gw = width / 16 + 2, gh = height / 16 + 2;
  std::vector<double> lattice(gw * gh);
  for (auto& v : lattice) v = rng.Uniform(-1.0, 1.0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double fx = x / 16.0, fy = y / 16.0;
      const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
      const double ax = fx - ix, ay = fy - iy;
      const double n = (1 - ay) * ((1 - ax) * lattice[iy * gw + ix] + ax * lattice[iy * gw + ix + 1]) +
                       ay * ((1 - ax) * lattice[(iy + 1) * gw + ix] + ax * lattice[(iy + 1) * gw + ix + 1]);
      cv::Vec3d c;
      if (y < horizon) {
        const double t = y / std::max(1.0, horizon);
        c = indoor ? wall * (0.9 + 0.1 * t) : sky * (0.85 + 0.15 * t);
        if (indoor && (x / static_cast<int>(tile * 2)) % 2 == 0) c *= 0.93;
      } else {
        // Floor tiles in perspective-ish rows.
        const double depth = (y - horizon) / std::max(1.0, height - horizon);
        const double ts = tile * (0.4 + depth);
        const int checker = (static_cast<int>(x / ts) + static_cast<int>((y - horizon) / (ts * 0.6))) % 2;
        c = floor * (checker ? 1.0 : 0.78) * (0.8 + 0.2 * depth);
      }
      c *= 1.0 + 0.08 * n;
      for (int k = 0; k < 3; ++k) img.at<cv::Vec3b>(y, x)[k] = cv::saturate_cast<uchar>(c[k]);
    }
  }
  return img;
}

nlohmann::json MatrixJson(const Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}

std::optional<std::array<int, 4>> MaskBox(const cv::Mat& mask) {
  int x1 = mask.cols, y1 = mask.rows, x2 = -1, y2 = -1;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x)
      if (mask.at<uchar>(y, x) > 127) {
        x1 = std::min(x1, x), y1 = std::min(y1, y), x2 = std::max(x2, x), y2 = std::max(y2, y);
      }
  if (x2 < 0) return std::nullopt;
  return std::array<int, 4>{x1, y1, x2, y2};
}

struct Context {
  const body::SmplxModel* model;
  const body::PartMap* part_map;
  std::string part_map_version;
  const SynthOptions* options;
  std::filesystem::path out_dir;
  std::vector<std::vector<int>> part_neighbours;  // with contact_noise > 0
};

// One attempt at a sample; nullopt when the random scene is rejected.
std::optional<SampleSummary> TrySample(const Context& ctx, int index, Rng& rng) {
  const SynthOptions& opt = *ctx.options;
  // 1. Interaction and object.
  const Interaction kind = static_cast<Interaction>(rng.UniformInt(4));
  ShapeKind shape;
  double size;
  switch (kind) {
    case Interaction::kHold: {
      const ShapeKind k[] = {ShapeKind::kBox, ShapeKind::kCylinder, ShapeKind::kSphere, ShapeKind::kTorus};
      shape = k[rng.UniformInt(4)];
      size = rng.Uniform(0.1, 0.45);
      break;
    }
    case Interaction::kCarry:
      shape = ShapeKind::kBag;
      size = rng.Uniform(0.25, 0.45);
      break;
    case Interaction::kSitOn: {
      const ShapeKind k[] = {ShapeKind::kChair, ShapeKind::kBox, ShapeKind::kCylinder};
      shape = k[rng.UniformInt(3)];
      size = shape == ShapeKind::kChair ? rng.Uniform(0.8, 1.0) : rng.Uniform(0.38, 0.55);
      break;
    }
    case Interaction::kTouch:
    default: {
      const ShapeKind k[] = {ShapeKind::kBox, ShapeKind::kCylinder, ShapeKind::kSphere, ShapeKind::kTorus};
      shape = k[rng.UniformInt(4)];
      size = rng.Uniform(0.5, 1.5);
      break;
    }
  }
  Vector3d object_anchor;
  TriangleMesh object = MakeShape(shape, size, rng, &object_anchor);
  const bool left = rng.Uniform() < 0.5;
  const double yaw = rng.Uniform(-0.8, 0.8);

  // 2. Pose the body (body frame: camera axes, y down).
  const body::SmplxParams params = RandomPose(kind, left, yaw, rng);
  const body::SmplxOutput fwd = ctx.model->Forward(params);
  TriangleMesh human;
  human.vertices = fwd.vertices;
  human.faces = ctx.model->FaceIndices();
  const geometry::MeshQuery human_query(human.vertices, human.faces);

  // 3. Place the object in contact.
  const Matrix3d body_rot = geometry::RotationFromAxisAngle(params.root_pose);
  const Vector3d down = body_rot * Vector3d(0, -1, 0);  // the body's down in the body frame
  Vector3d dir, body_anchor;
  Matrix3d object_rot = Rx(M_PI) * Ry(yaw + rng.Uniform(-M_PI, M_PI));
  const std::string hand = left ? "left_" : "right_";
  // The parts that must touch for the interaction to be what it claims.
  const std::vector<std::string> anchor_parts = kind == Interaction::kSitOn
                                                    ? std::vector<std::string>{"bottom"}
                                                    : std::vector<std::string>{hand + "palm", hand + "fingers"};
  if (kind == Interaction::kSitOn) {
    dir = down;
    body_anchor = ExtremeVertex(human.vertices, PartVertices(*ctx.part_map, anchor_parts), dir);
    object_rot = body_rot * Ry(rng.Uniform(-0.15, 0.15));  // chair back behind the back
    if (shape != ShapeKind::kChair) object_anchor = Vector3d(0, object.vertices.col(1).maxCoeff(), 0);
  } else if (kind == Interaction::kCarry) {
    dir = Vector3d(0, 1, 0);
    body_anchor = ExtremeVertex(human.vertices, PartVertices(*ctx.part_map, anchor_parts), dir);
    object_rot = body_rot * Ry(rng.Uniform(-0.4, 0.4) + M_PI / 2);
  } else {
    const Vector3d elbow = fwd.joints.row(left ? kLElbow : kRElbow).transpose();
    const Vector3d wrist = fwd.joints.row(left ? kLWrist : kRWrist).transpose();
    dir = (wrist - elbow).normalized();
    body_anchor = ExtremeVertex(human.vertices, PartVertices(*ctx.part_map, anchor_parts), dir);
  }
  const geometry::MeshQuery object_query(object.vertices, object.faces);
  const auto placement =
      PlaceInContact(human, human_query, object, object_query, object_rot, object_anchor, body_anchor, dir);
  if (!placement) return std::nullopt;
  TriangleMesh object_gt = object.Transformed(placement->body_from_object);

  // 4. Contact parts from proximity.
  const Points human_in_object = placement->body_from_object.Inverse().Apply(human.vertices);
  const Eigen::VectorXd dist = object_query.Distances(human_in_object);
  const Eigen::VectorXd wind = object_query.WindingNumbers(human_in_object);
  std::map<int, int> touching;
  for (int i = 0; i < dist.size(); ++i)
    if (dist[i] <= kContactDistance || wind[i] > 0.5) ++touching[ctx.part_map->part_of_vertex[i]];
  std::vector<std::string> contact_parts;
  std::vector<int> contact_ids;
  for (const auto& [part, n] : touching) {
    contact_parts.push_back(body::PartNames()[part]);
    contact_ids.push_back(part);
  }
  if (contact_parts.empty()) return std::nullopt;
  bool anchor_touches = false;
  for (const auto& n : anchor_parts)
    if (touching.count(body::PartId(n))) anchor_touches = true;
  if (!anchor_touches) return std::nullopt;  // slid off the hand / seat: not this interaction

  // 5. Camera and framing: the human box centre lands at the principal point (OSX) or at a
  // random point near the image centre (ordinary).
  const Vector3d lo = human.vertices.colwise().minCoeff(), hi = human.vertices.colwise().maxCoeff();
  const Vector3d centre = (lo + hi) / 2;
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const int W = opt.width, H = opt.height;
  const double box_px = rng.Uniform(0.45, 0.7) * H;
  camera::PinholeCamera cam;
  cam.width = W, cam.height = H;
  Vector3d cam_trans;
  if (opt.camera == CameraKind::kOsx) {
    const double z = rng.Uniform(20.0, 30.0);
    cam.fx = cam.fy = box_px * z / extent;
    cam.cx = std::round(rng.Uniform(0.4, 0.6) * W * 2) / 2;
    cam.cy = std::round(rng.Uniform(0.42, 0.58) * H * 2) / 2;
    cam_trans = Vector3d(0, 0, z) - centre;
  } else {
    const double z = rng.Uniform(2.5, 4.5);
    cam.fx = cam.fy = box_px * z / extent;
    cam.cx = (W - 1) / 2.0, cam.cy = (H - 1) / 2.0;
    const double du = rng.Uniform(-0.1, 0.1) * W, dv = rng.Uniform(-0.06, 0.06) * H;
    cam_trans = Vector3d(du * z / cam.fx, dv * z / cam.fy, z) - centre;
  }
  const Sim3 cam_from_body{Matrix3d::Identity(), cam_trans, 1.0};
  TriangleMesh human_cam = human.Transformed(cam_from_body);
  human_cam.colors = HumanColors(*ctx.part_map, rng);
  const TriangleMesh object_cam = object_gt.Transformed(cam_from_body);

  // 6. Render: masks with mutual occlusion, depth, photo.
  camera::RasterOptions ropt;
  ropt.num_threads = 1;
  const camera::MultiRasterBuffers buf = camera::RasterizeMany(cam, {&human_cam, &object_cam}, ropt);
  cv::Mat person_mask(H, W, CV_8UC1, cv::Scalar(0)), object_mask(H, W, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int id = buf.mesh_id.at<int>(y, x);
      if (id == 0) person_mask.at<uchar>(y, x) = 255;
      if (id == 1) object_mask.at<uchar>(y, x) = 255;
    }
  const int person_px = image::CountForeground(person_mask), object_px = image::CountForeground(object_mask);
  if (person_px < 400 || object_px < 60) return std::nullopt;
  const auto human_box = MaskBox(person_mask), object_box = MaskBox(object_mask);
  if (!human_box || !object_box) return std::nullopt;

  const cv::Mat background = Background(W, H, rng);
  const cv::Mat photo = camera::RenderShaded(cam, {&human_cam, &object_cam}, background);

  // Monocular-style depth: unknown global scale, per-object bias, pixel noise; background a
  // far plane. Written in millimetres (16 bit).
  const double depth_scale = rng.Uniform(0.9, 1.1);
  const double object_bias = rng.Normal() * 0.04;  // metres
  const double z_far = cam_trans.z() + rng.Uniform(3.0, 8.0);
  cv::Mat depth(H, W, CV_32FC1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      double z = buf.depth.at<float>(y, x);
      const int id = buf.mesh_id.at<int>(y, x);
      if (id < 0 || z <= 0) z = z_far * (1.0 + 0.08 * (0.5 - static_cast<double>(y) / H));
      if (id == 1) z += object_bias;
      z = depth_scale * z + rng.Normal() * 0.004;
      depth.at<float>(y, x) = static_cast<float>(std::clamp(z, 0.001, 65.0));
    }

  // 7. Coarse pose: the truth perturbed about its centroid (translation 5–30 cm, mostly in z
  // like the real data; rotation up to 25°; scale ±25 %); the vertices permuted.
  const Vector3d c_gt = object_gt.VertexCentroid();
  Vector3d tdir = rng.UnitVector();
  tdir.z() *= 2.0;
  tdir.normalize();
  const double tlen = rng.Uniform(0.05, 0.30);
  const double angle = rng.Uniform(0.0, 25.0) * M_PI / 180.0;
  const Matrix3d dR = geometry::RotationFromAxisAngle(rng.UnitVector() * angle);
  const double dscale = 1.0 + rng.Uniform(-0.25, 0.25);
  Sim3 perturb;
  perturb.rotation = dR;
  perturb.scale = dscale;
  perturb.translation = c_gt + tlen * tdir - dscale * (dR * c_gt);
  // Realistic profile: its own stream (seed, sample index), drawn after the scene is fixed.
  const bool realistic = opt.profile == Profile::kRealistic;
  Rng real_rng(SplitMix64(opt.seed * 0xA24BAED4963EE407ULL + static_cast<std::uint64_t>(index) + 0x4EA1));
  nlohmann::json real_truth;
  TriangleMesh object_given = object_gt;  // the object mesh the pipeline gets, in its true pose
  body::SmplxParams params_given = params;
  TriangleMesh human_given = human;
  double given_focal = cam.fx;
  Vector3d given_cam_trans = cam_trans;
  Sim3 coarse_from_given = perturb;  // the file's coarse mesh = coarse_from_given(object_given)
  if (realistic) {
    const RealisticOptions& ro = opt.realistic;
    const Vector3d extent3 = object.vertices.colwise().maxCoeff() - object.vertices.colwise().minCoeff();
    depth = RealisticDepth(depth, buf.mesh_id, extent3.minCoeff(), ro, real_rng, real_truth["depth"]);
    RealisticMasks(person_mask, object_mask, ro, real_rng, real_truth["masks"]);
    params_given = FittedParams(params, ro, real_rng, real_truth["human"]);
    human_given.vertices = ctx.model->Forward(params_given).vertices;
    const Vector3d view_dir = (c_gt + cam_trans).normalized();  // camera centre -> object, body frame
    object_given = ReconstructedObject(object_gt, view_dir, ro, real_rng, real_truth["object_mesh"]);
    const Matrix3d rot_err = CanonicalRotationError(ro, real_rng, real_truth["object_mesh"]);
    const Sim3 err{rot_err, c_gt - rot_err * c_gt, 1.0};  // about the true centroid
    coarse_from_given = perturb * err;
    if (ro.assumed_focal_px > 0) {
      // A fixed-focal fit keeps the projected size: the human moves to depth z · f' / f.
      const double z = cam_trans.z() + centre.z();
      given_focal = ro.assumed_focal_px;
      given_cam_trans.z() = z * given_focal / cam.fx - centre.z();
    }
    real_truth["camera"] = {{"true_focal_px", cam.fx},
                            {"given_focal_px", given_focal},
                            {"true_cam_trans", {cam_trans.x(), cam_trans.y(), cam_trans.z()}},
                            {"given_cam_trans", {given_cam_trans.x(), given_cam_trans.y(), given_cam_trans.z()}}};
  }
  TriangleMesh coarse_in_order = object_given.Transformed(coarse_from_given);
  std::vector<int> perm(object_gt.NumVertices());
  for (int i = 0; i < static_cast<int>(perm.size()); ++i) perm[i] = i;
  for (int i = static_cast<int>(perm.size()) - 1; i > 0; --i) std::swap(perm[i], perm[rng.UniformInt(i + 1)]);
  // perm[new] = old.
  std::vector<int> new_of_old(perm.size());
  TriangleMesh coarse;
  coarse.vertices.resize(perm.size(), 3);
  coarse.colors.resize(perm.size(), 3);
  for (int n = 0; n < static_cast<int>(perm.size()); ++n) {
    coarse.vertices.row(n) = coarse_in_order.vertices.row(perm[n]);
    coarse.colors.row(n) = coarse_in_order.colors.row(perm[n]);
    new_of_old[perm[n]] = n;
  }
  coarse.faces.resize(object_gt.NumFaces(), 3);
  for (int f = 0; f < object_gt.NumFaces(); ++f)
    for (int k = 0; k < 3; ++k) coarse.faces(f, k) = new_of_old[object_gt.faces(f, k)];

  // 8. Write the sample.
  SampleSummary s;
  s.category = ShapeName(shape);
  s.sample_id = fmt::format("synth_{:04d}", index);
  s.interaction = InteractionName(kind);
  s.verb = kind == Interaction::kTouch ? (rng.Uniform() < 0.5 ? "touch" : "push") : s.interaction;
  s.object = s.category;
  s.contact_parts = contact_parts;
  s.contact_part_ids = contact_ids;
  s.ground_truth_from_coarse = coarse_from_given.Inverse();
  s.max_penetration_m = placement->penetration;
  s.perturb_translation_m = tlen;
  s.perturb_rotation_deg = angle * 180.0 / M_PI;
  s.perturb_scale = dscale;
  s.human_distance_m = cam_trans.z() + centre.z();
  s.focal_px = cam.fx;
  s.given_focal_px = given_focal;

  const std::filesystem::path dir_out = DatasetLayout::SampleDir(ctx.out_dir, s.category, s.sample_id);
  image::WriteImage(dir_out / DatasetLayout::kImage, photo);
  image::WriteImage(dir_out / DatasetLayout::kPersonMask, person_mask);
  image::WriteImage(dir_out / DatasetLayout::kObjectMask, object_mask);
  image::WriteDepth(dir_out / DatasetLayout::kDepth, depth);
  WriteJsonFile(dir_out / DatasetLayout::kBoxes,
                {{"obj", {(*object_box)[0], (*object_box)[1], (*object_box)[2], (*object_box)[3]}},
                 {"human", {(*human_box)[0], (*human_box)[1], (*human_box)[2], (*human_box)[3]}}});
  nlohmann::json pj = body::ParamsToJson(params_given, given_cam_trans);
  pj["cam_trans"] = {given_cam_trans.x(), given_cam_trans.y(), given_cam_trans.z()};
  pj["focal"] = {given_focal, given_focal};
  pj["princpt"] = {cam.cx, cam.cy};
  WriteJsonFile(dir_out / DatasetLayout::kSmplxParameters, pj);
  mesh::WriteMesh(dir_out / DatasetLayout::kHumanMesh, human_given);
  mesh::WriteMesh(dir_out / DatasetLayout::kObjectMesh, object_given);
  mesh::WriteMesh(dir_out / DatasetLayout::kCoarseObjectMesh, coarse);
  camera::PinholeCamera given_cam = cam;
  given_cam.fx = given_cam.fy = given_focal;
  WriteJsonFile(dir_out / DatasetLayout::kCalibration, {{"K", MatrixJson(given_cam.K())}});
  if (realistic) {
    // The exact truth beside the perturbed inputs (hoi-store import does not read these).
    mesh::WriteMesh(dir_out / DatasetLayout::kSynthTrueHumanMesh, human);
    mesh::WriteMesh(dir_out / DatasetLayout::kSynthTrueObjectMesh, object_gt);
  }
  WriteJsonFile(dir_out / DatasetLayout::kExtrinsic,
                {{"rotation", MatrixJson(Matrix3d::Identity())}, {"translation", {0.0, 0.0, 0.0}}});
  if (opt.contact_noise > 0) {
    // Its own stream (seed, sample index): the scene above is the same for every noise level.
    Rng noise_rng(SplitMix64(opt.seed * 0xD1B54A32D192ED03ULL + static_cast<std::uint64_t>(index) + 0x5EED));
    s.annotated_contact_part_ids = NoisyContactParts(contact_ids, ctx.part_neighbours, opt.contact_noise, noise_rng);
  }
  nlohmann::json annotation = {
      {"contact_parts", contact_parts},
      {"contact_part_ids", contact_ids},
      {"part_map_version", ctx.part_map_version},
      {"hoi", {{"verb", s.verb}, {"object", s.object}}},
      {"interaction", s.interaction},
      {"depth_encoding", {{"metres_per_unit", 0.001}}},
      {"truth",
       {{"max_penetration_m", s.max_penetration_m},
        {"depth_scale", depth_scale},
        {"object_depth_bias_m", object_bias},
        {"perturbation", {{"translation_m", tlen}, {"rotation_deg", s.perturb_rotation_deg}, {"scale", dscale}}}}}};
  if (realistic) {
    annotation["profile"] = "realistic";
    annotation["truth"]["realistic"] = real_truth;
  }
  if (opt.contact_noise > 0) {
    annotation["annotated_contact_part_ids"] = s.annotated_contact_part_ids;
    annotation["contact_noise"] = opt.contact_noise;
  }
  WriteJsonFile(dir_out / DatasetLayout::kSynthAnnotation, annotation);
  return s;
}

}  // namespace

std::vector<int> NoisyContactParts(const std::vector<int>& truth, const std::vector<std::vector<int>>& neighbours,
                                   double noise, Rng& rng) {
  HOI_CHECK(noise >= 0 && noise <= 1, "contact noise must lie in [0, 1] (got {})", noise);
  const std::set<int> true_set(truth.begin(), truth.end());
  std::set<int> out, candidates;
  for (const int p : true_set) {
    if (rng.Uniform() >= noise) out.insert(p);
    if (p >= 0 && p < static_cast<int>(neighbours.size()))
      for (const int q : neighbours[p])
        if (!true_set.count(q)) candidates.insert(q);
  }
  for (const int q : candidates)
    if (rng.Uniform() < noise) out.insert(q);
  bool any_true = false;
  for (const int p : out) any_true = any_true || true_set.count(p) > 0;
  if (!any_true && !true_set.empty()) {
    auto it = true_set.begin();
    std::advance(it, rng.UniformInt(static_cast<int>(true_set.size())));
    out.insert(*it);
  }
  return {out.begin(), out.end()};
}

CameraKind ParseCameraKind(const std::string& text) {
  if (text == "osx") return CameraKind::kOsx;
  if (text == "ordinary") return CameraKind::kOrdinary;
  HOI_THROW("unknown camera kind '{}' (expected osx or ordinary)", text);
}

std::vector<SampleSummary> GenerateDataset(const std::filesystem::path& out_dir, const SynthOptions& options,
                                           const ProgressCallback& progress) {
  HOI_CHECK(options.count >= 0, "hoi-synth: --count must be >= 0, got {}", options.count);
  HOI_CHECK(options.width >= 32 && options.height >= 32, "hoi-synth: image size {}x{} too small", options.width,
            options.height);
  std::filesystem::create_directories(out_dir);
  std::filesystem::path model_path = options.model_path;
  std::string model_ref;
  if (model_path.empty()) {
    model_path = out_dir / DatasetLayout::kModelsFolder / "mannequin.npz";
    body::WriteMannequinModel(model_path);
    model_ref = "models/mannequin.npz";
  } else {
    model_ref = std::filesystem::absolute(model_path).string();
  }
  const body::SmplxModel model = body::SmplxModel::Load(model_path);
  const body::PartMap part_map = body::BuildPartMap(model);
  body::WritePartMap(out_dir / DatasetLayout::kPartMapFile, part_map);

  HOI_CHECK(options.contact_noise >= 0 && options.contact_noise <= 1,
            "hoi-synth: --contact-noise must lie in [0, 1], got {}", options.contact_noise);
  Context ctx{&model, &part_map, part_map.version, &options, out_dir, {}};
  if (options.contact_noise > 0) ctx.part_neighbours = body::PartNeighbours(part_map, model.FaceIndices());
  std::vector<std::optional<SampleSummary>> results(options.count);
  std::mutex progress_mutex;
  size_t done = 0;
  ThreadPool pool(ResolveThreadCount(options.jobs));
  pool.ParallelFor(0, options.count, [&](size_t i) {
    Rng rng(SplitMix64(options.seed * 0x9E3779B97F4A7C15ULL + i + 1));
    for (int attempt = 0; attempt < options.max_attempts && !results[i]; ++attempt) {
      Rng attempt_rng = rng.Fork(static_cast<std::uint64_t>(attempt));
      results[i] = TrySample(ctx, static_cast<int>(i), attempt_rng);
    }
    HOI_CHECK(results[i].has_value(), "hoi-synth: sample {} could not be placed in {} attempts", i,
              options.max_attempts);
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(++done, options.count, results[i]->category + "/" + results[i]->sample_id);
    }
  });

  std::vector<SampleSummary> out;
  nlohmann::json samples = nlohmann::json::array();
  nlohmann::json store_samples = nlohmann::json::array();
  auto pose_json = [](const Sim3& t, int order) {
    nlohmann::json r = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) r.push_back({t.rotation(i, 0), t.rotation(i, 1), t.rotation(i, 2)});
    return nlohmann::json{{"R", r},
                          {"t", {t.translation.x(), t.translation.y(), t.translation.z()}},
                          {"s", t.scale},
                          {"order", order},
                          {"author", {{"annotator", "hoi-synth"}}}};
  };
  for (auto& r : results) {
    out.push_back(*r);
    nlohmann::json contacts = {{{"parts", r->contact_part_ids},
                                {"part_map_version", part_map.version},
                                {"author", {{"annotator", "hoi-synth"}}}}};
    if (options.contact_noise > 0)
      contacts.push_back({{"parts", r->annotated_contact_part_ids},
                          {"part_map_version", part_map.version},
                          {"author", {{"annotator", "hoi-synth-noisy"}}}});
    store_samples.push_back({{"name", r->category + "/" + r->sample_id},
                             {"canonical_mesh", DatasetLayout::kCoarseObjectMesh},
                             {"poses",
                              {{"coarse", {pose_json(Sim3::Identity(), 1)}},
                               {"ground_truth", {pose_json(r->ground_truth_from_coarse, 2)}}}},
                             {"contacts", contacts},
                             {"triplets", {{{"verb", r->verb}, {"object", r->object}, {"annotator", "hoi-synth"}}}}});
    samples.push_back({{"name", r->category + "/" + r->sample_id},
                       {"interaction", r->interaction},
                       {"hoi", {{"verb", r->verb}, {"object", r->object}}},
                       {"contact_parts", r->contact_parts},
                       {"human_distance_m", r->human_distance_m},
                       {"focal_px", r->focal_px},
                       {"given_focal_px", r->given_focal_px},
                       {"perturbation",
                        {{"translation_m", r->perturb_translation_m},
                         {"rotation_deg", r->perturb_rotation_deg},
                         {"scale", r->perturb_scale}}}});
  }
  nlohmann::json synth_manifest = {{"format", "hoikit-synth/1"},
                                   {"generator_version", Version()},
                                   {"seed", options.seed},
                                   {"count", options.count},
                                   {"camera", options.camera == CameraKind::kOsx ? "osx" : "ordinary"},
                                   {"image_size", {options.width, options.height}},
                                   {"model", model_ref},
                                   {"part_map_version", part_map.version},
                                   {"profile", ProfileName(options.profile)},
                                   {"samples", samples}};
  if (options.profile == Profile::kRealistic) synth_manifest["realistic"] = options.realistic.ToJson();
  if (options.contact_noise > 0) synth_manifest["contact_noise"] = options.contact_noise;
  WriteJsonFile(out_dir / DatasetLayout::kSynthManifest, synth_manifest);
  WriteJsonFile(out_dir / DatasetLayout::kManifest, {{"format", DatasetLayout::kManifestFormat},
                                                     {"generator", "hoi-synth " + Version()},
                                                     {"samples", store_samples}});
  return out;
}

}  // namespace hoi::synth
