// The schema machinery and the "did you mean" hints, on tables built by plain Lua.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "script/limits.hpp"
#include "script/lua_api.hpp"
#include "script/schema.hpp"
#include "script/suggest.hpp"

namespace exodyad::script {
namespace {

TEST(EditDistance, CountsInsertionsDeletionsSubstitutionsAndTranspositions) {
  EXPECT_EQ(edit_distance("stifness", "stiffness"), 1);  // one insertion
  EXPECT_EQ(edit_distance("trail", "trial"), 1);         // one transposition
  EXPECT_EQ(edit_distance("duraton", "duration"), 1);
  EXPECT_EQ(edit_distance("k", "K"), 0);  // case does not count
  EXPECT_EQ(edit_distance("", "abc"), 3);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);  // the textbook example
}

TEST(Closest, SuggestsOnlyPlausibleTypos) {
  const std::vector<std::string> keys = {"name", "duration", "coupling", "every", "each"};
  EXPECT_EQ(closest("duraton", keys).value_or(""), "duration");
  EXPECT_EQ(closest("copuling", keys).value_or(""), "coupling");
  EXPECT_FALSE(closest("zzzzzzz", keys).has_value());
  // One-character names are only matched by case: "x" is no typo of "K".
  const std::vector<std::string> gains = {"K", "C"};
  EXPECT_EQ(closest("k", gains).value_or(""), "K");
  EXPECT_FALSE(closest("x", gains).has_value());
}

TEST(Closest, ANameWithoutItsUnitSuffixGetsTheKeyWithIt) {
  // "rate" is 1 edit from "name" but 3 from "rate_hz": the missing unit wins.
  const std::vector<std::string> keys = {"name", "rate_hz", "rate_hz_max", "urdf"};
  EXPECT_EQ(closest("rate", keys).value_or(""), "rate_hz");
  EXPECT_EQ(closest("RATE", keys).value_or(""), "rate_hz");
  EXPECT_EQ(closest("nam", keys).value_or(""), "name");  // no head up to an underscore: a typo
  const std::vector<std::string> rates = {"rate"};
  EXPECT_FALSE(closest("rate", rates).has_value());  // the word itself is no hint
}

struct Pump {
  double flow = 0;  // m^3/s
  int stages = 0;
  bool enabled = false;
  std::string mode;
  struct Inlet {
    double diameter = 0;  // m
  } inlet;
};

Schema<Pump> pump_schema() {
  Schema<Pump> s("pump{}");
  NumberSpec flow;
  flow.unit = "l/s";
  flow.min = 0;
  flow.min_exclusive = true;
  flow.max = 10;
  flow.required = true;
  flow.hints = {"rate"};
  s.number("flow", flow, "volume flow", [](Pump& p, double v) { p.flow = v / 1000; });
  NumberSpec stages;
  stages.integer = true;
  stages.min = 1;
  stages.max = 4;
  stages.fallback = 2;
  s.number("stages", stages, "stages", [](Pump& p, double v) { p.stages = static_cast<int>(v); });
  s.boolean("enabled", true, "on", [](Pump& p, bool v) { p.enabled = v; });
  s.choice("mode", {"eco", "boost"}, "eco", "mode",
           [](Pump& p, const std::string& v) { p.mode = v; });
  Schema<Pump::Inlet> inlet("inlet");
  NumberSpec d;
  d.unit = "cm";
  d.min = 1;
  d.max = 20;
  d.fallback = 5;
  inlet.number("diameter_cm", d, "inlet diameter",
               [](Pump::Inlet& i, double v) { i.diameter = v / 100; });
  s.table<Pump::Inlet>("inlet", inlet, "inlet", [](Pump& p) -> Pump::Inlet& { return p.inlet; });
  return s;
}

class SchemaTest : public ::testing::Test {
 protected:
  SchemaTest() : L(luaL_newstate()) {}
  ~SchemaTest() override { lua_close(L); }

  Pump read(const std::string& table) {
    EXPECT_EQ(luaL_dostring(L, ("return " + table).c_str()), LUA_OK) << lua_tostring(L, -1);
    Pump p;
    try {
      pump_schema().read(ReadContext{L, "pumps.lua:7", "pump 'P1'"}, -1, p);
    } catch (...) {
      lua_settop(L, 0);
      throw;
    }
    lua_settop(L, 0);
    return p;
  }
  std::string error(const std::string& table) {
    try {
      read(table);
    } catch (const ScriptError& e) {
      return e.what();
    }
    return "no error";
  }

  lua_State* L;
};

TEST_F(SchemaTest, ConvertsUnitsAndAppliesDefaults) {
  const Pump p = read("{ flow = 2.5, inlet = { diameter_cm = 8 } }");
  EXPECT_DOUBLE_EQ(p.flow, 0.0025);  // 2.5 l/s
  EXPECT_EQ(p.stages, 2);            // fallback
  EXPECT_TRUE(p.enabled);
  EXPECT_EQ(p.mode, "eco");
  EXPECT_DOUBLE_EQ(p.inlet.diameter, 0.08);
  EXPECT_DOUBLE_EQ(read("{ flow = 1 }").inlet.diameter, 0.0);  // absent table: struct default
}

TEST_F(SchemaTest, NamesWhereSubjectAndPathInEveryError) {
  EXPECT_EQ(error("{ flow = 2, stagse = 3 }"),
            "pumps.lua:7: pump 'P1': unknown key 'stagse' in pump{} (did you mean 'stages'?)");
  EXPECT_EQ(
      error("{ rate = 2 }"),
      "pumps.lua:7: pump 'P1': unknown key 'rate' in pump{} (did you mean 'flow', the rate?)");
  EXPECT_EQ(error("{ flow = 2, inlet = { diameter = 8 } }"),
            "pumps.lua:7: pump 'P1': inlet: unknown key 'diameter' (did you mean 'diameter_cm'?)");
  EXPECT_EQ(error("{ flow = '2' }"),
            "pumps.lua:7: pump 'P1': flow: expected a number (l/s), got string \"2\"");
  EXPECT_EQ(error("{ flow = 0 }"),
            "pumps.lua:7: pump 'P1': flow: 0 l/s is out of range: must be (0, 10] l/s");
  EXPECT_EQ(error("{ flow = 1, stages = 2.5 }"),
            "pumps.lua:7: pump 'P1': stages: expected an integer, got 2.5");
  EXPECT_EQ(error("{ stages = 2 }"), "pumps.lua:7: pump 'P1': flow: missing (required key)");
  EXPECT_EQ(error("{ flow = 1, mode = 'boots' }"),
            "pumps.lua:7: pump 'P1': mode: unknown value \"boots\" (did you mean \"boost\"?); one "
            "of \"eco\" | \"boost\"");
  EXPECT_EQ(error("{ flow = 1, enabled = 1 }"),
            "pumps.lua:7: pump 'P1': enabled: expected true or false, got number 1");
  EXPECT_EQ(error("{ flow = 1, inlet = { diameter_cm = 30 } }"),
            "pumps.lua:7: pump 'P1': inlet.diameter_cm: 30 cm is out of range: must be [1, 20] cm");
  EXPECT_EQ(error("{ 3, flow = 1 }"),
            "pumps.lua:7: pump 'P1': positional value (number 3) in pump{}: every value needs a "
            "name, as in { key = value }");
  EXPECT_EQ(error("{ flow = 1/0 }"),
            "pumps.lua:7: pump 'P1': flow: inf l/s is not a finite number");
}

TEST_F(SchemaTest, AnUnknownKeyWithoutNearNameListsTheValidKeys) {
  EXPECT_EQ(error("{ flow = 1, zzzzzz = 1 }"),
            "pumps.lua:7: pump 'P1': unknown key 'zzzzzz' in pump{}; valid keys: flow, stages, "
            "enabled, mode, inlet");
}

TEST_F(SchemaTest, ErrorsCarryTheKeyTheyAreAbout) {
  try {
    read("{ flow = 1, inlet = { diameterr_cm = 3 } }");
    FAIL();
  } catch (const ScriptError& e) {
    EXPECT_EQ(e.key, "inlet.diameterr_cm");
    EXPECT_EQ(e.where(), "pumps.lua:7");
  }
}

TEST(SchemaDocs, EnumeratesEveryKeyWithTypeUnitRangeAndDefault) {
  const auto docs = pump_schema().fields();
  ASSERT_EQ(docs.size(), 6u);
  EXPECT_EQ(docs[0].path, "flow");
  EXPECT_EQ(docs[0].unit, "l/s");
  EXPECT_EQ(docs[0].range, "(0, 10]");
  EXPECT_EQ(docs[0].default_value, "required");
  EXPECT_EQ(docs[1].type, "integer");
  EXPECT_EQ(docs[1].default_value, "2");
  EXPECT_EQ(docs[3].type, "\"eco\" | \"boost\"");
  EXPECT_EQ(docs[4].path, "inlet");
  EXPECT_EQ(docs[5].path, "inlet.diameter_cm");
  EXPECT_EQ(docs[5].range, "[1, 20]");
}

TEST(Limits, EveryLimitKeyIsInTheSchemaAndConvertsToSi) {
  const auto docs = limits_schema(LimitsDoc::Hardware).fields();
  for (const LimitField& f : limit_fields()) {
    bool found = false;
    for (const auto& d : docs) found = found || d.path == f.path;
    EXPECT_TRUE(found) << f.path;
  }
  lua_State* L = luaL_newstate();
  ASSERT_EQ(luaL_dostring(L,
                          "return { velocity = { hip = 90 }, rom = { knee = { max = 100 } }, "
                          "interaction_torque = { knee = 20 }, coupling = { task_neutral_max_cm "
                          "= 10 } }"),
            LUA_OK);
  SafetyLimits l;
  limits_schema(LimitsDoc::Protocol).read(ReadContext{L, "x.lua:1", ""}, -1, l);
  lua_close(L);
  const double pi = std::numbers::pi;
  EXPECT_DOUBLE_EQ(l.velocity[0], pi / 2);  // both hips
  EXPECT_DOUBLE_EQ(l.velocity[2], pi / 2);
  EXPECT_DOUBLE_EQ(l.velocity[1], 3.0);  // knees keep the built-in 3 rad/s
  EXPECT_DOUBLE_EQ(l.position_max[1], 100 * pi / 180);
  EXPECT_DOUBLE_EQ(l.position_max[3], 100 * pi / 180);
  EXPECT_DOUBLE_EQ(l.coupling.torque_limit_a[2], 20);  // left knee of A
  EXPECT_DOUBLE_EQ(l.coupling.torque_limit_b[4], 20);  // right knee of B
  EXPECT_DOUBLE_EQ(l.coupling.torque_limit_a[1], 39);  // hips untouched
  EXPECT_DOUBLE_EQ(l.coupling.task_r0_max, 0.10);
}

TEST(Limits, TighteningIsAllowedLooseningIsNot) {
  const SafetyLimits hw;
  SafetyLimits p = hw;
  p.motor_torque.setConstant(50);
  p.position_min[0] = p.position_min[2] = -0.3;  // raising a lower bound tightens
  EXPECT_NO_THROW(check_tightens(hw, p, "x.lua:2", "protocol{}"));
  p.position_min[1] = p.position_min[3] = -0.1;  // knee min below 0 loosens
  try {
    check_tightens(hw, p, "x.lua:2", "protocol{}");
    FAIL();
  } catch (const ScriptError& e) {
    EXPECT_STREQ(e.what(),
                 "x.lua:2: protocol{}: limits.rom.knee.min: -5.73 deg would loosen the hardware "
                 "limit 0 deg; a protocol can only tighten limits (raise it or leave it out)");
  }
}

TEST(Limits, ValidateRejectsAnEmptyRange) {
  SafetyLimits l;
  l.position_min[0] = l.position_max[0];
  EXPECT_EQ(validate(l).value_or(""), "limits.rom.hip: min 120 deg must be below max 120 deg");
  EXPECT_FALSE(validate(SafetyLimits{}).has_value());
}

}  // namespace
}  // namespace exodyad::script
