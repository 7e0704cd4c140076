// Robustness of the mesh parsers: every corpus file, then a seeded mutation fuzz of them. Each
// result must be either a usable mesh (indices in range, finite coordinates, at least one
// triangle) or an error whose message starts with the name given. Crashes, hangs and
// out-of-bounds reads show up as a failed test run (and under -DTRIDEM_SANITIZE=ON as reports).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include "tridem/io/mesh_io.hpp"
#include "tridem/math/random.hpp"

namespace tridem {
namespace {

namespace fs = std::filesystem;

struct CorpusFile {
  std::string name;
  std::string bytes;
};

std::vector<CorpusFile> load_corpus() {
  std::vector<CorpusFile> files;
  for (const auto& e : fs::directory_iterator(fs::path(TRIDEM_SOURCE_DIR) / "fuzz" / "corpus")) {
    if (!e.is_regular_file()) continue;
    std::ifstream f(e.path(), std::ios::binary);
    files.push_back({e.path().filename().string(),
                     {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()}});
  }
  // Directory order is unspecified; sorting keeps the seeded run reproducible.
  std::sort(files.begin(), files.end(),
            [](const CorpusFile& a, const CorpusFile& b) { return a.name < b.name; });
  return files;
}

struct Tally {
  std::size_t meshes = 0, errors = 0;
};

// The contract of parse_stl / parse_obj on any input. Returns a description of the violation,
// or an empty string.
std::string violation(const Result<TriangleMesh>& r, std::string_view name, Tally& tally) {
  if (!r) {
    ++tally.errors;
    const std::string& m = r.error().message;
    if (m.size() <= name.size() || m.compare(0, name.size(), name) != 0)
      return "error message does not start with the name: '" + m + "'";
    return {};
  }
  ++tally.meshes;
  if (r->triangles.empty()) return "a mesh without triangles was returned";
  for (const auto& t : r->triangles)
    for (std::uint32_t v : t)
      if (v >= r->vertices.size()) return "index " + std::to_string(v) + " out of range";
  for (const Vec3& v : r->vertices)
    if (!is_finite(v)) return "non-finite vertex";
  return {};
}

// A file as printable text for a failure message (the input that broke the contract).
std::string escaped(std::string_view s) {
  std::string r;
  for (char ch : s.substr(0, 600)) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\n' || (c >= 0x20 && c < 0x7F)) {
      r += ch;
    } else {
      static constexpr char hex[] = "0123456789ABCDEF";
      r += "\\x";
      r += hex[c >> 4];
      r += hex[c & 0xF];
    }
  }
  return r;
}

void check_both(std::string_view bytes, const std::string& name, double scale, Tally& tally) {
  const std::string stl = violation(parse_stl(bytes, name, scale), name, tally);
  EXPECT_TRUE(stl.empty()) << "parse_stl: " << stl << "\ninput:\n" << escaped(bytes);
  const std::string obj = violation(parse_obj(bytes, name, scale), name, tally);
  EXPECT_TRUE(obj.empty()) << "parse_obj: " << obj << "\ninput:\n" << escaped(bytes);
}

TEST(MeshIoFuzz, CorpusFiles) {
  const std::vector<CorpusFile> corpus = load_corpus();
  ASSERT_GE(corpus.size(), 20u) << "fuzz/corpus is missing files";
  Tally tally;
  for (const CorpusFile& f : corpus)
    for (double scale : {1.0, 1e-300, 1e300}) check_both(f.bytes, "corpus/" + f.name, scale, tally);
  // The corpus holds valid files of both formats and broken ones: both outcomes must occur.
  EXPECT_GT(tally.meshes, 10u);
  EXPECT_GT(tally.errors, 10u);
  // Corpus naming: ascii_*, binary_*, obj_* are valid files of their format and must load;
  // broken_* and empty must be refused by their parser; found_* (inputs kept from libFuzzer
  // runs for their coverage) only have to honour the contract above.
  std::size_t valid = 0, broken = 0;
  for (const CorpusFile& f : corpus) {
    const bool is_stl = f.name.ends_with(".stl");
    if (f.name.starts_with("ascii_") || f.name.starts_with("binary_") ||
        f.name.starts_with("obj_")) {
      const Result<TriangleMesh> r =
          is_stl ? parse_stl(f.bytes, f.name) : parse_obj(f.bytes, f.name);
      EXPECT_TRUE(r) << f.name << ": " << r.error().message;
      ++valid;
    } else if (f.name.starts_with("broken_") || f.name == "empty") {
      EXPECT_FALSE(is_stl ? parse_stl(f.bytes, f.name) : parse_obj(f.bytes, f.name)) << f.name;
      ++broken;
    }
  }
  EXPECT_GE(valid, 10u);
  EXPECT_GE(broken, 10u);
}

// Values a number may be replaced with: the edges of every numeric check, and ordinary values
// so that many mutants stay valid and reach the end of the parsers.
// clang-format off
constexpr std::string_view nasty_numbers[] = {
    "nan", "-nan", "inf", "-inf", "1e999", "-1e-999", "1e308", "-1.7976931348623157e308", "0",
    "-0", "-1", "-2", "-9", "4294967295", "4294967296", "-4294967296", "9223372036854775807",
    "-9223372036854775808", "99999999999999999999", "1e38", "3.5e38", "1.", ".5", "+1", "0x10",
    "1e", "", "1/2/3", "1//", "-1/-1/-1", "1", "2", "3", "0.5", "-3.25", "1e-5", "123456.789",
    "7"};
// clang-format on
constexpr std::string_view tokens[] = {
    "solid", "endsolid", "facet", "normal", "outer", "loop", "vertex", "endloop", "endfacet",
    "v",     "f",        "vt",    "vn",     "#",     "/",    "//",     "\n",      "\r\n",
    " ",     "\t",       "curv",  "o x",    "\0",    "fo",   "l 1 2"};

class Mutator {
 public:
  Mutator(const std::vector<CorpusFile>& corpus, std::uint64_t seed)
      : corpus_(corpus), rng_(seed) {}

  std::size_t below(std::size_t n) { return n == 0 ? 0 : rng_.next_u64() % n; }

  std::string mutate() {
    std::string s = corpus_[below(corpus_.size())].bytes;
    // Mostly one mutation (the result often stays valid and reaches deep states), sometimes a few.
    const std::size_t rounds = below(2) == 0 ? 1 : 2 + below(3);
    for (std::size_t i = 0; i < rounds; ++i) mutate_once(s);
    // Bounded size keeps the run time bounded; the parsers are linear anyway.
    if (s.size() > 64 * 1024) s.resize(64 * 1024);
    return s;
  }

 private:
  void mutate_once(std::string& s) {
    switch (below(10)) {
      case 0:  // bit flip
        if (!s.empty()) s[below(s.size())] ^= static_cast<char>(1u << below(8));
        break;
      case 1:  // insert a random byte
        s.insert(s.begin() + static_cast<std::ptrdiff_t>(below(s.size() + 1)),
                 static_cast<char>(rng_.next_u64()));
        break;
      case 2:  // delete a run of bytes
        if (!s.empty()) {
          const std::size_t at = below(s.size());
          s.erase(at, 1 + below(std::min<std::size_t>(16, s.size() - at)));
        }
        break;
      case 3:  // truncate
        s.resize(below(s.size() + 1));
        break;
      case 4: {  // splice: a prefix of this file and a suffix of another
        const std::string& other = corpus_[below(corpus_.size())].bytes;
        s = s.substr(0, below(s.size() + 1)) + other.substr(below(other.size() + 1));
        break;
      }
      case 5:
      case 6:
        replace_number(s);
        break;
      case 7: {  // insert a keyword or separator
        const std::string_view t = tokens[below(std::size(tokens))];
        s.insert(below(s.size() + 1), t.empty() ? std::string(1, '\0') : std::string(t));
        break;
      }
      case 8: {  // duplicate a chunk (repeated lines/facets/records)
        if (s.empty()) break;
        const std::size_t at = below(s.size());
        const std::string chunk = s.substr(at, 1 + below(200));
        s.insert(below(s.size() + 1), chunk);
        break;
      }
      case 9:  // overwrite the binary STL count with something large or off by a little
        if (s.size() >= 84) {
          const std::uint32_t real = static_cast<std::uint32_t>((s.size() - 84) / 50);
          const std::uint32_t choices[] = {
              0xFFFFFFFFu, real + 1,    real - 1,
              real,        0x80000000u, static_cast<std::uint32_t>(rng_.next_u64())};
          const std::uint32_t n = choices[below(std::size(choices))];
          for (int i = 0; i < 4; ++i)
            s[80 + static_cast<std::size_t>(i)] = static_cast<char>(n >> (8 * i));
        }
        break;
    }
  }

  // Replaces one number-looking token (a run of digits, '.', '-', 'e') with a nasty value.
  void replace_number(std::string& s) {
    if (s.empty()) return;
    std::size_t at = below(s.size());
    auto numeric = [](char c) {
      return (c >= '0' && c <= '9') || c == '.' || c == '-' || c == 'e';
    };
    std::size_t tries = 0;
    while (!numeric(s[at]) && tries++ < 64) at = (at + 1) % s.size();
    if (!numeric(s[at])) return;
    std::size_t b = at, e = at;
    while (b > 0 && numeric(s[b - 1])) --b;
    while (e < s.size() && numeric(s[e])) ++e;
    s.replace(b, e - b, nasty_numbers[below(std::size(nasty_numbers))]);
  }

  const std::vector<CorpusFile>& corpus_;
  Random rng_;
};

TEST(MeshIoFuzz, SeededMutations) {
  const std::vector<CorpusFile> corpus = load_corpus();
  ASSERT_FALSE(corpus.empty());
  Mutator mutator(corpus, 20240611);
  constexpr double scales[] = {1.0, 1.0, 2.5, 1e-300, 1e300};
  constexpr int iterations = 20000;  // each through both parsers
  Tally tally;
  std::size_t total_bytes = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < iterations; ++i) {
    const std::string input = mutator.mutate();
    total_bytes += input.size();
    const double scale = scales[mutator.below(std::size(scales))];
    check_both(input, "fuzz#" + std::to_string(i), scale, tally);
    if (HasFailure()) break;  // one reported input is enough
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%d mutated inputs (%zu bytes), %zu meshes, %zu errors, %.2f s\n", iterations,
              total_bytes, tally.meshes, tally.errors, seconds);
  // Mutations must reach both outcomes, or the fuzz has degenerated into testing one path. Most
  // inputs give errors: each goes through both parsers (one of which always refuses it), and
  // most mutations break a file; about 2% of the parses give a mesh with this seed and corpus.
  EXPECT_GT(tally.meshes, 300u);
  EXPECT_GT(tally.errors, 10000u);
}

}  // namespace
}  // namespace tridem
