#include "core/collision/collision_checker.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "absl/status/status.h"
#include "core/collision/internal/fcl_geometry.h"
#include "core/collision/internal/world_data.h"
#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::collision {
namespace {

using internal::PosedObject;
using internal::StaticEntity;
using internal::WorldData;

// One side of a candidate pair: its kind, its index among the parts of that kind (robot primitive, static
// entity, human capsule; 0 for the carried object) and its posed FCL object.
struct Part {
  EntityKind kind = EntityKind::kRobotLink;
  int index = 0;
  const fcl::CollisionObjectd* object = nullptr;
};

// State of one broad-phase query of a robot part against the static scene. `visit(robot, other)` decides
// on a pair whose AABBs overlap and returns true to stop the whole search.
template <typename Visit>
struct StaticCollisionQuery {
  Part robot;
  const std::uint8_t* skip = nullptr;  // per static entity, 1 to leave it out
  Visit* visit = nullptr;
  bool stopped = false;
};

template <typename Visit>
bool OnStaticCandidate(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data) {
  auto& query = *static_cast<StaticCollisionQuery<Visit>*>(data);
  const fcl::CollisionObjectd* other = o1 == query.robot.object ? o2 : o1;
  const auto& entity = *static_cast<const StaticEntity*>(other->getUserData());
  if (query.skip[entity.index] != 0) return false;
  query.stopped = (*query.visit)(query.robot, Part{entity.entity.kind, entity.index, other});
  return query.stopped;
}

// The closest pair found so far in one distance search, pruning every pair whose AABBs are farther apart.
struct ClosestPair {
  explicit ClosestPair(double max_distance) : distance(max_distance) {}

  double distance;  // the search's max_distance until a closer pair is found
  bool found = false;
  Part robot;
  Part other;
  Eigen::Vector3d robot_point = Eigen::Vector3d::Zero();
  Eigen::Vector3d other_point = Eigen::Vector3d::Zero();

  // Considers a pair; true once the parts touch, when nothing can be closer.
  bool Consider(const Part& r, const Part& o) {
    if (r.object->getAABB().distance(o.object->getAABB()) >= distance) return distance <= 0.0;
    Eigen::Vector3d pr, po;
    const double d = internal::Distance(*r.object, *o.object, pr, po);
    if (d < distance) {
      distance = d;
      found = true;
      robot = r;
      other = o;
      robot_point = pr;
      other_point = po;
    }
    return distance <= 0.0;
  }
};

struct StaticDistanceQuery {
  Part robot;
  const std::uint8_t* skip = nullptr;
  ClosestPair* closest = nullptr;
};

bool OnStaticDistanceCandidate(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data, double& dist) {
  auto& query = *static_cast<StaticDistanceQuery*>(data);
  const fcl::CollisionObjectd* other = o1 == query.robot.object ? o2 : o1;
  const auto& entity = *static_cast<const StaticEntity*>(other->getUserData());
  bool stop = false;
  if (query.skip[entity.index] == 0) {
    stop = query.closest->Consider(query.robot, Part{entity.entity.kind, entity.index, other});
  }
  // Tells the tree the best distance over all robot parts so far, so that it prunes by it.
  dist = query.closest->distance;
  return stop;
}

bool IsFinite(const Eigen::Isometry3d& pose) { return pose.matrix().allFinite(); }

}  // namespace

struct CollisionChecker::State {
  struct HumanPart {
    std::string name;
    PosedObject object;
  };
  struct HumanCandidate {
    double bound = 0.0;  // AABB distance
    Part robot;
    int human = 0;
  };
  struct Carried {
    std::string id;
    int body = 0;
    Eigen::Isometry3d pose_in_body = Eigen::Isometry3d::Identity();
    int scene_index = -1;  // the scene's copy among the statics, -1 if none
    PosedObject object;
  };

  explicit State(const WorldData& w)
      : world(w),
        robot(w.primitives, w.robot.num_bodies()),
        num_statics(w.statics.size()),
        allowed_objects(w.statics.size(), 0) {
    RebuildSkip();
  }

  // skip rows 0 .. num_bodies-1 are the robot's bodies, row num_bodies the carried object.
  const std::uint8_t* SkipRow(int row) const { return skip.data() + row * num_statics; }
  int carried_row() const { return world.robot.num_bodies(); }

  void RebuildSkip() {
    const int bodies = world.robot.num_bodies();
    skip.assign((bodies + 1) * num_statics, 0);
    for (int row = 0; row <= bodies; ++row) {
      for (size_t s = 0; s < num_statics; ++s) {
        const bool acm = row < bodies && world.static_allowed[row * num_statics + s] != 0;
        const bool carried_copy = carried && carried->scene_index == static_cast<int>(s);
        skip[row * num_statics + s] = acm || allowed_objects[s] != 0 || carried_copy ? 1 : 0;
      }
    }
  }

  void Pose(std::span<const double> q) {
    robot.Update(world.kinematics, world.base, q);
    if (carried) carried->object.SetPose(robot.body_pose(carried->body) * carried->pose_in_body);
  }

  Part RobotPart(int i) const { return {EntityKind::kRobotLink, i, &robot[i]}; }
  Part CarriedPart() const { return {EntityKind::kAttachedObject, 0, &carried->object}; }
  Part HumanPartAt(int i) const { return {EntityKind::kHuman, i, &human[i].object}; }

  Entity Name(const Part& part) const {
    switch (part.kind) {
      case EntityKind::kRobotLink:
        return {part.kind, world.robot.links()[world.primitives[part.index].link].name};
      case EntityKind::kAttachedObject:
        return {part.kind, carried->id};
      case EntityKind::kObstacle:
      case EntityKind::kObject:
        return world.statics[part.index].entity;
      case EntityKind::kHuman:
        return {part.kind, human[part.index].name};
    }
    return {};
  }

  // Hands every checked pair whose AABBs overlap to visit(robot side, other side) until it returns true;
  // true when it did.
  template <typename Visit>
  bool VisitOverlappingPairs(Visit& visit) const {
    for (const auto& [i, j] : world.self_pairs) {
      if (robot[i].getAABB().overlap(robot[j].getAABB()) && visit(RobotPart(i), RobotPart(j))) return true;
    }
    for (int i = 0; i < robot.size(); ++i) {
      if (VisitStatics(RobotPart(i), SkipRow(world.primitives[i].body), visit)) return true;
    }
    for (int i = 0; i < robot.size(); ++i) {
      if (VisitHuman(RobotPart(i), visit)) return true;
    }
    if (!carried) return false;
    const Part part = CarriedPart();
    if (VisitStatics(part, SkipRow(carried_row()), visit)) return true;
    for (int i = 0; i < robot.size(); ++i) {
      if (world.primitives[i].body != carried->body && part.object->getAABB().overlap(robot[i].getAABB()) &&
          visit(part, RobotPart(i))) {
        return true;
      }
    }
    return VisitHuman(part, visit);
  }

  template <typename Visit>
  bool VisitStatics(const Part& part, const std::uint8_t* skip_row, Visit& visit) const {
    StaticCollisionQuery<Visit> query{part, skip_row, &visit};
    // FCL takes the query object by non-const pointer but only reads it.
    world.manager.collide(const_cast<fcl::CollisionObjectd*>(part.object), &query, &OnStaticCandidate<Visit>);
    return query.stopped;
  }

  template <typename Visit>
  bool VisitHuman(const Part& part, Visit& visit) const {
    for (int h = 0; h < static_cast<int>(human.size()); ++h) {
      if (part.object->getAABB().overlap(human[h].object.getAABB()) && visit(part, HumanPartAt(h))) return true;
    }
    return false;
  }

  // Every robot-side part (links, carried object) against the static scene.
  void ClosestToStatics(ClosestPair& closest) const {
    auto query = [&](const Part& part, const std::uint8_t* skip_row) {
      StaticDistanceQuery data{part, skip_row, &closest};
      world.manager.distance(const_cast<fcl::CollisionObjectd*>(part.object), &data, &OnStaticDistanceCandidate);
    };
    for (int i = 0; i < robot.size() && closest.distance > 0.0; ++i) {
      query(RobotPart(i), SkipRow(world.primitives[i].body));
    }
    if (carried && closest.distance > 0.0) query(CarriedPart(), SkipRow(carried_row()));
  }

  // Best first: pairs in order of their AABB distance, a lower bound of their distance, until the bound
  // reaches the closest pair found; the first pairs tried are nearly always the closest.
  void ClosestToHuman(ClosestPair& closest) {
    human_candidates.clear();
    auto add = [&](const Part& part) {
      for (int h = 0; h < static_cast<int>(human.size()); ++h) {
        human_candidates.push_back({part.object->getAABB().distance(human[h].object.getAABB()), part, h});
      }
    };
    for (int i = 0; i < robot.size(); ++i) add(RobotPart(i));
    if (carried) add(CarriedPart());
    std::sort(human_candidates.begin(), human_candidates.end(),
              [](const HumanCandidate& a, const HumanCandidate& b) { return a.bound < b.bound; });
    for (const HumanCandidate& candidate : human_candidates) {
      if (candidate.bound >= closest.distance || closest.Consider(candidate.robot, HumanPartAt(candidate.human))) {
        return;
      }
    }
  }

  Clearance ToClearance(const ClosestPair& closest) const {
    Clearance clearance;
    if (!closest.found) return clearance;
    clearance.distance = closest.distance;
    clearance.robot = Name(closest.robot);
    clearance.other = Name(closest.other);
    clearance.robot_point = closest.robot_point;
    clearance.other_point = closest.other_point;
    return clearance;
  }

  Contact ToContact(const Part& a, const Part& b, const fcl::Contactd& detail) const {
    return {Name(a), Name(b), detail.pos, detail.normal, detail.penetration_depth};
  }

  const WorldData& world;
  internal::RobotObjects robot;
  size_t num_statics = 0;
  std::vector<std::uint8_t> allowed_objects;  // per static entity, 1 when SetAllowedObjects named it
  std::vector<std::uint8_t> skip;             // see SkipRow
  std::vector<HumanPart> human;
  std::vector<HumanCandidate> human_candidates;  // ClosestToHuman's buffer, kept to save allocations
  std::optional<Carried> carried;
};

CollisionChecker::CollisionChecker(std::shared_ptr<const CollisionWorld> world)
    : world_(std::move(world)), state_(std::make_unique<State>(*world_->data_)) {}
CollisionChecker::~CollisionChecker() = default;
CollisionChecker::CollisionChecker(CollisionChecker&&) noexcept = default;
CollisionChecker& CollisionChecker::operator=(CollisionChecker&&) noexcept = default;

absl::Status CollisionChecker::SetAllowedObjects(std::span<const std::string> ids) {
  std::vector<std::uint8_t> allowed(state_->num_statics, 0);
  for (const std::string& id : ids) {
    const auto& statics = state_->world.statics;
    const auto it = std::find_if(statics.begin(), statics.end(), [&](const StaticEntity& s) {
      return s.entity.kind == EntityKind::kObject && s.entity.name == id;
    });
    if (it == statics.end()) return absl::NotFoundError(StrCat("allowed object ", Quoted(id), " is not in the scene"));
    allowed[it->index] = 1;
  }
  state_->allowed_objects = std::move(allowed);
  state_->RebuildSkip();
  return absl::OkStatus();
}

absl::Status CollisionChecker::SetHumanCapsules(std::span<const HumanCapsule> capsules) {
  std::vector<State::HumanPart> human;
  human.reserve(capsules.size());
  for (size_t i = 0; i < capsules.size(); ++i) {
    const HumanCapsule& c = capsules[i];
    if (!IsFinite(c.pose) || !(c.radius > 0.0 && std::isfinite(c.radius)) ||
        !(c.length >= 0.0 && std::isfinite(c.length))) {
      return absl::InvalidArgumentError(StrCat("human capsule ", i, " ", Quoted(c.name), ": radius ", c.radius,
                                               " (must be > 0), length ", c.length,
                                               " (must be >= 0) and pose must be finite"));
    }
    human.push_back({c.name, PosedObject(internal::MakeCapsule(c.radius, c.length), c.pose)});
  }
  state_->human = std::move(human);
  return absl::OkStatus();
}

absl::Status CollisionChecker::Attach(const AttachedObject& object) {
  auto geometry = internal::MakeGeometry(object.shape);
  if (geometry == nullptr) {
    return absl::InvalidArgumentError(StrCat("attached object ", Quoted(object.id), ": no geometry given"));
  }
  const robot::RobotModel& model = state_->world.robot;
  const std::string& link_name = object.link.empty() ? model.tip_link() : object.link;
  const std::optional<int> link = model.FindLink(link_name);
  if (!link) {
    return absl::NotFoundError(
        StrCat("attached object ", Quoted(object.id), ": link ", Quoted(link_name), " is not a link of the robot"));
  }
  const robot::Link& l = model.links()[*link];
  int scene_index = -1;
  for (const StaticEntity& s : state_->world.statics) {
    if (s.entity.kind == EntityKind::kObject && s.entity.name == object.id) scene_index = s.index;
  }
  state_->carried = State::Carried{object.id, l.body, l.pose_in_body * object.pose_in_link, scene_index,
                                   PosedObject(std::move(geometry))};
  state_->RebuildSkip();
  return absl::OkStatus();
}

void CollisionChecker::Detach() {
  state_->carried.reset();
  state_->RebuildSkip();
}

bool CollisionChecker::has_attached_object() const { return state_->carried.has_value(); }

bool CollisionChecker::IsValid(std::span<const double> q) {
  state_->Pose(q);
  auto collide = [](const Part& a, const Part& b) { return internal::Collide(*a.object, *b.object); };
  return !state_->VisitOverlappingPairs(collide);
}

std::optional<Contact> CollisionChecker::FirstContact(std::span<const double> q) {
  state_->Pose(q);
  std::optional<Contact> first;
  auto collide = [&](const Part& a, const Part& b) {
    fcl::Contactd detail;
    if (internal::Collide(*a.object, *b.object, &detail)) first = state_->ToContact(a, b, detail);
    return first.has_value();
  };
  state_->VisitOverlappingPairs(collide);
  return first;
}

std::vector<Contact> CollisionChecker::Contacts(std::span<const double> q) {
  state_->Pose(q);
  std::vector<Contact> contacts;
  // One contact per pair of named parts (a link has several primitives), the deepest.
  auto collect = [&](const Part& a, const Part& b) {
    fcl::Contactd detail;
    if (!internal::Collide(*a.object, *b.object, &detail)) return false;
    Contact contact = state_->ToContact(a, b, detail);
    const auto same = std::find_if(contacts.begin(), contacts.end(), [&](const Contact& c) {
      return c.robot == contact.robot && c.other == contact.other;
    });
    if (same == contacts.end()) {
      contacts.push_back(std::move(contact));
    } else if (contact.penetration_depth > same->penetration_depth) {
      *same = std::move(contact);
    }
    return false;
  };
  state_->VisitOverlappingPairs(collect);
  return contacts;
}

DistanceResult CollisionChecker::Distance(std::span<const double> q, double max_distance) {
  state_->Pose(q);
  ClosestPair environment(max_distance);
  state_->ClosestToStatics(environment);
  ClosestPair human(max_distance);
  state_->ClosestToHuman(human);
  return {state_->ToClearance(environment), state_->ToClearance(human)};
}

}  // namespace tandem::collision
