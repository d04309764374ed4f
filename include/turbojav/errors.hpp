#pragma once
/// @file errors.hpp
/// @brief The three exception types of the engine (bound to Python as ValueError,
/// turbojav_core.DataError and turbojav_core.SolverError).
#include <sstream>
#include <stdexcept>
#include <string>

namespace turbojav {

/// A caller-supplied value breaks a rule: the message names field, value and rule.
class InvalidInput : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A file's content is unusable: the message names the file and line.
class DataError : public std::runtime_error {
 public:
  DataError(const std::string& file, long line, const std::string& what)
      : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " +
                           what),
        file_(file),
        line_(line) {}
  const std::string& file() const { return file_; }
  long line() const { return line_; }

 private:
  std::string file_;
  long line_;
};

/// A numerical solver gave up: carries the solver's flag and the time reached.
class SolverError : public std::runtime_error {
 public:
  SolverError(const std::string& what, int flag, double t_s)
      : std::runtime_error(what), flag_(flag), t_s_(t_s) {}
  int flag() const { return flag_; }
  double t_s() const { return t_s_; }

 private:
  int flag_;
  double t_s_;
};

namespace detail {
/// Throw InvalidInput("<field> = <value>, need <rule>") unless ok.
inline void require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (!ok) {
    std::ostringstream os;
    os.precision(10);
    os << field << " = " << value << ", need " << rule;
    throw InvalidInput(os.str());
  }
}
}  // namespace detail

}  // namespace turbojav
