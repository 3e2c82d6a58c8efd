#include "hoi/splat/optimizer_options.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "hoi/core/error.h"
#include "hoi/splat/hoi_optimizer.h"
#include "hoi/testing/errors.h"

namespace hoi::splat {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const nlohmann::json& config) {
  return hoi::testing::ErrorOf([&] { OptimizerOptions::FromJson(config); });
}

TEST(OptimizerOptions, DefaultsAreTheDefaultConfiguration) {
  const nlohmann::json defaults = DefaultOptimizerConfig();
  EXPECT_TRUE(OptimizerOptions::FromJson(defaults) == OptimizerOptions{});
  EXPECT_EQ(ExecutionFromJson(defaults).threads, 0);
  // ToJson is the configuration without the execution setting.
  nlohmann::json without_threads = defaults;
  without_threads.erase("threads");
  EXPECT_EQ(OptimizerOptions{}.ToJson(), without_threads);
}

TEST(OptimizerOptions, EveryFieldSurvivesTheJsonRoundTrip) {
  OptimizerOptions o;
  o.image_long_side = 300;
  o.seed = 7;
  o.iterations.pose_warmup = 5;
  o.init.object_source = "vertices";
  o.learning_rates.translation_ray = 0.002;
  o.learn.body_pose_from_hoi = true;
  o.render_loss.ssim.human = 0.25;
  o.render_loss.occlusion.dilate_px = 3;
  o.hoi_loss.contact.source = "both";
  o.hoi_loss.contact.annotated.ramp_iters = 4;
  o.hoi_loss.contact.depth_init.tolerance_m = 0.02;
  o.hoi_loss.contact.depth_init.min_closing = 0.3;
  o.hoi_loss.pose_prior.weight = 0.5;
  o.contact.min_part_vertices = 9;
  o.limits.scale_ratio = 2.0;
  const OptimizerOptions back = OptimizerOptions::FromJson(o.ToJson());
  EXPECT_TRUE(back == o);
  EXPECT_FALSE(back == OptimizerOptions{});
  EXPECT_EQ(back.render_loss.ssim[1], 0.25);
  EXPECT_EQ(back.render_loss.ssim[0], OptimizerOptions{}.render_loss.ssim.all);
  EXPECT_EQ(o.ToJson().at("hoi_loss").at("contact").at("annotated").at("ramp_iters"), 4);
  EXPECT_FALSE(o.ToJson().contains("threads"));
}

TEST(OptimizerOptions, MissingAndMistypedKeysNameTheKey) {
  nlohmann::json c = DefaultOptimizerConfig();
  c["hoi_loss"]["contact"]["annotated"].erase("delta_m");
  EXPECT_THAT(ErrorOf(c), HasSubstr("optimizer config: hoi_loss.contact.annotated.delta_m is missing"));
  c = DefaultOptimizerConfig();
  c["learn"]["rotation"] = 1;
  EXPECT_THAT(ErrorOf(c), HasSubstr("learn.rotation must be true or false (got 1)"));
  c = DefaultOptimizerConfig();
  c["iterations"]["stage1"] = 1.5;
  EXPECT_THAT(ErrorOf(c), HasSubstr("iterations.stage1 must be an integer (got 1.5)"));
  c = DefaultOptimizerConfig();
  c["seed"] = -1;
  EXPECT_THAT(ErrorOf(c), HasSubstr("seed must be an integer >= 0 (got -1)"));
  c = DefaultOptimizerConfig();
  c["init"]["object_source"] = 3;
  EXPECT_THAT(ErrorOf(c), HasSubstr("init.object_source must be a string"));
  c = DefaultOptimizerConfig();
  c["render_loss"]["centroid"] = "one";
  EXPECT_THAT(ErrorOf(c), HasSubstr("render_loss.centroid must be a number"));
  // A number where a number is expected may be written as an integer.
  c = DefaultOptimizerConfig();
  c["render_loss"]["centroid"] = 2;
  EXPECT_EQ(OptimizerOptions::FromJson(c).render_loss.centroid, 2.0);
}

TEST(OptimizerOptions, IsValidNamesTheFirstBrokenRule) {
  std::string error;
  EXPECT_TRUE(OptimizerOptions{}.IsValid(&error));
  OptimizerOptions o;
  o.limits.scale_ratio = 0.9;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "optimizer config: limits.scale_ratio must be >= 1 (got 0.9)");  // IsValid adds no location
  o = {};
  o.hoi_loss.contact.source = "guess";
  EXPECT_FALSE(o.IsValid(nullptr));
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("hoi_loss.contact.source must be auto, annotated, predicted or both (got 'guess')"));
  o = {};
  o.hoi_loss.contact.annotated.facing_fraction = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("facing_fraction must lie in (0, 1]"));
  o = {};
  o.init.opacity = 1.0;
  EXPECT_FALSE(o.IsValid(&error));
  o = {};
  o.hoi_loss.pose_prior.weight = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("hoi_loss.pose_prior.weight must be >= 0"));
  o = {};
  o.hoi_loss.contact.depth_init.min_closing = 1.5;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("depth_init needs min_gap_m >= 0 and min_closing in [0, 1] (got 0.03, 1.5)"));
  o = {};
  o.hoi_loss.contact.depth_init.min_gap_m = -0.01;
  EXPECT_FALSE(o.IsValid(&error));
  o = {};
  o.image_long_side = 15;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(ErrorOf(nlohmann::json::array()), HasSubstr("must be a JSON object"));
}

TEST(OptimizerOptions, ThreadsIsAnExecutionSettingOnly) {
  nlohmann::json c = DefaultOptimizerConfig();
  c["threads"] = 6;
  EXPECT_EQ(ExecutionFromJson(c).threads, 6);
  EXPECT_TRUE(OptimizerOptions::FromJson(c) == OptimizerOptions::FromJson(DefaultOptimizerConfig()));
  c["threads"] = -2;
  EXPECT_THROW(ExecutionFromJson(c), Error);
  c.erase("threads");
  EXPECT_THROW(ExecutionFromJson(c), Error);
}

}  // namespace
}  // namespace hoi::splat
