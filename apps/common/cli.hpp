#pragma once
// Small command-line toolkit shared by jav_sim and jav_track: option parsing with generated
// --help, a sub-command registry, and the error -> exit-code policy (1 runtime, 2 usage).
#include <cfenv>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace turbojav::cli {

/// Wrong command-line usage: exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ArgParser {
 public:
  ArgParser(std::string prog, std::string summary)
      : prog_(std::move(prog)), summary_(std::move(summary)) {}

  ArgParser& positional(const std::string& name, const std::string& help, bool required = true) {
    pos_.push_back({name, help, required});
    return *this;
  }
  /// A value option, e.g. option("V0", "M/S", "release speed", "14.4"); default "" = unset.
  ArgParser& option(const std::string& name, const std::string& metavar, const std::string& help,
                    const std::string& dflt = "") {
    opts_.push_back({name, metavar, help, dflt, false});
    return *this;
  }
  ArgParser& flag(const std::string& name, const std::string& help) {
    opts_.push_back({name, "", help, "", true});
    return *this;
  }
  ArgParser& epilog(const std::string& text) {
    epilog_ = text;
    return *this;
  }

  /// Parse argv[first..]. Returns false if --help was given (help already printed to stdout).
  bool parse(int argc, char** argv, int first = 1) {
    for (int i = first; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "-h" || a == "--help") {
        std::cout << usage();
        return false;
      }
      if (a.rfind("--", 0) == 0 && a.size() > 2) {
        std::string name = a.substr(2), value;
        const auto eq = name.find('=');
        bool has_eq = eq != std::string::npos;
        if (has_eq) {
          value = name.substr(eq + 1);
          name = name.substr(0, eq);
        }
        const Opt* o = find(name);
        if (!o) throw UsageError("unknown option --" + name + " (see " + prog_ + " --help)");
        if (o->is_flag) {
          if (has_eq) throw UsageError("option --" + name + " takes no value");
          flags_[name] = true;
        } else {
          if (!has_eq) {
            if (i + 1 >= argc)
              throw UsageError("option --" + name + " needs a value (" + o->metavar + ")");
            value = argv[++i];
          }
          values_[name] = value;
        }
      } else if (a == "-o") {
        if (!find("out")) throw UsageError("unknown option -o");
        if (i + 1 >= argc) throw UsageError("option -o needs a value");
        values_["out"] = argv[++i];
      } else {
        args_.push_back(a);
      }
    }
    size_t required = 0;
    for (auto& p : pos_) required += p.required ? 1 : 0;
    if (args_.size() < required)
      throw UsageError("missing argument " + pos_[args_.size()].name + " (see " + prog_ +
                       " --help)");
    if (args_.size() > pos_.size())
      throw UsageError("unexpected argument '" + args_[pos_.size()] + "' (see " + prog_ +
                       " --help)");
    return true;
  }

  bool has(const std::string& name) const {
    return values_.count(name) || flags_.count(name) || !defaults(name).empty();
  }
  bool given(const std::string& name) const { return values_.count(name) || flags_.count(name); }
  bool flag_set(const std::string& name) const { return flags_.count(name) > 0; }
  std::string get(const std::string& name) const {
    auto it = values_.find(name);
    return it != values_.end() ? it->second : defaults(name);
  }
  double number(const std::string& name) const {
    const std::string s = get(name);
    if (s.empty()) throw UsageError("option --" + name + " is required");
    return parse_number(s, "--" + name);
  }
  long integer(const std::string& name) const {
    const double v = number(name);
    if (v != std::floor(v) || std::fabs(v) > 1e15)
      throw UsageError("option --" + name + " = " + get(name) + ", need a whole number");
    return static_cast<long>(v);
  }
  std::vector<double> numbers(const std::string& name) const {
    std::vector<double> out;
    std::stringstream ss(get(name));
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(parse_number(item, "--" + name));
    if (out.empty())
      throw UsageError("option --" + name + " needs a comma-separated list of numbers");
    return out;
  }
  const std::vector<std::string>& args() const { return args_; }
  std::string arg(size_t i) const { return i < args_.size() ? args_[i] : std::string(); }

  std::string usage() const {
    std::ostringstream os;
    os << "usage: " << prog_;
    for (auto& p : pos_) os << (p.required ? " " : " [") << p.name << (p.required ? "" : "]");
    os << " [options]\n\n" << summary_ << "\n";
    if (!pos_.empty()) {
      os << "\narguments:\n";
      for (auto& p : pos_) os << "  " << pad(p.name, 26) << p.help << "\n";
    }
    os << "\noptions:\n";
    for (auto& o : opts_) {
      std::string lhs = "--" + o.name + (o.is_flag ? "" : " " + o.metavar);
      os << "  " << pad(lhs, 26) << o.help;
      if (!o.dflt.empty()) os << " (default " << o.dflt << ")";
      os << "\n";
    }
    os << "  " << pad("-h, --help", 26) << "show this help and exit\n";
    if (!epilog_.empty()) os << "\n" << epilog_ << "\n";
    return os.str();
  }

  static double parse_number(const std::string& s, const std::string& what) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
      throw UsageError(what + " = '" + s + "', need a finite number");
    return v;
  }

 private:
  struct Pos {
    std::string name, help;
    bool required;
  };
  struct Opt {
    std::string name, metavar, help, dflt;
    bool is_flag;
  };
  const Opt* find(const std::string& n) const {
    for (auto& o : opts_)
      if (o.name == n) return &o;
    return nullptr;
  }
  std::string defaults(const std::string& n) const {
    const Opt* o = find(n);
    return o ? o->dflt : std::string();
  }
  static std::string pad(const std::string& s, size_t w) {
    return s.size() + 1 >= w ? s + "\n" + std::string(w + 2, ' ')
                             : s + std::string(w - s.size(), ' ');
  }
  std::string prog_, summary_, epilog_;
  std::vector<Pos> pos_;
  std::vector<Opt> opts_;
  std::vector<std::string> args_;
  std::map<std::string, std::string> values_;
  std::map<std::string, bool> flags_;
};

/// Sub-command registry: each cmd_*.cpp registers itself with a static Register object.
struct Command {
  std::string name, summary;
  std::function<int(int, char**)> run;
};
inline std::vector<Command>& registry() {
  static std::vector<Command> r;
  return r;
}
struct Register {
  Register(const std::string& name, const std::string& summary,
           std::function<int(int, char**)> fn) {
    registry().push_back({name, summary, std::move(fn)});
  }
};

/// Run fn, mapping exceptions to the documented exit codes: 2 usage, 1 everything else.
inline int guarded(const std::function<int()>& fn) {
  try {
    return fn();
  } catch (const UsageError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}

/// Turn on floating-point traps (invalid, divide-by-zero, overflow) for --fpe debugging.
inline void enable_fpe() { feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW); }

}  // namespace turbojav::cli
