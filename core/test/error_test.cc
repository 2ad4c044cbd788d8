#include "core/error.h"

#include <gtest/gtest.h>

#include "core/text_format.h"

namespace horti {
namespace {

TEST(InputErrorTest, NamesSourceFieldAndProblem) {
  InputError e("scenes/x.yaml", "rows[3].spacing_m", "must be > 0, got -1.5");
  EXPECT_STREQ(e.what(), "scenes/x.yaml: rows[3].spacing_m: must be > 0, got -1.5");
}

TEST(FormatNumberTest, TrimsAndIsStable) {
  EXPECT_EQ(FormatNumber(1.5), "1.5");
  EXPECT_EQ(FormatNumber(3.0), "3");
  EXPECT_EQ(FormatNumber(-0.0000001), "0");
  EXPECT_EQ(FormatNumber(0.1234567, 4), "0.1235");
}

TEST(CheckTest, AbortsWithMessage) {
  EXPECT_DEATH(HORTI_CHECK(1 + 1 == 3, "arithmetic"), "check failed: 1 \\+ 1 == 3: arithmetic");
}

}  // namespace
}  // namespace horti
