// Nothing lost: every output goes through write_file_atomic (temporary name + rename), an
// interrupted run (SIGINT) leaves no half-written file and no stray temporary, and re-running a
// command on the same input gives byte-identical output.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "catch.hpp"
#include "temp_dir.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"

using namespace turbojav;
namespace fs = std::filesystem;

namespace {

struct OutputsDir : test::TempDir {
  OutputsDir() : test::TempDir("turbojav_out") {}
};
using test::slurp;

/// Every regular file under dir: relative path -> bytes.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = slurp(e.path().string());
  return out;
}

/// Names in dir (recursively) that look like a leftover temporary of write_file_atomic.
std::vector<std::string> stray_temporaries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos)
      out.push_back(e.path().string());
  return out;
}

int run(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

const std::string kJavSimOut = TURBOJAV_JAV_SIM;

}  // namespace

TEST_CASE("write_file_atomic: content in place, old content replaced, no temporary left",
          "[unit]") {
  OutputsDir d;
  const std::string p = d / "out.csv";
  write_file_atomic(p, "a,b\n1,2\n");
  REQUIRE(slurp(p) == "a,b\n1,2\n");
  write_file_atomic(p, "replaced\n");
  REQUIRE(slurp(p) == "replaced\n");
  write_file_atomic(p, "");
  REQUIRE(slurp(p).empty());
  REQUIRE(stray_temporaries(d.path).empty());
  // A folder that does not exist: DataError naming the path; nothing created.
  const std::string bad = d / "no_such_folder/out.csv";
  REQUIRE_THROWS_AS(write_file_atomic(bad, "x"), DataError);
  REQUIRE_THROWS_WITH(write_file_atomic(bad, "x"), Catch::Contains(bad));
  // The target is a folder: the rename fails, the temporary is removed.
  fs::create_directory(d / "a_dir");
  fs::create_directory(d / "a_dir/inner");
  REQUIRE_THROWS_AS(write_file_atomic(d / "a_dir", "x"), DataError);
  REQUIRE(stray_temporaries(d.path).empty());
}

TEST_CASE("write_file_atomic: SIGINT in the middle of a write leaves no file and no temporary",
          "[unit]") {
  // A child process writes 64 MB; the parent waits until the temporary exists (the write has
  // started), then sends SIGINT. Either the child died mid-write (then neither the file nor the
  // temporary may exist) or it had already renamed (then the file is complete).
  const std::string content(64u << 20, 'x');
  int interrupted_mid_write = 0;
  for (int trial = 0; trial < 3; ++trial) {
    OutputsDir d;
    const std::string p = d / "big.bin";
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      // As in a command-line program: default signal actions (Catch2 installs its own).
      ::signal(SIGINT, SIG_DFL);
      try {
        write_file_atomic(p, content);
      } catch (...) {
        ::_exit(10);
      }
      ::_exit(0);
    }
    bool seen = false;
    const auto t0 = std::chrono::steady_clock::now();
    while (!seen && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
      for (const auto& e : fs::directory_iterator(d.path))
        seen = seen || e.path().filename().string().find(".tmp.") != std::string::npos;
      if (!seen) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    ::kill(pid, SIGINT);
    int st = 0;
    REQUIRE(::waitpid(pid, &st, 0) == pid);
    CAPTURE(trial, seen, st);
    if (WIFSIGNALED(st)) {
      REQUIRE(WTERMSIG(st) == SIGINT);
      ++interrupted_mid_write;
      REQUIRE_FALSE(fs::exists(p));
    } else {
      REQUIRE(WEXITSTATUS(st) == 0);
      REQUIRE(fs::file_size(p) == content.size());
    }
    REQUIRE(stray_temporaries(d.path).empty());
  }
  // The test must have exercised the interesting case at least once.
  REQUIRE(interrupted_mid_write > 0);
}

TEST_CASE("jav_sim map interrupted by SIGINT: no output file, no temporary", "[unit]") {
  OutputsDir d;
  const std::string out = d / "map.csv";
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 1);
    ::dup2(devnull, 2);
    ::execl(kJavSimOut.c_str(), kJavSimOut.c_str(), "map", "--grid", "301", "--theta0", "30,40,50",
            "--out", out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  ::kill(pid, SIGINT);
  int st = 0;
  REQUIRE(::waitpid(pid, &st, 0) == pid);
  REQUIRE(WIFSIGNALED(st));
  REQUIRE(WTERMSIG(st) == SIGINT);
  REQUIRE_FALSE(fs::exists(out));
  REQUIRE(stray_temporaries(d.path).empty());
}

TEST_CASE("re-running synth, aero, map, fit --json and analyze --json gives byte-identical output",
          "[unit]") {
  OutputsDir d;
  const std::string camp = d / "camp";
  // synth: the whole folder, twice into the same place.
  const std::string synth =
      kJavSimOut + " synth " + camp + " --throws 4 --seed 7 --force > /dev/null 2>&1";
  REQUIRE(run(synth) == 0);
  const auto s1 = snapshot(camp);
  REQUIRE(s1.size() >= 4 + 4 + 3);
  REQUIRE(run(synth) == 0);
  REQUIRE(snapshot(camp) == s1);
  REQUIRE(stray_temporaries(camp).empty());

  // aero: table and reduced folder.
  const std::string aero = kJavSimOut + " aero " + camp + "/wind_tunnel.csv -o " +
                           (d / "aero.csv") + " --reduced " + (d / "reduced") + " > /dev/null 2>&1";
  REQUIRE(run(aero) == 0);
  const std::string a1 = slurp(d / "aero.csv");
  const auto r1 = snapshot(d / "reduced");
  fs::remove_all(d / "reduced");
  REQUIRE(run(aero) == 0);
  REQUIRE(slurp(d / "aero.csv") == a1);
  REQUIRE(snapshot(d / "reduced") == r1);

  // map: also identical with 1 and 2 threads.
  const std::string map = kJavSimOut + " map --grid 9 --theta0 35,45 --out " + (d / "map.csv");
  REQUIRE(run(map + " --threads 2 2> /dev/null") == 0);
  const std::string m1 = slurp(d / "map.csv");
  REQUIRE(m1.size() > 100);
  REQUIRE(run(map + " --threads 2 2> /dev/null") == 0);
  REQUIRE(slurp(d / "map.csv") == m1);
  REQUIRE(run(map + " --threads 1 2> /dev/null") == 0);
  REQUIRE(slurp(d / "map.csv") == m1);

  // fit --json and analyze --json: stdout only (progress goes to stderr).
  for (const std::string cmd : {" fit " + camp + " --json", " analyze " + camp + " --json"}) {
    CAPTURE(cmd);
    REQUIRE(run(kJavSimOut + cmd + " > " + (d / "j1.json") + " 2> /dev/null") == 0);
    REQUIRE(run(kJavSimOut + cmd + " > " + (d / "j2.json") + " 2> /dev/null") == 0);
    const std::string j1 = slurp(d / "j1.json");
    REQUIRE(j1.size() > 10);
    REQUIRE(j1.front() == '{');
    REQUIRE(slurp(d / "j2.json") == j1);
  }
  REQUIRE(stray_temporaries(d.path).empty());
}
