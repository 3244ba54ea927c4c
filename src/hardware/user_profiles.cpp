#include "hardware/user_profiles.hpp"

#include <stdexcept>

#include "script/returned_table.hpp"

namespace exodyad::script {
namespace fs = std::filesystem;

const Schema<sim::UserProfile>& user_profile_schema() {
  static const Schema<sim::UserProfile> schema = [] {
    Schema<sim::UserProfile> s("user profile");
    s.string("name", false, "the file's name without .lua", "the user's name in the logs",
             [](sim::UserProfile& u, const std::string& v) { u.name = v; });
    for (const sim::UserProfileField& f : sim::user_profile_fields()) {
      NumberSpec spec;
      spec.unit = std::string(f.unit) == "1" ? "" : f.unit;  // "1": a ratio or a factor
      spec.default_doc = "paper user A";
      const auto member = f.member;
      s.number(f.name, spec, "see sim::UserProfile",
               [member](sim::UserProfile& u, double v) { u.*member = v; });
    }
    return s;
  }();
  return schema;
}

sim::UserProfile load_user_profile(const fs::path& file, const SandboxOptions& options) {
  sim::UserProfile user;  // absent keys keep paper user A's values
  user.name = file.stem().string();
  load_returned_table(file, user_profile_schema(), user, options, "", "user profile");
  try {
    user.validate();
  } catch (const std::invalid_argument& e) {
    throw ScriptError(Sandbox::display_name(file), e.what());
  }
  return user;
}

}  // namespace exodyad::script
