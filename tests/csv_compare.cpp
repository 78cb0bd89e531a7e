// csv_compare A B FIRST LAST REL ABS: exit 0 when every row of the two CSV files agrees in
// columns FIRST..LAST (0-based) within |a - b| <= REL (|a| + |b|) / 2 + ABS; prints the worst.
// For checks that need floating-point tolerances (CMake scripts only compare numbers).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

static std::vector<std::vector<std::string>> read(const char* path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> r;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');)
      r.push_back(cell);
    rows.push_back(r);
  }
  return rows;
}

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: csv_compare A B FIRST LAST REL ABS\n");
    return 2;
  }
  const auto a = read(argv[1]), b = read(argv[2]);
  const std::size_t first = std::strtoul(argv[3], nullptr, 10),
                    last = std::strtoul(argv[4], nullptr, 10);
  const double rel = std::atof(argv[5]), abs = std::atof(argv[6]);
  if (a.size() != b.size() || a.size() < 2) {
    std::fprintf(stderr, "%zu rows against %zu\n", a.size(), b.size());
    return 1;
  }
  double worst = 0;
  for (std::size_t r = 1; r < a.size(); ++r)
    for (std::size_t c = first; c <= last; ++c) {
      if (c >= a[r].size() || c >= b[r].size()) return 1;
      const double x = std::atof(a[r][c].c_str()), y = std::atof(b[r][c].c_str());
      const double excess = std::fabs(x - y) / (rel * 0.5 * (std::fabs(x) + std::fabs(y)) + abs);
      if (!(excess <= 1)) {
        std::fprintf(stderr, "row %zu column %s: %s against %s\n", r, a[0][c].c_str(),
                     a[r][c].c_str(), b[r][c].c_str());
        return 1;
      }
      worst = std::fmax(worst, excess);
    }
  std::printf("agree: worst difference %.3g of the tolerance\n", worst);
  return 0;
}
