// Scene-file fuzzing: mutates the shipped scene files (wrong types, extremes, NaN/inf, deleted,
// duplicated and swapped lines, swapped sections, unknown keys) and runs each through
// `mesogran run FILE --check`. Every mutation must end with exit 0 (valid) or 2 (a message
// naming the problem) within the time limit: never a crash, an abort, another code or a hang.
//
//   fuzz_scenes MESOGRAN SCENE_DIR WORK_DIR [mutations=600] [seed=1] [workers=2]
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);)
    out.push_back(l);
  return out;
}

bool is_set(const std::string& l) {
  return l.find("set ") != std::string::npos && l.find('=') != std::string::npos &&
         l.find("set Scene") == std::string::npos;
}

// "m12.prm" (GCC 12 warns falsely on "m" + std::to_string(n)).
std::string name(const char* stem, int n, const char* ext) {
  std::string s(stem);
  s.append(std::to_string(n));
  s.append(ext);
  return s;
}

std::string with_value(const std::string& line, const std::string& v) {
  std::string out(line, 0, line.find('=') + 1);
  out.push_back(' ');
  out.append(v);
  return out;
}

const std::vector<std::string> kValues = {"nan",
                                          "NaN",
                                          "inf",
                                          "-inf",
                                          "1e308",
                                          "-1e308",
                                          "1e-320",
                                          "0",
                                          "-0",
                                          "-1",
                                          "2147483647",
                                          "-2147483648",
                                          "99999999999999999999",
                                          "1e9",
                                          "abc",
                                          "",
                                          "true",
                                          "1,2,3",
                                          "0x10",
                                          "1e",
                                          "--5",
                                          "3.5.5",
                                          "\"quoted\"",
                                          "disc",
                                          "pbc",
                                          "0.999999",
                                          "1.0000001",
                                          "1e-12"};

// One mutation of a scene file; describes it in what.
std::vector<std::string> mutate(std::vector<std::string> L, std::mt19937_64& rng,
                                std::string& what) {
  auto pick = [&](std::size_t n) {
    return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
  };
  std::vector<std::size_t> sets;
  for (std::size_t k = 0; k < L.size(); ++k)
    if (is_set(L[k])) sets.push_back(k);
  const int kind = static_cast<int>(pick(8));
  if (sets.empty()) {
    L.push_back("set Scene = biaxial");
    what = "extra Scene";
    return L;
  }
  const std::size_t k = sets[pick(sets.size())];
  switch (kind) {
  case 0:
  case 1: { // a value replaced
    const std::string v = kValues[pick(kValues.size())];
    L[k] = with_value(L[k], v);
    what = "value '" + v + "' on line " + std::to_string(k + 1);
    break;
  }
  case 2: // a line deleted
    what = "line " + std::to_string(k + 1) + " deleted";
    L.erase(L.begin() + static_cast<long>(k));
    break;
  case 3: // a line duplicated
    what = "line " + std::to_string(k + 1) + " duplicated";
    L.insert(L.begin() + static_cast<long>(k), L[k]);
    break;
  case 4: { // two lines swapped (may move a key into another section)
    const std::size_t j = pick(L.size());
    std::swap(L[k], L[j]);
    what = "lines " + std::to_string(k + 1) + " and " + std::to_string(j + 1) + " swapped";
    break;
  }
  case 5: { // a subsection name changed or an 'end' removed
    for (std::size_t j = pick(L.size()); j < L.size(); ++j)
      if (L[j].find("subsection") != std::string::npos) {
        if (pick(2)) L[j].push_back('s');
        if (L[j].back() != 's') {
          for (std::size_t e = j; e < L.size(); ++e)
            if (L[e].find("end") != std::string::npos) {
              L.erase(L.begin() + static_cast<long>(e));
              break;
            }
          what = "an end removed after line " + std::to_string(j + 1);
        } else {
          what = "subsection renamed on line " + std::to_string(j + 1);
        }
        return L;
      }
    what = "no subsection: value emptied";
    L[k] = with_value(L[k], "");
    break;
  }
  case 6: // an unknown key
    L.insert(L.begin() + static_cast<long>(k), "  set Colour of grains = red");
    what = "unknown key before line " + std::to_string(k + 1);
    break;
  default: { // numeric extreme scaled
    const std::string v = pick(2) ? "1e300" : "-1e-300";
    L[k] = with_value(L[k], v);
    what = "extreme '" + v + "' on line " + std::to_string(k + 1);
  }
  }
  return L;
}

// Starts argv with stderr to log and stdout to /dev/null; returns the child's pid.
pid_t start(const std::vector<std::string>& argv, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (!std::freopen(log.c_str(), "w", stderr) || !std::freopen("/dev/null", "w", stdout))
      _exit(127);
    std::vector<char*> args;
    for (const auto& a : argv)
      args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  return pid;
}

struct Job {
  pid_t pid;
  int n;
  std::string what, src;
  std::chrono::steady_clock::time_point t0;
};

} // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s MESOGRAN SCENE_DIR WORK_DIR [mutations] [seed]\n", argv[0]);
    return 2;
  }
  const std::string mesogran = fs::absolute(argv[1]).string();
  const fs::path scenes = argv[2], work = argv[3];
  const int total = argc > 4 ? std::atoi(argv[4]) : 600;
  std::mt19937_64 rng(argc > 5 ? std::strtoull(argv[5], nullptr, 10) : 1);
  fs::remove_all(work);
  fs::create_directories(work);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(scenes))
    if (e.path().extension() == ".prm") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  const int workers = argc > 6 ? std::max(1, std::atoi(argv[6])) : 2;
  const auto t0 = std::chrono::steady_clock::now();
  std::map<int, int> codes;
  int bad = 0, next = 0;
  std::vector<Job> jobs;
  auto finish = [&](const Job& j, int rc) {
    ++codes[rc];
    const fs::path f = work / name("m", j.n, ".prm");
    const std::string log = (work / name("m", j.n, ".log")).string();
    std::ifstream lg(log);
    std::string msg((std::istreambuf_iterator<char>(lg)), std::istreambuf_iterator<char>());
    const bool ok = rc == 0 || (rc == 2 && msg.find("input error") != std::string::npos);
    if (!ok || fs::exists(work / name("out", j.n, ""))) {
      ++bad;
      std::fprintf(stderr, "FAIL %s (%s from %s): exit %d%s\n  %s\n", f.c_str(), j.what.c_str(),
                   j.src.c_str(), rc, rc == -1 ? " (timeout)" : "", msg.c_str());
    } else {
      fs::remove(f);
      fs::remove(log);
    }
  };
  while (next < total || !jobs.empty()) {
    while (next < total && static_cast<int>(jobs.size()) < workers) {
      const fs::path& src = files[static_cast<std::size_t>(next) % files.size()];
      Job j{0, next, "", src.filename().string(), std::chrono::steady_clock::now()};
      const auto lines = mutate(lines_of(src), rng, j.what);
      const fs::path f = work / name("m", next, ".prm");
      {
        std::ofstream out(f);
        for (const auto& l : lines)
          out << l << "\n";
      }
      j.pid = start({mesogran, "run", f.string(), "--check", "--quiet", "--out",
                     (work / name("out", next, "")).string()},
                    (work / name("m", next, ".log")).string());
      jobs.push_back(j);
      ++next;
    }
    for (std::size_t k = 0; k < jobs.size();) {
      int status = 0;
      const pid_t r = waitpid(jobs[k].pid, &status, WNOHANG);
      int rc = -2;
      if (r == jobs[k].pid) {
        rc = WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status);
      } else if (std::chrono::steady_clock::now() - jobs[k].t0 > std::chrono::seconds(60)) {
        kill(jobs[k].pid, SIGKILL);
        waitpid(jobs[k].pid, &status, 0);
        rc = -1;
      }
      if (rc != -2) {
        finish(jobs[k], rc);
        jobs.erase(jobs.begin() + static_cast<long>(k));
      } else {
        ++k;
      }
    }
    usleep(2000);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%d mutations of %zu scene files in %.1f s:", total, files.size(), secs);
  for (const auto& [c, k] : codes)
    std::printf(" exit %d: %d;", c, k);
  std::printf(" %d failures\n", bad);
  return bad ? 1 : 0;
}
