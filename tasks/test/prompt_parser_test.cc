#include "tasks/prompt_parser.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "core/file_io.h"

namespace horti::tasks {
namespace {

// "tomato[northernmost/easternmost/different_row], eggplant | 0:fruit/ripe 1:leaf".
std::string Summary(const ParsedPrompt& p) {
  if (!p.annotated) return "unannotated: " + p.problem;
  std::string out;
  for (const auto& n : p.navigation) {
    out += (out.empty() ? "" : ", ") + n.crop;
    std::string sel = n.selector.row;
    if (!n.selector.plant.empty()) sel += (sel.empty() ? "" : "/") + n.selector.plant;
    if (n.selector.different_row) sel += (sel.empty() ? "" : "/") + std::string("different_row");
    if (!sel.empty()) out += "[" + sel + "]";
  }
  out += " |";
  for (const auto& i : p.inspection) {
    out += " " + std::to_string(i.navigation) + ":" + i.part +
           (i.attribute.empty() ? "" : "/" + i.attribute);
  }
  return out;
}

TEST(PromptParserTest, ThePapersExampleIsThreePlusSix) {
  const ParsedPrompt p = ParsePrompt(
      "Navigate to three tomato plants and take two pictures from each - one of a green tomato "
      "and one of a ripe tomato.");
  EXPECT_EQ(Summary(p),
            "tomato, tomato, tomato | 0:fruit/green 0:fruit/ripe 1:fruit/green 1:fruit/ripe "
            "2:fruit/green 2:fruit/ripe");
  EXPECT_EQ(p.category, Category::kMultiplePlantsMultipleTargets);
  // With an em dash, as printed in the paper.
  EXPECT_EQ(Summary(ParsePrompt("navigate to three tomato plants and take two pictures from each "
                                "\xE2\x80\x94 one of a green tomato and one of a ripe tomato")),
            Summary(p));
}

TEST(PromptParserTest, ReadsOurOwnPhrasings) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"Go to two tomato plants and photograph a ripe tomato on each",
       "tomato, tomato | 0:fruit/ripe 1:fruit/ripe"},
      {"Photograph a stem on the easternmost tomato plant in the middle row.",
       "tomato[middle/easternmost] | 0:stem"},
      {"Visit an eggplant plant and a strawberry plant and take one photo from each: a leaf and a "
       "cluster of strawberries.",
       "eggplant, strawberry | 0:leaf 1:fruit_cluster"},
      {"Approach a bell pepper plant and take three pictures: two orange peppers and leaves.",
       "bell_pepper | 0:fruit/orange 0:fruit/orange 0:leaf"},
      {"Move toward two tomato plants in different rows. At the first tomato plant, capture a "
       "yellow tomato. At the second tomato plant, photograph two leaves and a stem.",
       "tomato[different_row], tomato[different_row] | 0:fruit/yellow 1:leaf 1:leaf 1:stem"},
      {"Head to a lettuce plant and snap a picture of a lettuce leaf.", "lettuce | 0:leaf"},
      {"Focus on an aubergine and take a picture.", "eggplant | 0:fruit"},
  };
  for (const auto& [prompt, expected] : cases) {
    EXPECT_EQ(Summary(ParsePrompt(prompt)), expected) << prompt;
  }
}

TEST(PromptParserTest, OrdersThePlantsOnlyWhereThePromptDoes) {
  const std::vector<std::pair<std::string, std::string>> ordered = {
      {"Drive to a tomato plant and an eggplant plant in turn and photograph a leaf on each.",
       "tomato, eggplant | 0:leaf 1:leaf"},
      {"One after another, go to a strawberry plant and a lettuce plant and take one photo from "
       "each: a strawberry and a lettuce head.",
       "strawberry, lettuce | 0:fruit 1:lettuce_head"},
      {"First go to a tomato plant and photograph a leaf, then go to an eggplant plant and "
       "photograph an eggplant.",
       "tomato, eggplant | 0:leaf 1:fruit"},
      {"Go to a strawberry plant and photograph a strawberry. After that, move to a lettuce plant "
       "and photograph a lettuce head.",
       "strawberry, lettuce | 0:fruit 1:lettuce_head"},
      // Two interchangeable lettuce planters, then the pepper plant.
      {"Approach two lettuce clusters and take a close-up view of a lettuce head from each. Then "
       "go to the bell-pepper plants and get a photo of a bell pepper",
       "lettuce, lettuce, bell_pepper | 0:lettuce_head 1:lettuce_head 2:fruit"},
  };
  for (const auto& [prompt, expected] : ordered) {
    const ParsedPrompt p = ParsePrompt(prompt);
    EXPECT_EQ(Summary(p), expected) << prompt;
    EXPECT_TRUE(p.ordered) << prompt;
  }
  const std::vector<std::pair<std::string, std::string>> unordered = {
      // One plant: nothing to order (its photos stay in any order).
      {"Go to a tomato plant, then photograph a ripe tomato and a leaf.",
       "tomato | 0:fruit/ripe 0:leaf"},
      // "then" between the plants and their photos, and ordinals that only name the plants.
      {"Navigate to three tomato plants, then photograph a ripe tomato on the first plant, a leaf "
       "on the second plant, and a stem on the third plant.",
       "tomato, tomato, tomato | 0:fruit/ripe 1:leaf 2:stem"},
      {"Go to two tomato plants in order to photograph a leaf on each.",
       "tomato, tomato | 0:leaf 1:leaf"},
      // A partial order (the pepper plant last, the other two in any order) is not judged.
      {"Go to a tomato plant and an eggplant plant, then go to a bell pepper plant, and "
       "photograph a leaf on each.",
       "tomato, eggplant, bell_pepper | 0:leaf 1:leaf 2:leaf"},
  };
  for (const auto& [prompt, expected] : unordered) {
    const ParsedPrompt p = ParsePrompt(prompt);
    EXPECT_EQ(Summary(p), expected) << prompt;
    EXPECT_FALSE(p.ordered) << prompt;
  }
}

TEST(PromptParserTest, ReportsWhatItCannotAnnotate) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "names neither a plant nor a target"},
      {"aditya", "names neither a plant nor a target"},
      {"Go to a tomato plant and photograph a flower.", "flowers are not a part"},
      {"Go to two tomato plants and photograph a leaf, a stem, and a ripe tomato.",
       "cannot tell which plant"},
      {"Go to a tomato plant and photograph a strawberry.", "names no strawberry plant"},
      {"Go to three tomato plants and photograph a leaf.", "has no target"},
      {"Go to a tomato plant.", "names no target"},
      {"Take a photo of a tomato plant.", "names no part"},
      {"Go to four tomato plants and photograph a leaf on each.", "at most 3"},
  };
  for (const auto& [prompt, problem] : cases) {
    const ParsedPrompt p = ParsePrompt(prompt);
    EXPECT_FALSE(p.annotated) << prompt << " -> " << Summary(p);
    EXPECT_NE(p.problem.find(problem), std::string::npos) << prompt << " -> " << p.problem;
  }
}

// The authors' prompts live in ../shared (never in this repository); the expected annotations
// below were checked by hand against each prompt and are keyed by the authors' task ids.
const std::filesystem::path kPrompts =
    std::filesystem::path(HORTI_SHARED_DIR) / "seed/authors-release/unique_tasks_prompts.json";

std::map<std::string, std::string> AuthorsPrompts() {
  std::map<std::string, std::string> out;
  const auto root = nlohmann::json::parse(ReadFileOrThrow(kPrompts, "prompts"));
  for (const auto& [world, cats] : root.items()) {
    for (const auto& [cat, list] : cats.items()) {
      for (const auto& t : list) out[t["task_id"]] = t["task_prompt"];
    }
  }
  return out;
}

TEST(PromptParserTest, MatchesHandCheckedAnnotationsOfTwentyAuthorsPrompts) {
  if (!std::filesystem::exists(kPrompts))
    GTEST_SKIP() << "authors' release not found at " << kPrompts;
  const std::map<std::string, std::string> expected = {
      {"20250922_122157", "tomato | 0:fruit/ripe"},
      {"20250924_230716", "strawberry | 0:fruit"},
      {"20250924_231144", "lettuce | 0:lettuce_head"},
      {"20250925_152246", "tomato | 0:stem"},
      {"20250922_144822", "tomato | 0:fruit/ripe 0:fruit/ripe 0:leaf"},
      {"20250925_153839", "lettuce | 0:lettuce_head 0:lettuce_head"},
      {"20250925_194229", "tomato | 0:stem 0:fruit/ripe 0:leaf"},
      {"20250925_195142", "strawberry | 0:fruit_cluster 0:leaf"},
      {"20250927_211415", "strawberry | 0:fruit_cluster 0:fruit_cluster 0:leaf"},
      {"20250927_212757", "bell_pepper | 0:stem 0:stem 0:stem"},
      {"20250929_193309", "lettuce | 0:lettuce_head 0:lettuce_head 0:lettuce_head"},
      {"20250926_225930", "tomato, bell_pepper, tomato | 0:fruit/green 1:stem 2:fruit/ripe"},
      {"20250927_213741", "tomato, tomato, tomato | 0:leaf 1:fruit/ripe 2:fruit/green"},
      {"20250929_215314",
       "bell_pepper[different_row], bell_pepper[different_row], bell_pepper[different_row] | "
       "0:fruit 1:fruit 2:fruit"},
      {"20250929_223138", "lettuce, lettuce, bell_pepper | 0:lettuce_head 1:lettuce_head 2:fruit"},
      {"20251002_130811", "tomato[northernmost/easternmost] | 0:fruit/ripe"},
      {"20251002_162442", "tomato[northernmost] | 0:stem"},
      {"20251002_135113", "tomato[middle] | 0:fruit_cluster/green"},
      {"20251020_194825", "tomato, eggplant, bell_pepper | 0:stem 1:fruit 2:fruit/red"},
      {"20251021_042114", "tomato, eggplant, eggplant | 0:fruit/ripe 1:fruit 2:leaf"},
  };
  const auto prompts = AuthorsPrompts();
  for (const auto& [id, summary] : expected) {
    ASSERT_TRUE(prompts.count(id)) << id;
    EXPECT_EQ(Summary(ParsePrompt(prompts.at(id))), summary) << id << ": " << prompts.at(id);
  }
}

TEST(PromptParserTest, AnnotatesAtLeast95PercentOfTheAuthorsPrompts) {
  if (!std::filesystem::exists(kPrompts))
    GTEST_SKIP() << "authors' release not found at " << kPrompts;
  int annotated = 0, total = 0;
  for (const auto& [id, prompt] : AuthorsPrompts()) {
    ++total;
    const ParsedPrompt p = ParsePrompt(prompt);
    if (p.annotated) {
      ++annotated;
    } else {
      std::printf("unannotated %s \"%s\": %s\n", id.c_str(), prompt.c_str(), p.problem.c_str());
    }
  }
  std::printf("annotated %d of %d prompts\n", annotated, total);
  EXPECT_EQ(total, 165);
  EXPECT_GE(annotated, 0.95 * total);
}

TEST(PromptParserTest, OneAuthorsPromptOrdersItsPlants) {
  if (!std::filesystem::exists(kPrompts))
    GTEST_SKIP() << "authors' release not found at " << kPrompts;
  std::vector<std::string> ordered;
  for (const auto& [id, prompt] : AuthorsPrompts()) {
    if (ParsePrompt(prompt).ordered) ordered.push_back(id);
  }
  // "Approach two lettuce clusters ... from each. Then go to the bell-pepper plants ...".
  EXPECT_EQ(ordered, std::vector<std::string>{"20250929_223138"});
}

}  // namespace
}  // namespace horti::tasks
