#include "base/error.hpp"

namespace mesogran {

std::string InputError::where() const {
  std::string s;
  if (!file_.empty()) s += file_ + ":";
  if (line_ > 0) s += std::to_string(line_) + ":";
  if (!s.empty()) s += " ";
  if (!key_.empty()) s += "'" + key_ + "': ";
  return s + what();
}

namespace detail {

void require_failed(const std::string& msg, const char* cond, const char* file, int line) {
  throw InputError(msg + " (check '" + cond + "' failed at " + file + ":" + std::to_string(line) +
                   ")");
}

} // namespace detail

} // namespace mesogran
