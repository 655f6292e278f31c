#include "core/execution/object_offers.h"

#include <algorithm>
#include <tuple>

namespace tandem::execution {

std::vector<std::string> OfferedObjects(const model::Scene& scene, const model::Slot& slot,
                                        const std::set<std::string>& taken, int max) {
  std::vector<std::pair<double, const std::string*>> candidates;
  for (const model::Object& object : scene.objects) {
    if (object.state != model::ObjectState::kFree || taken.count(object.id) ||
        !model::HasAllTags(object.tags, slot.required_tags)) {
      continue;
    }
    candidates.emplace_back(model::Distance(object.pose.position, slot.pose.position), &object.id);
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const auto& a, const auto& b) { return std::tie(a.first, *a.second) < std::tie(b.first, *b.second); });
  std::vector<std::string> offered;
  for (const auto& [distance, id] : candidates) {
    if (static_cast<int>(offered.size()) >= max) break;
    offered.push_back(*id);
  }
  return offered;
}

}  // namespace tandem::execution
