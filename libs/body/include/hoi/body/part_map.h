#pragma once
// The 34-part body map (DESIGN.md "Body parts"): every vertex gets exactly one part id.

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace hoi::body {

class SmplxModel;

constexpr int kNumParts = 34;
// Names in id order (0..33), e.g. "bottom", "back", ..., "left_eye", "right_eye", ...
const std::vector<std::string>& PartNames();
// Id of a name; -1 when unknown.
int PartId(const std::string& name);

struct PartMap {
  std::string version;             // e.g. "hoikit-partmap/1:<model fingerprint>"
  Eigen::VectorXi part_of_vertex;  // #V, values in [0, 34)
  std::vector<std::vector<int>> VerticesOfParts() const;  // 34 lists
};

// Derives the map from the model's skinning weights and rest geometry.
PartMap BuildPartMap(const SmplxModel& model);
// Versioned JSON: {"format":"hoikit-partmap/1","version":...,"parts":[{"id","name","vertices"}]}.
void WritePartMap(const std::filesystem::path& path, const PartMap& map);
PartMap ReadPartMap(const std::filesystem::path& path);

}  // namespace hoi::body
