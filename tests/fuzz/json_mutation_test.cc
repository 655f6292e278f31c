// A seeded mutation fuzzer of the JSON the service accepts (scenes, process models): every mutant of the
// shipped files is read as ImportScene and PlanProcess read theirs (proto/convert/json_files), validated,
// and, when accepted, used as the service would use it (a collision world checked at the robot's stored
// configuration and with the human's mannequin; a search under a node cap). The properties: nothing
// crashes or hangs, every refusal is INVALID_ARGUMENT or FAILED_PRECONDITION with a message that names a
// field, and whatever is accepted yields finite geometry and a finite plan or a clear status.
//
// Mutations are typed, through protobuf reflection on the parsed message: extreme and non-finite
// numbers, long and odd strings, unknown enum numbers, cleared or duplicated repeated fields; and textual:
// the JSON cut short or a byte flipped. A fixed seed and count keep the run the same everywhere.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/reflection.h>
#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <limits>
#include <random>
#include <memory>
#include <string>
#include <vector>

#include "core/collision/allowed_collision_sampling.h"
#include "core/robot/robot_model.h"
#include "proto/convert/json_files.h"
#include "tandem/v1/process.pb.h"
#include "tandem/v1/scene.pb.h"
#include "tests/common/shipped_scenes.h"
#include "tests/fuzz/json_consumers.h"

namespace tandem::testing {
namespace {

namespace pb = google::protobuf;

constexpr int kMutantsPerFile = 2000;

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : random_(seed) {}

  // The JSON of `message` after a few typed mutations, or its JSON text damaged.
  std::string Mutant(const pb::Message& original) {
    std::unique_ptr<pb::Message> message(original.New());
    message->CopyFrom(original);
    const int mutations = Uniform(1, 4);
    for (int i = 0; i < mutations; ++i) MutateSomewhere(*message, 0);
    std::string json;
    pb::util::JsonPrintOptions options;
    options.always_print_enums_as_ints = Uniform(0, 1) == 1;
    if (!pb::util::MessageToJsonString(*message, &json, options).ok()) return "{";
    switch (Uniform(0, 9)) {
      case 0:
        return json.substr(0, static_cast<size_t>(Uniform(0, static_cast<int>(json.size()))));
      case 1:
        if (!json.empty()) json[static_cast<size_t>(Uniform(0, static_cast<int>(json.size()) - 1))] ^= static_cast<char>(Uniform(1, 127));
        return json;
      default:
        return json;
    }
  }

 private:
  int Uniform(int low, int high) { return std::uniform_int_distribution<int>(low, high)(random_); }

  double OddNumber(double current) {
    static const double kValues[] = {0.0,
                                     -1.0,
                                     1e-300,
                                     1e200,
                                     -1e200,
                                     std::numeric_limits<double>::max(),
                                     std::numeric_limits<double>::infinity(),
                                     -std::numeric_limits<double>::infinity(),
                                     std::numeric_limits<double>::quiet_NaN(),
                                     1e6,
                                     -0.0};
    if (Uniform(0, 3) == 0) return current * std::pow(10.0, Uniform(-6, 12));
    return kValues[Uniform(0, static_cast<int>(std::size(kValues)) - 1)];
  }

  std::string OddString() {
    switch (Uniform(0, 5)) {
      case 0: return "";
      case 1: return std::string(static_cast<size_t>(Uniform(100, 20000)), 'x');
      case 2: return "line\nbreak\tand \"quotes\"";
      case 3: return "\x01\x02\x7f";
      case 4: return "B2";
      default: return "héllo wörld";
    }
  }

  // Mutates one field of `message` or, at random, of a message below it.
  void MutateSomewhere(pb::Message& message, int depth) {
    const pb::Descriptor* descriptor = message.GetDescriptor();
    const pb::Reflection* reflection = message.GetReflection();
    if (descriptor->field_count() == 0) return;
    const pb::FieldDescriptor* field = descriptor->field(Uniform(0, descriptor->field_count() - 1));
    if (field->is_repeated()) {
      const int size = reflection->FieldSize(message, field);
      const int choice = Uniform(0, 3);
      if (choice == 0) {
        reflection->ClearField(&message, field);
      } else if (choice == 1 && size > 0 && size < 2000 && field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        // A duplicate of an element: ids and labels repeat. Copied out first: adding to a map field
        // rebuilds its repeated view, so a reference into it would dangle.
        const pb::Message& original = reflection->GetRepeatedMessage(message, field, Uniform(0, size - 1));
        std::unique_ptr<pb::Message> duplicate(original.New());
        duplicate->CopyFrom(original);
        reflection->AddMessage(&message, field)->CopyFrom(*duplicate);
      } else if (size > 0 && field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE && depth < 4) {
        MutateSomewhere(*reflection->MutableRepeatedMessage(&message, field, Uniform(0, size - 1)), depth + 1);
      } else if (size > 0 && field->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE) {
        const int index = Uniform(0, size - 1);
        reflection->SetRepeatedDouble(&message, field, index, OddNumber(reflection->GetRepeatedDouble(message, field, index)));
      } else if (size > 0 && field->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING) {
        reflection->SetRepeatedString(&message, field, Uniform(0, size - 1), OddString());
      }
      return;
    }
    switch (field->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_DOUBLE:
        reflection->SetDouble(&message, field, OddNumber(reflection->GetDouble(message, field)));
        break;
      case pb::FieldDescriptor::CPPTYPE_FLOAT:
        reflection->SetFloat(&message, field, static_cast<float>(OddNumber(reflection->GetFloat(message, field))));
        break;
      case pb::FieldDescriptor::CPPTYPE_INT32:
        reflection->SetInt32(&message, field, Uniform(0, 1) ? -1 : std::numeric_limits<std::int32_t>::max());
        break;
      case pb::FieldDescriptor::CPPTYPE_INT64:
        reflection->SetInt64(&message, field, Uniform(0, 1) ? -1 : std::numeric_limits<std::int64_t>::max());
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT32:
        reflection->SetUInt32(&message, field, std::numeric_limits<std::uint32_t>::max());
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT64:
        reflection->SetUInt64(&message, field, std::numeric_limits<std::uint64_t>::max());
        break;
      case pb::FieldDescriptor::CPPTYPE_BOOL:
        reflection->SetBool(&message, field, !reflection->GetBool(message, field));
        break;
      case pb::FieldDescriptor::CPPTYPE_ENUM:
        reflection->SetEnumValue(&message, field, Uniform(0, 1) ? 99 : Uniform(0, 3));
        break;
      case pb::FieldDescriptor::CPPTYPE_STRING:
        reflection->SetString(&message, field, OddString());
        break;
      case pb::FieldDescriptor::CPPTYPE_MESSAGE:
        if (depth < 4) MutateSomewhere(*reflection->MutableMessage(&message, field), depth + 1);
        else reflection->ClearField(&message, field);
        break;
    }
  }

  std::mt19937_64 random_;
};

const robot::RobotModel& Robot() {
  static const robot::RobotModel* robot = [] {
    auto model = robot::RobotModel::FromUrdfFile(SourcePath("data/robot/ur5_track.urdf"));
    if (!model.ok()) throw std::runtime_error(std::string(model.status().message()));
    return new robot::RobotModel(*std::move(model));
  }();
  return *robot;
}

template <typename Message>
Message Parsed(const std::string& path) {
  auto text = convert::ReadTextFile(SourcePath(path));
  if (!text.ok()) throw std::runtime_error(std::string(text.status().message()));
  Message message;
  if (!pb::util::JsonStringToMessage(*text, &message).ok()) throw std::runtime_error("cannot parse " + path);
  return message;
}

TEST(JsonMutationFuzz, SceneMutantsAreRefusedClearlyOrUsableByTheCollisionWorld) {
  const v1::Scene original = Parsed<v1::Scene>("data/scenes/mosaic-9.json");
  const auto acm = collision::ComputeAllowedCollisionMatrix(Robot(), ShippedScene("mosaic-9"), {.num_samples = 500, .seed = 3});
  ASSERT_TRUE(acm.ok()) << acm.status();
  Mutator mutator(2026);
  int accepted = 0;
  for (int i = 0; i < kMutantsPerFile; ++i) {
    SCOPED_TRACE(i);
    const JsonOutcome outcome = ConsumeSceneJson(mutator.Mutant(original), Robot(), *acm);
    EXPECT_EQ(outcome.violation, "") << outcome.refusal;
    accepted += outcome.accepted ? 1 : 0;
  }
  std::printf("%d of %d scene mutants accepted\n", accepted, kMutantsPerFile);
  EXPECT_GT(accepted, kMutantsPerFile / 20) << "the mutations are too destructive to test the accepted path";
}

TEST(JsonMutationFuzz, ProcessModelMutantsAreRefusedClearlyOrPlanned) {
  const v1::ProcessModel original = Parsed<v1::ProcessModel>("data/models/kitting-cell.json");
  Mutator mutator(2027);
  int accepted = 0;
  for (int i = 0; i < kMutantsPerFile; ++i) {
    SCOPED_TRACE(i);
    const JsonOutcome outcome = ConsumeProcessModelJson(mutator.Mutant(original));
    EXPECT_EQ(outcome.violation, "") << outcome.refusal;
    accepted += outcome.accepted ? 1 : 0;
  }
  std::printf("%d of %d model mutants accepted\n", accepted, kMutantsPerFile);
  EXPECT_GT(accepted, kMutantsPerFile / 20) << "the mutations are too destructive to test the accepted path";
}

}  // namespace
}  // namespace tandem::testing
