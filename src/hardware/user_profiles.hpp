#pragma once
// Simulated users (hw/users/*.lua): a table with the keys of sim::UserProfile, one per numeric
// field of sim::user_profile_fields() (so a field the simulator adds is a key at once) plus name,
// in the simulator's SI units; then UserProfile::validate().
#include <filesystem>

#include "script/sandbox.hpp"
#include "script/schema.hpp"
#include "sim/user_profile.hpp"

namespace exodyad::script {

const Schema<sim::UserProfile>& user_profile_schema();

// Throws ScriptError("hw/users/x.lua:12", "mass: expected a number (kg), ...") or, for
// UserProfile::validate()'s reasons, ScriptError("hw/users/x.lua", "user profile 'A': ...").
sim::UserProfile load_user_profile(const std::filesystem::path& file,
                                   const SandboxOptions& options = {});

}  // namespace exodyad::script
