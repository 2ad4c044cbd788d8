// Built when Cairo is absent: every part of horti-bench but the charts.

#include "core/error.h"
#include "reports/chart.h"

namespace horti::reports {

bool ChartsAvailable() { return false; }

std::string ComparisonChart(const Comparison&, ChartFormat) {
  throw InputError("--chart", "",
                   "this build draws no charts: install libcairo2-dev (scripts/setup.sh does) and "
                   "build again");
}

}  // namespace horti::reports
