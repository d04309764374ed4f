// libFuzzer entry (clang -fsanitize=fuzzer): one executable per target, chosen at compile time
// with -DTURBOJAV_FUZZ_TARGET_NAME="aero_csv". See tests/fuzz/CMakeLists.txt.
#include <cstdlib>
#include <iostream>

#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const turbojav::fuzz::Target* t = [] {
    const auto* p = turbojav::fuzz::find_target(TURBOJAV_FUZZ_TARGET_NAME);
    if (!p) {
      std::cerr << "unknown fuzz target " << TURBOJAV_FUZZ_TARGET_NAME << "\n";
      std::abort();
    }
    return p;
  }();
  t->run(data, size);
  return 0;
}
