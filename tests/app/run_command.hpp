// Runs a host tool as a user would, with text on stdin, and captures exit code, stdout, stderr.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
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

// The last non-empty line of a tool's output (its JSON summary).
inline std::string lastLine(const std::string& text) {
  std::string t = text;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  return t.substr(t.find_last_of('\n') + 1);
}

// `args` is appended to the tool's path as shell words; run from the source tree's root.
inline CommandResult runTool(const std::string& tool, const std::string& args,
                             const std::string& stdinText = "") {
  // ctest runs test processes in parallel: name the files by process and call.
  static int calls = 0;
  const std::string base = testing::TempDir() + "/syclop-cmd-" + std::to_string(getpid()) + "-" +
                           std::to_string(calls++);
  const std::string in = base + ".in";
  const std::string out = base + ".out";
  const std::string err = base + ".err";
  std::ofstream(in, std::ios::binary) << stdinText;
  const std::string cmd = "cd '" SYCLOP_SOURCE_DIR "' && '" + tool + "' " + args + " <'" + in +
                          "' >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  for (const std::string& f : {in, out, err}) std::remove(f.c_str());
  return r;
}

}  // namespace syclop::test
