// The comparison chart, drawn with Cairo (cairo.h stays in this file).

#include "reports/chart.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"

namespace horti::reports {
namespace {

// Candidate colours (colour-blind safe, Okabe-Ito).
constexpr double kColours[][3] = {{0.00, 0.45, 0.70}, {0.84, 0.37, 0.00}, {0.00, 0.62, 0.45},
                                  {0.80, 0.47, 0.65}, {0.94, 0.89, 0.26}, {0.34, 0.71, 0.91},
                                  {0.90, 0.62, 0.00}};
constexpr CompareMetric kPanels[] = {CompareMetric::kSuccess, CompareMetric::kCompletion,
                                     CompareMetric::kSpl};

constexpr double kPanelWidth = 330, kPanelGap = 30, kLeft = 235, kTop = 90, kRowHeight = 26;
constexpr double kBottom = 70;

// The slices drawn, in order: "all", then the categories.
std::vector<std::string> ChartSlices(const Comparison& c) {
  std::vector<std::string> out;
  for (const SliceComparison& s : c.slices) {
    const bool wanted = s.slice == "all" || s.slice.rfind("category ", 0) == 0;
    if (wanted && std::find(out.begin(), out.end(), s.slice) == out.end()) out.push_back(s.slice);
  }
  return out;
}

const MetricDifference* Find(const Comparison& c, const std::string& slice, size_t candidate,
                             CompareMetric metric) {
  for (const SliceComparison& s : c.slices) {
    if (s.slice != slice || s.candidate != candidate) continue;
    for (const MetricDifference& d : s.metrics) {
      if (d.metric == metric) return d.available ? &d : nullptr;
    }
  }
  return nullptr;
}

std::string SliceTitle(const std::string& slice) {
  if (slice == "all") return "All categories";
  if (slice.rfind("category ", 0) == 0) {
    return metrics::CategoryName(std::stoi(slice.substr(9)));
  }
  return slice;
}

void Text(cairo_t* cr, double x, double y, const std::string& text, double size, bool bold,
          double align /* 0 left, 0.5 centre, 1 right */) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  cairo_move_to(cr, x - align * extents.x_advance, y);
  cairo_show_text(cr, text.c_str());
}

// A "nice" tick step for a range of `span`.
double TickStep(double span) {
  const double raw = span / 5;
  const double magnitude = std::pow(10, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (raw <= m * magnitude) return m * magnitude;
  }
  return 10 * magnitude;
}

void DrawPanel(cairo_t* cr, const Comparison& c, CompareMetric metric,
               const std::vector<std::string>& slices, double x0, double height) {
  const size_t candidates = c.variants.size() - 1;
  // The axis covers every interval and 0.
  double lo = 0, hi = 0;
  for (const std::string& slice : slices) {
    for (size_t k = 1; k <= candidates; ++k) {
      if (const MetricDifference* d = Find(c, slice, k, metric)) {
        if (std::isfinite(d->paired.interval.lo)) lo = std::min(lo, d->paired.interval.lo);
        if (std::isfinite(d->paired.interval.hi)) hi = std::max(hi, d->paired.interval.hi);
      }
    }
  }
  if (hi - lo < 1e-9) {
    lo -= 1;
    hi += 1;
  }
  const double pad = 0.06 * (hi - lo);
  lo -= pad;
  hi += pad;
  const double plot_bottom = kTop + height;
  auto x_of = [&](double v) { return x0 + (v - lo) / (hi - lo) * kPanelWidth; };

  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  Text(cr, x0 + kPanelWidth / 2, kTop - 14,
       std::string(CompareMetricTitle(metric)) + ": candidate - baseline", 13, true, 0.5);
  // Frame, ticks and grid.
  cairo_set_line_width(cr, 1);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_rectangle(cr, x0, kTop, kPanelWidth, height);
  cairo_stroke(cr);
  const double step = TickStep(hi - lo);
  for (double t = std::ceil(lo / step) * step; t <= hi; t += step) {
    const double x = x_of(t);
    cairo_set_source_rgb(cr, 0.92, 0.92, 0.92);
    cairo_move_to(cr, x, kTop + 1);
    cairo_line_to(cr, x, plot_bottom - 1);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
    char label[32];
    std::snprintf(label, sizeof(label), "%g", std::abs(t) < 1e-9 ? 0.0 : t);
    Text(cr, x, plot_bottom + 16, label, 11, false, 0.5);
  }
  // Zero.
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_line_width(cr, 1.2);
  cairo_move_to(cr, x_of(0), kTop);
  cairo_line_to(cr, x_of(0), plot_bottom);
  cairo_stroke(cr);
  const char* better = HigherIsBetter(metric) ? "better \xe2\x86\x92" : "\xe2\x86\x90 better";
  Text(cr, HigherIsBetter(metric) ? x0 + kPanelWidth : x0, plot_bottom + 34, better, 11, false,
       HigherIsBetter(metric) ? 1 : 0);
  // One row per slice and candidate.
  double y = kTop + kRowHeight / 2;
  for (const std::string& slice : slices) {
    for (size_t k = 1; k <= candidates; ++k, y += kRowHeight) {
      const double* colour = kColours[(k - 1) % std::size(kColours)];
      const MetricDifference* d = Find(c, slice, k, metric);
      if (d == nullptr) {
        cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
        Text(cr, x0 + kPanelWidth / 2, y + 4, "n/a", 11, false, 0.5);
        continue;
      }
      const metrics::PairedResult& r = d->paired;
      cairo_set_source_rgb(cr, colour[0], colour[1], colour[2]);
      cairo_set_line_width(cr, 2.2);
      if (std::isfinite(r.interval.lo) && std::isfinite(r.interval.hi)) {
        cairo_move_to(cr, x_of(r.interval.lo), y);
        cairo_line_to(cr, x_of(r.interval.hi), y);
        for (double end : {r.interval.lo, r.interval.hi}) {
          cairo_move_to(cr, x_of(end), y - 5);
          cairo_line_to(cr, x_of(end), y + 5);
        }
        cairo_stroke(cr);
      }
      cairo_arc(cr, x_of(r.difference), y, d->significant ? 5.5 : 4.5, 0, 2 * M_PI);
      if (d->significant) {
        cairo_fill(cr);
      } else {
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, colour[0], colour[1], colour[2]);
        cairo_set_line_width(cr, 2);
        cairo_stroke(cr);
      }
    }
  }
}

struct Writer {
  std::string bytes;
  static cairo_status_t Write(void* closure, const unsigned char* data, unsigned int length) {
    static_cast<Writer*>(closure)->bytes.append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
  }
};

void Draw(cairo_t* cr, const Comparison& c, double width, double height) {
  const std::vector<std::string> slices = ChartSlices(c);
  const size_t candidates = c.variants.size() - 1;
  const double plot_height = kRowHeight * static_cast<double>(slices.size() * candidates);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  Text(cr, 16, 26, "Paired differences from " + c.variants[0].name + " (baseline)", 16, true, 0);
  char subtitle[200];
  std::snprintf(subtitle, sizeof(subtitle),
                "points: mean difference (filled: significant after Holm at alpha %.2f); bars: "
                "%.0f%% paired bootstrap interval",
                c.options.paired.alpha, 100 * c.options.paired.level);
  cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
  Text(cr, 16, 46, subtitle, 11, false, 0);
  // Legend.
  double lx = 16;
  for (size_t k = 1; k <= candidates; ++k) {
    const double* colour = kColours[(k - 1) % std::size(kColours)];
    cairo_set_source_rgb(cr, colour[0], colour[1], colour[2]);
    cairo_arc(cr, lx + 5, 62, 5, 0, 2 * M_PI);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    const std::string name = c.variants[k].name;
    Text(cr, lx + 14, 66, name, 12, false, 0);
    cairo_text_extents_t extents;
    cairo_text_extents(cr, name.c_str(), &extents);
    lx += 34 + extents.x_advance;
  }
  // Slice labels.
  double y = kTop + kRowHeight / 2;
  for (const std::string& slice : slices) {
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    const double block = kRowHeight * static_cast<double>(candidates);
    Text(cr, kLeft - 10, y - kRowHeight / 2 + block / 2 + 4, SliceTitle(slice), 11, slice == "all",
         1);
    y += block;
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_set_line_width(cr, 0.8);
    cairo_move_to(cr, 12, y - kRowHeight / 2);
    cairo_line_to(cr, width - 12, y - kRowHeight / 2);
    cairo_stroke(cr);
  }
  for (size_t p = 0; p < std::size(kPanels); ++p) {
    DrawPanel(cr, c, kPanels[p], slices, kLeft + static_cast<double>(p) * (kPanelWidth + kPanelGap),
              plot_height);
  }
  (void)height;
}

}  // namespace

bool ChartsAvailable() { return true; }

std::string ComparisonChart(const Comparison& c, ChartFormat format) {
  const std::vector<std::string> slices = ChartSlices(c);
  const double width = kLeft + std::size(kPanels) * (kPanelWidth + kPanelGap);
  const double height =
      kTop + kRowHeight * static_cast<double>(slices.size() * (c.variants.size() - 1)) + kBottom;
  Writer writer;
  cairo_surface_t* surface =
      format == ChartFormat::kPng
          ? cairo_image_surface_create(CAIRO_FORMAT_RGB24, static_cast<int>(width),
                                       static_cast<int>(height))
          : cairo_svg_surface_create_for_stream(&Writer::Write, &writer, width, height);
  cairo_t* cr = cairo_create(surface);
  Draw(cr, c, width, height);
  cairo_destroy(cr);
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  if (format == ChartFormat::kPng) {
    status = cairo_surface_write_to_png_stream(surface, &Writer::Write, &writer);
  } else {
    cairo_surface_finish(surface);
    status = cairo_surface_status(surface);
  }
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    throw InternalError(std::string("cairo could not draw the chart: ") +
                        cairo_status_to_string(status));
  }
  return writer.bytes;
}

}  // namespace horti::reports
