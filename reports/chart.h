#pragma once

// The comparison chart: for SR, TCR and SPL, each candidate's paired difference from the baseline
// with its interval, overall and per category (a forest plot), drawn with Cairo as PNG or SVG.

#include <string>

#include "reports/compare.h"

namespace horti::reports {

enum class ChartFormat { kPng, kSvg };

// The format a chart file's extension names (.png, .svg); throws InputError naming `flag`
// otherwise.
ChartFormat ChartFormatForPath(const std::string& path, const std::string& flag);

// Whether this build can draw charts (it was built with Cairo).
bool ChartsAvailable();

// The chart's bytes. Throws InputError when this build has no Cairo.
std::string ComparisonChart(const Comparison& comparison, ChartFormat format);

}  // namespace horti::reports
