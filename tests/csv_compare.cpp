// csv_compare A B FIRST LAST REL ABS: exit 0 when every row of the two CSV files agrees in
// columns FIRST..LAST (0-based) within |a - b| <= REL (|a| + |b|) / 2 + ABS; prints the worst.
// csv_compare --steps A COLUMN FROM STEP ABS: exit 0 when, from data row FROM (1-based) on,
// each row's COLUMN exceeds the previous row's by STEP within ABS.
// csv_compare --ratio A B LO HI: exit 0 when LO <= A / B <= HI (numbers, not files).
// csv_compare --curve A B X Y REL: exit 0 when every row of A whose column X lies inside B's
// range of X has column Y within REL (relative) of B's Y there, interpolated linearly in X
// (B's X monotone, increasing or decreasing); at least two rows compared.
// csv_compare --within A VALUE CENTRE SCALE K: exit 0 when every data row of A has
// |VALUE - CENTRE| <= K SCALE with SCALE > 0 (columns by name).
// csv_compare --range A COLUMN LO HI: exit 0 when every data row of A has LO <= COLUMN <= HI
// (column by name).
// For checks that need floating-point tolerances (CMake scripts only compare numbers).
#include <algorithm>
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

static int check_steps(char** argv) {
  const auto a = read(argv[2]);
  const std::size_t c = std::strtoul(argv[3], nullptr, 10),
                    from = std::strtoul(argv[4], nullptr, 10);
  const double step = std::atof(argv[5]), abs = std::atof(argv[6]);
  if (from < 2 || a.size() < from + 1) {
    std::fprintf(stderr, "%zu rows: nothing to check from row %zu\n", a.size(), from);
    return 1;
  }
  for (std::size_t r = from; r < a.size(); ++r) {
    if (c >= a[r].size() || c >= a[r - 1].size()) return 1;
    const double d = std::atof(a[r][c].c_str()) - std::atof(a[r - 1][c].c_str());
    if (!(std::fabs(d - step) <= abs)) {
      std::fprintf(stderr, "row %zu column %s: step %.12g, not %.12g\n", r, a[0][c].c_str(), d,
                   step);
      return 1;
    }
  }
  std::printf("every step of %s is %g\n", a[0][c].c_str(), step);
  return 0;
}

static int check_curve(char** argv) {
  const auto a = read(argv[2]), b = read(argv[3]);
  const std::size_t x = std::strtoul(argv[4], nullptr, 10), y = std::strtoul(argv[5], nullptr, 10);
  const double rel = std::atof(argv[6]);
  const auto at = [](const std::vector<std::string>& row, std::size_t c) {
    return c < row.size() ? std::atof(row[c].c_str()) : std::nan("");
  };
  int compared = 0;
  double worst = 0;
  for (std::size_t r = 1; r < a.size(); ++r) {
    const double xa = at(a[r], x), ya = at(a[r], y);
    for (std::size_t k = 2; k < b.size(); ++k) {
      const double x0 = at(b[k - 1], x), x1 = at(b[k], x);
      if (!(std::min(x0, x1) <= xa && xa <= std::max(x0, x1) && x1 != x0)) continue;
      const double yb = at(b[k - 1], y) + (xa - x0) / (x1 - x0) * (at(b[k], y) - at(b[k - 1], y));
      const double d = std::fabs(ya - yb) / std::fabs(yb);
      worst = std::max(worst, d);
      if (!(d <= rel)) {
        std::fprintf(stderr, "at %s = %.9g: %s %.9g against %.9g\n", a[0][x].c_str(), xa,
                     a[0][y].c_str(), ya, yb);
        return 1;
      }
      ++compared;
      break;
    }
  }
  if (compared < 2) {
    std::fprintf(stderr, "%d rows compared\n", compared);
    return 1;
  }
  std::printf("%d rows, worst relative difference %.3g\n", compared, worst);
  return 0;
}

static int check_within(char** argv) {
  const auto a = read(argv[2]);
  const double k = std::atof(argv[6]);
  if (a.size() < 2) return 1;
  std::size_t c[3];
  for (int i = 0; i < 3; ++i) {
    const auto it = std::find(a[0].begin(), a[0].end(), std::string(argv[3 + i]));
    if (it == a[0].end()) {
      std::fprintf(stderr, "no column %s\n", argv[3 + i]);
      return 1;
    }
    c[i] = static_cast<std::size_t>(it - a[0].begin());
  }
  double worst = 0;
  for (std::size_t r = 1; r < a.size(); ++r) {
    const auto at = [&](std::size_t j) {
      return c[j] < a[r].size() ? std::atof(a[r][c[j]].c_str()) : std::nan("");
    };
    const double d = std::fabs(at(0) - at(1)) / at(2);
    if (!(at(2) > 0 && d <= k)) {
      std::fprintf(stderr, "row %zu: %s %.9g, %s %.9g, %s %.9g\n", r, argv[3], at(0), argv[4],
                   at(1), argv[5], at(2));
      return 1;
    }
    worst = std::max(worst, d);
  }
  std::printf("%zu rows, worst |%s - %s| = %.3g %s\n", a.size() - 1, argv[3], argv[4], worst,
              argv[5]);
  return 0;
}

static int check_range(char** argv) {
  const auto a = read(argv[2]);
  const double lo = std::atof(argv[4]), hi = std::atof(argv[5]);
  if (a.size() < 2) {
    std::fprintf(stderr, "no rows in %s\n", argv[2]);
    return 1;
  }
  const auto it = std::find(a[0].begin(), a[0].end(), std::string(argv[3]));
  if (it == a[0].end()) {
    std::fprintf(stderr, "no column %s\n", argv[3]);
    return 1;
  }
  const auto c = static_cast<std::size_t>(it - a[0].begin());
  for (std::size_t r = 1; r < a.size(); ++r) {
    const double v = c < a[r].size() ? std::atof(a[r][c].c_str()) : std::nan("");
    if (!(v >= lo && v <= hi)) {
      std::fprintf(stderr, "row %zu: %s %.9g outside [%g, %g]\n", r, argv[3], v, lo, hi);
      return 1;
    }
  }
  std::printf("%zu rows of %s in [%g, %g]\n", a.size() - 1, argv[3], lo, hi);
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 6 && std::string(argv[1]) == "--range") return check_range(argv);
  if (argc == 7 && std::string(argv[1]) == "--within") return check_within(argv);
  if (argc == 7 && std::string(argv[1]) == "--curve") return check_curve(argv);
  if (argc == 7 && std::string(argv[1]) == "--steps") return check_steps(argv);
  if (argc == 6 && std::string(argv[1]) == "--ratio") {
    const double q = std::atof(argv[2]) / std::atof(argv[3]);
    const bool ok = q >= std::atof(argv[4]) && q <= std::atof(argv[5]);
    std::fprintf(ok ? stdout : stderr, "ratio %.6g\n", q);
    return ok ? 0 : 1;
  }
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
