#include "agents/checkpoint.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "agents/registry.hpp"
#include "core/io.hpp"

using namespace ductile;

namespace {
std::string tmp(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / "ductile_ck_test";
  std::filesystem::create_directories(d);
  return (d / name).string();
}
std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void spit(const std::string& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }
}  // namespace

TEST(Checkpoint, RoundTripRestoresEveryTensorExactly) {
  AgentConfigs c;
  c.sac.hidden1 = c.sac.hidden2 = 8;
  auto a = make_agent("sac", c, 5, 2, 1), b = make_agent("sac", c, 5, 2, 2);
  const std::string p = tmp("rt.safetensors");
  save_checkpoint(p, {{"algo", "sac"}}, a->tensors());
  const CheckpointData ck = load_checkpoint(p);
  EXPECT_EQ(ck.metadata.at("algo"), "sac");
  EXPECT_EQ(ck.metadata.at("format"), "ductile-checkpoint");
  restore_tensors(ck, b->tensors(), p);
  const auto ta = a->tensors(), tb = b->tensors();
  for (size_t i = 0; i < ta.size(); ++i)
    ASSERT_EQ(0, std::memcmp(ta[i].value, tb[i].value, sizeof(float) * ta[i].size)) << ta[i].name;
  const Eigen::VectorXf o = Eigen::VectorXf::Random(5);
  EXPECT_EQ(a->act_deterministic(o), b->act_deterministic(o));
}

TEST(Checkpoint, SafetensorsLayout) {
  float w[3] = {1.0f, 2.0f, 3.0f}, g[3];
  const std::string p = tmp("layout.safetensors");
  save_checkpoint(p, {}, {{"w", w, g, 3, {3}}});
  const std::string f = slurp(p);
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<uint64_t>(static_cast<uint8_t>(f[i])) << (8 * i);
  EXPECT_EQ((8 + n) % 8, 0u);
  EXPECT_NE(f.substr(8, n).find("\"w\":{\"data_offsets\":[0,12],\"dtype\":\"F32\",\"shape\":[3]}"), std::string::npos);
  float back[3];
  std::memcpy(back, f.data() + 8 + n, 12);
  EXPECT_EQ(back[2], 3.0f);
}

TEST(Checkpoint, TruncatedAndCorruptedFilesAreRefused) {
  float w[4] = {1, 2, 3, 4}, g[4];
  const std::string p = tmp("good.safetensors");
  save_checkpoint(p, {}, {{"w", w, g, 4, {4}}});
  const std::string f = slurp(p);
  auto refused = [&](const std::string& content, const std::string& word) {
    const std::string q = tmp("bad.safetensors");
    spit(q, content);
    try {
      load_checkpoint(q);
    } catch (const InputError& e) {
      return std::string(e.what()).find(word) != std::string::npos;
    }
    return false;
  };
  EXPECT_TRUE(refused(f.substr(0, f.size() - 3), "truncated"));
  EXPECT_TRUE(refused(f.substr(0, 5), "truncated"));
  EXPECT_TRUE(refused(f.substr(0, 30), "truncated"));
  std::string flipped = f;
  flipped[f.size() - 2] ^= 0x40;
  EXPECT_TRUE(refused(flipped, "checksum"));
  std::string header = f;
  header[8] = '#';  // the header's opening brace
  EXPECT_TRUE(refused(header, "corrupted"));
  EXPECT_TRUE(refused(f + "xx", "corrupted"));
}

TEST(Checkpoint, ShapeMismatchIsRefused) {
  AgentConfigs c;
  c.td3.hidden1 = c.td3.hidden2 = 8;
  auto a = make_agent("td3", c, 5, 1, 1), b = make_agent("td3", c, 6, 1, 1);
  const std::string p = tmp("shape.safetensors");
  save_checkpoint(p, {}, a->tensors());
  EXPECT_THROW(restore_tensors(load_checkpoint(p), b->tensors(), p), InputError);
}
