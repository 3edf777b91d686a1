// What a batch shows while it runs: on a terminal a live progress bar
// (done / total, rate, ETA, failures), otherwise one log line per model;
// and the final summary.
#ifndef ISODEX_INDEXER_PROGRESS_H_
#define ISODEX_INDEXER_PROGRESS_H_

#include <cstdio>
#include <string>

#include "indexer/indexer.h"

namespace isodex {

// "[12/41] indexed occ/bottle (71 faces, 3 symmetries, 2.1 s)",
// "[13/41] failed occ/edge: <reason>", "[14/41] skipped occ/nut (unchanged)".
std::string FormatJobLine(const JobReport& report, const IndexProgress& progress);

// One line of at most `width` columns: a bar, done/total, the rate of
// models run (indexed or failed) per minute, the ETA and the failures.
std::string FormatProgressBar(const IndexProgress& progress, int width);

// "4m10s", "1h02m", "12s", "0.4s".
std::string FormatDuration(double seconds);

// Counts, wall time, rate, the time in workers and in the store, and
// every failure with its reason; several lines, each ending in '\n'.
std::string FormatSummary(const IndexSummary& summary);

class ProgressPrinter : public IndexObserver {
 public:
  // `terminal`: redraw one bar line in place on `out` (failures are
  // printed above it); otherwise one FormatJobLine per model. `out` is
  // not owned.
  ProgressPrinter(std::FILE* out, bool terminal, int width = 80);
  void OnJob(const JobReport& report, const IndexProgress& progress) override;
  void OnTick(const IndexProgress& progress) override;
  // Erases the bar (terminal); call before printing the summary.
  void Finish();

 private:
  void Draw(const IndexProgress& progress);
  std::FILE* out_;
  bool terminal_;
  int width_;
  bool drawn_ = false;
};

}  // namespace isodex

#endif  // ISODEX_INDEXER_PROGRESS_H_
