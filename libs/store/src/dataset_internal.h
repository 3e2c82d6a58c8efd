#pragma once
// Shared by the dataset folder's import (dataset_import.cc), export (dataset_export.cc) and its
// manifest records (dataset_json.cc). The folder format itself: hoi/core/dataset_layout.h.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hoi/store/annotation_store.h"

namespace hoi::store::internal {

// `p` made absolute and lexically normal, without a trailing '/'.
std::filesystem::path Normalized(const std::filesystem::path& p);
// Whether `p` is `root` or lies below it, compared after Normalized (links not followed).
bool IsUnder(const std::filesystem::path& p, const std::filesystem::path& root);

// The manifest (DatasetLayout::kManifest, "format": DatasetLayout::kManifestFormat).
// An author as {"annotator", "run_id"} (missing keys empty).
Author AuthorFromJson(const nlohmann::json& j);
nlohmann::json AuthorToJson(const Author& a);
// Adds "revoked_at"/"revoked_by" to a record's JSON when it is revoked.
void AddRevocation(nlohmann::json& j, const std::string& revoked_at, const std::string& revoked_by);
// Export: the records of sample `s` that need no files of their own (poses, decisions, latest
// decisions, templates, cannot-annotate flags, contacts, stage predictions, triplets), added to
// its manifest entry.
void AddManifestRecords(const AnnotationStore& store, const Sample& s, nlohmann::json& entry);
// Export: the file beside a sample's files that holds a kept template's bytes (schema 11),
// named by its content: template_<first 16 hex digits of its SHA-256><the template's extension>.
std::string TemplateExportFile(const TemplateAssignment& t);
// Import: the records of manifest entry `m` for the just-added sample `name` (its mesh versions
// read from `sample_dir`, its mask versions already read from their files), in one transaction
// the caller holds.
void RestoreManifestRecords(AnnotationStore& store, const std::string& name, const nlohmann::json& m,
                            const std::filesystem::path& sample_dir, const std::vector<MaskVersion>& masks,
                            const std::string& actor);
// Export: every run of the store with its metrics.
nlohmann::json ManifestRuns(const AnnotationStore& store);
// Import: the manifest's runs (one transaction; `manifest_path` named in errors), and the metrics
// of sample `name` (inside the sample's transaction).
void RestoreManifestRuns(AnnotationStore& store, const nlohmann::json& manifest,
                         const std::filesystem::path& manifest_path, const std::string& actor);
void RestoreManifestMetrics(AnnotationStore& store, const nlohmann::json& manifest, const std::string& name);

}  // namespace hoi::store::internal
