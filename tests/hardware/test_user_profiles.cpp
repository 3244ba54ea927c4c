// hw/users/*.lua through the user-profile schema: the paper's users load to exactly the
// simulator's C++ values, and bad files name the key and line.
#include <gtest/gtest.h>

#include "hardware/user_profiles.hpp"
#include "script/script_test_support.hpp"

namespace exodyad::script {
namespace {

using test::TempDir;

void expect_same(const sim::UserProfile& got, const sim::UserProfile& want) {
  EXPECT_EQ(got.name, want.name);
  for (const auto& f : sim::user_profile_fields())
    EXPECT_DOUBLE_EQ(got.*f.member, want.*f.member) << f.name;
}

TEST(UserProfiles, ThePapersUsersMatchTheSimulatorsValues) {
  test::enter_source_dir();
  expect_same(load_user_profile("hw/users/paper-a.lua"), sim::paper_user_a());
  expect_same(load_user_profile("hw/users/paper-b.lua"), sim::paper_user_b());
}

TEST(UserProfiles, EveryFieldIsAKey) {
  const auto docs = user_profile_schema().fields();
  ASSERT_EQ(docs.size(), sim::user_profile_fields().size() + 1);
  EXPECT_EQ(docs[0].path, "name");
  for (std::size_t i = 0; i < sim::user_profile_fields().size(); ++i)
    EXPECT_EQ(docs[i + 1].path, sim::user_profile_fields()[i].name);
}

std::string error_of(const std::string& text) {
  TempDir dir;
  const auto file = dir.write("u.lua", text);
  try {
    load_user_profile(file);
  } catch (const ScriptError& e) {
    const std::string msg = e.what();
    return msg.rfind(file.string(), 0) == 0 ? msg.substr(file.string().size()) : msg;
  }
  return "no error";
}

TEST(UserProfiles, BadFilesNameTheKey) {
  EXPECT_EQ(error_of("return {\n  name = 'C',\n  hieght = 1.7,\n}\n"),
            ":3: unknown key 'hieght' in user profile (did you mean 'height'?)");
  EXPECT_EQ(error_of("return {\n  mass = '80 kg',\n}\n"),
            ":2: mass: expected a number (kg), got string \"80 kg\"");
  // UserProfile::validate()'s own ranges.
  const std::string e = error_of("return { name = 'C', mass = 500 }\n");
  EXPECT_EQ(e.rfind(": user profile 'C': mass", 0), 0u) << e;
}

}  // namespace
}  // namespace exodyad::script
