#include "harness/control/navigation.h"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <optional>

#include "core/error.h"
#include "core/text_format.h"

namespace horti::control {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using perception::Cell;
using perception::OccupancyGrid;

// Parameter along a-b (0..1) where the segment first enters a cell that is not free (off the grid
// counts as not free); +infinity when it never does. Amanatides-Woo grid traversal: every cell the
// segment touches is visited, so no thin obstacle is skipped.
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

// Motions are valid when the segment between the states crosses only free cells.
class GridMotionValidator : public ob::MotionValidator {
 public:
  GridMotionValidator(const ob::SpaceInformationPtr& si, const OccupancyGrid& grid)
      : ob::MotionValidator(si), grid_(grid) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const double t = FirstBlockedFraction(grid_, Point(s1), Point(s2));
    if (t <= 1) {
      ++invalid_;
      return false;
    }
    ++valid_;
    return true;
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const double t = FirstBlockedFraction(grid_, Point(s1), Point(s2));
    if (t > 1) {
      ++valid_;
      return true;
    }
    ++invalid_;
    // Stop a hair before the blocked cell so that the last valid state is itself valid.
    const double length = (Point(s2) - Point(s1)).norm();
    const double back = length > 0 ? 1e-6 / length : 0;
    last_valid.second = std::max(0.0, t - back);
    if (last_valid.first != nullptr) {
      si_->getStateSpace()->interpolate(s1, s2, last_valid.second, last_valid.first);
    }
    return false;
  }

  static Eigen::Vector2d Point(const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    return {v->values[0], v->values[1]};
  }

 private:
  const OccupancyGrid& grid_;
};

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

bool AllSegmentsFree(const OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& points) {
  for (size_t i = 1; i < points.size(); ++i) {
    if (FirstBlockedFraction(grid, points[i - 1], points[i]) <= 1) return false;
  }
  return true;
}

// Runs RRT-Connect from a to b (both free) and simplifies the result; nullopt when no path was
// found within the iteration budget.
std::optional<std::vector<Eigen::Vector2d>> PlanWithOmpl(const OccupancyGrid& grid,
                                                         const Eigen::Vector2d& a,
                                                         const Eigen::Vector2d& b,
                                                         const PlannerOptions& options) {
  // OMPL's only seeding hook is its process-wide seed generator: every RNG created after this call
  // (samplers, planner, simplifier) draws its seed from it in creation order, which is fixed here.
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(options.seed == 0 ? 1 : options.seed));

  // OMPL's API is built on shared_ptr; these objects live only for this call.
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, grid.origin_x_m);
  bounds.setHigh(0, grid.max_x_m());
  bounds.setLow(1, grid.origin_y_m);
  bounds.setHigh(1, grid.max_y_m());
  space->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([&grid](const ob::State* s) {
    const Eigen::Vector2d p = GridMotionValidator::Point(s);
    return grid.AtWorld(p.x(), p.y()) == Cell::kFree;
  });
  si->setMotionValidator(std::make_shared<GridMotionValidator>(si, grid));
  si->setup();

  ob::ScopedState<ob::RealVectorStateSpace> start(space), goal(space);
  start[0] = a.x();
  start[1] = a.y();
  goal[0] = b.x();
  goal[1] = b.y();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal);
  auto planner = std::make_shared<og::RRTConnect>(si);
  planner->setProblemDefinition(pdef);
  planner->setup();
  int iterations = 0;
  const int max_iterations = options.max_iterations;
  const ob::PlannerTerminationCondition ptc(
      [&iterations, max_iterations] { return ++iterations > max_iterations; });
  if (planner->solve(ptc) != ob::PlannerStatus::EXACT_SOLUTION) return std::nullopt;

  og::PathGeometric path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  // Candidates from most to least processed. The simplifier checks every motion it creates, but
  // subdividing a checked segment can move a point lying exactly on a cell boundary into the
  // neighbouring cell; so each candidate is checked whole and the first that passes is used. The
  // raw solution always passes: its edges are exactly the motions RRT-Connect checked.
  std::vector<og::PathGeometric> candidates;
  candidates.push_back(path);
  og::PathSimplifier simplifier(si);
  simplifier.reduceVertices(path);
  simplifier.shortcutPath(path, static_cast<unsigned>(options.shortcut_attempts));
  candidates.push_back(path);
  if (options.smoothing_steps > 0) {
    simplifier.smoothBSpline(path, static_cast<unsigned>(options.smoothing_steps));
    candidates.push_back(path);
  }
  for (auto it = candidates.rbegin(); it != candidates.rend(); ++it) {
    std::vector<Eigen::Vector2d> points;
    points.reserve(it->getStateCount());
    for (const ob::State* s : it->getStates()) points.push_back(GridMotionValidator::Point(s));
    if (AllSegmentsFree(grid, points)) return points;
  }
  HORTI_UNREACHABLE("RRT-Connect returned a path with a blocked segment");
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
  if (max_iterations < 1)
    throw InputError("planner", "max_iterations",
                     "must be >= 1, got " + std::to_string(max_iterations));
  if (!(start_escape_m >= 0))
    throw InputError("planner", "start_escape_m",
                     "must be >= 0, got " + FormatNumber(start_escape_m));
  if (!(max_goal_snap_m >= 0))
    throw InputError("planner", "max_goal_snap_m",
                     "must be >= 0, got " + FormatNumber(max_goal_snap_m));
  if (shortcut_attempts < 0)
    throw InputError("planner", "shortcut_attempts",
                     "must be >= 0, got " + std::to_string(shortcut_attempts));
  if (smoothing_steps < 0)
    throw InputError("planner", "smoothing_steps",
                     "must be >= 0, got " + std::to_string(smoothing_steps));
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
  const std::vector<uint8_t> reachable = ConnectedFreeCells(inflated, sx, sy);

  // The goal: as given when free, else the nearest free cell reachable from the start.
  Eigen::Vector2d to = goal;
  const auto [gx, gy] = inflated.CellOf(goal.x(), goal.y());
  if (!IsFree(inflated, gx, gy)) {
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
  } else if (!reachable[static_cast<size_t>(gy) * inflated.width + gx]) {
    result.status = PlanStatus::kUnreachable;
    result.message = "the goal " + Point2(goal) +
                     " is free space that cannot be reached from the start " + Point2(start) +
                     ": obstacles enclose it";
    return result;
  } else {
    result.status = PlanStatus::kOk;
  }

  std::vector<Eigen::Vector2d> path;
  if (SegmentIsFree(inflated, from, to)) {
    path = {from, to};
  } else {
    auto planned = PlanWithOmpl(inflated, from, to, options);
    if (!planned) {
      result.status = PlanStatus::kUnreachable;
      result.message = "no path from " + Point2(start) + " to " + Point2(to) + " found in " +
                       std::to_string(options.max_iterations) + " planner iterations";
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
