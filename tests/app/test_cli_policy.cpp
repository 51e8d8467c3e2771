// What `syclop` accepts (README, "What the programs accept"): every number option outside its
// range, NaN or not of its type is refused with one line naming the option and the range, exit
// 1, and nothing written; every output goes through the atomic writer, so a device, a folder,
// a FIFO, a planted link or a full disk never loses or redirects a file.
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "run_command.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;
using test::CommandResult;
using test::runTool;
using test::slurp;

const std::string kPrevious = "the previous output, which a failed run must leave as it was\n";

std::string scratch(const std::string& name) {
  const std::string dir =
      testing::TempDir() + "/syclop-policy-" + std::to_string(getpid()) + "-" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::set<std::string> namesIn(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename());
  return names;
}

const std::string kBaseBuildPaperLab =
    "base build --sensor board/sensors/syclop-paper.toml --map board/maps/paper-lab";
// A base small enough to build in milliseconds: one window, 180 orientations (11.6 KB).
const std::string kBaseBuild = kBaseBuildPaperLab + " --grid 10000 --orient-step 2";

// Checks a refused run: exit 1, nothing on stdout, exactly one line on stderr that contains
// `says`.
void expectRefused(const CommandResult& r, const std::string& args, const std::string& says) {
  EXPECT_EQ(r.exitCode, 1) << args << "\n" << r.err;
  EXPECT_EQ(r.out, "") << args;
  EXPECT_EQ(r.err.rfind("syclop: ", 0), 0u) << args << "\n" << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(says), std::string::npos) << args << "\n" << r.err;
}

struct OptionCase {
  std::string options;
  std::string says;
};

// Runs `command OPTIONS -o OUT` for each case with OUT holding kPrevious beforehand: each is
// refused and OUT is byte-identical afterwards, with nothing beside it.
void expectOptionsRefused(const std::string& command, const std::string& output,
                          std::initializer_list<OptionCase> cases) {
  const std::string dir = scratch("options-" + output);
  const std::string out = dir + "/" + output;
  for (const OptionCase& c : cases) {
    std::ofstream(out, std::ios::binary) << kPrevious;
    const std::string args = command + " " + c.options + " -o '" + out + "'";
    expectRefused(runTool(SYCLOP_CLI, args), args, c.says);
    EXPECT_EQ(slurp(out), kPrevious) << args;
    EXPECT_EQ(namesIn(dir), std::set<std::string>{output}) << args;
  }
}

// Property: each number of `base build` is checked against its range before the base is sized
// (the cases that used to abort with bad_alloc or system_error, or to write a useless base).
TEST(CliPolicy, BaseBuildNumbersOutOfRangeAreRefused) {
  expectOptionsRefused(
      kBaseBuildPaperLab, "lab.base",
      {
          {"--height nan", "--height: 'nan' is not a number in 0..10000 mm"},
          {"--height inf", "--height: 'inf' is not a number in 0..10000 mm"},
          {"--height -1", "--height: '-1' is not a number in 0..10000 mm"},
          {"--height 1e300", "--height: '1e300' is not a number in 0..10000 mm"},
          {"--grid 5", "--grid: '5' is not a number in 10..10000 mm"},
          {"--grid nan", "--grid: 'nan' is not a number in 10..10000 mm"},
          {"--orient-step 0", "--orient-step: '0' is not a number in 0.01..360 degrees"},
          {"--orient-step 7", "--orient-step 7: must divide 360 degrees"},
          {"--threads 100000", "--threads: '100000' is not a whole number in 1..256 threads"},
          {"--threads 0", "--threads: '0' is not a whole number in 1..256 threads"},
          {"--threads 1.5", "--threads: '1.5' is not a whole number in 1..256 threads"},
          {"--threads 99999999999", "--threads: '99999999999' is not a whole number in 1..256"},
          {"--threads nan", "--threads: 'nan' is not a whole number in 1..256 threads"},
          {"--area -1e7,1e7,-1e7,1e7",
           "--area XMIN '-10000000' is not a number in -1000000..1000000 mm"},
          {"--area 0,1,0,1e300", "--area YMAX '1e+300' is not a number in -1000000..1000000 mm"},
          {"--area 0,nan,0,1", "--area '0,nan,0,1': 'nan' is not a finite number"},
          {"--area 5,1,0,1", "--area '5,1,0,1': empty area"},
          {"--area -1e6,1e6,-1e6,1e6 --grid 10",
           "--area: a base of 40000000000 positions and 400320064 cells and its localizer take "
           "11008.2 GB, more than the 1 GB allowed"},
          {"--cell 5", "--cell: '5' is not a number in 10..10000 mm"},
      });
}

// Property: the numbers of `render`, `project`, `targets` and `map check` are refused outside
// their ranges the same way (render's ranges are those of algo's validateRenderOptions).
TEST(CliPolicy, OtherNumbersOutOfRangeAreRefused) {
  const std::string render =
      "render --sensor board/sensors/syclop-paper.toml --map board/maps/paper-lab "
      "--supersample 1";
  const std::string pose = " --pose 1000,1000,511.5,0,0,0";
  expectOptionsRefused(
      render, "frame.png",
      {
          {"--pose 1e9,0,0,0,0,0", "--pose X '1000000000' is not a number in -1000000..1000000"},
          {"--pose 0,0,0,0,0,nan", "--pose '0,0,0,0,0,nan': 'nan' is not a finite number"},
          {"--pose 0,0,0,0,0,1e6", "--pose RZ '1000000' is not a number in -36000..36000 degrees"},
          {"--threads 100000" + pose, "--threads: must be 1..256"},
          {"--subposes 99999999999" + pose,
           "--subposes 99999999999: not a value of this option (Poses averaged over the exposure "
           "for motion blur, 1..32)"},
          {"--gain nan" + pose, "--gain: must be 0.01..10"},
          {"--seed 1e30" + pose, "--seed: '1e30' is not a whole number in 0..18446744073709551615"},
          {"--seed -1" + pose, "--seed: '-1' is not a whole number in 0..18446744073709551615"},
      });
  expectOptionsRefused(
      "targets --map board/maps/paper-lab --sensor board/sensors/syclop-paper.toml", "targets.pdf",
      {
          {"--max-range nan", "--max-range: 'nan' is not a number in 100..20000"},
          {"--max-range -5", "--max-range: '-5' is not a number in 100..20000"},
          {"--max-range 1e9", "--max-range: '1e9' is not a number in 100..20000"},
          {"--sensor-height nan", "--sensor-height: 'nan' is not a number in"},
      });
  const std::string project =
      "project --sensor board/sensors/syclop-paper.toml --pose 0,0,0,0,1e300,0";
  expectRefused(runTool(SYCLOP_CLI, project, "0 0 0\n"), project,
                "--pose RY '1e+300' is not a number in -36000..36000 degrees");
  for (const char* flag : {"nan", "0", "1e9"}) {
    const std::string check =
        "map check --sensor board/sensors/syclop-paper.toml --map board/maps/paper-lab "
        "--flag-px " +
        std::string(flag) + " tests/data/frames/table4/frame_01.pgm";
    expectRefused(runTool(SYCLOP_CLI, check), check,
                  "--flag-px: '" + std::string(flag) + "' is not a number in 0.01..100 px");
  }
}

// Property: stdin without end (/dev/zero) is refused once 64 MiB are read, not read forever.
TEST(CliPolicy, EndlessStdinIsRefused) {
  const std::string project = "'" SYCLOP_CLI
                              "' project --sensor board/sensors/syclop-paper.toml --pose "
                              "0,0,0,0,0,0 < /dev/zero";
  const CommandResult r = runTool("sh", "-c \"" + project + "\"");
  expectRefused(r, project, "syclop: stdin: more than 67108864 bytes");
}

// Property: `experiment robustness` checks its counts before it renders or creates anything.
TEST(CliPolicy, RobustnessNumbersOutOfRangeAreRefused) {
  const std::string out = scratch("robustness") + "/out";
  for (const OptionCase& c : {
           OptionCase{"--frames 0", "--frames: '0' is not a whole number in 1..10000"},
           OptionCase{"--frames 100000", "--frames: '100000' is not a whole number in 1..10000"},
           OptionCase{"--frames nan", "--frames: 'nan' is not a whole number in 1..10000"},
           OptionCase{"--threads 100000", "--threads: '100000' is not a whole number in 1..256"},
           OptionCase{"--supersample 17", "--supersample: '17' is not a whole number in 1..16"},
       }) {
    const std::string args =
        "experiment robustness --only noise:0 --out '" + out + "' " + c.options;
    expectRefused(runTool(SYCLOP_CLI, args), args, c.says);
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}

// A device node with the numbers of /dev/null (1, 3) or /dev/full (1, 7) to write onto: made
// in `dir` when allowed (root), so that a writer that replaced it would not break the
// machine's; else the real one, which a user without that right cannot replace anyway.
std::string deviceNode(const std::string& dir, const char* name, unsigned minor) {
  const std::string node = dir + "/" + name;
  if (mknod(node.c_str(), S_IFCHR | 0666, makedev(1, minor)) == 0) return node;
  return std::string("/dev/") + name;
}

// Property: `-o` onto a device node, /dev/full, a folder or a FIFO is refused, and each is left
// as it was (the writer checks before it opens anything, so a FIFO does not block it either).
TEST(CliPolicy, OutputOntoWhatIsNotARegularFileIsRefused) {
  const std::string dir = scratch("not-regular");
  const std::string folder = dir + "/folder";
  fs::create_directory(folder);
  std::ofstream(folder + "/inside", std::ios::binary) << kPrevious;
  const std::string fifo = dir + "/fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  struct Case {
    std::string path;
    const char* kind;
  };
  for (const Case& c : {Case{deviceNode(dir, "null", 3), "a character device"},
                        Case{deviceNode(dir, "full", 7), "a character device"},
                        Case{folder, "a folder"}, Case{fifo, "a FIFO"}}) {
    struct stat before {};
    ASSERT_EQ(lstat(c.path.c_str(), &before), 0) << c.path;
    const std::string args = kBaseBuild + " -o '" + c.path + "'";
    expectRefused(runTool(SYCLOP_CLI, args), args,
                  c.path + ": " + c.kind + ", not a regular file; refusing to replace it");
    struct stat after {};
    ASSERT_EQ(lstat(c.path.c_str(), &after), 0) << c.path;
    EXPECT_EQ(after.st_ino, before.st_ino) << c.path;
    EXPECT_EQ(after.st_mode, before.st_mode) << c.path;
    EXPECT_EQ(after.st_rdev, before.st_rdev) << c.path;
  }
  EXPECT_EQ(slurp(folder + "/inside"), kPrevious);
  const std::string missing = dir + "/no-such-folder/lab.base";
  const std::string args = kBaseBuild + " -o '" + missing + "'";
  expectRefused(
      runTool(SYCLOP_CLI, args), args,
      missing + ": cannot create a file in " + dir + "/no-such-folder (No such file or directory)");
  fs::remove_all(dir);  // the device nodes made here have no use beyond the test
}

// Property: a link planted at the name the old writer used for its temporary (OUT.tmp) is
// neither followed nor removed: the file it points to is byte-identical, the base is written.
TEST(CliPolicy, PlantedLinkAtTheTemporaryNameIsNotFollowed) {
  const std::string dir = scratch("planted");
  const std::string victim = dir + "/victim";
  std::ofstream(victim, std::ios::binary) << kPrevious;
  const std::string out = dir + "/lab.base";
  fs::create_symlink(victim, out + ".tmp");
  const std::string args = kBaseBuild + " -o '" + out + "'";
  const CommandResult r = runTool(SYCLOP_CLI, args);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(slurp(victim), kPrevious);
  EXPECT_EQ(slurp(out).substr(0, 8), "SYCLBASE");
  EXPECT_TRUE(fs::is_symlink(out + ".tmp"));
  EXPECT_EQ(namesIn(dir), (std::set<std::string>{"victim", "lab.base", "lab.base.tmp"}));
}

// Property: a write that fails for want of space (ENOSPC on a 32 KiB tmpfs, mounted in a
// private user and mount namespace) is one line naming the target and the reason, exit 1, and
// the previous file is byte-identical with no temporary left beside it.
TEST(CliPolicy, FullDiskLeavesThePreviousFileIntact) {
  const std::string dir = scratch("full-disk");
  const std::string mounted = dir + "/small";
  fs::create_directory(mounted);
  const std::string script = dir + "/run.sh";
  // This base (one position, 1600 visibility cells of 20 mm: 51 KB) does not fit beside the
  // previous file in 32 KiB.
  std::ofstream(script) << "mount -t tmpfs -o size=32k tmpfs '" << mounted << "' || exit 77\n"
                        << "printf '%s' '" << kPrevious << "' > '" << mounted << "/lab.base'\n"
                        << "'" << SYCLOP_CLI << "' " << kBaseBuildPaperLab
                        << " --grid 10000 --cell 20 -o '" << mounted << "/lab.base'\n"
                        << "echo \"exit $?\"\n"
                        << "cat '" << mounted << "/lab.base'\n"
                        << "ls -A '" << mounted << "'\n";
  const CommandResult r = runTool("unshare", "--user --map-root-user --mount sh '" + script + "'");
  if (r.exitCode != 0)
    GTEST_SKIP() << "no private mount namespace to make a full disk in (unshare exit " << r.exitCode
                 << "): " << r.err;
  EXPECT_EQ(r.out, "exit 1\n" + kPrevious + "lab.base\n");
  EXPECT_EQ(r.err, "syclop: " + mounted +
                       "/lab.base: write error (No space left on device); the file is unchanged\n");
}

}  // namespace
}  // namespace syclop
