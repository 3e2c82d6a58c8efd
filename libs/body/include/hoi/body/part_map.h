#pragma once
// The 34-part body map (DESIGN.md "Body parts"): every vertex gets exactly one part id.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace hoi::body {

class SmplxModel;

constexpr int kNumParts = 34;
// Names in id order (0..33), e.g. "bottom", "back", ..., "left_eye", "right_eye", ...
const std::vector<std::string>& PartNames();
// Id of a name; -1 when unknown.
int PartId(const std::string& name);

struct PartMap {
  std::string version;                                    // e.g. "hoikit-partmap/1:<model fingerprint>"
  Eigen::VectorXi part_of_vertex;                         // #V, values in [0, 34)
  std::vector<std::vector<int>> VerticesOfParts() const;  // 34 lists
};

// Parts adjacent over mesh edges: element p lists (sorted) the parts q ≠ p that share an edge
// of `faces` (vertex ids of the map) with p. Throws hoi::Error when a face index is outside the
// map. An annotator confuses a touching part with these (hoi-synth --contact-noise).
std::vector<std::vector<int>> PartNeighbours(const PartMap& map,
                                             const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>& faces);

// Derives the map from the model's skinning weights and rest geometry: dominant joint per
// vertex, then elbow/knee bands, trunk front/back (torso/back), bottom vs hips, and face
// regions (eyes, nose, mouth, ears) placed from the eye joints, in the model's own body
// frame (left = right hip -> left hip). Each part is then made one connected piece over
// mesh edges; on very coarse meshes an empty face region takes the nearest head vertex.
PartMap BuildPartMap(const SmplxModel& model);
// Versioned JSON: {"format":"hoikit-partmap/1","version":...,"parts":[{"id","name","vertices"}]}.
void WritePartMap(const std::filesystem::path& path, const PartMap& map);
PartMap ReadPartMap(const std::filesystem::path& path);

}  // namespace hoi::body
