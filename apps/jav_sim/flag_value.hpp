#pragma once
// A flag's value through the library's parser, its InvalidInput turned into the CLI's usage
// error naming the flag ("--global: global algorithm 'x', need ..."; exit status 2).
#include <string>

#include "cli.hpp"
#include "turbojav/errors.hpp"

namespace turbojav::cli {

/// parse(p.get(flag)); @throws UsageError "--<flag>: <message>" on InvalidInput
template <class Parse>
auto flag_value(const ArgParser& p, const char* flag, Parse parse) {
  try {
    return parse(p.get(flag));
  } catch (const InvalidInput& e) {
    throw UsageError(std::string("--") + flag + ": " + e.what());
  }
}

}  // namespace turbojav::cli
