// SPDX-License-Identifier: Apache-2.0
// View validation: each bad field gets a message naming the view and field.
#include "kiln_test.h"

#include <cmath>

#include "kiln/core/error.h"
#include "kiln/core/view.h"

namespace kiln {
namespace {

using ::testing::HasSubstr;

TEST(View, DefaultIsValid) { EXPECT_NO_THROW(validate(View{})); }

TEST(View, RejectsBadFieldsNamingThem) {
  View v;
  v.id = 7;
  v.name = "north";
  v.step = 0;
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("view 7 'north'"), HasSubstr("step 0"));
  v = View{};
  v.width = 0;
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("image size 0x512"));
  v = View{};
  v.camera.lookAt = v.camera.eye;
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("eye equals lookAt"));
  v = View{};
  v.camera.up = v.camera.lookAt - v.camera.eye;
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("parallel"));
  v = View{};
  v.name = "a/b";
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("contains '/'"));
  // ".." in a pattern such as {view}/{dump} would climb out of the output folder.
  for (const char* name : {"..", ".hidden"}) {
    v.name = name;
    KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("starts with '.'"));
  }
  v.name = "tab\there";
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("control character"));
  v = View{};
  v.width = 8192, v.height = 4096;
  for (int r = 0; r <= 16; ++r) v.shellRadii.push_back(0.1 + r);  // 16 shells of 8192 x 4096: accepted
  EXPECT_NO_THROW(validate(v));
  for (int r = 17; r <= 64; ++r) v.shellRadii.push_back(0.1 + r);  // 64: 32 GiB of float partials
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("64 layers of 8192x4096"));
  v = View{};
  v.clipBox.lo.y = std::nan("");
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("clip box along axis 1"));
  v = View{};
  v.background = {1, 0, 0, 0.5f};
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, HasSubstr("premultiplied"));
}

}  // namespace
}  // namespace kiln
