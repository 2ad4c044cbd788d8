#include "harness/control/navigation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <optional>
#include <queue>

#include "core/error.h"
#include "core/text_format.h"

namespace horti::control {
namespace {

using perception::Cell;
using perception::OccupancyGrid;

// Parameter along a-b (0..1) where the segment first enters a cell that is not free (off the grid
// counts as not free); +infinity when it never does. Amanatides-Woo grid traversal: every cell the
// segment touches is visited, so no thin obstacle is skipped; a segment through a cell corner
// touches all four cells there.
double FirstBlockedFraction(const OccupancyGrid& grid, const Eigen::Vector2d& a,
                            const Eigen::Vector2d& b) {
  auto [ix, iy] = grid.CellOf(a.x(), a.y());
  auto blocked = [&grid](int x, int y) {
    return !grid.InBounds(x, y) || grid.At(x, y) != Cell::kFree;
  };
  if (blocked(ix, iy)) return 0;
  const auto [end_x, end_y] = grid.CellOf(b.x(), b.y());
  const Eigen::Vector2d d = b - a;
  const double inf = std::numeric_limits<double>::infinity();
  const int step_x = d.x() > 0 ? 1 : (d.x() < 0 ? -1 : 0);
  const int step_y = d.y() > 0 ? 1 : (d.y() < 0 ? -1 : 0);
  auto boundary = [&grid](int i, int step, double origin) {
    return origin + (i + (step > 0 ? 1 : 0)) * grid.resolution_m;
  };
  double t_max_x = step_x == 0 ? inf : (boundary(ix, step_x, grid.origin_x_m) - a.x()) / d.x();
  double t_max_y = step_y == 0 ? inf : (boundary(iy, step_y, grid.origin_y_m) - a.y()) / d.y();
  const double t_delta_x = step_x == 0 ? inf : grid.resolution_m / std::abs(d.x());
  const double t_delta_y = step_y == 0 ? inf : grid.resolution_m / std::abs(d.y());
  while (ix != end_x || iy != end_y) {
    double t;
    if (std::abs(t_max_x - t_max_y) <= 1e-9) {
      // Through a corner (to rounding): the segment touches all four cells there, so both cells
      // beside the diagonal step must be free too.
      t = std::min(t_max_x, t_max_y);
      if (t > 1) break;
      if (blocked(ix + step_x, iy) || blocked(ix, iy + step_y)) return std::max(t, 0.0);
      ix += step_x;
      iy += step_y;
      t_max_x += t_delta_x;
      t_max_y += t_delta_y;
      if (blocked(ix, iy)) return std::max(t, 0.0);
      continue;
    }
    if (t_max_x < t_max_y) {
      t = t_max_x;
      ix += step_x;
      t_max_x += t_delta_x;
    } else {
      t = t_max_y;
      iy += step_y;
      t_max_y += t_delta_y;
    }
    // Rounding can leave the walk a cell short of or past b's cell; past the end is not on the
    // segment.
    if (t > 1) break;
    if (blocked(ix, iy)) return std::max(t, 0.0);
  }
  return inf;
}

bool IsFree(const OccupancyGrid& grid, int ix, int iy) {
  return grid.InBounds(ix, iy) && grid.At(ix, iy) == Cell::kFree;
}

// Free cells 4-connected to (ix, iy) (which must be free), as a mask over the grid.
std::vector<uint8_t> ConnectedFreeCells(const OccupancyGrid& grid, int ix, int iy) {
  std::vector<uint8_t> mask(grid.cells.size(), 0);
  std::deque<std::pair<int, int>> queue{{ix, iy}};
  mask[static_cast<size_t>(iy) * grid.width + ix] = 1;
  constexpr int kDx[4] = {1, -1, 0, 0};
  constexpr int kDy[4] = {0, 0, 1, -1};
  while (!queue.empty()) {
    const auto [x, y] = queue.front();
    queue.pop_front();
    for (int k = 0; k < 4; ++k) {
      const int nx = x + kDx[k], ny = y + kDy[k];
      if (!IsFree(grid, nx, ny)) continue;
      uint8_t& seen = mask[static_cast<size_t>(ny) * grid.width + nx];
      if (seen) continue;
      seen = 1;
      queue.emplace_back(nx, ny);
    }
  }
  return mask;
}

struct NearestCell {
  int ix = -1, iy = -1;
  double distance_m = std::numeric_limits<double>::infinity();
};

// The free cell (of `mask` when given) whose centre is nearest to p; ties go to the lowest row,
// then the lowest column, so the choice never depends on anything but the inputs.
NearestCell NearestFreeCell(const OccupancyGrid& grid, const Eigen::Vector2d& p,
                            const std::vector<uint8_t>* mask) {
  NearestCell best;
  for (int iy = 0; iy < grid.height; ++iy) {
    for (int ix = 0; ix < grid.width; ++ix) {
      const size_t i = static_cast<size_t>(iy) * grid.width + ix;
      if (grid.cells[i] != Cell::kFree || (mask != nullptr && !(*mask)[i])) continue;
      const double d = (grid.CenterOf(ix, iy) - p).norm();
      if (d < best.distance_m) best = {ix, iy, d};
    }
  }
  return best;
}

std::string Point2(const Eigen::Vector2d& p) {
  return "(" + FormatNumber(p.x(), 2) + ", " + FormatNumber(p.y(), 2) + ")";
}

// The length (cells) of the shortest unobstructed path over a displacement of (dx, dy) cells with
// GridAStar's moves: the heuristic, exact in open space.
double Lattice16Distance(int dx, int dy) {
  dx = std::abs(dx);
  dy = std::abs(dy);
  if (dx < dy) std::swap(dx, dy);
  if (2 * dy <= dx) return dy * std::sqrt(5.0) + (dx - 2 * dy);
  return (dx - dy) * std::sqrt(5.0) + (2 * dy - dx) * std::sqrt(2.0);
}

// A* over the grid's cells from cell `start` to cell `goal` (row-major indices, both free), with
// 16 moves: to the 8 neighbours and to the 8 cells a knight's move away. A move is allowed when
// every cell its centre-to-centre segment touches is free (a diagonal passes a corner, so both
// cells beside it count), so the path crosses free cells alone. Costs are the moves' lengths and
// the heuristic is exact in open space, so the path is a shortest one over these moves (at most
// 2.7% longer than a straight line). Ties go to the entry nearer the goal, then to the lower index:
// the result depends on the inputs alone. The cells from start to goal; empty when none connects
// them.
std::vector<int> GridAStar(const OccupancyGrid& grid, int start, int goal) {
  struct Move {
    int dx, dy;
    // Cells besides the destination that the segment touches, relative to the origin.
    int ax, ay, bx, by;
  };
  static constexpr Move kMoves[16] = {
      {1, 0, 1, 0, 1, 0}, {-1, 0, -1, 0, -1, 0}, {0, 1, 0, 1, 0, 1},    {0, -1, 0, -1, 0, -1},
      {1, 1, 1, 0, 0, 1}, {1, -1, 1, 0, 0, -1},  {-1, 1, -1, 0, 0, 1},  {-1, -1, -1, 0, 0, -1},
      {2, 1, 1, 0, 1, 1}, {2, -1, 1, 0, 1, -1},  {-2, 1, -1, 0, -1, 1}, {-2, -1, -1, 0, -1, -1},
      {1, 2, 0, 1, 1, 1}, {1, -2, 0, -1, 1, -1}, {-1, 2, 0, 1, -1, 1},  {-1, -2, 0, -1, -1, -1},
  };
  // The search runs on a copy of the free cells with a blocked border two cells wide, so that a
  // move needs no bounds checks: cell (x, y) is index (y + 2) * pw + x + 2.
  const int pw = grid.width + 4, ph = grid.height + 4;
  const size_t n = static_cast<size_t>(pw) * ph;
  std::vector<uint8_t> free(n, 0);
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      free[static_cast<size_t>(y + 2) * pw + x + 2] = grid.At(x, y) == Cell::kFree;
    }
  }
  auto padded = [&grid, pw](int cell) {
    return (cell / grid.width + 2) * pw + cell % grid.width + 2;
  };
  int to[16], side_a[16], side_b[16];
  double step[16];
  for (int k = 0; k < 16; ++k) {
    const Move& m = kMoves[k];
    to[k] = m.dy * pw + m.dx;
    side_a[k] = m.ay * pw + m.ax;
    side_b[k] = m.by * pw + m.bx;
    step[k] = std::hypot(m.dx, m.dy);
  }
  const int s = padded(start), t = padded(goal);
  const int tx = t % pw, ty = t / pw;
  // Keys are g + h * (1 + 1e-9): among entries of equal g + h the one nearer the goal comes
  // first (far fewer expansions in open space, where many share the same g + h), at a cost of at
  // most a billionth of the path's length; equal keys pop by cell index.
  constexpr double kTieBreak = 1 + 1e-9;
  using Entry = std::pair<double, int>;
  std::vector<double> g_cost(n, std::numeric_limits<double>::infinity());
  std::vector<int> parent(n, -1);
  std::vector<uint8_t> closed(n, 0);
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  g_cost[static_cast<size_t>(s)] = 0;
  open.emplace(kTieBreak * Lattice16Distance(s % pw - tx, s / pw - ty), s);
  bool found = false;
  while (!open.empty()) {
    const int cell = open.top().second;
    open.pop();
    if (closed[static_cast<size_t>(cell)]) continue;  // a stale entry: the cell came out earlier
    closed[static_cast<size_t>(cell)] = 1;
    if (cell == t) {
      found = true;
      break;
    }
    const double g0 = g_cost[static_cast<size_t>(cell)];
    const int x = cell % pw, y = cell / pw;
    for (int k = 0; k < 16; ++k) {
      const int next = cell + to[k];
      if (!free[static_cast<size_t>(next)] || !free[static_cast<size_t>(cell + side_a[k])] ||
          !free[static_cast<size_t>(cell + side_b[k])]) {
        continue;
      }
      const double g = g0 + step[k];
      if (g >= g_cost[static_cast<size_t>(next)]) continue;
      g_cost[static_cast<size_t>(next)] = g;
      parent[static_cast<size_t>(next)] = cell;
      open.emplace(g + kTieBreak * Lattice16Distance(x + kMoves[k].dx - tx, y + kMoves[k].dy - ty),
                   next);
    }
  }
  std::vector<int> cells;
  if (!found) return cells;
  for (int c = t; c != -1; c = parent[static_cast<size_t>(c)]) {
    cells.push_back((c / pw - 2) * grid.width + c % pw - 2);
  }
  std::reverse(cells.begin(), cells.end());
  return cells;
}

// Shortens `points` in one pass forwards: from each kept point the segment is stretched along the
// path for as long as it stays free, and the point where it stops is kept; the first and last
// points stay. Never lengthens the path.
std::vector<Eigen::Vector2d> Shortcut(const OccupancyGrid& grid,
                                      const std::vector<Eigen::Vector2d>& points) {
  if (points.size() <= 2) return points;
  std::vector<Eigen::Vector2d> out{points.front()};
  size_t anchor = 0;
  for (size_t i = 1; i + 1 < points.size(); ++i) {
    if (SegmentIsFree(grid, points[anchor], points[i + 1])) continue;
    out.push_back(points[i]);
    anchor = i;
  }
  out.push_back(points.back());
  return out;
}

// Moves each interior point of `points` within its own cell (to its centre or 0.45 cells from it
// along x, y or both: close to the corners that a shortest path wraps around) where that shortens
// the two segments beside it and keeps them free, in two passes; then drops the points that the
// moves made unnecessary. Never lengthens the path.
void Tighten(const OccupancyGrid& grid, std::vector<Eigen::Vector2d>& points) {
  if (points.size() <= 2) return;
  constexpr double kOffsets[3] = {-0.45, 0, 0.45};
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t i = 1; i + 1 < points.size(); ++i) {
      const Eigen::Vector2d& prev = points[i - 1];
      const Eigen::Vector2d& next = points[i + 1];
      const auto [cx, cy] = grid.CellOf(points[i].x(), points[i].y());
      const Eigen::Vector2d centre = grid.CenterOf(cx, cy);
      double best = (points[i] - prev).norm() + (next - points[i]).norm();
      for (double ox : kOffsets) {
        for (double oy : kOffsets) {
          const Eigen::Vector2d c = centre + grid.resolution_m * Eigen::Vector2d(ox, oy);
          const double length = (c - prev).norm() + (next - c).norm();
          if (length >= best - 1e-12) continue;
          if (!SegmentIsFree(grid, prev, c) || !SegmentIsFree(grid, c, next)) continue;
          best = length;
          points[i] = c;
        }
      }
    }
  }
  points = Shortcut(grid, points);
}

// A shortest 8-connected cell path from a to b (both in free cells), as the polyline a, the cell
// centres between, b, shortened by Shortcut and Tighten; nullopt when no cell path connects them.
std::optional<std::vector<Eigen::Vector2d>> PlanOnGrid(const OccupancyGrid& grid,
                                                       const Eigen::Vector2d& a,
                                                       const Eigen::Vector2d& b) {
  const auto [ax, ay] = grid.CellOf(a.x(), a.y());
  const auto [bx, by] = grid.CellOf(b.x(), b.y());
  const std::vector<int> cells = GridAStar(grid, ay * grid.width + ax, by * grid.width + bx);
  if (cells.empty()) return std::nullopt;
  std::vector<Eigen::Vector2d> points{a};
  for (size_t i = 1; i + 1 < cells.size(); ++i) {
    points.push_back(grid.CenterOf(cells[i] % grid.width, cells[i] / grid.width));
  }
  points.push_back(b);
  points = Shortcut(grid, points);
  Tighten(grid, points);
  return points;
}

}  // namespace

const char* PlanStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kGoalSnapped:
      return "goal_snapped";
    case PlanStatus::kUnreachable:
      return "unreachable";
    case PlanStatus::kStartBlocked:
      return "start_blocked";
  }
  return "?";
}

void PlannerOptions::Validate() const {
  if (!(start_escape_m >= 0))
    throw InputError("planner", "start_escape_m",
                     "must be >= 0, got " + FormatNumber(start_escape_m));
  if (!(max_goal_snap_m >= 0))
    throw InputError("planner", "max_goal_snap_m",
                     "must be >= 0, got " + FormatNumber(max_goal_snap_m));
}

bool SegmentIsFree(const OccupancyGrid& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return FirstBlockedFraction(grid, a, b) > 1;
}

double PathLength(const std::vector<Eigen::Vector2d>& points) {
  double length = 0;
  for (size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

PlanResult PlanPath(const OccupancyGrid& inflated, const Eigen::Vector2d& start,
                    const Eigen::Vector2d& goal, const PlannerOptions& options) {
  options.Validate();
  PlanResult result;
  result.goal_used = goal;

  // The start: as given when free, else the nearest free cell within reach.
  Eigen::Vector2d from = start;
  auto [sx, sy] = inflated.CellOf(start.x(), start.y());
  if (!IsFree(inflated, sx, sy)) {
    const NearestCell escape = NearestFreeCell(inflated, start, nullptr);
    if (escape.distance_m > options.start_escape_m) {
      result.status = PlanStatus::kStartBlocked;
      result.message = "the start " + Point2(start) +
                       " is not free space on the map and no free cell lies within " +
                       FormatNumber(options.start_escape_m, 2) + " m of it";
      return result;
    }
    from = inflated.CenterOf(escape.ix, escape.iy);
    result.start_escaped = true;
    result.start_escape_m = escape.distance_m;
    sx = escape.ix;
    sy = escape.iy;
  }
  // The goal: as given when free, else the nearest free cell reachable from the start.
  Eigen::Vector2d to = goal;
  const auto [gx, gy] = inflated.CellOf(goal.x(), goal.y());
  result.status = PlanStatus::kOk;
  if (!IsFree(inflated, gx, gy)) {
    const std::vector<uint8_t> reachable = ConnectedFreeCells(inflated, sx, sy);
    const NearestCell snap = NearestFreeCell(inflated, goal, &reachable);
    if (snap.distance_m > options.max_goal_snap_m) {
      result.status = PlanStatus::kUnreachable;
      result.message =
          "the goal " + Point2(goal) + " is not free space on the map and the " +
          "nearest reachable free point is " +
          (std::isinf(snap.distance_m) ? std::string("nowhere")
                                       : FormatNumber(snap.distance_m, 2) + " m away") +
          " (more than " + FormatNumber(options.max_goal_snap_m, 2) + " m)";
      return result;
    }
    to = inflated.CenterOf(snap.ix, snap.iy);
    result.status = PlanStatus::kGoalSnapped;
    result.goal_used = to;
    result.goal_snap_m = snap.distance_m;
  }

  std::vector<Eigen::Vector2d> path;
  if (SegmentIsFree(inflated, from, to)) {
    path = {from, to};
  } else {
    auto planned = PlanOnGrid(inflated, from, to);
    if (!planned) {
      // Only a free goal can get here: a snapped one is reachable by construction.
      result.status = PlanStatus::kUnreachable;
      result.message = "the goal " + Point2(goal) +
                       " is free space that cannot be reached from the start " + Point2(start) +
                       ": obstacles enclose it";
      return result;
    }
    path = std::move(*planned);
  }
  if (result.start_escaped) path.insert(path.begin(), start);
  result.waypoints = std::move(path);
  result.length_m = PathLength(result.waypoints);

  std::string msg = "path of " + FormatNumber(result.length_m, 2) + " m with " +
                    std::to_string(result.waypoints.size()) + " waypoints from " + Point2(start) +
                    " to " + Point2(result.goal_used);
  if (result.start_escaped) {
    msg += "; the start was not free space, so the path first leaves it to the free point " +
           Point2(from) + " " + FormatNumber(result.start_escape_m, 2) + " m away";
  }
  if (result.status == PlanStatus::kGoalSnapped) {
    msg += "; the goal " + Point2(goal) + " is not free space, so the path ends at the nearest " +
           "reachable free point, " + FormatNumber(result.goal_snap_m, 2) + " m from it";
  }
  result.message = msg;
  return result;
}

}  // namespace horti::control
