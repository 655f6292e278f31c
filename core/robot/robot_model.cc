#include "core/robot/robot_model.h"

#include "core/common/enum_names.h"

#include <console_bridge/console.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>

#include "absl/status/status.h"
#include "core/common/str_cat.h"

namespace tandem::robot {
namespace {

// urdfdom reports parse errors through console_bridge's process-wide output handler, i.e. on stderr. This
// collects them during one parse so that they end up in the returned status. The handler is global, hence
// the lock: two models parsed at once must not swap each other's messages.
class ConsoleCapture : public console_bridge::OutputHandler {
 public:
  ConsoleCapture() : lock_(Mutex()), previous_(console_bridge::getOutputHandler()) {
    console_bridge::useOutputHandler(this);
  }
  ~ConsoleCapture() override { console_bridge::useOutputHandler(previous_); }
  ConsoleCapture(const ConsoleCapture&) = delete;
  ConsoleCapture& operator=(const ConsoleCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/, int /*line*/) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    if (!messages_.empty()) messages_ += "; ";
    messages_ += text;
  }
  const std::string& messages() const { return messages_; }

 private:
  static std::mutex& Mutex() {
    static std::mutex mutex;
    return mutex;
  }

  std::lock_guard<std::mutex> lock_;
  console_bridge::OutputHandler* previous_;
  std::string messages_;
};

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  double x = 0, y = 0, z = 0, w = 1;
  pose.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d result = Eigen::Isometry3d::Identity();
  result.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  result.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return result;
}

bool IsPositive(double value) { return std::isfinite(value) && value > 0.0; }

}  // namespace

// Walks the URDF tree along the chain from root to tip and fills a RobotModel. Every error message starts
// with the source (file name) and names the link or joint.
class RobotModelBuilder {
 public:
  RobotModelBuilder(const urdf::ModelInterface& urdf, std::string_view source) : urdf_(urdf), source_(source) {}

  absl::StatusOr<RobotModel> Build(const ChainSpec& chain) {
    model_.name_ = urdf_.getName();
    urdf::LinkConstSharedPtr root = chain.root_link.empty() ? urdf_.getRoot() : urdf_.getLink(chain.root_link);
    if (root == nullptr) return NotFound(StrCat("root link '", chain.root_link, "' is not in the URDF"));
    urdf::LinkConstSharedPtr tip = urdf_.getLink(chain.tip_link);
    if (tip == nullptr) return NotFound(StrCat("tip link '", chain.tip_link, "' is not in the URDF"));
    root_name_ = root->name;
    tip_name_ = tip->name;
    if (auto status = CollectChainJoints(*root, *tip); !status.ok()) return status;

    // One pass per body: its own link, then everything welded to it; the chain's next moving joint (found
    // on the way) starts the next body.
    urdf::JointConstSharedPtr next_moving_joint;
    urdf::LinkConstSharedPtr body_link = root;
    Eigen::Isometry3d body_origin = Eigen::Isometry3d::Identity();
    while (true) {
      const int body = static_cast<int>(model_.body_links_.size());
      model_.body_links_.push_back(static_cast<int>(model_.links_.size()));
      next_moving_joint = nullptr;
      if (auto status = AddWelded(*body_link, body, Eigen::Isometry3d::Identity(), next_moving_joint, body_origin);
          !status.ok()) {
        return status;
      }
      if (next_moving_joint == nullptr) break;
      auto joint = ToJoint(*next_moving_joint, body_origin);
      if (!joint.ok()) return joint.status();
      model_.joints_.push_back(*std::move(joint));
      body_link = urdf_.getLink(next_moving_joint->child_link_name);
    }
    if (model_.joints_.empty()) {
      return Invalid(StrCat("no moving joint between root link '", root->name, "' and tip link '", tip->name, "'"));
    }
    model_.tip_link_ = *model_.FindLink(tip->name);
    return std::move(model_);
  }

 private:
  absl::Status Invalid(std::string_view what) const { return absl::InvalidArgumentError(StrCat(source_, ": ", what)); }
  absl::Status NotFound(std::string_view what) const { return absl::NotFoundError(StrCat(source_, ": ", what)); }

  // Remembers the joints on the path from root to tip; fails when the tip is not below the root.
  absl::Status CollectChainJoints(const urdf::Link& root, const urdf::Link& tip) {
    for (const urdf::Link* link = &tip; link != &root; link = link->getParent().get()) {
      if (link->parent_joint == nullptr) {
        return Invalid(StrCat("tip link '", tip.name, "' is not below root link '", root.name, "'"));
      }
      chain_joints_.insert(link->parent_joint->name);
    }
    return absl::OkStatus();
  }

  // Adds `link` (at `pose_in_body`) and, depth first, every link hanging from it by fixed joints. The chain's
  // moving joint leaving this body is returned in `next_joint`, with its origin in the body frame.
  absl::Status AddWelded(const urdf::Link& link, int body, const Eigen::Isometry3d& pose_in_body,
                         urdf::JointConstSharedPtr& next_joint, Eigen::Isometry3d& next_joint_origin) {
    auto collisions = ReadCollisions(link);
    if (!collisions.ok()) return collisions.status();
    model_.links_.push_back(Link{link.name, body, pose_in_body, *std::move(collisions)});
    for (const urdf::JointSharedPtr& joint : link.child_joints) {
      const Eigen::Isometry3d origin = pose_in_body * ToIsometry(joint->parent_to_joint_origin_transform);
      if (joint->type == urdf::Joint::FIXED) {
        urdf::LinkConstSharedPtr child = urdf_.getLink(joint->child_link_name);
        if (auto status = AddWelded(*child, body, origin, next_joint, next_joint_origin); !status.ok()) {
          return status;
        }
      } else if (chain_joints_.contains(joint->name)) {
        next_joint = joint;
        next_joint_origin = origin;
      } else {
        return Invalid(StrCat("joint '", joint->name, "' moves link '", joint->child_link_name,
                              "' off the chain from '", root_name_, "' to '", tip_name_,
                              "'; only fixed joints may branch off the chain"));
      }
    }
    return absl::OkStatus();
  }

  absl::StatusOr<Joint> ToJoint(const urdf::Joint& urdf_joint, const Eigen::Isometry3d& origin) const {
    const std::string where = StrCat("joint '", urdf_joint.name, "'");
    Joint joint;
    joint.name = urdf_joint.name;
    joint.origin = origin;
    joint.child_link = urdf_joint.child_link_name;
    switch (urdf_joint.type) {
      case urdf::Joint::REVOLUTE:
        joint.type = JointType::kRevolute;
        break;
      case urdf::Joint::CONTINUOUS:
        joint.type = JointType::kContinuous;
        break;
      case urdf::Joint::PRISMATIC:
        joint.type = JointType::kPrismatic;
        break;
      default:
        return Invalid(StrCat(where, ": only revolute, continuous and prismatic joints may be on the chain"));
    }
    if (urdf_joint.mimic != nullptr) return Invalid(StrCat(where, ": mimic joints are not supported"));

    const Eigen::Vector3d axis(urdf_joint.axis.x, urdf_joint.axis.y, urdf_joint.axis.z);
    if (!(axis.norm() > 1e-9)) {
      return Invalid(StrCat(where, ": axis (", axis.x(), ", ", axis.y(), ", ", axis.z(), ") has no direction"));
    }
    joint.axis = axis.normalized();

    const urdf::JointLimits* limits = urdf_joint.limits.get();
    if (limits == nullptr || !IsPositive(limits->velocity)) {
      return Invalid(StrCat(where, ": no velocity limit (give <limit velocity=\"...\"> > 0)"));
    }
    joint.limits.velocity = limits->velocity;
    if (joint.type == JointType::kContinuous) {
      joint.limits.lower = -std::numeric_limits<double>::infinity();
      joint.limits.upper = std::numeric_limits<double>::infinity();
    } else {
      joint.limits.lower = limits->lower;
      joint.limits.upper = limits->upper;
      if (!std::isfinite(limits->lower) || !std::isfinite(limits->upper) || limits->lower > limits->upper) {
        return Invalid(StrCat(where, ": position limits [", limits->lower, ", ", limits->upper,
                              "] are not a finite range with lower <= upper"));
      }
    }
    return joint;
  }

  absl::StatusOr<std::vector<CollisionPrimitive>> ReadCollisions(const urdf::Link& link) const {
    std::vector<CollisionPrimitive> primitives;
    for (size_t i = 0; i < link.collision_array.size(); ++i) {
      const urdf::Collision& collision = *link.collision_array[i];
      const std::string where = StrCat("link '", link.name, "' collision[", i, "]");
      auto shape = ToShape(collision.geometry.get(), where);
      if (!shape.ok()) return shape.status();
      primitives.push_back(CollisionPrimitive{*std::move(shape), ToIsometry(collision.origin)});
    }
    return primitives;
  }

  absl::StatusOr<model::Shape> ToShape(const urdf::Geometry* geometry, std::string_view where) const {
    if (geometry == nullptr) return Invalid(StrCat(where, ": no geometry"));
    switch (geometry->type) {
      case urdf::Geometry::BOX: {
        const urdf::Vector3& dim = static_cast<const urdf::Box*>(geometry)->dim;
        if (IsPositive(dim.x) && IsPositive(dim.y) && IsPositive(dim.z)) {
          return model::Box{model::Vector3{dim.x, dim.y, dim.z}};
        }
        return Invalid(StrCat(where, ": box size (", dim.x, ", ", dim.y, ", ", dim.z, ") must be > 0"));
      }
      case urdf::Geometry::CYLINDER: {
        const auto* cylinder = static_cast<const urdf::Cylinder*>(geometry);
        if (IsPositive(cylinder->radius) && IsPositive(cylinder->length)) {
          return model::Cylinder{cylinder->radius, cylinder->length};
        }
        return Invalid(
            StrCat(where, ": cylinder radius ", cylinder->radius, " and length ", cylinder->length, " must be > 0"));
      }
      case urdf::Geometry::SPHERE: {
        const double radius = static_cast<const urdf::Sphere*>(geometry)->radius;
        if (IsPositive(radius)) return model::Sphere{radius};
        return Invalid(StrCat(where, ": sphere radius ", radius, " must be > 0"));
      }
      case urdf::Geometry::MESH:
        return Invalid(StrCat(where, ": mesh '", static_cast<const urdf::Mesh*>(geometry)->filename,
                              "' is not supported; cover the link with boxes, cylinders or spheres"));
    }
    return Invalid(StrCat(where, ": unknown geometry type"));
  }

  const urdf::ModelInterface& urdf_;
  const std::string source_;
  std::string root_name_;
  std::string tip_name_;
  std::set<std::string> chain_joints_;
  RobotModel model_;
};

std::string_view ToString(JointType type) {
  static constexpr std::array<std::string_view, 3> kNames = {"revolute", "continuous", "prismatic"};
  return EnumName(type, kNames);
}

absl::StatusOr<RobotModel> RobotModel::FromUrdfFile(std::string_view path, const ChainSpec& chain) {
  std::ifstream in{std::string(path), std::ios::binary};
  if (!in) return absl::NotFoundError(StrCat(path, ": cannot open URDF file (", std::strerror(errno), ")"));
  std::ostringstream text;
  text << in.rdbuf();
  return FromUrdfString(text.str(), chain, path);
}

absl::StatusOr<RobotModel> RobotModel::FromUrdfString(std::string_view urdf, const ChainSpec& chain,
                                                      std::string_view source) {
  urdf::ModelInterfaceSharedPtr parsed;
  {
    ConsoleCapture capture;
    parsed = urdf::parseURDF(std::string(urdf));
    if (parsed == nullptr) {
      return absl::InvalidArgumentError(StrCat(source, ": invalid URDF: ", capture.messages()));
    }
  }
  return RobotModelBuilder(*parsed, source).Build(chain);
}

std::vector<std::string> RobotModel::joint_names() const {
  std::vector<std::string> names;
  names.reserve(joints_.size());
  for (const Joint& joint : joints_) names.push_back(joint.name);
  return names;
}

std::optional<int> RobotModel::FindLink(std::string_view name) const {
  for (size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> RobotModel::FindJoint(std::string_view name) const {
  for (size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

}  // namespace tandem::robot
