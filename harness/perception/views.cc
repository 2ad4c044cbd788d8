#include "harness/perception/views.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <string_view>

#include "core/error.h"
#include "core/text_format.h"
#include "harness/perception/camera_geometry.h"

namespace horti::perception {
namespace {

// Every cv::Mat in this file holds RGB, not OpenCV's usual BGR: colours are written (R, G, B) and
// pixels go straight into ViewImage. Only EncodeView converts.
struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};
cv::Scalar S(Rgb c) { return cv::Scalar(c.r, c.g, c.b); }
Rgb Darker(Rgb c, double f) {
  return {static_cast<uint8_t>(c.r * f), static_cast<uint8_t>(c.g * f),
          static_cast<uint8_t>(c.b * f)};
}

constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kInk{20, 20, 20};  // text and outlines on light backgrounds
constexpr Rgb kFreeShade{255, 255, 255};
constexpr Rgb kOccupiedShade{75, 75, 80};
constexpr Rgb kUnknownShade{178, 178, 178};
constexpr Rgb kUnknownHatch{140, 140, 140};
constexpr Rgb kGridLine{214, 220, 232};
constexpr Rgb kGridLineMajor{176, 186, 206};
constexpr Rgb kRobotFill{20, 90, 235};
constexpr Rgb kRingColor{0, 150, 200};
constexpr Rgb kCaptionStrip{35, 38, 45};
constexpr int kCaptionStripPx = 48;  // the robot-centric map's two caption lines
constexpr double kDiscAlpha = 0.45;
constexpr double kRobotLength_m = 0.50;  // the chassis (scenes::RobotSpec)
constexpr double kRobotWidth_m = 0.38;
constexpr int kMaxImageSidePx = 10000;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kPi = 3.14159265358979323846;

double Rad(double deg) { return deg * kPi / 180.0; }
std::string Num(double v, int decimals = 2) { return FormatNumber(v, decimals); }

// ---- text ----------------------------------------------------------------------------------

enum class Halo { kNone, kOutline, kBox };

struct TextStyle {
  double scale = 0.5;
  int thickness = 1;
  Rgb color = kInk;
  Halo halo = Halo::kNone;
  Rgb halo_color = kInk;
  double box_alpha = 0.65;
};

cv::Size TextBox(const std::string& s, const TextStyle& st) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, st.scale, st.thickness, &baseline);
  return {size.width, size.height + baseline};
}

void BlendRect(cv::Mat& img, cv::Rect r, Rgb color, double alpha) {
  r &= cv::Rect(0, 0, img.cols, img.rows);
  if (r.empty()) return;
  cv::Mat roi = img(r);
  cv::Mat fill(roi.size(), roi.type(), S(color));
  cv::addWeighted(fill, alpha, roi, 1.0 - alpha, 0.0, roi);
}

// Draws `s` so that the point (ax, ay) of its box (fractions of its width and height: 0, 0 is the
// top-left corner, 0.5, 0.5 the centre) lands on `at`. Returns the box.
cv::Rect DrawText(cv::Mat& img, const std::string& s, cv::Point2d at, double ax, double ay,
                  const TextStyle& st) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, st.scale, st.thickness, &baseline);
  const int box_h = size.height + baseline;
  const int left = static_cast<int>(std::lround(at.x - ax * size.width));
  const int top = static_cast<int>(std::lround(at.y - ay * box_h));
  const cv::Point origin(left, top + size.height);
  const cv::Rect box(left, top, size.width, box_h);
  if (st.halo == Halo::kBox) {
    BlendRect(img, cv::Rect(left - 3, top - 2, size.width + 6, box_h + 3), st.halo_color,
              st.box_alpha);
  } else if (st.halo == Halo::kOutline) {
    cv::putText(img, s, origin, kFont, st.scale, S(st.halo_color), st.thickness + 2, cv::LINE_AA);
  }
  cv::putText(img, s, origin, kFont, st.scale, S(st.color), st.thickness, cv::LINE_AA);
  return box;
}

// ---- shapes ---------------------------------------------------------------------------------

// OpenCV draws at sub-pixel positions through fixed-point coordinates with this many bits.
constexpr int kShift = 4;
cv::Point Fixed(cv::Point2d p) {
  return {static_cast<int>(std::lround(p.x * (1 << kShift))),
          static_cast<int>(std::lround(p.y * (1 << kShift)))};
}
int FixedLen(double px) { return static_cast<int>(std::lround(px * (1 << kShift))); }

// A filled disc blended over the image (only its bounding box is touched, so discs compose).
void BlendDisc(cv::Mat& img, cv::Point2d c, double radius_px, Rgb color, double alpha) {
  const cv::Rect box = cv::Rect(static_cast<int>(std::floor(c.x - radius_px)) - 2,
                                static_cast<int>(std::floor(c.y - radius_px)) - 2,
                                static_cast<int>(std::ceil(2 * radius_px)) + 5,
                                static_cast<int>(std::ceil(2 * radius_px)) + 5) &
                       cv::Rect(0, 0, img.cols, img.rows);
  if (box.empty()) return;
  cv::Mat roi = img(box);
  cv::Mat painted = roi.clone();
  cv::circle(painted, Fixed(c - cv::Point2d(box.x, box.y)), FixedLen(radius_px), S(color),
             cv::FILLED, cv::LINE_AA, kShift);
  cv::addWeighted(painted, alpha, roi, 1.0 - alpha, 0.0, roi);
}

void DrawPolygon(cv::Mat& img, const std::vector<cv::Point2d>& pts, Rgb fill, Rgb edge,
                 int edge_px) {
  std::vector<cv::Point> fixed;
  for (const auto& p : pts) fixed.push_back(Fixed(p));
  const std::vector<std::vector<cv::Point>> polys{fixed};
  cv::fillPoly(img, polys, S(fill), cv::LINE_AA, kShift);
  cv::polylines(img, polys, true, S(edge), edge_px, cv::LINE_AA, kShift);
}

// The robot as a triangle pointing along `forward` (a unit vector in image coordinates), drawn at
// its chassis size but never smaller than `min_len_px`.
void DrawRobot(cv::Mat& img, cv::Point2d center, cv::Point2d forward, double ppm,
               double min_len_px) {
  const double len = std::max(kRobotLength_m * ppm, min_len_px);
  const double wid = len * kRobotWidth_m / kRobotLength_m;
  const cv::Point2d side(-forward.y, forward.x);
  DrawPolygon(img,
              {center + 0.6 * len * forward, center - 0.4 * len * forward + 0.5 * wid * side,
               center - 0.2 * len * forward, center - 0.4 * len * forward - 0.5 * wid * side},
              kRobotFill, kWhite, 2);
  cv::circle(img, Fixed(center), FixedLen(2.5), S(kWhite), cv::FILLED, cv::LINE_AA, kShift);
}

// Cell shading: free white, occupied dark, unknown grey hatched with diagonal lines (anchored to
// the image, so the hatching is the same wherever the map is drawn).
Rgb CellShade(Cell c, int u, int v) {
  switch (c) {
    case Cell::kFree:
      return kFreeShade;
    case Cell::kOccupied:
      return kOccupiedShade;
    case Cell::kUnknown:
      return (u + v) % 9 < 2 ? kUnknownHatch : kUnknownShade;
  }
  return kUnknownShade;
}

void PutPixel(cv::Mat& img, int u, int v, Rgb c) {
  uint8_t* p = img.ptr<uint8_t>(v) + 3 * u;
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
}

// ---- checks ---------------------------------------------------------------------------------

void CheckGrid(const OccupancyGrid& g, const std::string& field) {
  if (g.width <= 0 || g.height <= 0 || !(g.resolution_m > 0) ||
      g.cells.size() != static_cast<size_t>(g.width) * g.height) {
    throw InputError("map", field,
                     "has no cells (" + std::to_string(g.width) + " x " + std::to_string(g.height) +
                         " at " + Num(g.resolution_m, 3) + " m, " + std::to_string(g.cells.size()) +
                         " cells)");
  }
}

void CheckFrameRgb(const sim::Frame& f, const std::string& which) {
  const auto& k = f.intrinsics;
  const std::string name = which + " frame";
  if (k.width <= 0 || k.height <= 0) {
    throw InputError(name, "intrinsics",
                     "image size must be positive, got " + std::to_string(k.width) + " x " +
                         std::to_string(k.height));
  }
  if (f.rgb.empty()) {
    throw InputError(name, "rgb", "has no RGB image (render it with RenderRequest::rgb = true)");
  }
  if (f.rgb.size() != static_cast<size_t>(k.width) * k.height * 3) {
    throw InputError(name, "rgb",
                     "has " + std::to_string(f.rgb.size()) + " bytes, expected " +
                         std::to_string(k.width) + " x " + std::to_string(k.height) + " x 3");
  }
}

cv::Mat FrameImage(const sim::Frame& f) {
  return cv::Mat(f.intrinsics.height, f.intrinsics.width, CV_8UC3,
                 const_cast<uint8_t*>(f.rgb.data()))
      .clone();
}

ViewImage ToView(const cv::Mat& img, std::string text) {
  HORTI_CHECK(img.type() == CV_8UC3 && img.isContinuous(), "views draw on continuous RGB images");
  ViewImage v;
  v.width = img.cols;
  v.height = img.rows;
  v.rgb.assign(img.data, img.data + img.total() * 3);
  v.text = std::move(text);
  return v;
}

// The word drawn under an object: its label without " plant" and without qualifiers
// ("bell pepper plant" -> "pepper"), so that neighbours' words do not run into each other.
std::string ShortLabel(const std::string& label) {
  constexpr std::string_view kSuffix = " plant";
  std::string s = label;
  if (s.size() > kSuffix.size() &&
      s.compare(s.size() - kSuffix.size(), kSuffix.size(), kSuffix) == 0)
    s.resize(s.size() - kSuffix.size());
  const size_t space = s.rfind(' ');
  return space == std::string::npos ? s : s.substr(space + 1);
}

Rgb LabelRgb(const std::string& label) {
  const auto c = LabelColor(label);
  return {c[0], c[1], c[2]};
}

std::string MapDescription(const SemanticMap& map) {
  if (map.mode == "gt") return "ground-truth map";
  if (map.mode == "noisy") return "noisy map, seed " + std::to_string(map.seed);
  return map.mode.empty() ? "map" : map.mode + " map";
}

std::string SceneName(const SemanticMap& map) {
  return map.scene.empty() ? "(unnamed scene)" : map.scene;
}

std::string PoseText(const sim::BasePose& p) {
  return "(" + Num(p.x_m) + ", " + Num(p.y_m) + ") m, heading " + Num(p.yaw_deg, 1) + " deg";
}

// Whole number of steps of `step` from `lo` to `hi` (inclusive), tolerant to rounding.
int StepCount(double lo, double hi, double step) {
  return static_cast<int>(std::floor((hi - lo) / step + 1e-9)) + 1;
}

// ---- global map layout ----------------------------------------------------------------------

struct GlobalLayout {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // world extent shown (m)
  double ppm = 0;
  int left = 0, top = 0, map_w = 0, map_h = 0;

  cv::Point2d Pixel(double x, double y) const {
    return {left + (x - x0) * ppm - 0.5, top + (y1 - y) * ppm - 0.5};
  }
};

GlobalLayout MakeGlobalLayout(const SemanticMap& map, const sim::BasePose& robot,
                              const GlobalMapOptions& o) {
  CheckGrid(map.grid, "grid");
  const OccupancyGrid& g = map.grid;
  double min_x = g.origin_x_m, max_x = g.max_x_m(), min_y = g.origin_y_m, max_y = g.max_y_m();
  auto include = [&](double x, double y, double r) {
    min_x = std::min(min_x, x - r);
    max_x = std::max(max_x, x + r);
    min_y = std::min(min_y, y - r);
    max_y = std::max(max_y, y + r);
  };
  for (const MapObject& obj : map.objects)
    include(obj.position_W.x(), obj.position_W.y(), obj.radius_m);
  include(robot.x_m, robot.y_m, kRobotLength_m);
  const double step = o.grid_step_m;
  GlobalLayout l;
  l.x0 = std::floor(min_x / step + 1e-6) * step;
  l.y0 = std::floor(min_y / step + 1e-6) * step;
  l.x1 = std::ceil(max_x / step - 1e-6) * step;
  l.y1 = std::ceil(max_y / step - 1e-6) * step;
  l.ppm = o.pixels_per_m;
  l.left = o.margin_px;
  l.top = o.margin_px;
  const double w = (l.x1 - l.x0) * l.ppm, h = (l.y1 - l.y0) * l.ppm;
  if (w > kMaxImageSidePx || h > kMaxImageSidePx) {
    throw InputError("GlobalMapOptions", "pixels_per_m",
                     std::to_string(o.pixels_per_m) + " makes the " + Num(l.x1 - l.x0) + " m x " +
                         Num(l.y1 - l.y0) + " m map larger than " +
                         std::to_string(kMaxImageSidePx) + " pixels");
  }
  l.map_w = static_cast<int>(std::lround(w));
  l.map_h = static_cast<int>(std::lround(h));
  return l;
}

// Paints every pixel of the map area with the shade of the grid cell under its centre.
void FillCells(cv::Mat& img, const OccupancyGrid& g, const GlobalLayout& l) {
  std::vector<int> col_ix(l.map_w), row_iy(l.map_h);
  for (int u = 0; u < l.map_w; ++u) {
    const double x = l.x0 + (u + 0.5) / l.ppm;
    col_ix[u] = static_cast<int>(std::floor((x - g.origin_x_m) / g.resolution_m));
  }
  for (int v = 0; v < l.map_h; ++v) {
    const double y = l.y1 - (v + 0.5) / l.ppm;
    row_iy[v] = static_cast<int>(std::floor((y - g.origin_y_m) / g.resolution_m));
  }
  for (int v = 0; v < l.map_h; ++v) {
    const int iy = row_iy[v];
    for (int u = 0; u < l.map_w; ++u) {
      const int ix = col_ix[u];
      const Cell c = g.InBounds(ix, iy) ? g.At(ix, iy) : Cell::kUnknown;
      PutPixel(img, l.left + u, l.top + v, CellShade(c, l.left + u, l.top + v));
    }
  }
}

// Every how many grid steps a tick gets a label, so that labels stay >= `min_px` apart.
int LabelEvery(double step_px, double min_px) {
  for (int k : {1, 2, 4, 5, 10, 20, 50, 100}) {
    if (k * step_px >= min_px) return k;
  }
  return 200;
}

void DrawAxes(cv::Mat& img, const GlobalLayout& l, double step) {
  const cv::Rect area(l.left, l.top, l.map_w, l.map_h);
  const int every = LabelEvery(step * l.ppm, 46);
  const TextStyle tick_style{0.45, 1, kInk};
  const int kx0 = static_cast<int>(std::ceil(l.x0 / step - 1e-6));
  const int kx1 = static_cast<int>(std::floor(l.x1 / step + 1e-6));
  const int ky0 = static_cast<int>(std::ceil(l.y0 / step - 1e-6));
  const int ky1 = static_cast<int>(std::floor(l.y1 / step + 1e-6));
  const int bottom = area.y + area.height - 1, right = area.x + area.width - 1;
  for (int k = kx0; k <= kx1; ++k) {
    const bool major = k % every == 0;
    const int u = static_cast<int>(std::lround(l.Pixel(k * step, 0).x));
    if (u >= area.x && u <= right) {
      cv::line(img, {u, area.y}, {u, bottom}, S(major ? kGridLineMajor : kGridLine), 1,
               cv::LINE_AA);
    }
    if (!major) continue;
    cv::line(img, {u, bottom + 1}, {u, bottom + 7}, S(kInk), 1, cv::LINE_AA);
    DrawText(img, Num(k * step), {static_cast<double>(u), bottom + 11.0}, 0.5, 0, tick_style);
  }
  for (int k = ky0; k <= ky1; ++k) {
    const bool major = k % every == 0;
    const int v = static_cast<int>(std::lround(l.Pixel(0, k * step).y));
    if (v >= area.y && v <= bottom) {
      cv::line(img, {area.x, v}, {right, v}, S(major ? kGridLineMajor : kGridLine), 1, cv::LINE_AA);
    }
    if (!major) continue;
    cv::line(img, {area.x - 7, v}, {area.x - 1, v}, S(kInk), 1, cv::LINE_AA);
    DrawText(img, Num(k * step), {area.x - 10.0, static_cast<double>(v)}, 1, 0.5, tick_style);
  }
  cv::rectangle(img, area.tl() - cv::Point(1, 1), area.br(), S(kInk), 1, cv::LINE_AA);
  const TextStyle caption{0.5, 1, kInk};
  DrawText(img, "x (m), east ->", {area.x + area.width / 2.0, bottom + 34.0}, 0.5, 0, caption);
  DrawText(img, "y (m), north ^", {static_cast<double>(area.x - 10), area.y - 8.0}, 0, 1, caption);
}

struct LegendEntry {
  enum Kind { kLabel, kRobot, kFree, kOccupied, kUnknown, kNorth } kind;
  std::string text;
  Rgb color;
};

constexpr int kLegendRowPx = 24;
constexpr int kLegendPadPx = 10;
constexpr int kLegendSwatchPx = 30;
constexpr TextStyle kLegendText{0.5, 1, kInk};

std::vector<LegendEntry> GlobalLegend(const SemanticMap& map) {
  std::set<std::string> labels;
  for (const MapObject& obj : map.objects) labels.insert(obj.label);
  std::vector<LegendEntry> e;
  for (const std::string& label : labels)
    e.push_back({LegendEntry::kLabel, label, LabelRgb(label)});
  e.push_back({LegendEntry::kRobot, "robot (tip = heading)", kRobotFill});
  e.push_back({LegendEntry::kFree, "free", kFreeShade});
  e.push_back({LegendEntry::kOccupied, "occupied", kOccupiedShade});
  e.push_back({LegendEntry::kUnknown, "unknown", kUnknownShade});
  e.push_back({LegendEntry::kNorth, "north", kInk});
  return e;
}

cv::Size LegendSize(const std::vector<LegendEntry>& entries) {
  int text_w = TextBox("Legend", kLegendText).width;
  for (const auto& e : entries) text_w = std::max(text_w, TextBox(e.text, kLegendText).width);
  return {2 * kLegendPadPx + kLegendSwatchPx + 8 + text_w,
          2 * kLegendPadPx + kLegendRowPx * static_cast<int>(entries.size() + 1)};
}

void DrawLegend(cv::Mat& img, cv::Point tl, const std::vector<LegendEntry>& entries) {
  const cv::Size size = LegendSize(entries);
  cv::rectangle(img, cv::Rect(tl, size), S({248, 248, 248}), cv::FILLED);
  cv::rectangle(img, cv::Rect(tl, size), S(kInk), 1, cv::LINE_AA);
  const double text_x = tl.x + kLegendPadPx + kLegendSwatchPx + 8;
  double row_y = tl.y + kLegendPadPx + kLegendRowPx / 2.0;
  DrawText(img, "Legend", {tl.x + kLegendPadPx + 0.0, row_y}, 0, 0.5, {0.55, 2, kInk});
  for (const LegendEntry& e : entries) {
    row_y += kLegendRowPx;
    const cv::Point2d sw(tl.x + kLegendPadPx + kLegendSwatchPx / 2.0, row_y);
    const cv::Rect box(static_cast<int>(sw.x) - 9, static_cast<int>(row_y) - 8, 18, 16);
    switch (e.kind) {
      case LegendEntry::kLabel:
        BlendDisc(img, sw, 9, e.color, kDiscAlpha);
        cv::circle(img, Fixed(sw), FixedLen(9), S(Darker(e.color, 0.7)), 1, cv::LINE_AA, kShift);
        break;
      case LegendEntry::kRobot:
        DrawRobot(img, sw, {0, -1}, 1, 24);
        break;
      case LegendEntry::kFree:
      case LegendEntry::kOccupied:
        cv::rectangle(img, box, S(e.color), cv::FILLED);
        cv::rectangle(img, box, S(kInk), 1);
        break;
      case LegendEntry::kUnknown:
        for (int v = box.y; v < box.y + box.height; ++v)
          for (int u = box.x; u < box.x + box.width; ++u)
            PutPixel(img, u, v, CellShade(Cell::kUnknown, u, v));
        cv::rectangle(img, box, S(kInk), 1);
        break;
      case LegendEntry::kNorth:
        cv::arrowedLine(img, Fixed(sw + cv::Point2d(0, 9)), Fixed(sw + cv::Point2d(0, -10)),
                        S(kInk), 2, cv::LINE_AA, kShift, 0.4);
        break;
    }
    DrawText(img, e.text, {text_x, row_y}, 0, 0.5, kLegendText);
  }
}

// Discs first, then all ids, so that no disc covers a neighbour's number.
template <typename ToPixel>
void DrawObjects(cv::Mat& img, const std::vector<const MapObject*>& objects, double ppm,
                 ToPixel to_pixel, bool with_labels) {
  for (const MapObject* obj : objects) {
    const cv::Point2d c = to_pixel(obj->position_W.x(), obj->position_W.y());
    const double r = std::max(obj->radius_m * ppm, 4.0);
    const Rgb color = LabelRgb(obj->label);
    BlendDisc(img, c, r, color, kDiscAlpha);
    cv::circle(img, Fixed(c), FixedLen(r), S(Darker(color, 0.7)), 1, cv::LINE_AA, kShift);
  }
  const TextStyle id_style{0.45, 1, kWhite, Halo::kOutline, kInk};
  const TextStyle label_style{0.4, 1, kInk, Halo::kBox, kWhite, 0.85};
  for (const MapObject* obj : objects) {
    const cv::Point2d c = to_pixel(obj->position_W.x(), obj->position_W.y());
    const double r = std::max(obj->radius_m * ppm, 4.0);
    const std::string id = std::to_string(obj->id);
    const std::string word = with_labels ? ShortLabel(obj->label) : "";
    // Id and word inside the disc when they fit (so that they never stray onto a neighbour),
    // else the id beside it and the word under it.
    if (with_labels && r >= 0.55 * TextBox(word, label_style).width + 4 && r >= 24) {
      DrawText(img, id, c + cv::Point2d(0, -8), 0.5, 0.5, id_style);
      DrawText(img, word, c + cv::Point2d(0, 10), 0.5, 0.5, label_style);
      continue;
    }
    if (r >= 0.6 * TextBox(id, id_style).width) {
      DrawText(img, id, c, 0.5, 0.5, id_style);
    } else {
      DrawText(img, id, c + cv::Point2d(0.75 * r, -0.75 * r), 0, 1, id_style);
    }
    if (with_labels) DrawText(img, word, c + cv::Point2d(0, r + 3), 0.5, 0, label_style);
  }
}

// ---- robot-centric geometry -----------------------------------------------------------------

// Robot frame R: x forward, y left, at the robot's centre. The image puts +x up and +y left.
struct RobotCentricLayout {
  Eigen::Vector2d p_W;
  Eigen::Vector2d forward_W, left_W;
  double ppm = 0;
  double c = 0;  // pixel coordinate of the image centre (both axes)

  Eigen::Vector2d ToRobot(double x, double y) const {
    const Eigen::Vector2d d = Eigen::Vector2d(x, y) - p_W;
    return {d.dot(forward_W), d.dot(left_W)};
  }
  cv::Point2d Pixel(double x, double y) const {
    const Eigen::Vector2d r = ToRobot(x, y);
    return {c - r.y() * ppm, c - r.x() * ppm};
  }
  cv::Point2d PixelOfBearing(double bearing_deg, double radius_px) const {
    return {c - std::sin(Rad(bearing_deg)) * radius_px, c - std::cos(Rad(bearing_deg)) * radius_px};
  }
};

// Bearing in degrees in (-180, 180], positive to the left.
double BearingDeg(const Eigen::Vector2d& p_R) {
  double b = std::atan2(p_R.y(), p_R.x()) * 180.0 / kPi;
  if (b <= -180.0) b += 360.0;
  return b;
}

std::string SignedDeg(double deg) {
  const std::string n = Num(deg, 0);
  if (n == "0" || n == "180" || n == "-180") return n == "-180" ? "180" : n;
  return deg > 0 ? "+" + n : n;
}

std::string BearingText(double deg) {
  const std::string n = SignedDeg(deg);
  if (n == "0") return "bearing 0 deg (straight ahead)";
  if (n == "180") return "bearing 180 deg (behind)";
  return "bearing " + n + " deg (" + (deg > 0 ? "left" : "right") + ")";
}

// Where a ray from the image centre at `bearing_deg` leaves the square inset by `inset` pixels.
cv::Point2d RayToSquare(const RobotCentricLayout& l, double bearing_deg, double inset) {
  const double dx = -std::sin(Rad(bearing_deg)), dy = -std::cos(Rad(bearing_deg));
  const double half = l.c - inset;
  const double t = half / std::max(std::abs(dx), std::abs(dy));
  return {l.c + t * dx, l.c + t * dy};
}

void FillRobotCentric(cv::Mat& img, const OccupancyGrid& g, const RobotCentricLayout& l) {
  // World point of pixel (u, v): p + f * forward + s * left with f = (c - v) / ppm and
  // s = (c - u) / ppm, so x and y are affine in u and v.
  const double inv = 1.0 / l.ppm, inv_res = 1.0 / g.resolution_m;
  const Eigen::Vector2d du = -inv * l.left_W, dv = -inv * l.forward_W;
  const Eigen::Vector2d base = l.p_W + l.c * inv * (l.forward_W + l.left_W);
  for (int v = 0; v < img.rows; ++v) {
    const Eigen::Vector2d row = base + v * dv;
    for (int u = 0; u < img.cols; ++u) {
      const Eigen::Vector2d p = row + u * du;
      const int ix = static_cast<int>(std::floor((p.x() - g.origin_x_m) * inv_res));
      const int iy = static_cast<int>(std::floor((p.y() - g.origin_y_m) * inv_res));
      PutPixel(img, u, v, CellShade(g.InBounds(ix, iy) ? g.At(ix, iy) : Cell::kUnknown, u, v));
    }
  }
}

// Bearings of the angle ticks: multiples of `step` in (-180, 180].
std::vector<double> TickBearings(double step) {
  std::vector<double> bearings;
  const int k0 = static_cast<int>(std::ceil(-180.0 / step - 1e-9));
  const int k1 = static_cast<int>(std::floor(180.0 / step + 1e-9));
  for (int k = k0; k <= k1; ++k) {
    const double b = k * step;
    if (b > -180.0 + 1e-9) bearings.push_back(b);  // -180 is the same ray as +180
  }
  return bearings;
}

int RingCount(const RobotCentricLayout& l, const RobotCentricOptions& o) {
  return static_cast<int>(std::floor(l.c * std::sqrt(2.0) / (o.ring_step_m * l.ppm)));
}

// Range rings and bearing lines, under the objects.
void DrawRingsAndBearingLines(cv::Mat& img, const RobotCentricLayout& l,
                              const RobotCentricOptions& o) {
  for (int k = 1; k <= RingCount(l, o); ++k) {
    cv::circle(img, Fixed({l.c, l.c}), FixedLen(k * o.ring_step_m * l.ppm), S(kRingColor), 1,
               cv::LINE_AA, kShift);
  }
  // Bearing lines start outside the robot's footprint and end at the image border.
  const double start_px = 0.45 * kRobotLength_m * l.ppm + 6;
  for (double b : TickBearings(o.angle_step_deg)) {
    const bool ahead = std::abs(b) < 1e-9;
    cv::line(img, Fixed(l.PixelOfBearing(b, start_px)), Fixed(RayToSquare(l, b, 0)), S(kRingColor),
             ahead ? 2 : 1, cv::LINE_AA, kShift);
  }
}

// Their labels, over the objects so that none is hidden.
void DrawRingAndBearingLabels(cv::Mat& img, const RobotCentricLayout& l,
                              const RobotCentricOptions& o) {
  const TextStyle tick_style{0.5, 1, kWhite, Halo::kBox, {0, 90, 130}, 0.85};
  for (double b : TickBearings(o.angle_step_deg)) {
    // Near the border, but with the whole label inside the image.
    const std::string label = SignedDeg(b);
    const cv::Size box = TextBox(label, tick_style);
    const cv::Point2d at = RayToSquare(l, b, 14);
    const double half_w = box.width / 2.0 + 4, half_h = box.height / 2.0 + 3;
    DrawText(img, label,
             {std::clamp(at.x, half_w, img.cols - 1 - half_w),
              std::clamp(at.y, half_h, img.rows - 1 - half_h)},
             0.5, 0.5, tick_style);
  }
  // Ring labels along the bisector of straight ahead and the first bearing to its right.
  const TextStyle ring_style{0.45, 1, {0, 70, 110}, Halo::kBox, kWhite, 0.75};
  const double label_bearing = -0.5 * std::min(o.angle_step_deg, 90.0);
  for (int k = 1; k <= RingCount(l, o); ++k) {
    const cv::Point2d at = l.PixelOfBearing(label_bearing, k * o.ring_step_m * l.ppm);
    if (at.x < 24 || at.y < 34 || at.x > img.cols - 24 || at.y > img.rows - 34) continue;
    DrawText(img, Num(k * o.ring_step_m) + " m", at, 0.5, 0.5, ring_style);
  }
}

// ---- polar markers --------------------------------------------------------------------------

constexpr TextStyle kMarkerText{0.55, 2, kInk};

// Marker radius fitting the widest id, so that every marker of a view has the same size.
double MarkerRadius(const std::vector<PolarAction>& actions) {
  int widest = 0;
  for (const PolarAction& a : actions)
    widest = std::max(widest, TextBox(std::to_string(a.id), kMarkerText).width);
  return std::max(15.0, widest / 2.0 + 7);
}

void DrawMarker(cv::Mat& img, cv::Point2d c, double radius_px, int id) {
  cv::circle(img, Fixed(c), FixedLen(radius_px + 1.5), S(kInk), cv::FILLED, cv::LINE_AA, kShift);
  cv::circle(img, Fixed(c), FixedLen(radius_px - 1), S(kWhite), cv::FILLED, cv::LINE_AA, kShift);
  DrawText(img, std::to_string(id), c, 0.5, 0.5, kMarkerText);
}

std::string ActionText(const PolarAction& a) {
  const std::string turn = Num(a.angle_deg, 1) == "0"
                               ? "turn 0 deg"
                               : "turn " + Num(std::abs(a.angle_deg), 1) + " deg " +
                                     (a.angle_deg > 0 ? "left" : "right");
  return "id " + std::to_string(a.id) + ": " + turn + ", then forward " + Num(a.distance_m) + " m";
}

std::string IdList(const std::vector<int>& ids) {
  std::string s;
  for (int id : ids) s += (s.empty() ? "" : ", ") + std::to_string(id);
  return s;
}

bool SegmentIsFree(const OccupancyGrid& g, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / (0.5 * g.resolution_m))));
  for (int k = 0; k <= n; ++k) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / n);
    if (g.AtWorld(p.x(), p.y()) != Cell::kFree) return false;
  }
  return true;
}

// Blends `color` over pixel (u, v) with opacity `percent` / 100 (integer arithmetic, so the result
// is exact and reproducible).
void BlendPixel(cv::Mat& img, int u, int v, uint8_t color, int percent) {
  uint8_t* p = img.ptr<uint8_t>(v) + 3 * u;
  for (int ch = 0; ch < 3; ++ch)
    p[ch] = static_cast<uint8_t>((p[ch] * (100 - percent) + color * percent + 50) / 100);
}

}  // namespace

// ---- public -----------------------------------------------------------------------------------

std::array<uint8_t, 3> LabelColor(const std::string& label) {
  if (label == "tomato plant") return {215, 35, 35};
  if (label == "bell pepper plant") return {245, 135, 0};
  if (label == "eggplant plant") return {125, 50, 175};
  if (label == "strawberry plant") return {235, 60, 150};
  if (label == "lettuce plant") return {40, 165, 50};
  // FNV-1a: a stable choice that does not depend on the order labels are met in.
  uint32_t h = 2166136261u;
  for (unsigned char ch : label) h = (h ^ ch) * 16777619u;
  constexpr std::array<std::array<uint8_t, 3>, 6> kPalette = {
      {{0, 150, 150}, {140, 90, 40}, {150, 150, 0}, {200, 120, 180}, {60, 120, 80}, {190, 95, 60}}};
  return kPalette[h % kPalette.size()];
}

std::vector<uint8_t> EncodeView(const ViewImage& view, ImageFormat format, int jpeg_quality) {
  if (view.width <= 0 || view.height <= 0 ||
      view.rgb.size() != static_cast<size_t>(view.width) * view.height * 3) {
    throw InputError("view", "rgb",
                     "has " + std::to_string(view.rgb.size()) + " bytes for a " +
                         std::to_string(view.width) + " x " + std::to_string(view.height) +
                         " image (expected width * height * 3)");
  }
  if (format == ImageFormat::kJpeg && (jpeg_quality < 1 || jpeg_quality > 100)) {
    throw InputError("jpeg_quality", "", "must be 1..100, got " + std::to_string(jpeg_quality));
  }
  const cv::Mat rgb(view.height, view.width, CV_8UC3, const_cast<uint8_t*>(view.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> out;
  const bool png = format == ImageFormat::kPng;
  const std::vector<int> params = png ? std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 3}
                                      : std::vector<int>{cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
  if (!cv::imencode(png ? ".png" : ".jpg", bgr, out, params)) {
    throw InternalError(std::string("OpenCV could not encode the view as ") +
                        (png ? "PNG" : "JPEG"));
  }
  return out;
}

void GlobalMapOptions::Validate() const {
  if (pixels_per_m < 1) {
    throw InputError("GlobalMapOptions", "pixels_per_m",
                     "must be >= 1, got " + std::to_string(pixels_per_m));
  }
  if (!(grid_step_m > 0)) {
    throw InputError("GlobalMapOptions", "grid_step_m", "must be > 0, got " + Num(grid_step_m, 4));
  }
  if (margin_px < 40) {
    throw InputError("GlobalMapOptions", "margin_px",
                     "must be >= 40 (room for tick labels), got " + std::to_string(margin_px));
  }
}

Eigen::Vector2d GlobalMapPixel(const SemanticMap& map, const sim::BasePose& robot,
                               const GlobalMapOptions& options, const Eigen::Vector2d& p_W) {
  options.Validate();
  const cv::Point2d p = MakeGlobalLayout(map, robot, options).Pixel(p_W.x(), p_W.y());
  return {p.x, p.y};
}

ViewImage RenderGlobalMap(const SemanticMap& map, const sim::BasePose& robot,
                          const GlobalMapOptions& options) {
  options.Validate();
  const GlobalLayout l = MakeGlobalLayout(map, robot, options);
  const std::vector<LegendEntry> legend = GlobalLegend(map);
  const cv::Size legend_size = LegendSize(legend);
  const int width = l.left + l.map_w + 24 + legend_size.width + 16;
  const int height = std::max(l.top + l.map_h + options.margin_px, l.top + legend_size.height + 16);
  cv::Mat img(height, width, CV_8UC3, S(kWhite));

  FillCells(img, map.grid, l);
  DrawAxes(img, l, options.grid_step_m);
  // Objects and the robot stay inside the map area.
  cv::Mat area = img(cv::Rect(l.left, l.top, l.map_w, l.map_h));
  std::vector<const MapObject*> objects;
  for (const MapObject& obj : map.objects) objects.push_back(&obj);
  auto to_area = [&](double x, double y) { return l.Pixel(x, y) - cv::Point2d(l.left, l.top); };
  DrawObjects(area, objects, l.ppm, to_area, false);
  const double yaw = Rad(robot.yaw_deg);
  DrawRobot(area, to_area(robot.x_m, robot.y_m), {std::cos(yaw), -std::sin(yaw)}, l.ppm, 18);

  DrawText(img, "Global map - " + SceneName(map) + " (" + MapDescription(map) + "), north up",
           {static_cast<double>(l.left), 8.0}, 0, 0, {0.6, 2, kInk});
  DrawLegend(img, {l.left + l.map_w + 24, l.top}, legend);

  std::string text = "Global map of scene " + SceneName(map) + " (" + MapDescription(map) +
                     "), seen from above, north up.\n";
  text += "Axes: x east to the right, y north up, metres; grid lines every " +
          Num(options.grid_step_m) + " m. Shown: x " + Num(l.x0) + " .. " + Num(l.x1) + " m, y " +
          Num(l.y0) + " .. " + Num(l.y1) + " m.\n";
  text += "Cells: white = free, dark grey = occupied, hatched grey = unknown.\n";
  text += "Robot: at " + PoseText(robot) +
          " (0 = east, counter-clockwise positive); the blue triangle points where it faces.\n";
  text += "Objects: " + std::to_string(map.objects.size()) +
          " (disc = footprint radius, colour = label, number = id)\n";
  for (const MapObject& obj : map.objects) {
    text += "id " + std::to_string(obj.id) + ": " + obj.label + " at (" + Num(obj.position_W.x()) +
            ", " + Num(obj.position_W.y()) + "), radius " + Num(obj.radius_m) + ", confidence " +
            Num(obj.confidence) + "\n";
  }
  return ToView(img, std::move(text));
}

void RobotCentricOptions::Validate() const {
  if (!(window_m > 0)) {
    throw InputError("RobotCentricOptions", "window_m", "must be > 0, got " + Num(window_m, 4));
  }
  if (size_px < 64 || size_px > 4096) {
    throw InputError("RobotCentricOptions", "size_px",
                     "must be 64..4096, got " + std::to_string(size_px));
  }
  if (!(ring_step_m > 0)) {
    throw InputError("RobotCentricOptions", "ring_step_m",
                     "must be > 0, got " + Num(ring_step_m, 4));
  }
  if (!(angle_step_deg > 0 && angle_step_deg <= 180)) {
    throw InputError("RobotCentricOptions", "angle_step_deg",
                     "must be in (0, 180], got " + Num(angle_step_deg, 4));
  }
}

ViewImage RenderRobotCentricMap(const SemanticMap& map, const sim::BasePose& robot,
                                const RobotCentricOptions& options) {
  options.Validate();
  CheckGrid(map.grid, "grid");
  RobotCentricLayout l;
  const double yaw = Rad(robot.yaw_deg);
  l.p_W = {robot.x_m, robot.y_m};
  l.forward_W = {std::cos(yaw), std::sin(yaw)};
  l.left_W = {-std::sin(yaw), std::cos(yaw)};
  l.ppm = options.size_px / options.window_m;
  l.c = (options.size_px - 1) / 2.0;
  cv::Mat img(options.size_px + kCaptionStripPx, options.size_px, CV_8UC3, S(kCaptionStrip));
  cv::Mat area = img(cv::Rect(0, 0, options.size_px, options.size_px));

  FillRobotCentric(area, map.grid, l);
  DrawRingsAndBearingLines(area, l, options);

  struct Seen {
    const MapObject* obj;
    double distance_m, bearing_deg;
  };
  std::vector<Seen> listed;
  std::vector<const MapObject*> drawn;
  const double half = options.window_m / 2;
  for (const MapObject& obj : map.objects) {
    const Eigen::Vector2d p_R = l.ToRobot(obj.position_W.x(), obj.position_W.y());
    const double reach = half + obj.radius_m;
    if (std::abs(p_R.x()) > reach || std::abs(p_R.y()) > reach) continue;
    drawn.push_back(&obj);
    if (std::abs(p_R.x()) <= half && std::abs(p_R.y()) <= half)
      listed.push_back({&obj, p_R.norm(), BearingDeg(p_R)});
  }
  DrawObjects(
      area, drawn, l.ppm, [&](double x, double y) { return l.Pixel(x, y); }, true);
  DrawRingAndBearingLabels(area, l, options);
  DrawRobot(area, {l.c, l.c}, {0, -1}, l.ppm, 18);

  const TextStyle caption{0.5, 1, kWhite};
  const double line1 = options.size_px + 6.0, line2 = options.size_px + 26.0;
  DrawText(img,
           "Robot-centric, " + Num(options.window_m) + " x " + Num(options.window_m) +
               " m: forward is up, left is left",
           {8, line1}, 0, 0, caption);
  DrawText(img,
           "angles: 0 ahead, + left (CCW), - right; rings every " + Num(options.ring_step_m) + " m",
           {8, line2}, 0, 0, caption);

  std::stable_sort(listed.begin(), listed.end(),
                   [](const Seen& a, const Seen& b) { return a.distance_m < b.distance_m; });
  std::string text = "Robot-centric map: " + Num(options.window_m) + " m x " +
                     Num(options.window_m) +
                     " m around the robot, which is at the centre; its forward direction points "
                     "up, its left to the left.\n";
  text +=
      "Bearings: 0 deg = straight ahead, positive = to the left (counter-clockwise), "
      "negative = to the right; range rings every " +
      Num(options.ring_step_m) + " m.\n";
  text += "Robot pose: " + PoseText(robot) + ".\n";
  text += "Objects in view: " + std::to_string(listed.size()) + ", nearest first\n";
  for (const Seen& s : listed) {
    text += "id " + std::to_string(s.obj->id) + ": " + s.obj->label + ", " + Num(s.distance_m) +
            " m away, " + BearingText(s.bearing_deg) + "\n";
  }
  return ToView(img, std::move(text));
}

void PolarOptions::Validate() const {
  if (!(angle_step_deg > 0)) {
    throw InputError("PolarOptions", "angle_step_deg",
                     "must be > 0, got " + Num(angle_step_deg, 4));
  }
  if (!(max_angle_deg >= min_angle_deg)) {
    throw InputError(
        "PolarOptions", "max_angle_deg",
        "must be >= min_angle_deg (" + Num(min_angle_deg, 4) + "), got " + Num(max_angle_deg, 4));
  }
  if (!(distance_step_m > 0)) {
    throw InputError("PolarOptions", "distance_step_m",
                     "must be > 0, got " + Num(distance_step_m, 4));
  }
  if (!(min_distance_m > 0)) {
    throw InputError("PolarOptions", "min_distance_m",
                     "must be > 0, got " + Num(min_distance_m, 4));
  }
  if (!(max_distance_m >= min_distance_m)) {
    throw InputError("PolarOptions", "max_distance_m",
                     "must be >= min_distance_m (" + Num(min_distance_m, 4) + "), got " +
                         Num(max_distance_m, 4));
  }
  const double n = ((max_angle_deg - min_angle_deg) / angle_step_deg + 1) *
                   ((max_distance_m - min_distance_m) / distance_step_m + 1);
  if (n > 10000) {
    throw InputError("PolarOptions", "angle_step_deg/distance_step_m",
                     "give more than 10000 candidates (" + Num(n, 0) + ")");
  }
}

std::vector<PolarAction> CandidatePolarActions(const SemanticMap& map, const sim::BasePose& robot,
                                               const PolarOptions& options) {
  options.Validate();
  CheckGrid(map.inflated, "inflated");
  const Eigen::Vector2d p_W(robot.x_m, robot.y_m);
  const int na = StepCount(options.min_angle_deg, options.max_angle_deg, options.angle_step_deg);
  const int nd = StepCount(options.min_distance_m, options.max_distance_m, options.distance_step_m);
  std::vector<PolarAction> actions;
  for (int i = 0; i < na; ++i) {
    const double angle = options.min_angle_deg + i * options.angle_step_deg;
    const double heading = Rad(robot.yaw_deg + angle);
    const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
    for (int j = 0; j < nd; ++j) {
      const double distance = options.min_distance_m + j * options.distance_step_m;
      const Eigen::Vector2d end = p_W + distance * dir;
      if (!SegmentIsFree(map.inflated, p_W, end)) continue;
      actions.push_back({static_cast<int>(actions.size()) + 1, angle, distance, end});
    }
  }
  return actions;
}

ViewImage RenderPolarActions(const sim::Frame& front, const std::vector<PolarAction>& actions) {
  CheckFrameRgb(front, front.camera.empty() ? "front" : front.camera);
  cv::Mat img = FrameImage(front);
  const auto& k = front.intrinsics;
  struct Placed {
    const PolarAction* action;
    cv::Point2d px;
    double depth_m;
  };
  std::vector<Placed> placed;
  std::vector<int> outside, behind, hidden;
  for (const PolarAction& a : actions) {
    const auto p = WorldToPixel(k, front.X_WC, Eigen::Vector3d(a.end_W.x(), a.end_W.y(), 0.0));
    if (!p) {
      behind.push_back(a.id);
      continue;
    }
    const double u = std::round(p->x()), v = std::round(p->y());
    if (!(u >= 0 && v >= 0 && u < k.width && v < k.height)) {  // also catches NaN
      outside.push_back(a.id);
      continue;
    }
    // With depth, a marker is drawn only where the camera sees that floor point: a nearer surface
    // (a leaf hanging into the aisle) at the pixel hides it.
    if (!front.depth_m.empty()) {
      const float seen = front.depth_m[static_cast<size_t>(v) * k.width + static_cast<size_t>(u)];
      if (seen > 0 && seen < p->z() - 0.1) {
        hidden.push_back(a.id);
        continue;
      }
    }
    placed.push_back({&a, {p->x(), p->y()}, p->z()});
  }
  // Farther markers first, so that the nearer (larger on screen, lower) ones stay readable.
  std::stable_sort(placed.begin(), placed.end(),
                   [](const Placed& a, const Placed& b) { return a.depth_m > b.depth_m; });
  const double radius_px = MarkerRadius(actions);
  for (const Placed& p : placed) DrawMarker(img, p.px, radius_px, p.action->id);

  std::string text = "Candidate moves on the " + (front.camera.empty() ? "front" : front.camera) +
                     " camera image (" + std::to_string(k.width) + " x " +
                     std::to_string(k.height) +
                     "): each numbered white circle marks where the robot would stop, on the "
                     "floor.\n";
  text +=
      "A move turns the robot in place by the angle (left = counter-clockwise), then drives "
      "straight forward by the distance.\n";
  if (actions.empty()) text += "No candidate moves: every one tried is blocked.\n";
  for (const PolarAction& a : actions) text += ActionText(a) + "\n";
  if (!outside.empty()) text += "Not drawn (outside the image): " + IdList(outside) + "\n";
  if (!behind.empty()) text += "Not drawn (behind the camera): " + IdList(behind) + "\n";
  if (!hidden.empty())
    text += "Not drawn (hidden behind something nearer): " + IdList(hidden) + "\n";
  return ToView(img, std::move(text));
}

void TipGridOptions::Validate() const {
  if (step_px < 20) {
    throw InputError("TipGridOptions", "step_px", "must be >= 20, got " + std::to_string(step_px));
  }
}

ViewImage RenderTipGrid(const sim::Frame& tip, const TipGridOptions& options) {
  options.Validate();
  CheckFrameRgb(tip, tip.camera.empty() ? "tip" : tip.camera);
  cv::Mat img = FrameImage(tip);
  const int w = img.cols, h = img.rows, step = options.step_px;
  // A light line with a dark one beside it shows on bright and dark backgrounds alike.
  for (int x = 0; x < w; x += step) {
    for (int v = 0; v < h; ++v) {
      BlendPixel(img, x, v, 255, 55);
      if (x + 1 < w) BlendPixel(img, x + 1, v, 0, 45);
    }
  }
  for (int y = 0; y < h; y += step) {
    for (int u = 0; u < w; ++u) {
      if (u % step == 0 || u % step == 1) continue;  // crossings are blended once
      BlendPixel(img, u, y, 255, 55);
      if (y + 1 < h) BlendPixel(img, u, y + 1, 0, 45);
    }
  }
  const TextStyle style{0.5, 1, kWhite, Halo::kBox, kInk, 0.6};
  for (int x = 0; x < w; x += step) {
    const std::string s = std::to_string(x);
    const double half = TextBox(s, style).width / 2.0;
    const double at = std::clamp(static_cast<double>(x), half + 3, w - half - 4);
    DrawText(img, s, {at, 3}, 0.5, 0, style);
  }
  for (int y = step; y < h; y += step) {
    const double box_h = TextBox(std::to_string(y), style).height;
    const double at = std::clamp(static_cast<double>(y), box_h / 2 + 2, h - box_h / 2 - 3);
    DrawText(img, std::to_string(y), {4, at}, 0, 0.5, style);
  }
  std::string text = "Tip camera image, " + std::to_string(w) + " x " + std::to_string(h) +
                     " pixels, with grid lines every " + std::to_string(step) +
                     " px labelled with their pixel coordinates (top and left edges).\n";
  text += "Pixel (0, 0) is the top-left corner; x grows to the right (0.." + std::to_string(w - 1) +
          "), y grows down (0.." + std::to_string(h - 1) + ").\n";
  return ToView(img, std::move(text));
}

ViewImage ContactSheet(const std::vector<ViewImage>& tiles,
                       const std::vector<std::string>& captions, int columns, int tile_width) {
  if (columns < 1) throw InputError("columns", "", "must be >= 1, got " + std::to_string(columns));
  if (tile_width < 16) {
    throw InputError("tile_width", "", "must be >= 16, got " + std::to_string(tile_width));
  }
  if (tiles.empty()) return ToView(cv::Mat(1, 1, CV_8UC3, cv::Scalar(255, 255, 255)), "");
  constexpr int kBand = 22, kGap = 6;
  std::vector<cv::Mat> scaled;
  int tile_h = 0;
  for (size_t i = 0; i < tiles.size(); ++i) {
    const ViewImage& t = tiles[i];
    if (t.width <= 0 || t.height <= 0 || t.rgb.size() != 3u * t.width * t.height) {
      throw InputError("tiles", std::to_string(i), "size does not match its pixels");
    }
    const cv::Mat src(t.height, t.width, CV_8UC3, const_cast<uint8_t*>(t.rgb.data()));
    cv::Mat dst;
    const int h = std::max(1, static_cast<int>(std::lround(1.0 * t.height * tile_width / t.width)));
    cv::resize(src, dst, cv::Size(tile_width, h), 0, 0, cv::INTER_AREA);
    tile_h = std::max(tile_h, h);
    scaled.push_back(dst);
  }
  const int n = static_cast<int>(tiles.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  cv::Mat sheet(rows * (tile_h + kBand + kGap) + kGap, cols * (tile_width + kGap) + kGap, CV_8UC3,
                S(kWhite));
  TextStyle st;
  st.scale = 0.45;
  for (int i = 0; i < n; ++i) {
    const int x = kGap + (i % cols) * (tile_width + kGap);
    const int y = kGap + (i / cols) * (tile_h + kBand + kGap);
    scaled[i].copyTo(sheet(cv::Rect(x, y + kBand, scaled[i].cols, scaled[i].rows)));
    if (i < static_cast<int>(captions.size())) {
      DrawText(sheet, captions[i], {x + 2.0, y + kBand / 2.0}, 0, 0.5, st);
    }
  }
  return ToView(sheet, "");
}

}  // namespace horti::perception
