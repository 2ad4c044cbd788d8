#include "harness/episode/run.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "harness/store/store.h"

namespace horti::episode {
namespace {

// An agent that declares the task done at once: episodes cost only the runner's setup.
class DoneAgent : public agent::Agent {
 public:
  void Begin(const agent::EpisodeStart&) override {}
  agent::Turn Next() override {
    agent::Turn t;
    t.kind = agent::Turn::Kind::kDone;
    t.message = "done";
    return t;
  }
  void Observe(const agent::ToolCall&, const agent::Observation&) override {}
  void Notify(const std::string&) override {}
};

AgentFactoryMaker DoneMaker(std::vector<int64_t>* factories_made) {
  return [factories_made](int64_t run_id) {
    if (factories_made) factories_made->push_back(run_id);
    return AgentFactory([](const EpisodeView&) { return std::make_unique<DoneAgent>(); });
  };
}

class ExecuteRunsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = (std::filesystem::temp_directory_path() /
           ("run_test_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".sqlite"))
              .string();
    std::filesystem::remove(db_);
  }
  void TearDown() override {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_ + suffix);
  }
  RunPart Part(const std::string& label, std::vector<std::string> task_ids,
               std::vector<int64_t>* factories_made = nullptr) {
    RunPart part;
    part.spec.env = "mono";
    part.spec.agent = AgentKind::kRandom;  // its name only: the maker makes the agents
    part.spec.label = label;
    part.spec.db = db_;
    part.spec.resume = true;
    part.task_ids = std::move(task_ids);
    part.make_factory = DoneMaker(factories_made);
    return part;
  }
  std::string db_;
};

TEST_F(ExecuteRunsTest, RunsThePartsInterleavedAndResumesWithoutRunningAnythingTwice) {
  // First in two worker processes (before this process renders anything itself: a fork does not
  // take the renderer's threads along).
  std::vector<std::pair<size_t, std::string>> order;
  const std::vector<RunPart> few = {Part("a", {"mono-c0-01"}), Part("b", {"mono-c0-01"})};
  const RunsSummary first =
      ExecuteRuns(few, 2, [&](const RunProgress& p) { order.emplace_back(p.run, p.task_id); });
  std::sort(order.begin(), order.end());
  EXPECT_EQ(order,
            (std::vector<std::pair<size_t, std::string>>{{0, "mono-c0-01"}, {1, "mono-c0-01"}}));
  ASSERT_EQ(first.runs.size(), 2u);
  EXPECT_NE(first.runs[0].run_id, first.runs[1].run_id) << "one run per part, told by label";
  EXPECT_EQ(first.runs[0].ran, 1);
  EXPECT_EQ(first.runs[1].ran, 1);
  EXPECT_EQ(first.failed_workers, 0);

  // Then more tasks, in this process: only the new ones run, the k-th of every run before the
  // next of any.
  order.clear();
  std::vector<int64_t> made;
  const std::vector<RunPart> more = {Part("a", {"mono-c0-01", "mono-c1-01", "mono-c0-02"}, &made),
                                     Part("b", {"mono-c0-01", "mono-c1-01"}, &made)};
  const RunsSummary second = ExecuteRuns(more, 1, [&](const RunProgress& p) {
    order.emplace_back(p.run, p.task_id);
    EXPECT_EQ(p.total, 3);
  });
  EXPECT_EQ(order, (std::vector<std::pair<size_t, std::string>>{
                       {0, "mono-c1-01"}, {1, "mono-c1-01"}, {0, "mono-c0-02"}}));
  EXPECT_EQ(second.runs[0].run_id, first.runs[0].run_id);
  EXPECT_EQ(second.runs[1].run_id, first.runs[1].run_id);
  EXPECT_EQ(second.runs[0].already_done, 1);
  EXPECT_EQ(second.runs[0].ran, 2);
  EXPECT_EQ(second.runs[1].already_done, 1);
  EXPECT_EQ(second.runs[1].ran, 1);
  EXPECT_EQ(made, (std::vector<int64_t>{first.runs[0].run_id, first.runs[1].run_id}))
      << "one factory per run, made once by the worker";
  const store::Store db = store::Store::OpenReadOnly(db_);
  EXPECT_EQ(db.LoadEpisodes().size(), 5u);
  EXPECT_EQ(db.CountUnfinishedEpisodes(), 0);
}

TEST_F(ExecuteRunsTest, RefusesBadInputBeforeRunningAnything) {
  RunPart other = Part("b", {"mono-c0-01"});
  other.spec.db = db_ + ".other";
  EXPECT_THROW(ExecuteRuns({Part("a", {"mono-c0-01"}), other}, 1, nullptr), InputError);
  EXPECT_THROW(ExecuteRuns({Part("a", {"mono-c0-01"})}, 0, nullptr), InputError);
  EXPECT_THROW(ExecuteRuns({Part("a", {"mono-c9-99"})}, 1, nullptr), InputError);
  EXPECT_FALSE(std::filesystem::exists(db_)) << "nothing was written";
}

}  // namespace
}  // namespace horti::episode
