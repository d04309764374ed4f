#pragma once
// Fuzz targets for every parser a user's file reaches. Each target takes raw bytes, writes them
// where the parser expects a file, calls the parser and checks the contract:
//   - the parser either returns a value that satisfies the type's invariants (finite numbers,
//     sizes, ordering), or
//   - it throws turbojav::DataError / turbojav::InvalidInput (a clear message naming the file).
// Anything else (another exception type, an invariant broken, a sanitizer report, a crash) is a
// finding: the target calls fuzz_fail(), which prints the reason and aborts.
//
// The same targets are driven by fuzz_driver.cpp (a seeded random-mutation fuzzer that builds
// with g++ and runs in ctest) and, when built with clang, by libFuzzer (libfuzzer_entry.cpp).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace turbojav::fuzz {

/// One fuzz target: name (also the corpus sub-folder) and entry point.
struct Target {
  std::string name;
  void (*run)(const uint8_t* data, size_t size);
  /// Number of fuzz inputs the bounded ctest run uses (the video target is much slower).
  long default_runs;
};

/// Every target that was built (the calibration and video targets need the tracker).
const std::vector<Target>& targets();
const Target* find_target(const std::string& name);

/// Print "FUZZ FINDING [target]: what" to stderr and abort (so sanitizers, libFuzzer and the
/// driver all see a crash and keep the input).
[[noreturn]] void fuzz_fail(const std::string& target, const std::string& what);

/// A private scratch folder for this process (created on first use, removed at exit).
const std::string& scratch_dir();

/// Split a multi-file input into (relative path, content) pairs. Format: sections starting with a
/// line "=== <relative path>"; the text before the first such line is ignored. Paths are
/// sanitised (only [A-Za-z0-9_./-], no "..", no leading '/'), so a fuzzed input cannot write
/// outside the scratch folder.
std::vector<std::pair<std::string, std::string>> split_files(const std::string& text);

/// The bundled sample video the video target mutates (data/footage/sample_release.mp4).
std::string sample_video_path();

}  // namespace turbojav::fuzz
