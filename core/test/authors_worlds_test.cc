#include "core/authors_worlds.h"

#include <gtest/gtest.h>

namespace horti {
namespace {

TEST(AuthorsWorlds, EachReleasedWorldHasItsEnv) {
  EXPECT_EQ(EnvOfAuthorsWorld("greenhouse10"), "complex_poly");
  EXPECT_EQ(EnvOfAuthorsWorld("greenhouse11"), "mono");
  EXPECT_EQ(EnvOfAuthorsWorld("greenhouse12"), "simple_poly");
  EXPECT_EQ(EnvOfAuthorsWorld("greenhouse13"), "");
  EXPECT_EQ(EnvOfAuthorsWorld("complex_poly"), "") << "our own names are not the authors'";
}

}  // namespace
}  // namespace horti
