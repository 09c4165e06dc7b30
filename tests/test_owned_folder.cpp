// Folders glass owns: the marker decides, creation is atomic in a unique staging folder,
// --force removes only glass's files, and the lock keeps a second process out.
#include <gtest/gtest.h>

#include <filesystem>

#include "io/atomic_file.h"
#include "io/owned_folder.h"
#include "test_util.h"

namespace glass {
namespace {

namespace fs = std::filesystem;

FolderKind Kind() {
  return {"glass test folder 1",
          "a glass test folder",
          {R"(data\.txt)", R"(parts/\d+\.obj)"},
          {"parts"}};
}

std::string Read(const std::string& path) {
  Result<std::string> s = ReadFileToString(path);
  return s.ok() ? *s : "<missing>";
}

Status Fill(const std::string& dir, const std::string& text) {
  GLASS_RETURN_IF_ERROR(WriteFileAtomic(dir + "/data.txt", text));
  fs::create_directories(dir + "/parts");
  return WriteFileAtomic(dir + "/parts/1.obj", "v");
}

TEST(OwnedFolder, NormalizeFolderStripsTrailingSlashes) {
  EXPECT_EQ(NormalizeFolder("out/"), "out");
  EXPECT_EQ(NormalizeFolder("out//"), "out");
  EXPECT_EQ(NormalizeFolder("/"), "/");
  EXPECT_EQ(NormalizeFolder(""), ".");
}

TEST(OwnedFolder, CreatedFolderCarriesTheMarkerAndItsContents) {
  const std::string out = test::TempDir() + "/a";
  ASSERT_TRUE(CreateOwnedFolder(out, Kind(), false, [](const std::string& d) {
                return Fill(d, "one");
              }).ok());
  EXPECT_TRUE(IsOwnedFolder(out, Kind()));
  EXPECT_EQ(Read(out + "/data.txt"), "one");
  EXPECT_EQ(Read(out + "/" + kMarkerFile), "glass test folder 1\n");
  // Another kind's marker does not make it one of that kind.
  FolderKind other = Kind();
  other.marker = "glass other 1";
  EXPECT_FALSE(IsOwnedFolder(out, other));
  // Nothing was left beside it.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(fs::path(out).parent_path()))
    ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(OwnedFolder, AMarkerFileWithOtherContentIsNotOwned) {
  const std::string dir = test::TempDir();
  test::WriteText(dir + "/" + kMarkerFile, "something else\n");
  EXPECT_FALSE(IsOwnedFolder(dir, Kind()));
}

TEST(OwnedFolder, AFailingFillLeavesNothing) {
  const std::string base = test::TempDir();
  const Status s = CreateOwnedFolder(base + "/a", Kind(), false,
                                     [](const std::string&) { return IoError("disk full"); });
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(fs::is_empty(base));
}

TEST(OwnedFolder, ForceReplacesOnlyAnOwnedFolderWithOnlyGlassFiles) {
  const std::string out = test::TempDir() + "/a";
  auto fill = [](const std::string& text) {
    return [text](const std::string& d) { return Fill(d, text); };
  };
  ASSERT_TRUE(CreateOwnedFolder(out, Kind(), false, fill("one")).ok());
  const Status no_force = CreateOwnedFolder(out, Kind(), false, fill("two"));
  EXPECT_FALSE(no_force.ok());
  EXPECT_NE(no_force.message().find("--force"), std::string::npos);
  EXPECT_EQ(Read(out + "/data.txt"), "one");
  // A temporary of a killed write is glass's; a user's file is not.
  test::WriteText(out + "/data.txt.tmp.123.4", "torn");
  ASSERT_TRUE(CreateOwnedFolder(out, Kind(), true, fill("two")).ok());
  EXPECT_EQ(Read(out + "/data.txt"), "two");
  EXPECT_FALSE(fs::exists(out + "/data.txt.tmp.123.4"));
  test::WriteText(out + "/parts/readme.md", "mine");
  const Status foreign = CreateOwnedFolder(out, Kind(), true, fill("three"));
  EXPECT_FALSE(foreign.ok());
  EXPECT_NE(foreign.message().find("parts/readme.md"), std::string::npos) << foreign.message();
  EXPECT_EQ(Read(out + "/data.txt"), "two");
  EXPECT_EQ(Read(out + "/parts/readme.md"), "mine");
}

TEST(OwnedFolder, ANonEmptyForeignFolderIsNeverTouched) {
  const std::string dir = test::TempDir() + "/mine";
  test::WriteText(dir + "/data.txt", "mine");  // a glass file name, but no marker
  const Status s =
      CreateOwnedFolder(dir, Kind(), true, [](const std::string& d) { return Fill(d, "x"); });
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("is not a glass test folder"), std::string::npos) << s.message();
  EXPECT_EQ(Read(dir + "/data.txt"), "mine");
  // A symlink to an owned folder is not replaced through the link.
  const std::string real = test::TempDir() + "/real";
  ASSERT_TRUE(CreateOwnedFolder(real, Kind(), false, [](const std::string& d) {
                return Fill(d, "real");
              }).ok());
  const std::string link = test::TempDir() + "/link";
  fs::create_directory_symlink(real, link);
  EXPECT_FALSE(CreateOwnedFolder(link, Kind(), true, [](const std::string& d) {
                 return Fill(d, "x");
               }).ok());
  EXPECT_EQ(Read(real + "/data.txt"), "real");
}

TEST(OwnedFolder, AnEmptyFolderBecomesTheNewFolder) {
  const std::string dir = test::TempDir() + "/empty";
  fs::create_directories(dir);
  ASSERT_TRUE(CreateOwnedFolder(dir + "/", Kind(), false, [](const std::string& d) {
                return Fill(d, "x");
              }).ok());
  EXPECT_TRUE(IsOwnedFolder(dir, Kind()));
}

TEST(OwnedFolder, CurrentFolderNeedsAName) {
  EXPECT_FALSE(
      CreateOwnedFolder(".", Kind(), false, [](const std::string&) { return Status::Ok(); }).ok());
}

TEST(OwnedFolder, TheLockKeepsASecondHolderOutUntilReleased) {
  const std::string out = test::TempDir() + "/a";
  ASSERT_TRUE(CreateOwnedFolder(out, Kind(), false, [](const std::string& d) {
                return Fill(d, "x");
              }).ok());
  {
    Result<FolderLock> first = FolderLock::Acquire(out, Kind());
    ASSERT_TRUE(first.ok()) << first.status().message();
    Result<FolderLock> second = FolderLock::Acquire(out, Kind());
    ASSERT_FALSE(second.ok());
    EXPECT_NE(second.status().message().find("in use"), std::string::npos);
  }
  EXPECT_TRUE(FolderLock::Acquire(out, Kind()).ok());
  EXPECT_FALSE(FolderLock::Acquire(test::TempDir(), Kind()).ok());  // not owned: no lock
}

}  // namespace
}  // namespace glass
