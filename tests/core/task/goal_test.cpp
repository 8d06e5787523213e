#include "core/task/goal.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "core/task/env.hpp"
#include "core/util/io.hpp"
#include "core/model/wire.hpp"

using namespace ductile;

namespace {
std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "ductile_goal_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}
void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
}  // namespace

TEST(Goal, SineGoalIsPlasticAndOfOrderOneAwayFromStraight) {
  const Config c;
  const Goal g = make_sine_goal(c, {0.02, 8.0, 3.0});
  ASSERT_EQ(static_cast<int>(g.curvature.size()), c.task.tracked_points - 2);
  const double L = curvature_distance(std::vector<double>(g.curvature.size(), 0.0), g.curvature);
  EXPECT_GT(L, 0.5);
  EXPECT_LT(L, 3.0);
  EXPECT_EQ(g.actions.size(), 75u);
}

TEST(Goal, SaveLoadRoundTrip) {
  const Config c;
  const Goal g = make_sine_goal(c, {0.01, 4.0, 1.5});
  const std::string p = temp_path("round.json");
  save_goal(g, p);
  const Goal h = load_goal(p, c);
  ASSERT_EQ(h.curvature.size(), g.curvature.size());
  for (size_t i = 0; i < g.curvature.size(); ++i) EXPECT_DOUBLE_EQ(h.curvature[i], g.curvature[i]);
  EXPECT_DOUBLE_EQ(h.sine.amplitude, 0.01);
  EXPECT_EQ(h.actions, g.actions);
  EXPECT_TRUE((h.points - g.points).cwiseAbs().maxCoeff() < 1e-15);
}

TEST(Goal, IncompatibleConfigurationIsRefusedNamingTheKey) {
  const Config c;
  const std::string p = temp_path("other.json");
  save_goal(make_sine_goal(c, {0.01, 4.0, 1.5}), p);
  Config other = c;
  other.wire.radius = 0.5e-3;
  try {
    load_goal(p, other);
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("wire.radius"), std::string::npos) << e.what();
  }
  // keys that do not change the shape are fine
  Config fine = c;
  fine.task.threshold = 0.1;
  EXPECT_NO_THROW(load_goal(p, fine));
}

TEST(Goal, MalformedFilesAreRefused) {
  const Config c;
  const std::string p = temp_path("bad.json");
  for (const char* text : {"", "{", "[]", R"({"format": "other"})", R"({"format": "ductile-goal", "version": 2})",
                           R"({"format": "ductile-goal", "version": 1, "curvature": "x"})",
                           R"({"format": "ductile-goal", "version": 1, "curvature": [1, 2]})"}) {
    write(p, text);
    EXPECT_THROW(load_goal(p, c), InputError) << text;
  }
  EXPECT_THROW(load_goal(temp_path("missing.json"), c), InputError);
}

TEST(Goal, ParseSineValidates) {
  EXPECT_NO_THROW(parse_sine("0.02,8,3"));
  for (const char* bad : {"", "1,2", "a,b,c", "0.02,0,3", "0.02,8,-1", "nan,8,3", "0.02,8,3,4"})
    EXPECT_THROW(parse_sine(bad), InputError) << bad;
}

TEST(Goal, ReadyGoalsStayWellBelowTheBreakingStrain) {
  // every goal in assets/goals/, remade from its sine, keeps the outer-fibre strain below 15 %
  const Config c;
  int count = 0;
  for (const char* name : {"bend_10mm", "bend_20mm", "bend_30mm", "default"}) {
    const Goal g = load_goal(std::string(DUCTILE_SOURCE_DIR) + "/assets/goals/" + name + ".json", c);
    WireState end;
    const Goal again = make_sine_goal(c, g.sine, &end);
    for (size_t i = 0; i < g.curvature.size(); ++i) EXPECT_NEAR(again.curvature[i], g.curvature[i], 1e-9) << name;
    for (const auto& j : end.plastic) EXPECT_LT(j.peak_strain, 0.15) << name;
    ++count;
  }
  EXPECT_EQ(count, 4);
}

namespace {

// what parse_goal says of `good` edited by `edit` ("accepted" if it takes it)
std::string refusal_of(const nlohmann::json& good, const Config& c, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = good;
  edit(j);
  try {
    parse_goal(j.dump(), "g.json", c);
  } catch (const InputError& e) {
    return std::string(e.what());
  }
  return std::string("accepted");
}

}  // namespace

TEST(Goal, AnInstanceFileRoundTripsAndEveryInstanceFieldIsChecked) {
  const Config c;
  Instance in;
  in.bent_depth = 0.1;
  in.yield_scale = 0.8;
  in.modulus_scale = 1.1;
  in.grip_scale = 1.7;
  in.actuator_gain = 0.95;
  in.action_noise = 0.3;
  in.tracker_noise = 2e-4;
  in.noise_seed = (1ULL << 52) + 12345;
  const Goal g = make_instance_goal(c, {0.01, 4.0, 0.5}, in);
  const std::string p = temp_path("instance.json");
  save_goal(g, p);
  const Goal back = load_goal(p, c);
  ASSERT_TRUE(back.on_instance);
  EXPECT_EQ(back.instance.bent_depth, in.bent_depth);
  EXPECT_EQ(back.instance.yield_scale, in.yield_scale);
  EXPECT_EQ(back.instance.modulus_scale, in.modulus_scale);
  EXPECT_EQ(back.instance.grip_scale, in.grip_scale);
  EXPECT_EQ(back.instance.actuator_gain, in.actuator_gain);
  EXPECT_EQ(back.instance.action_noise, in.action_noise);
  EXPECT_EQ(back.instance.tracker_noise, in.tracker_noise);
  EXPECT_EQ(back.instance.noise_seed, in.noise_seed);
  EXPECT_EQ(back.curvature, g.curvature);
  const nlohmann::json good = nlohmann::json::parse(read_text_file(p));
  EXPECT_EQ(good["version"], 3);
  auto refusal = [&](const std::function<void(nlohmann::json&)>& edit) { return refusal_of(good, c, edit); };
  EXPECT_EQ(refusal([](auto&) {}), "accepted");
  for (const char* k : {"bent_depth", "yield_scale", "modulus_scale", "grip_scale", "actuator_gain", "action_noise",
                        "tracker_noise", "noise_seed"}) {
    EXPECT_NE(refusal([&](auto& j) { j["instance"].erase(k); }).find(k), std::string::npos) << k;
    EXPECT_NE(refusal([&](auto& j) { j["instance"][k] = -1; }).find(k), std::string::npos) << k;
    EXPECT_NE(refusal([&](auto& j) { j["instance"][k] = "1"; }).find(k), std::string::npos) << k;
  }
  EXPECT_NE(refusal([](auto& j) { j["instance"]["noise_seed"] = 1ULL << 53; }).find("2^53"), std::string::npos);
  EXPECT_NE(refusal([](auto& j) { j["instance"]["noise_seed"] = 1.5; }).find("noise_seed"), std::string::npos);
  EXPECT_NE(refusal([](auto& j) { j["instance"]["yield_scale"] = 11; }).find("out of range"), std::string::npos);
  EXPECT_NE(refusal([](auto& j) { j["instance"]["extra"] = 1; }).find("instance.extra"), std::string::npos);
  EXPECT_NE(refusal([](auto& j) { j["instance"] = 1; }).find("instance"), std::string::npos);
  EXPECT_NE(refusal([](auto& j) { j.erase("instance"); }).find("instance"), std::string::npos);
}

// the goal is made on the instance: its recorded actions replayed there without noise give it again
TEST(Goal, AnInstanceGoalIsReachableByItsRecipe) {
  Config c;
  c.material.yield_stress *= 1.0;
  Instance in;
  in.bent_depth = 0.15;
  in.yield_scale = 1.25;
  in.grip_scale = 0.6;
  in.actuator_gain = 1.08;
  in.action_noise = 0.3;
  const Goal g = make_instance_goal(c, {0.02, 8.0, 2.0}, in);
  WireEnv env(scripted_task(c), g.curvature);
  env.reset_instance(in, g.curvature, false);
  Eigen::VectorXd a(1);
  for (double v : g.actions) {
    a[0] = v;
    env.step(a);
  }
  EXPECT_LT(env.distance(), 0.01);
  EXPECT_EQ(env.distance(), 0.0);  // bit for bit
  // the same from the straight start on the nominal model lands elsewhere: the instance matters
  WireEnv nominal(scripted_task(c), g.curvature);
  nominal.reset(0, g.curvature);
  for (double v : g.actions) {
    a[0] = v;
    nominal.step(a);
  }
  EXPECT_GT(nominal.distance(), c.task.threshold);
}

TEST(Goal, EveryFieldIsValidatedAgainstTheSchema) {
  const Config c;
  const std::string p = temp_path("schema.json");
  save_goal(make_sine_goal(c, {0.01, 4.0, 0.5}), p);
  const nlohmann::json good = nlohmann::json::parse(read_text_file(p));
  auto refusal = [&](const std::function<void(nlohmann::json&)>& edit) { return refusal_of(good, c, edit); };
  auto has = [](const std::string& msg, const char* word) { return msg.find(word) != std::string::npos; };
  EXPECT_EQ(refusal([](auto&) {}), "accepted");
  EXPECT_TRUE(has(refusal([](auto& j) { j["version"] = true; }), "version"))
      << refusal([](auto& j) { j["version"] = true; });
  EXPECT_TRUE(has(refusal([](auto& j) { j["version"] = 4; }), "version 4"));
  // version 3 is an episode instance: it needs its "instance", and only it may have one
  EXPECT_TRUE(has(refusal([](auto& j) { j["version"] = 3; }), "\"instance\""));
  EXPECT_TRUE(has(refusal([](auto& j) { j["instance"] = nlohmann::json::object(); }), "needs version 3"));
  // the keys new in version 3 may be missing from the files before it (they keep their defaults)
  EXPECT_EQ(refusal([](auto& j) {
              for (const char* k : {"task.observation", "task.action_noise", "task.tracker_noise", "goals.on_instance",
                                    "domain.actuator_gain_scale"})
                j["config"].erase(k);
            }),
            "accepted");
  // version 1 predates the scene: its keys may be missing there (defaults), not in version 2
  EXPECT_EQ(
      refusal([](auto& j) {
        j["version"] = 1;
        for (const char* k : {"scene.pins", "scene.boxes", "scene.floor", "scene.floor_height", "scene.floor_friction",
                              "scene.contact_distance", "scene.contact_stiffness", "scene.friction_speed"})
          j["config"].erase(k);
      }),
      "accepted");
  EXPECT_TRUE(has(refusal([](auto& j) { j["config"].erase("scene.pins"); }), "scene.pins"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["config"]["scene.pins"] = {0.05, 0.0, 0.001, 0.3}; }), "scene.pins[0]"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["config"] = {{"wire.radius", 5e-4}}; }), "lacks"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["config"]["wire.nonsense"] = 1; }), "wire.nonsense"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["config"]["sim.substeps"] = 2.5; }), "integer"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["config"]["sim.substeps"] = 1e300; }), "sim.substeps"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["config"]["task.signed_curvature"] = 3; }), "true, false"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["tracked_points"] = nlohmann::json::array(); }), "tracked_points"));
  EXPECT_TRUE(has(refusal([](auto& j) { j.erase("wire"); }), "\"wire\""));
  EXPECT_TRUE(has(refusal([](auto& j) { j["wire"].erase(0); }), "nodes"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["curvature"].erase(0); }), "curvature"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["curvature"][0] = "1"; }), "\"curvature\" is \"1\", expected a finite"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["extra"] = 1; }), "unknown field \"extra\""));
  EXPECT_TRUE(has(refusal([](auto& j) { j["sine"]["phase"] = 1; }), "other than"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["config"]["wire.radius"] = nlohmann::json::array(); }), "wire.radius"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["config"]["goals.amplitude"] = {0.01, "x"}; }), "expected numbers"));

  EXPECT_TRUE(has(refusal([](auto& j) { j["actions"].push_back(0.0); }), "control steps"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["actions"][0] = 1.5; }), "outside [-1, 1]"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["sine"]["period"] = -1; }), "period"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["sine"].erase("duration"); }), "duration"));
  EXPECT_TRUE(has(refusal([](auto& j) { j["tracked_points"][0] = {0.0}; }), "[x, y]"));
  // a value nested 200,000 deep is described, not printed (printing it would overflow the stack)
  std::string deep = good.dump();
  deep.replace(deep.find("\"curvature\":[") + 13, 0, std::string(200000, '[') + "1" + std::string(200000, ']') + ",");
  try {
    parse_goal(deep, "g.json", c);
    ADD_FAILURE() << "a nested curvature value was accepted";
  } catch (const InputError& e) {
    EXPECT_TRUE(has(e.what(), "an array of 1 entries")) << e.what();
  }
  // a number beyond double range is a one-line InputError, not the JSON library's exception
  std::string text = good.dump();
  text.replace(text.find("\"curvature\":[") + 13, 0, "1e400,");
  EXPECT_THROW(parse_goal(text, "g.json", c), InputError);
  EXPECT_THROW(parse_goal(std::string("\xff\xfe{", 3), "g.json", c), InputError);
}
