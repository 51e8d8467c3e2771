// Runs a host tool as a user would, with text on stdin, and captures exit code, stdout, stderr.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace syclop::test {

struct CommandResult {
  int exitCode = -1;
  std::string out, err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// `args` is appended to the tool's path as shell words; run from the source tree's root.
inline CommandResult runTool(const std::string& tool, const std::string& args,
                             const std::string& stdinText = "") {
  const std::string dir = testing::TempDir();
  const std::string in = dir + "/cmd.in", out = dir + "/cmd.out", err = dir + "/cmd.err";
  std::ofstream(in, std::ios::binary) << stdinText;
  const std::string cmd = "cd '" SYCLOP_SOURCE_DIR "' && '" + tool + "' " + args + " <'" + in +
                          "' >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace syclop::test
