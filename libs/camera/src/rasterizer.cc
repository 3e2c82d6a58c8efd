#include "hoi/camera/rasterizer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

#include "hoi/core/error.h"
#include "hoi/core/thread_pool.h"

namespace hoi::camera {

namespace {

constexpr int kTileSize = 32;  // pixels per tile side

// Screen-space vertex of a (possibly clipped) triangle.
struct ScreenVertex {
  double u = 0, v = 0;  // pixel coordinates
  double inv_z = 0;     // 1 / camera z
};

// One edge function, evaluated as sign · Ecanon(p) where Ecanon uses the lexicographically
// smaller endpoint as origin. Both triangles sharing the edge compute the identical Ecanon
// (same operands, same order), so their inside tests agree exactly.
struct Edge {
  double ax = 0, ay = 0;  // canonical origin
  double dx = 0, dy = 0;  // canonical direction
  double sign = 1;        // ±1: makes the value positive inside the triangle
  bool owned = false;     // top-left rule: centres exactly on the edge belong to this triangle

  double RowTerm(double py) const { return dx * (py - ay); }
  double Eval(double row_term, double px) const { return sign * (row_term - dy * (px - ax)); }
  bool Inside(double w) const { return w > 0 || (w == 0 && owned); }
};

struct Triangle {
  std::array<Edge, 3> edge;  // edge[i] is opposite vertex i
  std::array<double, 3> inv_z;
  int mesh, face;
  int clip = -1;  // index into the chunk's clip_bary, or -1 when not clipped
};

// Barycentrics (of the original face) at the three vertices of a clipped sub-triangle.
using ClipBary = Eigen::Matrix3d;  // row i = original barycentrics of sub-vertex i

bool LexLess(const ScreenVertex& a, const ScreenVertex& b) { return a.u < b.u || (a.u == b.u && a.v < b.v); }

// Edge from a to b in the triangle's winding; `orient` = sign of the triangle's signed area.
Edge MakeEdge(const ScreenVertex& a, const ScreenVertex& b, double orient) {
  Edge e;
  const bool swap = LexLess(b, a);
  const ScreenVertex& o = swap ? b : a;
  const ScreenVertex& t = swap ? a : b;
  e.ax = o.u;
  e.ay = o.v;
  e.dx = t.u - o.u;
  e.dy = t.v - o.v;
  e.sign = (swap ? -1.0 : 1.0) * orient;
  // Direction in winding order (exactly ±(dx, dy)); with w = orient·E, ∂w/∂u = −orient·dy_w
  // and ∂w/∂v = orient·dx_w. Left edge: interior towards +u; top edge: horizontal, interior +v.
  const double dxw = b.u - a.u, dyw = b.v - a.v;
  e.owned = (orient * dyw < 0) || (dyw == 0 && orient * dxw > 0);
  return e;
}

struct MeshCam {
  geometry::Points x;           // camera-frame vertices
  std::vector<ScreenVertex> s;  // projections (valid where z > near)
};

// Bin entries: face − first_face for whole faces (rebuilt from the projected vertices in the
// tile pass, which keeps the working set small), or kClipped | index into `clipped`.
constexpr std::uint32_t kClipped = 0x80000000u;

struct BinEntry {
  std::uint32_t item;
  std::int32_t x0, x1, y0, y1;  // inclusive pixel bounding box in the image
};

struct Chunk {
  int mesh = 0, first_face = 0;
  std::vector<Triangle> clipped;            // sub-triangles of faces cut by the near plane
  std::vector<ClipBary> clip_bary;          // per clipped sub-triangle
  std::vector<std::vector<BinEntry>> bins;  // per tile, in face order
};

struct Setup {
  int width, height, tiles_x, tiles_y;
  double fx, fy, cx, cy;
};

ScreenVertex ProjectCam(const Setup& st, const Eigen::Vector3d& x) {
  ScreenVertex s;
  s.inv_z = 1.0 / x.z();
  s.u = st.fx * x.x() * s.inv_z + st.cx;
  s.v = st.fy * x.y() * s.inv_z + st.cy;
  return s;
}

// floor / ceil of a value already clamped to [0, 2^31) (no libm call on baseline x86-64).
int FloorNonNeg(double v) { return static_cast<int>(v); }
int CeilNonNeg(double v) {
  const int i = static_cast<int>(v);
  return static_cast<double>(i) < v ? i + 1 : i;
}

// Inclusive bounding box of the pixel centres a triangle may cover, clipped to the image;
// false when it holds no pixel centre or the triangle has zero (or non-finite) area.
bool Bounds(const Setup& st, const std::array<ScreenVertex, 3>& s, int* x0, int* x1, int* y0, int* y1) {
  const double umin = std::min(s[0].u, std::min(s[1].u, s[2].u));
  const double umax = std::max(s[0].u, std::max(s[1].u, s[2].u));
  const double vmin = std::min(s[0].v, std::min(s[1].v, s[2].v));
  const double vmax = std::max(s[0].v, std::max(s[1].v, s[2].v));
  if (!(umax >= 0 && vmax >= 0 && umin <= st.width - 1 && vmin <= st.height - 1)) return false;
  *x0 = CeilNonNeg(std::max(umin, 0.0));
  *x1 = FloorNonNeg(std::min(umax, st.width - 1.0));
  *y0 = CeilNonNeg(std::max(vmin, 0.0));
  *y1 = FloorNonNeg(std::min(vmax, st.height - 1.0));
  if (*x0 > *x1 || *y0 > *y1) return false;
  const double area = (s[1].u - s[0].u) * (s[2].v - s[0].v) - (s[1].v - s[0].v) * (s[2].u - s[0].u);
  return area != 0 && std::isfinite(area);
}

// Edge functions and 1/z of a triangle that passed Bounds().
void BuildEdges(const std::array<ScreenVertex, 3>& s, Triangle* t) {
  const double area = (s[1].u - s[0].u) * (s[2].v - s[0].v) - (s[1].v - s[0].v) * (s[2].u - s[0].u);
  const double orient = area > 0 ? 1.0 : -1.0;
  t->edge[0] = MakeEdge(s[1], s[2], orient);
  t->edge[1] = MakeEdge(s[2], s[0], orient);
  t->edge[2] = MakeEdge(s[0], s[1], orient);
  t->inv_z = {s[0].inv_z, s[1].inv_z, s[2].inv_z};
}

void Bin(const Setup& st, Chunk* chunk, const BinEntry& e) {
  for (int ty = e.y0 / kTileSize; ty <= e.y1 / kTileSize; ++ty) {
    for (int tx = e.x0 / kTileSize; tx <= e.x1 / kTileSize; ++tx) {
      chunk->bins[static_cast<std::size_t>(ty) * st.tiles_x + tx].push_back(e);
    }
  }
}

// Sets up face (mesh m, face f): culling, near-plane clipping, projection, binning.
void SetupFace(const Setup& st, const RasterOptions& options, const MeshCam& mc, const Eigen::Vector3i& idx, int m,
               int f, Chunk* chunk) {
  const Eigen::Vector3d p0 = mc.x.row(idx[0]).transpose(), p1 = mc.x.row(idx[1]).transpose(),
                        p2 = mc.x.row(idx[2]).transpose();
  if (options.cull_backfaces) {
    const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
    if (n.dot(p0) >= 0) return;  // camera at the origin of the camera frame
  }
  const bool in0 = p0.z() > kNearPlaneZ, in1 = p1.z() > kNearPlaneZ, in2 = p2.z() > kNearPlaneZ;
  Triangle t;
  t.mesh = m;
  t.face = f;
  if (in0 && in1 && in2) {
    BinEntry e;
    if (Bounds(st, {mc.s[idx[0]], mc.s[idx[1]], mc.s[idx[2]]}, &e.x0, &e.x1, &e.y0, &e.y1)) {
      e.item = static_cast<std::uint32_t>(f - chunk->first_face);
      Bin(st, chunk, e);
    }
    return;
  }
  if (!in0 && !in1 && !in2) return;
  // Sutherland–Hodgman against z > near, carrying the original barycentrics.
  const std::array<Eigen::Vector3d, 3> p = {p0, p1, p2};
  const std::array<bool, 3> in = {in0, in1, in2};
  std::array<Eigen::Vector3d, 4> q;
  std::array<Eigen::Vector3d, 4> qb;
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const Eigen::Vector3d bi = Eigen::Vector3d::Unit(i), bj = Eigen::Vector3d::Unit(j);
    if (in[i]) {
      q[n] = p[i];
      qb[n++] = bi;
    }
    if (in[i] != in[j]) {
      const double a = (kNearPlaneZ - p[i].z()) / (p[j].z() - p[i].z());
      q[n] = p[i] + a * (p[j] - p[i]);
      q[n].z() = kNearPlaneZ;
      qb[n++] = bi + a * (bj - bi);
    }
  }
  std::array<ScreenVertex, 4> s;
  for (int i = 0; i < n; ++i) s[i] = ProjectCam(st, q[i]);
  for (int k = 1; k + 1 < n; ++k) {
    BinEntry e;
    if (Bounds(st, {s[0], s[k], s[k + 1]}, &e.x0, &e.x1, &e.y0, &e.y1)) {
      BuildEdges({s[0], s[k], s[k + 1]}, &t);
      ClipBary cb;
      cb.row(0) = qb[0].transpose();
      cb.row(1) = qb[k].transpose();
      cb.row(2) = qb[k + 1].transpose();
      t.clip = static_cast<int>(chunk->clip_bary.size());
      chunk->clip_bary.push_back(cb);
      chunk->clipped.push_back(t);
      e.item = kClipped | static_cast<std::uint32_t>(chunk->clipped.size() - 1);
      Bin(st, chunk, e);
    }
  }
}

// Rasterizes the triangles binned to tile (tx, ty) into the output buffers.
void RasterTile(const Setup& st, const std::vector<const mesh::TriangleMesh*>& meshes, const std::vector<MeshCam>& cams,
                const std::vector<Chunk>& chunks, int tx, int ty, MultiRasterBuffers* out) {
  const int bx0 = tx * kTileSize, by0 = ty * kTileSize;
  const int bx1 = std::min(bx0 + kTileSize, st.width) - 1, by1 = std::min(by0 + kTileSize, st.height) - 1;
  const int tw = bx1 - bx0 + 1;
  constexpr int kPixels = kTileSize * kTileSize;
  std::array<double, kPixels> zbuf;
  std::array<int, kPixels> face_of;
  std::array<int, kPixels> mesh_of;
  std::array<std::array<double, 3>, kPixels> bary_of;
  std::array<const ClipBary*, kPixels> clip_of;
  zbuf.fill(std::numeric_limits<double>::infinity());
  face_of.fill(-1);
  const bool with_bary = !out->barycentric.empty();
  const std::size_t tile = static_cast<std::size_t>(ty) * st.tiles_x + tx;
  Triangle rebuilt;
  for (const Chunk& chunk : chunks) {
    const auto& bin = chunk.bins[tile];
    if (bin.empty()) continue;
    const MeshCam& mc = cams[chunk.mesh];
    const mesh::Faces& faces = meshes[chunk.mesh]->faces;
    for (const BinEntry& entry : bin) {
      const std::uint32_t item = entry.item;
      const Triangle* tp;
      if (item & kClipped) {
        tp = &chunk.clipped[item & ~kClipped];
      } else {
        const int f = chunk.first_face + static_cast<int>(item);
        BuildEdges({mc.s[faces(f, 0)], mc.s[faces(f, 1)], mc.s[faces(f, 2)]}, &rebuilt);
        rebuilt.mesh = chunk.mesh;
        rebuilt.face = f;
        rebuilt.clip = -1;
        tp = &rebuilt;
      }
      const Triangle& t = *tp;
      const ClipBary* clip = t.clip >= 0 ? &chunk.clip_bary[t.clip] : nullptr;
      const int x0 = std::max(entry.x0, bx0), x1 = std::min(entry.x1, bx1);
      const int y0 = std::max(entry.y0, by0), y1 = std::min(entry.y1, by1);
      for (int y = y0; y <= y1; ++y) {
        const double py = y;
        const double r0 = t.edge[0].RowTerm(py), r1 = t.edge[1].RowTerm(py), r2 = t.edge[2].RowTerm(py);
        for (int x = x0; x <= x1; ++x) {
          const double px = x;
          const double w0 = t.edge[0].Eval(r0, px);
          if (!t.edge[0].Inside(w0)) continue;
          const double w1 = t.edge[1].Eval(r1, px);
          if (!t.edge[1].Inside(w1)) continue;
          const double w2 = t.edge[2].Eval(r2, px);
          if (!t.edge[2].Inside(w2)) continue;
          const double sum = w0 + w1 + w2;
          if (!(sum > 0)) continue;
          // Screen-space weights λ_i = w_i / Σw; 1/z is linear in them.
          const double a0 = w0 * t.inv_z[0], a1 = w1 * t.inv_z[1], a2 = w2 * t.inv_z[2];
          const double inv_z_sum = a0 + a1 + a2;  // = Σw / z
          const double z = sum / inv_z_sum;
          const std::size_t k = static_cast<std::size_t>(y - by0) * tw + (x - bx0);
          if (z < zbuf[k]) {
            zbuf[k] = z;
            face_of[k] = t.face;
            mesh_of[k] = t.mesh;
            // Perspective-correct barycentrics: b_i = λ_i·z / z_i = a_i / Σa.
            bary_of[k] = {a0 / inv_z_sum, a1 / inv_z_sum, a2 / inv_z_sum};
            clip_of[k] = clip;
          }
        }
      }
    }
  }
  // Every pixel of the tile is written (empty ones with the empty values), so the output
  // buffers need no separate initialisation pass.
  const bool with_mesh = !out->mesh_id.empty();
  for (int y = by0; y <= by1; ++y) {
    float* depth = out->depth.ptr<float>(y);
    int* face = out->face_id.ptr<int>(y);
    int* mesh = with_mesh ? out->mesh_id.ptr<int>(y) : nullptr;
    std::uint8_t* sil = out->silhouette.ptr<std::uint8_t>(y);
    cv::Vec3f* bary = with_bary ? out->barycentric.ptr<cv::Vec3f>(y) : nullptr;
    for (int x = bx0; x <= bx1; ++x) {
      const std::size_t k = static_cast<std::size_t>(y - by0) * tw + (x - bx0);
      if (face_of[k] < 0) {
        depth[x] = 0.0f;
        face[x] = -1;
        if (with_mesh) mesh[x] = -1;
        sil[x] = 0;
        if (with_bary) bary[x] = cv::Vec3f(0, 0, 0);
        continue;
      }
      depth[x] = static_cast<float>(zbuf[k]);
      face[x] = face_of[k];
      if (with_mesh) mesh[x] = mesh_of[k];
      sil[x] = 255;
      if (with_bary) {
        Eigen::Vector3d b(bary_of[k][0], bary_of[k][1], bary_of[k][2]);
        if (clip_of[k] != nullptr) b = clip_of[k]->transpose() * b;
        bary[x] = cv::Vec3f(static_cast<float>(b[0]), static_cast<float>(b[1]), static_cast<float>(b[2]));
      }
    }
  }
}

void CheckMesh(const mesh::TriangleMesh& m, int index) {
  const int nv = m.NumVertices();
  for (int f = 0; f < m.NumFaces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int v = m.faces(f, c);
      HOI_CHECK(v >= 0 && v < nv, "Rasterize: mesh {} face {} indexes vertex {} (mesh has {} vertices)", index, f, v,
                nv);
    }
  }
  HOI_CHECK(m.vertices.allFinite(), "Rasterize: mesh {} has non-finite vertex coordinates", index);
}

MultiRasterBuffers RasterizeImpl(const PinholeCamera& camera, const std::vector<const mesh::TriangleMesh*>& meshes,
                                 const RasterOptions& options, bool with_mesh_id) {
  camera.Validate("Rasterize");
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    HOI_CHECK(meshes[m] != nullptr, "Rasterize: mesh {} is null", m);
    CheckMesh(*meshes[m], static_cast<int>(m));
  }
  Setup st;
  st.width = camera.width;
  st.height = camera.height;
  st.tiles_x = (st.width + kTileSize - 1) / kTileSize;
  st.tiles_y = (st.height + kTileSize - 1) / kTileSize;
  st.fx = camera.fx;
  st.fy = camera.fy;
  st.cx = camera.cx;
  st.cy = camera.cy;
  const int num_tiles = st.tiles_x * st.tiles_y;

  MultiRasterBuffers out;
  // Uninitialised: RasterTile writes every pixel of every tile.
  out.depth = cv::Mat(st.height, st.width, CV_32FC1);
  out.face_id = cv::Mat(st.height, st.width, CV_32SC1);
  if (with_mesh_id) out.mesh_id = cv::Mat(st.height, st.width, CV_32SC1);
  out.silhouette = cv::Mat(st.height, st.width, CV_8UC1);
  if (options.compute_barycentric) out.barycentric = cv::Mat(st.height, st.width, CV_32FC3);

  std::optional<ThreadPool> owned;
  ThreadPool* const pool = PoolForThreads(options.num_threads, owned);
  const auto parallel_for = [&](std::size_t n, const std::function<void(std::size_t)>& body) {
    if (pool) {
      pool->ParallelFor(0, n, body);
    } else {
      for (std::size_t i = 0; i < n; ++i) body(i);
    }
  };

  // 1. Vertices to the camera frame and the image plane.
  std::vector<MeshCam> cams(meshes.size());
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    cams[m].x = camera.ToCamera(meshes[m]->vertices);
    cams[m].s.resize(cams[m].x.rows());
  }
  constexpr std::size_t kVertexBlock = 8192;
  std::vector<std::pair<int, Eigen::Index>> vblocks;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    for (Eigen::Index b = 0; b < cams[m].x.rows(); b += kVertexBlock) vblocks.emplace_back(m, b);
  }
  parallel_for(vblocks.size(), [&](std::size_t i) {
    MeshCam& mc = cams[vblocks[i].first];
    const Eigen::Index end = std::min<Eigen::Index>(vblocks[i].second + kVertexBlock, mc.x.rows());
    for (Eigen::Index v = vblocks[i].second; v < end; ++v) {
      const Eigen::Vector3d x = mc.x.row(v).transpose();
      if (x.z() > kNearPlaneZ) mc.s[v] = ProjectCam(st, x);
    }
  });

  // 2. Triangle setup and binning in contiguous chunks of the (mesh, face) order.
  std::vector<std::pair<int, int>> face_ranges;  // (mesh, first face) per chunk
  constexpr int kFaceChunk = 4096;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    for (int f = 0; f < meshes[m]->NumFaces(); f += kFaceChunk) face_ranges.emplace_back(m, f);
  }
  std::vector<Chunk> chunks(face_ranges.size());
  parallel_for(chunks.size(), [&](std::size_t c) {
    const int m = face_ranges[c].first;
    const mesh::TriangleMesh& mesh = *meshes[m];
    Chunk& chunk = chunks[c];
    chunk.mesh = m;
    chunk.first_face = face_ranges[c].second;
    chunk.bins.resize(num_tiles);
    const int end = std::min(face_ranges[c].second + kFaceChunk, mesh.NumFaces());
    for (int f = face_ranges[c].second; f < end; ++f) {
      SetupFace(st, options, cams[m], mesh.faces.row(f).transpose(), m, f, &chunk);
    }
  });

  // 3. Tiles in parallel; each owns (and writes all of) its pixels.
  parallel_for(static_cast<std::size_t>(num_tiles), [&](std::size_t i) {
    RasterTile(st, meshes, cams, chunks, static_cast<int>(i) % st.tiles_x, static_cast<int>(i) / st.tiles_x, &out);
  });
  return out;
}

}  // namespace

MultiRasterBuffers RasterizeMany(const PinholeCamera& camera, const std::vector<const mesh::TriangleMesh*>& meshes,
                                 const RasterOptions& options) {
  return RasterizeImpl(camera, meshes, options, /*with_mesh_id=*/true);
}

RasterBuffers Rasterize(const PinholeCamera& camera, const mesh::TriangleMesh& mesh_in_world,
                        const RasterOptions& options) {
  MultiRasterBuffers many = RasterizeImpl(camera, {&mesh_in_world}, options, /*with_mesh_id=*/false);
  return static_cast<RasterBuffers>(many);
}

cv::Mat RenderShaded(const PinholeCamera& camera, const std::vector<const mesh::TriangleMesh*>& meshes,
                     const cv::Mat& background, const std::vector<cv::Vec3b>& default_rgb, double opacity) {
  HOI_CHECK(std::isfinite(opacity) && opacity >= 0 && opacity <= 1, "RenderShaded: opacity must be in [0, 1] (got {})",
            opacity);
  cv::Mat image;
  if (background.empty()) {
    image = cv::Mat(camera.height, camera.width, CV_8UC3, cv::Scalar(0, 0, 0));
  } else {
    HOI_CHECK(background.type() == CV_8UC3, "RenderShaded: background must be RGB CV_8UC3 (type {})",
              background.type());
    HOI_CHECK(background.cols == camera.width && background.rows == camera.height,
              "RenderShaded: background size {}x{} does not match the camera {}x{}", background.cols, background.rows,
              camera.width, camera.height);
    image = background.clone();
  }
  const MultiRasterBuffers rb = RasterizeMany(camera, meshes);
  // Unit face normals in the camera frame, computed once per mesh.
  std::vector<geometry::Points> normals(meshes.size());
  std::vector<geometry::Points> xcam(meshes.size());
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    xcam[m] = camera.ToCamera(meshes[m]->vertices);
    const auto& faces = meshes[m]->faces;
    normals[m].resize(faces.rows(), 3);
    for (Eigen::Index f = 0; f < faces.rows(); ++f) {
      const Eigen::Vector3d a = xcam[m].row(faces(f, 0)).transpose();
      const Eigen::Vector3d b = xcam[m].row(faces(f, 1)).transpose();
      const Eigen::Vector3d c = xcam[m].row(faces(f, 2)).transpose();
      const Eigen::Vector3d n = (b - a).cross(c - a);
      const double len = n.norm();
      normals[m].row(f) = (len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero()).transpose();
    }
  }
  const auto shade_row = [&](std::size_t row) {
    const int y = static_cast<int>(row);
    const int* mesh_id = rb.mesh_id.ptr<int>(y);
    const int* face_id = rb.face_id.ptr<int>(y);
    const float* depth = rb.depth.ptr<float>(y);
    const cv::Vec3f* bary = rb.barycentric.ptr<cv::Vec3f>(y);
    cv::Vec3b* px = image.ptr<cv::Vec3b>(y);
    for (int x = 0; x < camera.width; ++x) {
      const int m = mesh_id[x];
      if (m < 0) continue;
      const int f = face_id[x];
      const mesh::TriangleMesh& mesh = *meshes[m];
      Eigen::Vector3d rgb;
      if (mesh.HasColors()) {
        rgb.setZero();
        for (int c = 0; c < 3; ++c) {
          rgb += static_cast<double>(bary[x][c]) * mesh.colors.row(mesh.faces(f, c)).transpose().cast<double>();
        }
        rgb = 255.0 * rgb.cwiseMax(0.0).cwiseMin(1.0);
      } else if (static_cast<std::size_t>(m) < default_rgb.size()) {
        rgb = Eigen::Vector3d(default_rgb[m][0], default_rgb[m][1], default_rgb[m][2]);
      } else {
        rgb = Eigen::Vector3d(200, 200, 200);
      }
      // Headlight: from the surface point towards the camera (origin of the camera frame).
      const Eigen::Vector3d ray((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0);
      const Eigen::Vector3d l = -(ray * static_cast<double>(depth[x])).normalized();
      const double lambert = std::abs(normals[m].row(f).dot(l.transpose()));
      const double intensity = kShadeAmbient + (1.0 - kShadeAmbient) * lambert;
      for (int c = 0; c < 3; ++c) {
        const double v = opacity * rgb[c] * intensity + (1.0 - opacity) * px[x][c];
        px[x][c] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
    }
  };
  DefaultThreadPool().ParallelFor(0, static_cast<std::size_t>(camera.height), shade_row);
  return image;
}

void DrawWireframe(cv::Mat& image, const PinholeCamera& camera, const mesh::TriangleMesh& mesh_in_world,
                   const cv::Vec3b& rgb, int thickness) {
  HOI_CHECK(image.type() == CV_8UC3, "DrawWireframe: image must be RGB CV_8UC3 (type {})", image.type());
  HOI_CHECK(image.cols == camera.width && image.rows == camera.height,
            "DrawWireframe: image size {}x{} does not match the camera {}x{}", image.cols, image.rows, camera.width,
            camera.height);
  HOI_CHECK(thickness >= 1, "DrawWireframe: thickness must be >= 1 (got {})", thickness);
  const RasterBuffers rb = Rasterize(camera, mesh_in_world);
  const geometry::Points x = camera.ToCamera(mesh_in_world.vertices);
  const int lo = -(thickness - 1) / 2, hi = thickness / 2;
  const auto plot = [&](int u, int v) {
    for (int dy = lo; dy <= hi; ++dy) {
      for (int dx = lo; dx <= hi; ++dx) {
        const int uu = u + dx, vv = v + dy;
        if (uu >= 0 && vv >= 0 && uu < image.cols && vv < image.rows) image.at<cv::Vec3b>(vv, uu) = rgb;
      }
    }
  };
  const auto project = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector2d(camera.fx * p.x() / p.z() + camera.cx, camera.fy * p.y() / p.z() + camera.cy);
  };
  for (int f = 0; f < mesh_in_world.NumFaces(); ++f) {
    const std::array<Eigen::Vector3d, 3> p = {x.row(mesh_in_world.faces(f, 0)).transpose(),
                                              x.row(mesh_in_world.faces(f, 1)).transpose(),
                                              x.row(mesh_in_world.faces(f, 2)).transpose()};
    if (p[0].z() <= kNearPlaneZ || p[1].z() <= kNearPlaneZ || p[2].z() <= kNearPlaneZ) continue;
    const std::array<Eigen::Vector2d, 3> s = {project(p[0]), project(p[1]), project(p[2])};
    // Face plane: 1/z affine in screen space, 1/z = Σ λ_i(u, v) / z_i (λ extended outside).
    const double area = (s[1] - s[0]).x() * (s[2] - s[0]).y() - (s[1] - s[0]).y() * (s[2] - s[0]).x();
    if (area == 0 || !std::isfinite(area)) continue;
    const auto plane_z = [&](double u, double v) {
      const Eigen::Vector2d q(u, v);
      const auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        return a.x() * b.y() - a.y() * b.x();
      };
      const double l0 = cross(s[2] - s[1], q - s[1]) / area;
      const double l1 = cross(s[0] - s[2], q - s[2]) / area;
      const double l2 = 1.0 - l0 - l1;
      const double inv_z = l0 / p[0].z() + l1 / p[1].z() + l2 / p[2].z();
      return inv_z > 0 ? 1.0 / inv_z : std::numeric_limits<double>::infinity();
    };
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector2d a = s[e], b = s[(e + 1) % 3];
      const double len = (b - a).lpNorm<Eigen::Infinity>();
      if (!std::isfinite(len)) continue;
      // Skip edges entirely outside the image.
      if (std::max(a.x(), b.x()) < -0.5 - thickness || std::min(a.x(), b.x()) > image.cols - 0.5 + thickness ||
          std::max(a.y(), b.y()) < -0.5 - thickness || std::min(a.y(), b.y()) > image.rows - 0.5 + thickness) {
        continue;
      }
      const int steps = std::max(1, static_cast<int>(std::ceil(2.0 * len)));
      for (int i = 0; i <= steps; ++i) {
        const Eigen::Vector2d q = a + (b - a) * (static_cast<double>(i) / steps);
        const long u = std::lround(q.x()), v = std::lround(q.y());
        if (u < 0 || v < 0 || u >= image.cols || v >= image.rows) continue;
        const int iu = static_cast<int>(u), iv = static_cast<int>(v);
        const int shown = rb.face_id.at<int>(iv, iu);
        bool visible = shown < 0 || shown == f;
        if (!visible) {
          const double zbuf = rb.depth.at<float>(iv, iu);
          visible = plane_z(iu, iv) <= zbuf * (1.0 + 1e-5);
        }
        if (visible) plot(iu, iv);
      }
    }
  }
}

}  // namespace hoi::camera
