#include "indexer/progress.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace isodex {
namespace {

// Models run (not skipped) per second so far; 0 before the first.
double RunRate(const IndexProgress& p) {
  const int64_t run = p.indexed + p.failed;
  // Shared batch: about as fast in every indexer as in this one.
  return run > 0 && p.elapsed_s > 0 ? std::max(p.indexers, 1) * run / p.elapsed_s : 0.0;
}

}  // namespace

std::string FormatDuration(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "?";
  if (s < 10) return absl::StrFormat("%.1fs", s);
  const int64_t t = static_cast<int64_t>(std::llround(s));
  if (t < 60) return absl::StrFormat("%ds", t);
  if (t < 3600) return absl::StrFormat("%dm%02ds", t / 60, t % 60);
  return absl::StrFormat("%dh%02dm", t / 3600, (t % 3600) / 60);
}

std::string FormatJobLine(const JobReport& r, const IndexProgress& p) {
  const std::string head = absl::StrFormat("[%d/%d] %s %s", p.done, p.total,
                                           JobOutcomeName(r.outcome), r.part_id);
  switch (r.outcome) {
    case JobOutcome::kIndexed:
      return absl::StrFormat("%s (%d faces, %d symmetries, %.1f s)", head, r.faces, r.symmetries,
                             r.seconds);
    case JobOutcome::kSkipped:
      return head + " (unchanged)";
    case JobOutcome::kFailed:
      return absl::StrCat(head, ": ", r.reason);
  }
  return head;
}

std::string FormatProgressBar(const IndexProgress& p, int width) {
  const double rate = RunRate(p);
  const int64_t left = p.total - p.done;
  std::string eta = left == 0 ? "0s" : rate > 0 ? FormatDuration(left / rate) : "?";
  std::string tail = absl::StrFormat(" %d/%d  %.1f/min  ETA %s  failed %d", p.done, p.total,
                                     60.0 * rate, eta, p.failed);
  if (p.indexers > 1) absl::StrAppend(&tail, absl::StrFormat("  %d indexers", p.indexers));
  const int bar = std::clamp(width - static_cast<int>(tail.size()) - 2, 0, 40);
  std::string out;
  if (bar >= 5) {
    const int filled =
        p.total > 0 ? static_cast<int>(std::floor(bar * static_cast<double>(p.done) / p.total)) : 0;
    out = absl::StrCat("[", std::string(filled, '#'), std::string(bar - filled, '.'), "]");
  }
  out += tail;
  if (static_cast<int>(out.size()) > width && width > 0) out.resize(width);
  return out;
}

std::string FormatSummary(const IndexSummary& s) {
  const int64_t run = s.indexed + s.failed;
  std::string out = absl::StrFormat("indexed %d, skipped %d, failed %d in %s", s.indexed,
                                    s.skipped, s.failed, FormatDuration(s.wall_s));
  if (run > 0 && s.wall_s > 0) absl::StrAppend(&out, absl::StrFormat(" (%.1f models/min)", 60.0 * run / s.wall_s));
  absl::StrAppend(&out, "\n");
  if (run > 0 || s.storage_s > 0) {
    absl::StrAppend(&out, absl::StrFormat("time: workers %.1f s (read, sample, detect), store %.2f s",
                                          s.worker_s, s.storage_s));
    if (s.worker_s > 0)
      absl::StrAppend(&out, absl::StrFormat(" (%.2f%% of the workers' time)", 100.0 * s.storage_s / s.worker_s));
    absl::StrAppend(&out, absl::StrFormat("; %d faces indexed\n", s.faces));
  }
  if (!s.failures.empty()) {
    absl::StrAppend(&out, "failed:\n");
    for (const auto& [id, reason] : s.failures) absl::StrAppend(&out, "  ", id, ": ", reason, "\n");
  }
  return out;
}

ProgressPrinter::ProgressPrinter(std::FILE* out, bool terminal, int width)
    : out_(out), terminal_(terminal), width_(width) {}

void ProgressPrinter::Draw(const IndexProgress& progress) {
  std::fprintf(out_, "\r\033[K%s", FormatProgressBar(progress, width_ - 1).c_str());
  std::fflush(out_);
  drawn_ = true;
}

void ProgressPrinter::OnJob(const JobReport& report, const IndexProgress& progress) {
  if (!terminal_) {
    std::fprintf(out_, "%s\n", FormatJobLine(report, progress).c_str());
    std::fflush(out_);
    return;
  }
  if (report.outcome == JobOutcome::kFailed) {
    std::fprintf(out_, "\r\033[K%s\n", FormatJobLine(report, progress).c_str());
    drawn_ = false;
  }
  Draw(progress);
}

void ProgressPrinter::OnTick(const IndexProgress& progress) {
  if (terminal_) Draw(progress);
}

void ProgressPrinter::Finish() {
  if (terminal_ && drawn_) {
    std::fprintf(out_, "\r\033[K");
    std::fflush(out_);
    drawn_ = false;
  }
}

}  // namespace isodex
