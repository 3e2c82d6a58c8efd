// The dataset folder's shared path helpers and VerifyStore; import, export and the manifest
// records are dataset_import.cc, dataset_export.cc and dataset_json.cc.

#include "hoi/store/dataset_io.h"

#include <algorithm>

#include "dataset_internal.h"
#include "hoi/core/text.h"

namespace hoi::store {

namespace fs = std::filesystem;

namespace internal {

fs::path Normalized(const fs::path& p) {
  std::string s = fs::absolute(p).lexically_normal().generic_string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return fs::path(s);
}

bool IsUnder(const fs::path& p, const fs::path& root) {
  const std::string ps = Normalized(p).generic_string();
  const std::string rs = Normalized(root).generic_string();
  return ps == rs || (ps.size() > rs.size() && ps.compare(0, rs.size(), rs) == 0 && ps[rs.size()] == '/');
}

}  // namespace internal

// ---------------------------------------------------------------------------------------------
// verify

std::vector<VerifyProblem> VerifyStore(const AnnotationStore& store, const ProgressCallback& progress) {
  std::vector<VerifyProblem> out;
  for (const std::string& p : store.CheckDatabase()) out.push_back({"", store.path().string(), p});
  if (!out.empty()) return out;  // a damaged file: the rows below cannot be trusted
  for (const auto& p : store.VerifyFiles()) out.push_back({EscapeBytes(p.sample), EscapeBytes(p.path), p.reason});
  // Every asset a sample names must be kept (a store of schema >= 5 never reads the dataset).
  const auto samples = store.ListSamples();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    if (progress) progress(i, samples.size(), s.name);
    const SampleAssets a = store.GetAssets(s.name);
    const auto kept = store.SampleFiles(s.name);
    for (const std::string* rel : {&a.image, &a.person_mask, &a.object_mask, &a.object_mask_refine, &a.depth,
                                   &a.human_mesh, &a.object_mesh, &a.smplx_parameters_file}) {
      if (rel->empty() || fs::path(*rel).is_absolute() || kept.count(*rel)) continue;
      const bool flagged = std::any_of(out.begin(), out.end(), [&](const VerifyProblem& p) {
        return p.sample == EscapeBytes(s.name) && p.file == EscapeBytes(*rel);
      });
      if (!flagged) out.push_back({EscapeBytes(s.name), EscapeBytes(*rel), "asset is not kept in the store"});
    }
  }
  if (progress) progress(samples.size(), samples.size(), "");
  return out;
}

}  // namespace hoi::store
