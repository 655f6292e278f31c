#pragma once
// The repository's mosaic scenes for the action tests, read without the protobuf runtime: collision's
// loader plus the objects' tags, the slots and the human.

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/model/scene.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {

inline model::Scene LoadScene(const std::string& name) {
  const std::string path = collision::testing::SourcePath("data/scenes/" + name + ".json");
  model::Scene scene = collision::testing::LoadSceneJson(path);
  std::ifstream file(path);
  const nlohmann::json json = nlohmann::json::parse(file);
  const auto vector = [](const nlohmann::json& v) {
    return model::Vector3{v.value("x", 0.0), v.value("y", 0.0), v.value("z", 0.0)};
  };
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    scene.objects[i].tags = json.at("objects")[i].at("tags").get<model::Tags>();
  }
  for (const nlohmann::json& s : json.at("slots")) {
    model::Slot slot;
    slot.label = s.at("label");
    slot.required_tags = s.value("requiredTags", model::Tags{});
    slot.pose.position = vector(s.at("pose").at("position"));
    scene.slots.push_back(slot);
  }
  const nlohmann::json& human = json.at("human").at("pose");
  const nlohmann::json& o = human.at("orientation");
  scene.human.pose = {vector(human.at("position")),
                      {o.value("x", 0.0), o.value("y", 0.0), o.value("z", 0.0), o.value("w", 1.0)}};
  scene.robot.joint_names = json.at("robot").at("jointNames").get<std::vector<std::string>>();
  scene.robot.positions = json.at("robot").at("positions").get<std::vector<double>>();
  return scene;
}

}  // namespace tandem::action
