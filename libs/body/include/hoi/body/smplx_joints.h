#pragma once
// SMPL-X's body joints by index (the order of the model's J_regressor rows and of kintree_table;
// body_pose holds joints 1–21, jaw and eyes follow). One list for the part map's rules and
// hoi-synth's poses.

namespace hoi::body::smplx_joint {

enum Index : int {
  kPelvis = 0,
  kLHip = 1,
  kRHip = 2,
  kSpine1 = 3,
  kLKnee = 4,
  kRKnee = 5,
  kSpine2 = 6,
  kLAnkle = 7,
  kRAnkle = 8,
  kSpine3 = 9,
  kLFoot = 10,
  kRFoot = 11,
  kNeck = 12,
  kLCollar = 13,
  kRCollar = 14,
  kHead = 15,
  kLShoulder = 16,
  kRShoulder = 17,
  kLElbow = 18,
  kRElbow = 19,
  kLWrist = 20,
  kRWrist = 21,
  kJaw = 22,
  kLEye = 23,
  kREye = 24
};

}  // namespace hoi::body::smplx_joint
