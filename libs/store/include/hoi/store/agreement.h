#pragma once
// Inter-annotator agreement on the doubly annotated samples of a store (hoi-store agreement):
// each annotator's own latest record per sample (decisions, contact parts, fine poses; a
// run's records are not an annotator's), compared between annotators.
//
//   decisions (human, object): Cohen's κ per pair of annotators over the samples both decided,
//     Fleiss' κ over every sample decided by two or more (categories pass / delete /
//     needs_reconstruction); observed agreement.
//   contacts: per body part, Fleiss' κ of "in contact" over the samples with contact parts by
//     two or more annotators (parts nobody chose are left out: κ is undefined there); per
//     pair, mean Jaccard index and F1 of the part sets (1 for two empty sets).
//   poses: per pair and sample (same object mesh version), translation difference (cm),
//     rotation angle between the rotations (degrees), scale ratio (larger / smaller, ≥ 1) and
//     the two object IoUs against the sample's current object mask with their difference.
//
// κ = (p_o − p_e) / (1 − p_e); undefined (NaN, JSON null) when p_e = 1 (every rating in one
// category). Fleiss' κ for items with unequal numbers of raters uses each item's own n_i in
// P_i = (Σ_k n_ik² − n_i) / (n_i (n_i − 1)) and p_k = Σ_i n_ik / Σ_i n_i.

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hoi/store/annotation_store.h"

namespace hoi::store {

// Cohen's κ of two raters' labels of the same items (same length ≥ 1; throws otherwise).
double CohensKappa(const std::vector<std::string>& a, const std::vector<std::string>& b);
// Fleiss' κ: per item the number of raters per category (each item ≥ 2 raters; throws otherwise).
double FleissKappa(const std::vector<std::map<std::string, int>>& items);
// Jaccard index |A∩B| / |A∪B| and F1 2|A∩B| / (|A| + |B|) of two sets of part ids (1 when both empty).
double Jaccard(const std::vector<int>& a, const std::vector<int>& b);
double F1(const std::vector<int>& a, const std::vector<int>& b);

// The agreement report of the store as JSON — {"store", "decisions": {"human"|"object": {"items",
// "fleiss_kappa", "pairs": [{"a", "b", "items", "observed_agreement", "cohen_kappa"}]}}, "contacts":
// {"items", "parts": [{"part", "positives", "fleiss_kappa"}], "pairs": [{"a", "b", "items",
// "mean_jaccard", "mean_f1"}]}, "poses": {"items", "median_translation_cm", "median_rotation_deg",
// "median_scale_ratio", "mean_object_iou_difference", "pairs": [{"sample", "a", "b", "translation_cm",
// "rotation_deg", "scale_ratio", "object_iou_a", "object_iou_b", "object_iou_difference"} or
// {…, "skipped"}]}} (undefined κ: null) — and as Markdown tables.
nlohmann::json ComputeAgreement(const AnnotationStore& store);
std::string AgreementMarkdown(const nlohmann::json& report);

}  // namespace hoi::store
