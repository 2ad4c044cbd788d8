#include "harness/control/internal/joint_planner.h"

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

#include "core/error.h"

namespace horti::control::internal {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

Joints JointsOf(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  Joints q;
  for (int i = 0; i < 6; ++i) q[i] = v->values[i];
  return q;
}

// Delegates motions to the caller's check, which discretises them as execution does, so that a
// planned path is exactly as valid when it is executed.
class CallbackMotionValidator : public ob::MotionValidator {
 public:
  CallbackMotionValidator(const ob::SpaceInformationPtr& si,
                          const std::function<bool(const Joints&, const Joints&)>& valid)
      : ob::MotionValidator(si), check_(valid) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    if (check_(JointsOf(s1), JointsOf(s2))) {
      ++valid_;
      return true;
    }
    ++invalid_;
    return false;
  }

  // Used by RRT-Connect's extensions: the last valid state along the motion, by bisection to a
  // hundredth of the motion.
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const Joints a = JointsOf(s1), b = JointsOf(s2);
    if (check_(a, b)) {
      ++valid_;
      return true;
    }
    ++invalid_;
    auto at = [&](double t) {
      Joints q;
      for (int i = 0; i < 6; ++i) q[i] = a[i] + t * (b[i] - a[i]);
      return q;
    };
    double lo = 0, hi = 1;
    while (hi - lo > 0.01) {
      const double mid = 0.5 * (lo + hi);
      (check_(a, at(mid)) ? lo : hi) = mid;
    }
    last_valid.second = lo;
    if (last_valid.first != nullptr)
      si_->getStateSpace()->interpolate(s1, s2, lo, last_valid.first);
    return false;
  }

 private:
  const std::function<bool(const Joints&, const Joints&)>& check_;
};

}  // namespace

std::optional<std::vector<Joints>> PlanJointPath(const JointPlanRequest& r) {
  HORTI_CHECK(r.state_valid && r.motion_valid, "joint planning without validity checks");
  // OMPL's only seeding hook is its process-wide seed generator: every RNG created after this call
  // (samplers, planner, simplifier) draws its seed from it in creation order, which is fixed here.
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(r.seed == 0 ? 1 : r.seed));

  // OMPL's API is built on shared_ptr; these objects live only for this call.
  auto space = std::make_shared<ob::RealVectorStateSpace>(6);
  ob::RealVectorBounds bounds(6);
  for (int i = 0; i < 6; ++i) {
    bounds.setLow(i, r.lower[i]);
    bounds.setHigh(i, r.upper[i]);
  }
  space->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([&r](const ob::State* s) { return r.state_valid(JointsOf(s)); });
  si->setMotionValidator(std::make_shared<CallbackMotionValidator>(si, r.motion_valid));
  si->setup();

  ob::ScopedState<ob::RealVectorStateSpace> start(space), goal(space);
  for (int i = 0; i < 6; ++i) {
    start[i] = r.start[i];
    goal[i] = r.goal[i];
  }
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal);
  auto planner = std::make_shared<og::RRTConnect>(si);
  // Short extensions (radians, Euclidean over the joints): long ones fail often in clutter and
  // each failed one costs a full discretised check.
  planner->setRange(0.5);
  planner->setProblemDefinition(pdef);
  planner->setup();
  int iterations = 0;
  const int max_iterations = r.iterations;
  const ob::PlannerTerminationCondition ptc(
      [&iterations, max_iterations] { return ++iterations > max_iterations; });
  if (planner->solve(ptc) != ob::PlannerStatus::EXACT_SOLUTION) return std::nullopt;

  og::PathGeometric path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  og::PathSimplifier simplifier(si);
  simplifier.reduceVertices(path);
  simplifier.shortcutPath(path, static_cast<unsigned>(r.shortcut_attempts));
  std::vector<Joints> out;
  out.reserve(path.getStateCount());
  for (const ob::State* s : path.getStates()) out.push_back(JointsOf(s));
  // The simplifier checks each motion it creates with the validator above; the path's ends are
  // the exact start and goal.
  out.front() = r.start;
  out.back() = r.goal;
  return out;
}

}  // namespace horti::control::internal
