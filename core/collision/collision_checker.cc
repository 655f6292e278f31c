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
// The padded part drives the broad phase (its AABB holds the exact one's); a margin-exempt entity is then
// tested against the exact part.
template <typename Visit>
struct StaticCollisionQuery {
  Part padded;
  Part exact;
  const std::uint8_t* skip = nullptr;    // per static entity, 1 to leave it out
  const std::uint8_t* exempt = nullptr;  // per static entity, 1 to test it against `exact`
  Visit* visit = nullptr;
  bool stopped = false;
};

template <typename Visit>
bool OnStaticCandidate(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data) {
  auto& query = *static_cast<StaticCollisionQuery<Visit>*>(data);
  const fcl::CollisionObjectd* other = o1 == query.padded.object ? o2 : o1;
  const auto& entity = *static_cast<const StaticEntity*>(other->getUserData());
  if (query.skip[entity.index] != 0) return false;
  const Part part{entity.entity.kind, entity.index, other};
  if (query.exempt[entity.index] == 0) {
    query.stopped = (*query.visit)(query.padded, part);
  } else if (query.exact.object->getAABB().overlap(other->getAABB())) {
    query.stopped = (*query.visit)(query.exact, part);
  }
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

double ClampedLength(double value) { return std::isfinite(value) ? std::clamp(value, 0.0, kMaxSafetyMargin) : 0.0; }

std::vector<internal::RobotPrimitive> PaddedPrimitives(std::vector<internal::RobotPrimitive> primitives, double padding) {
  for (internal::RobotPrimitive& primitive : primitives) primitive.shape = internal::Inflated(primitive.shape, padding);
  return primitives;
}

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
    double reach = 0.0;    // from its body's origin to its farthest point, m
    PosedObject object;    // at its size: for distances
    PosedObject contact;   // kCarriedContactTolerance smaller: against the robot and margin-exempt entities
    std::optional<PosedObject> padded;  // grown by the padding, when there is one
  };

  State(const WorldData& w, const SafetyMargin& m)
      : world(w),
        margin{ClampedLength(m.margin_m), ClampedLength(m.sweep_allowance_m)},
        robot(w.primitives, w.robot.num_bodies()),
        padded_primitives(PaddedPrimitives(w.primitives, margin.padding_m())),
        num_statics(w.statics.size()),
        allowed_objects(w.statics.size(), 0),
        exempt(w.statics.size(), 0) {
    if (margin.padding_m() > 0.0) padded_robot.emplace(padded_primitives, w.robot.num_bodies());
    RebuildSkip();
    ComputeSweepRadii();
  }

  // Per joint, the farthest any geometry it moves can be from its axis (1 per metre for a prismatic joint).
  // A revolute joint's axis passes through the next body's origin; from there the chain's fixed offsets (and
  // a prismatic joint's travel) lead to each later body's origin, and each body's geometry lies within its
  // reach of that origin.
  void ComputeSweepRadii() {
    const auto& joints = world.robot.joints();
    const int bodies = world.robot.num_bodies();
    std::vector<double> reach(bodies, 0.0);
    for (const internal::RobotPrimitive& p : world.primitives) {
      reach[p.body] = std::max(reach[p.body], p.pose_in_body.translation().norm() + internal::BoundingRadius(p.shape));
    }
    if (carried) reach[carried->body] = std::max(reach[carried->body], carried->reach);
    // offset[k]: the farthest body k+1's origin can be from body k's.
    std::vector<double> offset(joints.size(), 0.0);
    for (size_t k = 0; k < joints.size(); ++k) {
      offset[k] = joints[k].origin.translation().norm();
      if (joints[k].type == robot::JointType::kPrismatic) {
        offset[k] += std::max(std::abs(joints[k].limits.lower), std::abs(joints[k].limits.upper));
      }
    }
    sweep_radii.assign(joints.size(), 0.0);
    for (size_t j = 0; j < joints.size(); ++j) {
      if (joints[j].type == robot::JointType::kPrismatic) {
        sweep_radii[j] = 1.0;
        continue;
      }
      double to_origin = 0.0;  // from the axis point (body j+1's origin) to body b's origin
      for (int b = static_cast<int>(j) + 1; b < bodies; ++b) {
        if (b > static_cast<int>(j) + 1) to_origin += offset[b - 1];
        sweep_radii[j] = std::max(sweep_radii[j], to_origin + reach[b]);
      }
    }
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
    // Padded primitives are posed when a query first needs one (PaddedRobotPart): most never come near.
    if (padded_robot) padded_posed.assign(robot.size(), 0);
    if (carried) {
      const Eigen::Isometry3d pose = robot.body_pose(carried->body) * carried->pose_in_body;
      carried->object.SetPose(pose);
      carried->contact.SetPose(pose);
      if (carried->padded) carried->padded->SetPose(pose);
    }
  }

  Part RobotPart(int i) const { return {EntityKind::kRobotLink, i, &robot[i]}; }
  Part PaddedRobotPart(int i) {
    if (!padded_robot) return RobotPart(i);
    if (padded_posed[i] == 0) {
      padded_robot->PoseLike(robot, i);
      padded_posed[i] = 1;
    }
    return {EntityKind::kRobotLink, i, &(*padded_robot)[i]};
  }
  Part CarriedPart() const { return {EntityKind::kAttachedObject, 0, &carried->object}; }
  Part ContactCarriedPart() const { return {EntityKind::kAttachedObject, 0, &carried->contact}; }
  Part PaddedCarriedPart() const {
    return {EntityKind::kAttachedObject, 0, carried->padded ? &*carried->padded : &carried->object};
  }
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
  bool VisitOverlappingPairs(Visit& visit) {
    for (const auto& [i, j] : world.self_pairs) {
      if (robot[i].getAABB().overlap(robot[j].getAABB()) && visit(RobotPart(i), RobotPart(j))) return true;
    }
    // The statics near the robot at all, by one pass over their AABBs; each part then meets only those.
    FindNearbyStatics();
    for (int i = 0; i < robot.size(); ++i) {
      if (VisitNearbyStatics(i, SkipRow(world.primitives[i].body), visit)) return true;
    }
    for (int i = 0; i < robot.size() && !human.empty(); ++i) {
      const fcl::AABBd reach = Grown(robot[i].getAABB(), PaddedReach());
      for (int h = 0; h < static_cast<int>(human.size()); ++h) {
        if (!reach.overlap(human[h].object.getAABB())) continue;
        const Part padded = PaddedRobotPart(i);
        if (padded.object->getAABB().overlap(human[h].object.getAABB()) && visit(padded, HumanPartAt(h))) return true;
      }
    }
    if (!carried) return false;
    const Part contact = ContactCarriedPart();
    if (VisitStatics(PaddedCarriedPart(), contact, SkipRow(carried_row()), visit)) return true;
    for (int i = 0; i < robot.size(); ++i) {
      if (world.primitives[i].body != carried->body && contact.object->getAABB().overlap(robot[i].getAABB()) &&
          visit(contact, RobotPart(i))) {
        return true;
      }
    }
    return VisitHuman(PaddedCarriedPart(), visit);
  }

  // A padded part's AABB lies within its exact part's grown by this much on every side: a grown box's
  // AABB extent along an axis is the exact one plus the padding times a row sum of |R|, at most sqrt(3).
  double PaddedReach() const { return std::sqrt(3.0) * margin.padding_m(); }

  static fcl::AABBd Grown(const fcl::AABBd& box, double by) {
    return fcl::AABBd(box.min_ - Eigen::Vector3d::Constant(by), box.max_ + Eigen::Vector3d::Constant(by));
  }

  // The statics whose AABBs meet the robot's links, grown by the padding's reach, into `nearby`.
  void FindNearbyStatics() {
    nearby.clear();
    fcl::AABBd all = robot[0].getAABB();
    for (int i = 1; i < robot.size(); ++i) all += robot[i].getAABB();
    all = Grown(all, PaddedReach());
    for (const StaticEntity& entity : world.statics) {
      if (all.overlap(entity.object.getAABB())) nearby.push_back(entity.index);
    }
  }

  // Robot primitive i against the nearby statics, as VisitStatics does for a part (padded, or exact against
  // a margin-exempt entity).
  template <typename Visit>
  bool VisitNearbyStatics(int i, const std::uint8_t* skip_row, Visit& visit) {
    const Part exact = RobotPart(i);
    const fcl::AABBd reach = Grown(exact.object->getAABB(), PaddedReach());
    for (const int s : nearby) {
      if (skip_row[s] != 0) continue;
      const StaticEntity& entity = world.statics[s];
      const fcl::AABBd& other = entity.object.getAABB();
      if (!reach.overlap(other)) continue;
      const Part part{entity.entity.kind, s, &entity.object};
      if (exempt[s] != 0) {
        if (exact.object->getAABB().overlap(other) && visit(exact, part)) return true;
        continue;
      }
      const Part padded = PaddedRobotPart(i);
      if (padded.object->getAABB().overlap(other) && visit(padded, part)) return true;
    }
    return false;
  }

  template <typename Visit>
  bool VisitStatics(const Part& padded, const Part& exact, const std::uint8_t* skip_row, Visit& visit) const {
    StaticCollisionQuery<Visit> query{padded, exact, skip_row, exempt.data(), &visit};
    // FCL takes the query object by non-const pointer but only reads it.
    world.manager.collide(const_cast<fcl::CollisionObjectd*>(padded.object), &query, &OnStaticCandidate<Visit>);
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
  SafetyMargin margin;
  internal::RobotObjects robot;
  std::vector<internal::RobotPrimitive> padded_primitives;  // padded_robot's, which points into them
  std::optional<internal::RobotObjects> padded_robot;       // when the padding is > 0
  size_t num_statics = 0;
  std::vector<std::uint8_t> allowed_objects;  // per static entity, 1 when SetAllowedObjects named it
  std::vector<std::uint8_t> exempt;           // per static entity, 1 when SetMarginExempt named it
  std::vector<double> sweep_radii;            // per joint, see ComputeSweepRadii
  std::vector<std::uint8_t> padded_posed;     // per primitive, 1 once posed for the current configuration
  std::vector<int> nearby;                    // FindNearbyStatics's result, kept to save allocations
  std::vector<std::uint8_t> skip;             // see SkipRow
  std::vector<HumanPart> human;
  std::vector<HumanCandidate> human_candidates;  // ClosestToHuman's buffer, kept to save allocations
  std::optional<Carried> carried;
};

CollisionChecker::CollisionChecker(std::shared_ptr<const CollisionWorld> world, const SafetyMargin& margin)
    : world_(std::move(world)), state_(std::make_unique<State>(*world_->data_, margin)) {}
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

const SafetyMargin& CollisionChecker::safety_margin() const { return state_->margin; }

absl::Status CollisionChecker::SetMarginExempt(std::span<const std::string> ids) {
  std::vector<std::uint8_t> exempt(state_->num_statics, 0);
  for (const std::string& id : ids) {
    const auto& statics = state_->world.statics;
    const auto it = std::find_if(statics.begin(), statics.end(), [&](const StaticEntity& s) { return s.entity.name == id; });
    if (it == statics.end()) {
      return absl::NotFoundError(StrCat("margin-exempt entity ", Quoted(id), " is no obstacle or object of the scene"));
    }
    exempt[it->index] = 1;
  }
  state_->exempt = std::move(exempt);
  return absl::OkStatus();
}

double CollisionChecker::SweepBound(std::span<const double> q0, std::span<const double> q1) const {
  double bound = 0.0;
  for (size_t j = 0; j < state_->sweep_radii.size(); ++j) bound += state_->sweep_radii[j] * std::abs(q1[j] - q0[j]);
  return bound;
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
  const Eigen::Isometry3d pose_in_body = l.pose_in_body * object.pose_in_link;
  const double reach = pose_in_body.translation().norm() + internal::BoundingRadius(object.shape);
  state_->carried = State::Carried{object.id,
                                   l.body,
                                   pose_in_body,
                                   scene_index,
                                   reach,
                                   PosedObject(std::move(geometry)),
                                   PosedObject(internal::MakeGeometry(internal::Inflated(object.shape, -kCarriedContactTolerance))),
                                   std::nullopt};
  if (const double padding = state_->margin.padding_m(); padding > 0.0) {
    state_->carried->padded.emplace(internal::MakeGeometry(internal::Inflated(object.shape, padding)));
  }
  state_->RebuildSkip();
  state_->ComputeSweepRadii();
  return absl::OkStatus();
}

void CollisionChecker::Detach() {
  state_->carried.reset();
  state_->RebuildSkip();
  state_->ComputeSweepRadii();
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
