// jav_sim: thin shell dispatching to the registered sub-commands (cmd_*.cpp).
#include <algorithm>
#include <cstring>
#include <iostream>

#include "cli.hpp"

using namespace turbojav::cli;

static void print_help() {
  auto cmds = registry();
  std::sort(cmds.begin(), cmds.end(), [](auto& a, auto& b) { return a.name < b.name; });
  std::cout
      << "usage: jav_sim COMMAND [options]\n\n"
         "Flight simulation, wind-tunnel reduction, model fitting and release optimisation\n"
         "for the turbo-jav. SI units; angles in degrees on the command line, phidot in rad/s.\n\n"
         "commands:\n";
  for (auto& c : cmds)
    std::cout << "  " << c.name << std::string(12 - std::min<size_t>(11, c.name.size()), ' ')
              << c.summary << "\n";
  std::cout
      << "\nglobal options (before the command):\n"
         "  --fpe       trap floating-point exceptions (debugging)\n"
         "\n'jav_sim COMMAND --help' explains each command. With --json, stdout holds only the "
         "JSON\n"
         "object; text, progress and warnings go to stderr. Exit codes: 0 ok, 1 runtime error\n"
         "(bad data, solver failure), 2 usage error, 3 partial result (see the command's help).\n";
}

int main(int argc, char** argv) {
  int first = 1;
  if (argc > 1 && std::strcmp(argv[1], "--fpe") == 0) {
    enable_fpe();
    ++first;
  }
  if (argc <= first) {
    print_help();
    return 2;
  }
  const std::string name = argv[first];
  if (name == "-h" || name == "--help" || name == "help") {
    print_help();
    return 0;
  }
  for (auto& c : registry())
    if (c.name == name) return guarded([&] { return c.run(argc - first, argv + first); });
  std::cerr << "error: unknown command '" << name << "' (see jav_sim --help)\n";
  return 2;
}
