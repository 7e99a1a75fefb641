// SPDX-License-Identifier: Apache-2.0
// A finish's share of the span from Slurm's array variables (and --share):
// a value Slurm would never set is refused by the variable's name, never
// read as another task, wrapped around or sized into an allocation.
#include "kiln_test.h"

#include <cstdlib>
#include <initializer_list>
#include <utility>

#include "kiln/core/error.h"
#include "kiln/jobs/shares.h"

namespace kiln::jobs {
namespace {

using ::testing::HasSubstr;

// Sets the array variables for one test and removes them after it.
class SlurmArray : public ::testing::Test {
 protected:
  void TearDown() override {
    for (const char* name : kNames) ::unsetenv(name);
  }
  static void set(std::initializer_list<std::pair<const char*, const char*>> values) {
    for (const char* name : kNames) ::unsetenv(name);
    for (const auto& [name, value] : values) ::setenv(name, value, 1);
  }
  static constexpr const char* kNames[] = {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_STEP",
                                           "SLURM_ARRAY_TASK_COUNT"};
  const MpiSession single{MpiSession::SingleProcess{}};
};

TEST_F(SlurmArray, TasksOfAStepArrayGetTheirShares) {
  set({{"SLURM_ARRAY_TASK_ID", "7"}, {"SLURM_ARRAY_TASK_MIN", "3"}, {"SLURM_ARRAY_TASK_STEP", "2"},
       {"SLURM_ARRAY_TASK_COUNT", "4"}});
  const finish::WorkShare share = shareFromEnvironment(single);
  EXPECT_EQ(share.index, 2u);
  EXPECT_EQ(share.count, 4u);
  set({});
  EXPECT_EQ(shareFromEnvironment(single).count, 1u);
}

TEST_F(SlurmArray, ValuesSlurmWouldNotSetAreRefusedByName) {
  const auto refused = [&](std::initializer_list<std::pair<const char*, const char*>> values, const char* message) {
    set(values);
    KILN_EXPECT_THROW_WITH(shareFromEnvironment(single), InvalidArgument, HasSubstr(message));
  };
  // strtol used to stop at the 'x', and wrap 2^64 + 1 around to 1.
  refused({{"SLURM_ARRAY_TASK_ID", "1x"}}, "$SLURM_ARRAY_TASK_ID='1x': expected a task id, a whole number from 0 to");
  refused({{"SLURM_ARRAY_TASK_ID", "18446744073709551617"}},
          "$SLURM_ARRAY_TASK_ID='18446744073709551617': expected a task id, a whole number from 0 to "
          "9223372036854775807");
  refused({{"SLURM_ARRAY_TASK_ID", "-1"}}, "$SLURM_ARRAY_TASK_ID='-1': expected a task id, a whole number from 0 to");
  // A negative step was taken for 1.
  refused({{"SLURM_ARRAY_TASK_ID", "0"}, {"SLURM_ARRAY_TASK_STEP", "-5"}},
          "$SLURM_ARRAY_TASK_STEP='-5': expected a step, a whole number from 1 to");
  // A count past what a share holds used to wrap (2^32 + 2 tasks: 2 shares).
  refused({{"SLURM_ARRAY_TASK_ID", "0"}, {"SLURM_ARRAY_TASK_COUNT", "4294967298"}},
          "$SLURM_ARRAY_TASK_COUNT='4294967298': expected a task count, a whole number from 1 to 4294967295");
  // Task 4 of 0, 3, 6, ... is between two tasks: it was taken for task 1.
  refused({{"SLURM_ARRAY_TASK_ID", "4"}, {"SLURM_ARRAY_TASK_STEP", "3"}, {"SLURM_ARRAY_TASK_COUNT", "3"}},
          "$SLURM_ARRAY_TASK_ID=4 (min 0, step 3, count 3): not a task of the array");
  refused({{"SLURM_ARRAY_TASK_ID", "9"}, {"SLURM_ARRAY_TASK_STEP", "3"}, {"SLURM_ARRAY_TASK_COUNT", "3"}},
          "not a task of the array");
}

TEST(Shares, AShareOfAShareThatWouldWrapIsRefusedByName) {
  const finish::WorkShare share = shareOfShare({1, 3}, {1, 2});
  EXPECT_EQ(share.index, 3u);
  EXPECT_EQ(share.count, 6u);
  KILN_EXPECT_THROW_WITH(shareOfShare({1, 4294967295u}, {0, 2}), InvalidArgument,
                         HasSubstr("--share 1/4294967295: split again into the 2 shares"),
                         HasSubstr("expected at most 4294967295"));
}

}  // namespace
}  // namespace kiln::jobs
