#pragma once

#include <stdexcept>
#include <string>

namespace palpa {

// The one error type that loading code throws: it names the file, the line (0 when the
// problem is not tied to a line) and the problem. `main` catches it and exits non-zero.
class LoadError : public std::runtime_error {
 public:
  LoadError(std::string file, int line, const std::string& problem)
      : std::runtime_error(format(file, line, problem)), m_file(std::move(file)), m_line(line) {}

  const std::string& file() const { return m_file; }
  int line() const { return m_line; }

 private:
  static std::string format(const std::string& file, int line, const std::string& problem) {
    return line > 0 ? file + ":" + std::to_string(line) + ": " + problem : file + ": " + problem;
  }

  std::string m_file;
  int m_line;
};

}  // namespace palpa
