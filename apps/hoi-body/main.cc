// hoi-body: SMPL-X tools without a display.
//   hoi-body forward    --model M.npz --params P.json [--pca N] [--flat-hand-mean] [--camera-frame]
//                       --out mesh.ply|obj [--joints joints.json]
//   hoi-body partmap    --model M.npz --out parts.json
//   hoi-body mannequin  --out m.npz [--height 1.72] [--betas 10]
//   hoi-body backfacing --mesh h_mesh.obj --params P.json --out flags.npy
// Where a model is needed, --model, --smplx-model or $HOI_SMPLX_MODEL give its path.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "hoi/body/mannequin.h"
#include "hoi/body/part_map.h"
#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/log.h"
#include "hoi/core/npz.h"
#include "hoi/core/version.h"
#include "hoi/mesh/triangle_mesh.h"

namespace fs = std::filesystem;
using namespace hoi;

namespace {

std::string ModelFlag(const std::string& model, const std::string& smplx_model) {
  return model.empty() ? smplx_model : model;
}

int RunForward(const std::string& model_path, const std::string& params_path, int pca, bool flat_hand_mean,
               bool camera_frame, const std::string& out_path, const std::string& joints_path) {
  const body::SmplxModel model = body::SmplxModel::Load(model_path);
  const nlohmann::json j = ReadJsonFile(params_path);
  body::SmplxParams params = body::ParamsFromJson(j, params_path);
  if (camera_frame) params.transl += body::CamTranslation(j, params_path);
  body::ForwardOptions opt;
  opt.use_pca = pca > 0;
  opt.flat_hand_mean = flat_hand_mean;
  if (opt.use_pca) {
    HOI_CHECK(params.lhand_pose.size() == pca && params.rhand_pose.size() == pca,
              "{}: --pca {} but the hand poses hold {} and {} values", params_path, pca, params.lhand_pose.size(),
              params.rhand_pose.size());
  }
  const body::SmplxOutput out = model.Forward(params, opt);
  mesh::TriangleMesh m;
  m.vertices = out.vertices;
  m.faces = model.FaceIndices();
  mesh::WriteMesh(out_path, m);
  if (!joints_path.empty()) {
    nlohmann::json jj;
    jj["frame"] = camera_frame ? "camera" : "body";
    jj["units"] = "metres";
    jj["names"] = body::JointNames();
    nlohmann::json rows = nlohmann::json::array();
    for (int i = 0; i < out.joints.rows(); ++i) rows.push_back({out.joints(i, 0), out.joints(i, 1), out.joints(i, 2)});
    jj["joints"] = rows;
    nlohmann::json lm = nlohmann::json::array();
    for (int i = 0; i < out.landmarks.rows(); ++i)
      lm.push_back({out.landmarks(i, 0), out.landmarks(i, 1), out.landmarks(i, 2)});
    jj["landmarks"] = lm;
    WriteJsonFile(joints_path, jj);
  }
  spdlog::info("{}: {} vertices, {} faces", out_path, m.NumVertices(), m.NumFaces());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hoi-body: SMPL-X forward pass, body-part maps, the mannequin model and back-facing flags"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off");

  std::string model, smplx_model, params, out, joints, mesh_path;
  int pca = 0;
  bool flat = false, camera_frame = false;
  double height = 1.72;
  int betas = 10;

  auto* fwd =
      app.add_subcommand("forward", "Pose the model with a parameter file (dataset key layout) and write the mesh");
  fwd->add_option("--model", model, "SMPL-X .npz (else --smplx-model or $HOI_SMPLX_MODEL)");
  fwd->add_option("--smplx-model", smplx_model, "SMPL-X .npz");
  fwd->add_option("--params", params, "smplx_parameters.json (values may be list-wrapped; transl allowed)")->required();
  fwd->add_option("--pca", pca, "hands are given as this many PCA coefficients (0: full axis-angle)")
      ->check(CLI::Range(0, 45));
  fwd->add_flag("--flat-hand-mean", flat, "do not add the hand mean pose");
  fwd->add_flag("--camera-frame", camera_frame, "add the file's cam_trans (camera frame instead of the body frame)");
  fwd->add_option("--out", out, "output mesh (.ply or .obj), metres")->required();
  fwd->add_option("--joints", joints, "also write the 55 joints and landmarks as JSON");

  auto* pm = app.add_subcommand("partmap", "Derive the 34-part vertex map of a model and write it as JSON");
  pm->add_option("--model", model, "SMPL-X .npz (else --smplx-model or $HOI_SMPLX_MODEL)");
  pm->add_option("--smplx-model", smplx_model, "SMPL-X .npz");
  pm->add_option("--out", out, "parts.json")->required();

  auto* mq = app.add_subcommand("mannequin", "Write the procedural mannequin model in the SMPL-X .npz format");
  mq->add_option("--out", out, "output .npz")->required();
  mq->add_option("--height", height, "height in metres")->check(CLI::Range(0.5, 2.5));
  mq->add_option("--betas", betas, "shape columns with content (0-10)")->check(CLI::Range(0, 10));

  auto* bf = app.add_subcommand("backfacing", "Flag the vertices of a posed body mesh that face away from the camera");
  bf->add_option("--mesh", mesh_path, "h_mesh.obj (body frame)")->required();
  bf->add_option("--params", params, "smplx_parameters.json (its cam_trans places the camera)")->required();
  bf->add_option("--out", out, "bool .npy of shape (#V,), true = facing away")->required();

  app.set_version_flag("--version", hoi::VersionText("hoi-body"));
  CLI11_PARSE(app, argc, argv);
  InitLogging(log_level);
  try {
    if (*fwd) {
      return RunForward(body::ResolveModelPath(ModelFlag(model, smplx_model)).string(), params, pca, flat, camera_frame,
                        out, joints);
    }
    if (*pm) {
      const body::SmplxModel m = body::SmplxModel::Load(body::ResolveModelPath(ModelFlag(model, smplx_model)));
      const body::PartMap map = body::BuildPartMap(m);
      body::WritePartMap(out, map);
      spdlog::info("{}: {} vertices in {} parts", out, m.NumVertices(), body::kNumParts);
      return 0;
    }
    if (*mq) {
      body::MannequinOptions opt;
      opt.height_m = height;
      opt.num_betas = betas;
      body::WriteMannequinModel(out, opt);
      spdlog::info("{}: mannequin written", out);
      return 0;
    }
    if (*bf) {
      const mesh::TriangleMesh m = mesh::ReadMesh(mesh_path);
      const Eigen::Vector3d cam_trans = body::CamTranslation(ReadJsonFile(params), params);
      // The camera frame is the body frame + cam_trans, so the camera centre is -cam_trans.
      const std::vector<bool> back = body::BackFacingVertices(m, -cam_trans);
      WriteNpy(out, NpyArray::FromBools({static_cast<std::int64_t>(back.size())}, back));
      spdlog::info("{}: {} of {} vertices face away", out, std::count(back.begin(), back.end(), true), back.size());
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "hoi-body: error: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
