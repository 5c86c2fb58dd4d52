// Scene parsing: the unknown-key message lists a section's keys from its own table (scene.cpp, accepted_keys), which
// must stay the keys the parser takes and Scene::to_toml writes.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <sstream>
#include <string>

#include "dem/scene.hpp"

using namespace dem;

namespace {

// Section → keys of a resolved scene text.
std::map<std::string, std::set<std::string>> keys_of(const std::string& toml) {
  std::map<std::string, std::set<std::string>> out;
  std::istringstream in(toml);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') section = line.substr(1, line.find(']') - 1);
    else out[section].insert(line.substr(0, line.find(' ')));
  }
  return out;
}

TEST(SceneKeys, TheUnknownKeyMessageListsExactlyTheKeysTheSceneWrites) {
  // Every optional key written: gamma_n instead of restitution, energy_audit = false.
  Scene both;
  const auto with_eps = keys_of(both.to_toml());
  both.restitution.reset();
  both.gamma_n = 10.0;
  both.energy_audit = false;
  auto all = keys_of(both.to_toml());
  for (const auto& [section, keys] : with_eps) all[section].insert(keys.begin(), keys.end());
  ASSERT_EQ(all.size(), 3u);
  for (const auto& [section, keys] : all) {
    SCOPED_TRACE(section);
    std::string message;
    try {
      scene_from_text("[" + section + "]\nno_such_key = 1\n", "test");
    } catch (const InputError& e) {
      message = e.what();
    }
    const auto listed_at = message.find("accepted in [" + section + "]: ");
    ASSERT_NE(listed_at, std::string::npos) << message;
    std::set<std::string> listed;
    std::istringstream list(message.substr(message.find("]: ", listed_at) + 3));
    for (std::string k; std::getline(list, k, ',');) listed.insert(k.substr(k.find_first_not_of(' ')));
    EXPECT_EQ(listed, keys);
  }
  // and the parser takes every key the scene writes (both texts read back)
  EXPECT_NO_THROW(scene_from_text(both.to_toml(), "round trip"));
  EXPECT_NO_THROW(scene_from_text(Scene{}.to_toml(), "round trip"));
}

}  // namespace
