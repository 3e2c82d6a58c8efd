// hoi::Version and the resource-folder search (hoi/core/version.h).
#include "hoi/core/version.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/testing/errors.h"

namespace fs = std::filesystem;

namespace hoi {
namespace {

// HOI_RESOURCE_DIR set for one test, restored after.
class ScopedResourceEnv {
 public:
  explicit ScopedResourceEnv(const char* value) {
    if (const char* old = std::getenv("HOI_RESOURCE_DIR")) old_ = old, had_ = true;
    if (value)
      setenv("HOI_RESOURCE_DIR", value, 1);
    else
      unsetenv("HOI_RESOURCE_DIR");
  }
  ~ScopedResourceEnv() {
    if (had_)
      setenv("HOI_RESOURCE_DIR", old_.c_str(), 1);
    else
      unsetenv("HOI_RESOURCE_DIR");
  }

 private:
  std::string old_;
  bool had_ = false;
};

std::string RunCommand(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[256];
    while (fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

TEST(Version, ProjectVersionPlusGitDescription) {
  EXPECT_TRUE(std::regex_match(ProjectVersion(), std::regex(R"(\d+\.\d+\.\d+)"))) << ProjectVersion();
  const std::string git = GitDescription();
  if (git.empty()) {
    EXPECT_EQ(Version(), ProjectVersion());
  } else {
    EXPECT_EQ(Version(), ProjectVersion() + " (git " + git + ")");
  }
  EXPECT_EQ(VersionText("hoi-x").substr(0, 6 + Version().size()), "hoi-x " + Version());
}

TEST(Version, GitDescriptionIsTheCheckoutsDescribe) {
  if (!fs::exists(fs::path(HOI_SOURCE_DIR) / ".git")) GTEST_SKIP() << "not built from a git checkout";
  const std::string describe =
      RunCommand("git -C '" + std::string(HOI_SOURCE_DIR) + "' describe --tags --always 2>/dev/null");
  if (describe.empty()) GTEST_SKIP() << "git describe does not run here";
  std::string git = GitDescription();
  const std::string dirty = "-dirty";
  if (git.size() > dirty.size() && git.compare(git.size() - dirty.size(), dirty.size(), dirty) == 0) {
    git.resize(git.size() - dirty.size());
  }
  EXPECT_EQ(git, describe) << "a commit made after the last build? The build refreshes the description: rebuild";
}

TEST(Resources, BuildTreeFolderIsFoundFromTheExecutable) {
  const ScopedResourceEnv env(nullptr);
  const auto dir = FindResourceDir();
  ASSERT_TRUE(dir.has_value()) << VersionText("hoi_core_tests");
  EXPECT_EQ(fs::weakly_canonical(*dir), fs::weakly_canonical(fs::path(HOI_BINARY_DIR) / "share" / "hoikit"));
  // The staged copy is the source's file, and the schemas are staged beside it.
  EXPECT_EQ(ReadFileToString(ResourcePath("body_parts.json")),
            ReadFileToString(fs::path(HOI_SOURCE_DIR) / "resources" / "body_parts.json"));
  EXPECT_TRUE(fs::is_regular_file(ResourcePath("schemas/0001_init.sql")));
  EXPECT_TRUE(fs::is_regular_file(ResourcePath("optimizer/presets/full.json")));
  EXPECT_NE(VersionText("t").find("\nresources: " + dir->string()), std::string::npos) << VersionText("t");
}

TEST(Resources, EnvironmentOverridesAndErrorsNameTheFolder) {
  const ScopedTempDir tmp("hoi_core_test_resources");
  const fs::path dir = tmp.path() / "share";
  {
    const ScopedResourceEnv env(dir.c_str());
    ASSERT_EQ(ResourceSearchPath().size(), 1u);
    EXPECT_EQ(ResourceSearchPath()[0], dir);
    EXPECT_FALSE(FindResourceDir().has_value());
    const std::string what = hoi::testing::ErrorOf([] { ResourcePath("body_parts.json"); });
    EXPECT_THAT(what, ::testing::HasSubstr("resource body_parts.json"));
    EXPECT_THAT(what, ::testing::HasSubstr(dir.string()));
    EXPECT_THAT(what, ::testing::HasSubstr("HOI_RESOURCE_DIR"));
    EXPECT_NE(VersionText("t").find("resources: not found (searched " + dir.string() + ")"), std::string::npos);
  }
  WriteFileAtomic(dir / "body_parts.json", "[]");
  WriteFileAtomic(dir / "optimizer" / "default.json", "{}");
  const ScopedResourceEnv env(dir.c_str());
  EXPECT_EQ(FindResourceDir(), dir);
  EXPECT_EQ(ResourcePath("optimizer/default.json"), dir / "optimizer" / "default.json");
  EXPECT_THAT(hoi::testing::ErrorOf([] { ResourcePath("optimizer/presets/full.json"); }),
              ::testing::HasSubstr((dir / "optimizer/presets/full.json").string() + " does not exist"));
}

}  // namespace
}  // namespace hoi
