// Tests for core/files: atomic writes leave either the whole file or nothing.
#include "core/files.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>

#include "core/error.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

size_t CountEntries(const fs::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFileTest, WriteReplacesTargetWhole) {
  test::TempDir dir;
  WriteTextFileAtomic(dir / "a.txt", "first");
  WriteTextFileAtomic(dir / "a.txt", "second");
  EXPECT_EQ(ReadTextFile(dir / "a.txt"), "second");
  EXPECT_EQ(CountEntries(dir.path()), 1u) << "no temporary file left behind";
}

TEST(AtomicFileTest, UncommittedFileLeavesNothing) {
  test::TempDir dir;
  {
    AtomicFile f(dir / "b.txt");
    std::ofstream(f.temp_path()) << "partial";
    EXPECT_TRUE(fs::exists(f.temp_path()));
  }  // an exception between writing and Commit() ends here
  EXPECT_EQ(CountEntries(dir.path()), 0u);
}

TEST(AtomicFileTest, CreatesParentFolders) {
  test::TempDir dir;
  WriteTextFileAtomic(dir / "x" / "y" / "c.txt", "ok");
  EXPECT_EQ(ReadTextFile(dir / "x" / "y" / "c.txt"), "ok");
}

TEST(AtomicFileTest, MissingFileIsAnInputErrorNamingIt) {
  try {
    ReadTextFile("/nonexistent/skyear/file.txt");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/skyear/file.txt"), std::string::npos);
  }
}

// As root, `--output /dev/full` replaced the device by a regular file; a FIFO was replaced too.
TEST(AtomicFileTest, SpecialFilesAndFoldersAreRefusedAsTargets) {
  test::TempDir dir;
  const fs::path fifo = dir / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  test::ExpectThrowNaming<OutputError>([&] { WriteTextFileAtomic(fifo, "x"); }, {"pipe", "special file"});
  EXPECT_TRUE(fs::is_fifo(fifo)) << "the FIFO is still a FIFO";
  test::ExpectThrowNaming<OutputError>([&] { WriteTextFileAtomic("/dev/null", "x"); }, {"/dev/null", "special file"});
  fs::create_directories(dir / "folder");
  test::ExpectThrowNaming<OutputError>([&] { WriteTextFileAtomic(dir / "folder", "x"); }, {"folder", "is a folder"});
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 2) << "no temporary file left";
}

TEST(AtomicFileTest, TheInputIsRefusedAsTheOutputAlsoThroughALink) {
  test::TempDir dir;
  WriteTextFileAtomic(dir / "in.wav", "data");
  fs::create_symlink(dir / "in.wav", dir / "link.wav");
  test::ExpectThrowNaming<OutputError>([&] { RefuseOutputOverInput(dir / "in.wav", dir / "in.wav"); }, "is the input");
  test::ExpectThrowNaming<OutputError>([&] { RefuseOutputOverInput(dir / "in.wav", dir / "link.wav"); }, "is the input");
  EXPECT_NO_THROW(RefuseOutputOverInput(dir / "in.wav", dir / "new.h5"));
}

}  // namespace
}  // namespace skyear
