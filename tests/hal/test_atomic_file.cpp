// The one output writer: whole content or nothing, no link followed, nothing but a regular file
// replaced, no temporary left behind, errors naming the target with the system's reason.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "syclop/formats/atomic_file.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test (ctest runs the cases of this binary in parallel processes).
std::string scratch(const std::string& name) {
  const fs::path dir =
      fs::path(testing::TempDir()) / ("atomic-" + std::to_string(getpid()) + "-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::string contentOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void put(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::set<std::string> namesIn(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename());
  return names;
}

// Property: the content replaces the file whole, in pieces or not, and only the target is left
// in its folder.
TEST(AtomicFile, WritesAndReplacesLeavingNoTemporary) {
  const std::string dir = scratch("replace");
  const std::string path = dir + "/out.csv";
  ASSERT_TRUE(writeFileAtomically(path, "first\n").ok());
  EXPECT_EQ(contentOf(path), "first\n");
  const std::array<std::string_view, 3> pieces{"a,", "b,", "c\n"};
  const Status replaced = writeFileAtomically(path, pieces);
  ASSERT_TRUE(replaced.ok()) << replaced.error().message;
  EXPECT_EQ(contentOf(path), "a,b,c\n");
  EXPECT_EQ(namesIn(dir), std::set<std::string>{"out.csv"});
  // A bare name is written in the working folder.
  const fs::path previous = fs::current_path();
  fs::current_path(dir);
  const Status bare = writeFileAtomically("bare.txt", "x");
  fs::current_path(previous);
  ASSERT_TRUE(bare.ok()) << bare.error().message;
  EXPECT_EQ(contentOf(dir + "/bare.txt"), "x");
}

// Property: a replaced file keeps its permission bits (a private file stays private).
TEST(AtomicFile, ReplacedFileKeepsItsPermissions) {
  const std::string dir = scratch("mode");
  const std::string path = dir + "/private.toml";
  put(path, "old");
  ASSERT_EQ(chmod(path.c_str(), 0640), 0);
  ASSERT_TRUE(writeFileAtomically(path, "new").ok());
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
  EXPECT_EQ(contentOf(path), "new");
}

// Property: links planted at the names a fixed-name temporary would use are never opened: the
// file they point to is untouched, they stay, and the target gets the content.
TEST(AtomicFile, PlantedLinksAtTemporaryNamesAreNotFollowed) {
  const std::string dir = scratch("planted");
  const std::string victim = dir + "/victim";
  put(victim, "precious\n");
  const std::string path = dir + "/out.base";
  for (const char* planted : {"/out.base.tmp", "/.out.base.tmp"})
    fs::create_symlink(victim, dir + planted);
  const Status written = writeFileAtomically(path, "content");
  ASSERT_TRUE(written.ok()) << written.error().message;
  EXPECT_EQ(contentOf(victim), "precious\n");
  EXPECT_EQ(contentOf(path), "content");
  EXPECT_TRUE(fs::is_symlink(dir + "/out.base.tmp"));
  EXPECT_TRUE(fs::is_symlink(dir + "/.out.base.tmp"));
  EXPECT_EQ(namesIn(dir),
            (std::set<std::string>{"victim", "out.base", "out.base.tmp", ".out.base.tmp"}));
}

// A character device node to write onto: one made here with /dev/null's numbers when allowed
// (root), so that a writer that replaced it would not break the machine's /dev/null; else the
// real one, which a user without that right cannot replace anyway.
std::string deviceNode(const std::string& dir) {
  const std::string node = dir + "/null";
  if (mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) return node;
  return "/dev/null";
}

// Property: a target that exists and is not a regular file is refused before anything is
// created, with its kind named; it is left as it was and no temporary remains.
TEST(AtomicFile, RefusesTargetsThatAreNotRegularFiles) {
  const std::string dir = scratch("refuse");
  const std::string folder = dir + "/folder";
  fs::create_directory(folder);
  put(folder + "/inside", "kept");
  const std::string fifo = dir + "/fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  const std::string regular = dir + "/regular";
  put(regular, "pointed at");
  const std::string link = dir + "/link";
  fs::create_symlink(regular, link);
  const std::string device = deviceNode(dir);
  struct Case {
    std::string path;
    const char* kind;
  };
  for (const Case& c : {Case{folder, "a folder"}, Case{fifo, "a FIFO"},
                        Case{link, "a symbolic link"}, Case{device, "a character device"}}) {
    struct stat before {};
    ASSERT_EQ(lstat(c.path.c_str(), &before), 0) << c.path;
    const Status s = writeFileAtomically(c.path, "must not land");
    ASSERT_FALSE(s.ok()) << c.path;
    EXPECT_EQ(s.error().message,
              c.path + ": " + c.kind + ", not a regular file; refusing to replace it");
    struct stat after {};
    ASSERT_EQ(lstat(c.path.c_str(), &after), 0) << c.path;
    EXPECT_EQ(after.st_ino, before.st_ino) << c.path;
    EXPECT_EQ(after.st_mode, before.st_mode) << c.path;
  }
  EXPECT_EQ(contentOf(folder + "/inside"), "kept");
  EXPECT_EQ(contentOf(regular), "pointed at");
  std::set<std::string> expected{"folder", "fifo", "regular", "link"};
  if (device != "/dev/null") expected.insert("null");
  EXPECT_EQ(namesIn(dir), expected);
  fs::remove_all(dir);  // the device node made here has no use beyond the test
}

// Property: a folder that does not exist is an error naming the target, the folder and the
// system's reason.
TEST(AtomicFile, MissingFolderIsNamed) {
  const std::string dir = scratch("missing");
  const Status s = writeFileAtomically(dir + "/no/out.pdf", "x");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, dir + "/no/out.pdf: cannot create a file in " + dir +
                                   "/no (No such file or directory)");
  EXPECT_FALSE(writeFileAtomically("", "x").ok());
}

}  // namespace
}  // namespace syclop
