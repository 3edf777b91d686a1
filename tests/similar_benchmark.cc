// Inter-model similarity speed (docs/performance.md): candidate ranking
// (descriptor k-NN over the FLANN index of a store, no geometry read) at
// 1,000 and 10,000 parts, p50 and p99 over random query parts; and the
// verification of one candidate pair of 100-face parts sampled at the
// indexer's default density.
//
// The stores are filled with generated records, not indexed models:
// indexing 10,000 models through detection would take hours on two cores.
// Each record has 4-40 faces with a small generated net (a few points per
// face with random curvatures on a random patch) and the descriptors
// ComputeDescriptors makes from that net, so the index holds descriptors
// of the real kind and dimension, spread like those of varied parts.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>

#include <unistd.h>

#include "core/descriptors.h"
#include "core/occt/brep_model.h"
#include "eval/models/part_families.h"
#include "core/occt/sampler.h"
#include "eval/models/shapes.h"
#include "query/similar_search.h"
#include "storage/sqlite_store.h"
#include "tests/util/files.h"
#include "tests/util/sampled_shape.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

// --eps X sets both SimilarOptions::approximate_global_eps and
// approximate_face_eps (for tuning them).
float eps_override = -1.0f;
// --store-dir DIR keeps the filled stores in DIR/parts-N.db and reuses one
// that holds its N records (the records are the same for a given N);
// without it they go to a temporary folder removed at exit.
std::string store_dir;

PartRecord GeneratedRecord(int i, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PartRecord r;
  r.part_id = "gen-" + std::to_string(i);
  r.source_path = r.part_id + ".step";
  r.sha256 = std::string(64, 'a');
  r.detector_version = "bench";
  const int faces = 4 + static_cast<int>(36 * u(rng));
  const double size = 10 + 200 * u(rng);
  SampleNet net;
  for (int f = 0; f < faces; ++f) {
    FaceInfo fi;
    fi.index = f;
    fi.surface = static_cast<SurfaceType>(static_cast<int>(u(rng) * 7));
    fi.area = size * size * (0.01 + 0.2 * u(rng));
    r.model.faces.push_back(fi);
    r.model.area += fi.area;
    const double k1 = fi.surface == SurfaceType::kPlane ? 0.0 : (u(rng) - 0.3) / (0.05 * size);
    const double k2 = std::min(k1, (u(rng) - 0.7) / (0.1 * size));
    const Vec3 origin(size * u(rng), size * u(rng), size * u(rng));
    for (int k = 0; k < 6; ++k) {
      SamplePoint p;
      p.position = origin + 0.2 * size * Vec3(u(rng), u(rng), 0.1 * u(rng));
      p.k1 = k1 * (1 + 0.05 * u(rng));
      p.k2 = k2 * (1 + 0.05 * u(rng));
      if (p.k2 > p.k1) std::swap(p.k1, p.k2);
      p.umbilic = std::abs(p.k1 - p.k2) < 1e-9;
      p.face = f;
      r.model.bbox.Add(p.position);
      net.points.push_back(p);
    }
  }
  r.model.diagonal = r.model.bbox.Diagonal();
  r.detection.spacing = size / 50;
  r.signatures = SignaturesFromNet(net);
  Descriptors d = ComputeDescriptors(net, r.model);
  r.descriptors.global = d.global;
  r.descriptors.per_face = d.per_face;
  return r;
}

struct BenchStore {
  fs::path dir;
  std::string db;
  std::unique_ptr<SqliteStore> store;
  std::unique_ptr<SimilarSearch> search;  // default options
  std::unique_ptr<SimilarSearch> exact;   // every index searched exactly
  int n = 0;
  double fill_s = 0.0;        // the Puts
  double snapshot_bytes = 0;  // resident memory the search's snapshot added
};

// Resident set size of this process, bytes (0 when /proc cannot be read).
double ResidentBytes() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  in >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

struct Stores {
  std::map<int, std::unique_ptr<BenchStore>> by_size;
  ~Stores() {
    for (auto& [n, s] : by_size) {
      if (!s) continue;
      const fs::path dir = s->dir;
      const bool temporary = store_dir.empty();
      s.reset();  // closes the store before its files go
      std::error_code ec;
      if (temporary) fs::remove_all(dir, ec);
    }
  }
};

BenchStore& StoreOf(int n) {
  static Stores stores;
  auto& s = stores.by_size[n];
  if (s) return *s;
  s = std::make_unique<BenchStore>();
  s->n = n;
  if (store_dir.empty()) {
    s->dir = testing::MakeTempDir("bench-similar-" + std::to_string(n));
    s->db = (s->dir / "parts.db").string();
  } else {
    s->dir = store_dir;
    fs::create_directories(s->dir);
    s->db = (s->dir / ("parts-" + std::to_string(n) + ".db")).string();
  }
  s->store = *SqliteStore::Open(s->db);
  absl::StatusOr<int64_t> held = s->store->Count();
  const int first = held.ok() && *held == n ? n : 0;  // reused whole, or refilled
  if (first == 0 && held.ok() && *held > 0) {
    s->store.reset();
    for (const char* suffix : {"", "-wal", "-shm", ".face_descriptor.idx", ".global_descriptor.idx"})
      fs::remove(s->db + suffix);
    s->store = *SqliteStore::Open(s->db);
  }
  std::mt19937_64 rng(n);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = first; i < n; ++i) {
    absl::Status st = s->store->Put(GeneratedRecord(i, rng));
    if (!st.ok()) std::abort();
    if (n >= 100000 && (i + 1) % 100000 == 0)
      std::fprintf(stderr, "bench_similar: %d/%d records stored\n", i + 1, n);
  }
  s->fill_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double before = ResidentBytes();
  SimilarOptions defaults;
  if (eps_override >= 0.0f)
    defaults.approximate_global_eps = defaults.approximate_face_eps = eps_override;
  s->search = *OpenSimilarSearch(*s->store, s->db, defaults);
  s->snapshot_bytes = ResidentBytes() - before;
  SimilarOptions exact;
  exact.approximate_above = 0;
  s->exact = *OpenSimilarSearch(*s->store, s->db, exact);
  return *s;
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

// Ranking latency with the default options (range 2 == 0: every index
// searched exactly, SimilarOptions::approximate_above = 0), and the recall
// of the default ranking against the exact one on the same query: the
// fraction of the exact ranking's parts (the `want` candidates a query
// verifies) the default ranking also returns, and the fraction of queries
// whose best candidate is the same.
void BM_RankCandidates(benchmark::State& state) {
  BenchStore& s = StoreOf(static_cast<int>(state.range(0)));
  const bool faces = state.range(1) != 0;
  const bool exact = state.range(2) == 0;
  const SimilarSearch& search = exact ? *s.exact : *s.search;
  std::mt19937_64 rng(42);
  std::vector<double> ms;
  int64_t wanted = 0, found = 0, queries = 0, same_first = 0;
  for (auto _ : state) {
    SimilarQuery q;
    q.part_id = "gen-" + std::to_string(rng() % s.n);
    q.rank_only = true;
    if (faces) q.faces = {0, 1, 2};
    const auto t0 = std::chrono::steady_clock::now();
    absl::StatusOr<SimilarResponse> r = search.Find(q, *s.store);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                     .count());
    if (!r.ok() || r->ranked_part_ids.empty()) {
      state.SkipWithError("ranking failed");
      break;
    }
    benchmark::DoNotOptimize(r);
    if (exact) continue;
    state.PauseTiming();
    absl::StatusOr<SimilarResponse> truth = s.exact->Find(q, *s.store);
    if (!truth.ok()) {
      state.SkipWithError("exact ranking failed");
      break;
    }
    const std::vector<std::string>& got = r->ranked_part_ids;
    for (const std::string& id : truth->ranked_part_ids)
      found += std::find(got.begin(), got.end(), id) != got.end() ? 1 : 0;
    wanted += static_cast<int64_t>(truth->ranked_part_ids.size());
    same_first += !truth->ranked_part_ids.empty() && truth->ranked_part_ids[0] == got[0] ? 1 : 0;
    ++queries;
    state.ResumeTiming();
  }
  state.counters["p50_ms"] = Percentile(ms, 0.5);
  state.counters["p99_ms"] = Percentile(ms, 0.99);
  if (!exact && queries > 0) {
    state.counters["recall"] = static_cast<double>(found) / static_cast<double>(wanted);
    state.counters["same_first"] = static_cast<double>(same_first) / static_cast<double>(queries);
  }
  state.counters["parts"] = s.n;
  state.counters["snapshot_B_per_part"] = s.snapshot_bytes / s.n;
  state.counters["db_B_per_part"] =
      static_cast<double>(fs::file_size(s.db)) / static_cast<double>(s.n);
  state.counters["fill_s"] = s.fill_s;
}
BENCHMARK(BM_RankCandidates)
    ->Args({1000, 0, 1})
    ->Args({10000, 0, 1})
    ->Args({1000, 1, 1})
    ->Args({10000, 1, 1})
    ->Iterations(400)
    ->Unit(benchmark::kMillisecond);

// A 100-face part: a filleted block with 90 through holes and a free-form
// cap, and a moved copy of it, sampled like `isodex index` does by default.
struct PairFixture {
  PartRecord a, b;
  int faces = 0;
};

// The part sampled at the indexer's default density (aborts on error: a
// benchmark fixture cannot fail a test).
PartRecord Sampled(const TopoDS_Shape& shape, const std::string& id) {
  absl::StatusOr<PartRecord> r = testing::RecordOfShape(shape, id, SamplingOptions{});
  if (!r.ok()) std::abort();
  return *std::move(r);
}

PairFixture& Pair() {
  static PairFixture* f = [] {
    FamilyPartParams p;
    p.dx = 300;
    p.dy = 200;
    p.dz = 12;
    p.fillet = 6;
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 9; ++j)
        p.holes.push_back({20 + 28.5 * i + 4 * u(rng), 20 + 20 * j + 3 * u(rng), 3 + 3 * u(rng)});
    p.cap_x0 = 20;
    p.cap_y0 = 20;
    p.cap_x = 200;
    p.cap_y = 150;
    p.cap_amplitude = 25;
    p.cap_seed = 3;
    const TopoDS_Shape shape = BuildFamilyPart(p);
    const RigidTransform motion = RigidTransform::Translation(Vec3(400, 100, -50))
                                      .Compose(RigidTransform::Rotation(Vec3(1, -2, 0.5), 0.9));
    auto* out = new PairFixture;
    out->a = Sampled(shape, "a");
    out->b = Sampled(shapes::Transformed(shape, motion), "b");
    out->faces = static_cast<int>(out->a.model.faces.size());
    return out;
  }();
  return *f;
}

void BM_VerifyPair(benchmark::State& state) {
  PairFixture& f = Pair();
  double coverage = 0.0;
  for (auto _ : state) {
    absl::StatusOr<std::optional<SimilarResult>> r =
        VerifyCandidate(f.a, {}, f.b, MirroredMode::kInclude);
    if (!r.ok() || !r->has_value()) {
      state.SkipWithError("verification failed");
      break;
    }
    coverage = std::min((*r)->coverage_query, (*r)->coverage_candidate);
  }
  state.counters["faces"] = f.faces;
  state.counters["points"] = static_cast<double>(f.a.signatures.size());
  int64_t points = 0;
  for (const FaceSignatures& s : f.a.signatures) points += static_cast<int64_t>(s.points.size());
  state.counters["points"] = static_cast<double>(points);
  state.counters["min_coverage"] = coverage;
}
BENCHMARK(BM_VerifyPair)->Iterations(5)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace isodex

// --large also ranks at 100,000 and 1,000,000 parts (issue 16's vault
// sizes), exactly and with the default options (approximate above
// SimilarOptions::approximate_above rows; --eps X to try another eps). Filling those stores takes minutes and a few GiB, so they are
// not part of the default run (`make bench`); scripts/bench-vault runs them.
int main(int argc, char** argv) {
  bool large = false;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--large")
      large = true;
    else if (std::string(argv[i]) == "--eps" && i + 1 < argc)
      isodex::eps_override = std::stof(argv[++i]);
    else if (std::string(argv[i]) == "--store-dir" && i + 1 < argc)
      isodex::store_dir = argv[++i];
    else
      argv[kept++] = argv[i];
  }
  argc = kept;
  if (large)
    benchmark::RegisterBenchmark("BM_RankCandidatesLarge", isodex::BM_RankCandidates)
        ->Args({100000, 0, 0})
        ->Args({100000, 0, 1})
        ->Args({100000, 1, 0})
        ->Args({100000, 1, 1})
        ->Args({1000000, 0, 0})
        ->Args({1000000, 0, 1})
        ->Args({1000000, 1, 0})
        ->Args({1000000, 1, 1})
        ->Iterations(400)
        ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
