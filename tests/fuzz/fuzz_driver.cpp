// Seeded random-mutation fuzzer for the targets of fuzz_targets.hpp (builds with g++, runs in
// ctest, reproducible: the same --seed and --runs give the same inputs).
//
//   turbojav_fuzz TARGET [--runs N] [--seed S] [--max-seconds T] [--max-len B] PATH...
//   turbojav_fuzz --list
//
// PATHs are seed files or folders of seed files. Every seed is first run as is (so the corpus,
// including the inputs of past findings, is a regression test), then N mutated inputs (default:
// the target's bounded ctest count). Mutations: bit flips, interesting bytes, range delete /
// duplicate / insert, truncation, line delete / duplicate / swap, number tokens replaced by
// edge values (nan, inf, 1e308, -0, huge integers, empty, text), splicing two seeds. A finding
// aborts the process (the input is kept in the printed scratch folder as last_input).
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_targets.hpp"

namespace fs = std::filesystem;
using turbojav::fuzz::Target;

namespace {

using Bytes = std::string;

Bytes slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

class Mutator {
 public:
  explicit Mutator(uint64_t seed) : rng_(seed) {}

  size_t below(size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<size_t>(0, n - 1)(rng_);
  }

  Bytes mutate(const std::vector<Bytes>& seeds, size_t max_len) {
    Bytes b = seeds[below(seeds.size())];
    const size_t n_ops = 1 + below(4);
    for (size_t k = 0; k < n_ops; ++k) one(b, seeds);
    if (b.size() > max_len) b.resize(max_len);
    return b;
  }

 private:
  void one(Bytes& b, const std::vector<Bytes>& seeds) {
    static const char kBytes[] = {'\0', '\xff', ',', '\n', '\r', '"', '-', '.', 'e',  '{',
                                  '}',  '[',    ']', ':',  ' ',  '0', '9', '#', '\t', '\x80'};
    static const char* kTokens[] = {"nan",
                                    "NaN",
                                    "inf",
                                    "-inf",
                                    "1e308",
                                    "-1e308",
                                    "1e999",
                                    "4.9e-324",
                                    "0",
                                    "-0",
                                    "",
                                    "abc",
                                    "99999999999999999999",
                                    "2147483648",
                                    "-2147483649",
                                    "1e-300",
                                    "0x1p3",
                                    " 1",
                                    "+5",
                                    "1,2",
                                    "\"x\"",
                                    "null",
                                    "true",
                                    "[]",
                                    "{}",
                                    "89",
                                    "-89",
                                    "90",
                                    "180",
                                    "1e6",
                                    "-1"};
    switch (below(b.empty() ? 2 : 12)) {
      case 0: {  // insert an interesting byte
        b.insert(b.begin() + static_cast<long>(below(b.size() + 1)), kBytes[below(sizeof kBytes)]);
        break;
      }
      case 1: {  // splice: the head of this input and the tail of another seed
        const Bytes& o = seeds[below(seeds.size())];
        const size_t cut = below(b.size() + 1), from = below(o.size() + 1);
        b = b.substr(0, cut) + o.substr(from);
        break;
      }
      case 2:
        b[below(b.size())] ^= static_cast<char>(1u << below(8));
        break;
      case 3:
        b[below(b.size())] = kBytes[below(sizeof kBytes)];
        break;
      case 4: {  // delete a range
        const size_t at = below(b.size()), len = 1 + below(std::min<size_t>(64, b.size() - at));
        b.erase(at, len);
        break;
      }
      case 5: {  // duplicate a range
        const size_t at = below(b.size()), len = 1 + below(std::min<size_t>(256, b.size() - at));
        b.insert(below(b.size() + 1), b.substr(at, len));
        break;
      }
      case 6:
        b.resize(below(b.size()));
        break;
      case 7:
      case 8:
      case 9: {  // replace a number token by an edge value
        std::vector<std::pair<size_t, size_t>> toks;
        for (size_t i = 0; i < b.size();) {
          if (std::isdigit(static_cast<unsigned char>(b[i])) || b[i] == '-' || b[i] == '.') {
            size_t j = i;
            while (j < b.size() && (std::isalnum(static_cast<unsigned char>(b[j])) || b[j] == '-' ||
                                    b[j] == '.' || b[j] == '+'))
              ++j;
            toks.emplace_back(i, j - i);
            i = j;
          } else {
            ++i;
          }
          if (toks.size() > 4096) break;
        }
        if (toks.empty()) break;
        const auto [at, len] = toks[below(toks.size())];
        b.replace(at, len, kTokens[below(sizeof kTokens / sizeof *kTokens)]);
        break;
      }
      default: {  // line operations
        std::vector<size_t> starts{0};
        for (size_t i = 0; i < b.size(); ++i)
          if (b[i] == '\n' && i + 1 < b.size()) starts.push_back(i + 1);
        auto line = [&](size_t k) {
          const size_t s = starts[k];
          const size_t e = k + 1 < starts.size() ? starts[k + 1] : b.size();
          return std::make_pair(s, e - s);
        };
        const auto [s, len] = line(below(starts.size()));
        const size_t op = below(3);
        if (op == 0) {
          b.erase(s, len);
        } else if (op == 1) {
          b.insert(s, b.substr(s, len));
        } else {
          const auto [s2, len2] = line(below(starts.size()));
          if (s2 > s + len) {
            const Bytes a = b.substr(s, len), c = b.substr(s2, len2);
            b.replace(s2, len2, a);
            b.replace(s, len, c);
          }
        }
      }
    }
  }

  std::mt19937_64 rng_;
};

int usage() {
  std::cerr << "usage: turbojav_fuzz TARGET [--runs N] [--seed S] [--max-seconds T] [--max-len B] "
               "PATH...\n       turbojav_fuzz --list\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "--list") == 0) {
    for (const auto& t : turbojav::fuzz::targets()) std::cout << t.name << "\n";
    return 0;
  }
  if (argc < 2) return usage();
  const Target* target = turbojav::fuzz::find_target(argv[1]);
  if (!target) {
    std::cerr << "error: unknown fuzz target '" << argv[1] << "' (see --list)\n";
    return 2;
  }
  long runs = target->default_runs;
  uint64_t seed = 1;
  double max_seconds = 0.0;
  size_t max_len = 0;
  std::vector<fs::path> paths;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--runs")
      runs = std::stol(value());
    else if (a == "--seed")
      seed = std::stoull(value());
    else if (a == "--max-seconds")
      max_seconds = std::stod(value());
    else if (a == "--max-len")
      max_len = std::stoul(value());
    else if (a.rfind("--", 0) == 0)
      return usage();
    else
      paths.emplace_back(a);
  }
  std::vector<Bytes> seeds;
  std::vector<std::string> names;
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
      std::sort(files.begin(), files.end());  // stable order: reproducible runs
      for (const auto& f : files) {
        seeds.push_back(slurp(f));
        names.push_back(f.string());
      }
    } else if (fs::is_regular_file(p, ec)) {
      seeds.push_back(slurp(p));
      names.push_back(p.string());
    } else {
      std::cerr << "error: no such seed file or folder: " << p << "\n";
      return 2;
    }
  }
  if (seeds.empty()) {
    std::cerr << "error: no seed inputs\n";
    return 2;
  }
  if (max_len == 0) {
    size_t biggest = 0;
    for (const auto& s : seeds) biggest = std::max(biggest, s.size());
    max_len = std::max<size_t>(4096, biggest + biggest / 4);
  }
  const std::string last = turbojav::fuzz::scratch_dir() + "/last_input";
  std::cerr << "[fuzz] target " << target->name << ": " << seeds.size() << " seed(s), " << runs
            << " mutated run(s), seed " << seed << "; a crashing input is kept in " << last << "\n";
  auto run_one = [&](const Bytes& b) {
    {
      std::ofstream out(last, std::ios::binary | std::ios::trunc);
      out << b;
    }
    target->run(reinterpret_cast<const uint8_t*>(b.data()), b.size());
  };
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < seeds.size(); ++i) run_one(seeds[i]);
  Mutator m(seed);
  long done = 0;
  for (; done < runs; ++done) {
    if (max_seconds > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > max_seconds)
      break;
    run_one(m.mutate(seeds, max_len));
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cerr << "[fuzz] target " << target->name << ": " << seeds.size() << " seed(s) + " << done
            << " mutated input(s) in " << secs << " s, no finding\n";
  std::filesystem::remove(last);
  return 0;
}
