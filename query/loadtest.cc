#include "query/loadtest.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;

enum Kind { kSymmetries, kGetPart, kList, kSimilar, kIndex, kUnknown, kKinds };
constexpr const char* kNames[kKinds] = {"GetSymmetries", "GetPart",   "ListParts",
                                        "FindSimilarParts", "IndexPart", "GetSymmetries(unknown)"};

struct Sample {
  double ms;
  absl::StatusCode code;
};

struct ClientLog {
  std::vector<Sample> samples[kKinds];
  std::string first_error[kKinds];
};

double Percentile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + i, v.end());
  return v[i];
}

}  // namespace

absl::StatusOr<LoadReport> RunLoad(const LoadOptions& o) {
  if (o.clients < 1 || o.clients > 1024)
    return absl::InvalidArgumentError("--clients must be in [1, 1024]");
  if (!(o.duration_s > 0)) return absl::InvalidArgumentError("--duration must be > 0");
  const double weights[kKinds] = {o.w_symmetries, o.w_get_part, o.w_list,
                                  o.w_similar,    o.w_index,    o.w_unknown};
  double total_weight = 0;
  for (double w : weights) {
    if (!(w >= 0)) return absl::InvalidArgumentError("--mix: weights must be >= 0");
    total_weight += w;
  }
  if (total_weight <= 0) return absl::InvalidArgumentError("--mix: all weights are 0");
  std::vector<std::string> uploads;  // file contents
  for (const std::string& f : o.upload_files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) return absl::InvalidArgumentError(absl::StrCat("--upload ", f, ": cannot be read"));
    std::ostringstream s;
    s << in.rdbuf();
    uploads.push_back(s.str());
  }
  if (o.w_index > 0 && uploads.empty())
    return absl::InvalidArgumentError("IndexPart in the mix needs --upload FILE");

  std::vector<std::string> parts = o.part_ids;
  if (parts.empty()) {
    absl::StatusOr<std::unique_ptr<QueryClient>> c = QueryClient::Connect(o.client);
    if (!c.ok()) return c.status();
    ListOptions list;
    list.page_size = kMaxPageSize;
    list.status = PartStatus::kIndexed;
    do {
      absl::StatusOr<RemoteListPage> page = (*c)->ListParts(list);
      if (!page.ok()) return page.status();
      for (const PartSummary& s : page->page.parts)
        // Parts uploaded by an earlier load run come and go: not queried.
        if (s.part_id.rfind("loadtest/", 0) != 0) parts.push_back(s.part_id);
      list.page_token = page->page.next_page_token;
    } while (!list.page_token.empty());
    if (parts.empty()) return absl::FailedPreconditionError("the server holds no indexed part");
  }
  if (o.sample_parts > 0 && parts.size() > static_cast<size_t>(o.sample_parts)) {
    std::mt19937_64 rng(o.seed);
    std::shuffle(parts.begin(), parts.end(), rng);
    parts.resize(static_cast<size_t>(o.sample_parts));
  }

  std::vector<ClientLog> logs(static_cast<size_t>(o.clients));
  std::vector<std::thread> threads;
  std::atomic<bool> failed_setup{false};
  const auto start = Clock::now();
  const auto stop = start + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(o.duration_s));
  for (int32_t t = 0; t < o.clients; ++t) {
    threads.emplace_back([&, t] {
      ClientLog& log = logs[static_cast<size_t>(t)];
      absl::StatusOr<std::unique_ptr<QueryClient>> client = QueryClient::Connect(o.client);
      if (!client.ok()) {
        failed_setup = true;
        return;
      }
      std::mt19937_64 rng(o.seed * 1000003u + static_cast<uint64_t>(t));
      std::discrete_distribution<int> pick(std::begin(weights), std::end(weights));
      std::uniform_int_distribution<size_t> part(0, parts.size() - 1);
      int64_t n = 0;
      while (Clock::now() < stop) {
        const int kind = pick(rng);
        const std::string& id = parts[part(rng)];
        const auto t0 = Clock::now();
        absl::Status s;
        switch (kind) {
          case kSymmetries:
            s = (*client)->GetSymmetries(id).status();
            break;
          case kGetPart:
            s = (*client)->GetPart(id).status();
            break;
          case kList: {
            ListOptions list;
            list.page_size = 50;
            s = (*client)->ListParts(list).status();
            break;
          }
          case kSimilar: {
            RemoteSimilarQuery q;
            q.part_id = id;
            q.top_k = o.similar_top_k;
            s = (*client)->FindSimilarParts(q).status();
            break;
          }
          case kIndex: {
            const size_t f = static_cast<size_t>(n) % uploads.size();
            const std::string stem =
                std::filesystem::path(o.upload_files[f]).stem().string();
            s = (*client)
                    ->IndexPart(absl::StrCat("loadtest/", t, "/", stem), uploads[f],
                                FormatFromExtension(o.upload_files[f]), /*reindex=*/true)
                    .status();
            break;
          }
          case kUnknown:
            s = (*client)->GetSymmetries(absl::StrCat("no-such-part-", n)).status();
            // The expected answer.
            s = absl::IsNotFound(s) ? absl::OkStatus()
                : s.ok()            ? absl::InternalError("an unknown part was found")
                                    : s;
            break;
        }
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        log.samples[kind].push_back({ms, s.code()});
        if (!s.ok() && log.first_error[kind].empty()) log.first_error[kind] = s.ToString();
        ++n;
        if (o.pause_ms > 0)
          std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(o.pause_ms));
      }
    });
  }
  for (std::thread& t : threads) t.join();
  if (failed_setup) return absl::InvalidArgumentError("a client could not be created");
  LoadReport report;
  report.clients = o.clients;
  report.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  report.parts = static_cast<int64_t>(parts.size());
  for (int k = 0; k < kKinds; ++k) {
    MethodStats m;
    m.method = kNames[k];
    std::vector<double> ok_ms;
    double sum = 0;
    for (const ClientLog& log : logs) {
      for (const Sample& s : log.samples[k]) {
        ++m.calls;
        if (s.code == absl::StatusCode::kOk) {
          ++m.ok;
          ok_ms.push_back(s.ms);
          sum += s.ms;
        } else {
          ++m.errors[absl::StatusCodeToString(s.code)];
        }
      }
      if (m.first_error.empty()) m.first_error = log.first_error[k];
    }
    if (m.calls == 0) continue;
    m.qps = static_cast<double>(m.ok) / report.wall_s;
    if (!ok_ms.empty()) {
      m.mean_ms = sum / static_cast<double>(ok_ms.size());
      m.max_ms = *std::max_element(ok_ms.begin(), ok_ms.end());
      m.p50_ms = Percentile(ok_ms, 0.50);
      m.p90_ms = Percentile(ok_ms, 0.90);
      m.p99_ms = Percentile(ok_ms, 0.99);
    }
    report.calls += m.calls;
    report.failed += m.calls - m.ok;
    report.methods.push_back(std::move(m));
  }
  return report;
}

std::string FormatLoadReport(const LoadReport& r) {
  std::string out = absl::StrFormat(
      "%d clients, %.1f s, %d parts queried; %d calls, %d failed\n", r.clients, r.wall_s, r.parts,
      r.calls, r.failed);
  absl::StrAppend(&out, absl::StrFormat("%-24s %8s %8s %9s %9s %9s %9s %9s %9s\n", "METHOD",
                                        "CALLS", "FAILED", "QPS", "MEAN_MS", "P50_MS", "P90_MS",
                                        "P99_MS", "MAX_MS"));
  for (const MethodStats& m : r.methods) {
    absl::StrAppend(&out, absl::StrFormat("%-24s %8d %8d %9.1f %9.3f %9.3f %9.3f %9.3f %9.3f\n",
                                          m.method, m.calls, m.calls - m.ok, m.qps, m.mean_ms,
                                          m.p50_ms, m.p90_ms, m.p99_ms, m.max_ms));
    for (const auto& [code, n] : m.errors)
      absl::StrAppend(&out, absl::StrFormat("    %s: %d\n", code, n));
    if (!m.first_error.empty()) absl::StrAppend(&out, "    first error: ", m.first_error, "\n");
  }
  return out;
}

}  // namespace isodex
