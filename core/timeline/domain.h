#pragma once
// A timeline-based planning domain, independent of any application: state variables whose values have
// uncertain durations and controllability tags, synchronization rules that make a value require tokens of
// other values (with alternatives), orderings between values, costs of concurrent values and values that
// may not run concurrently. The process
// compiler turns a process model into one of these; the planner knows nothing else.

#include <string>
#include <vector>

#include "core/model/controllability.h"
#include "core/temporal/temporal_network.h"

namespace tandem::timeline {

// Who decides when a token starts and ends: model::Controllability (kUnspecified counts as controllable).
using model::Controllability;

// A value of a state variable, by index.
struct ValueRef {
  int state_variable = 0;
  int value = 0;
  bool operator==(const ValueRef&) const = default;
};

struct Value {
  std::string name;
  // Bounds of a token's duration; contingent (chosen by the world) unless controllable.
  temporal::Interval duration{0.0, temporal::kInfinity};
  // The duration the objectives count (the nominal one).
  double expected_duration = 0.0;
  Controllability controllability = Controllability::kControllable;
  // A token of this value starts no earlier than this (a release time).
  double earliest_start = 0.0;
};

struct StateVariable {
  std::string name;
  std::vector<Value> values;
  // A timeline proper: its tokens never overlap, so each needs a place in its sequence (a scheduling
  // flaw). A non-exclusive variable only collects tokens (e.g. a production target and its tasks).
  bool exclusive = false;
  // The most tokens the variable may ever hold (0: no limit), e.g. 1 for a cube that can be used once.
  int capacity = 0;
};

// How a required (body) token relates in time to the token whose rule required it (the trigger).
enum class Relation {
  kEquals,    // same start and end (the body shares the trigger's time points)
  kDuring,    // trigger.start <= body.start and body.end <= trigger.end
  kContains,  // body.start <= trigger.start and trigger.end <= body.end
  kBefore,    // body.end + gap <= trigger.start
  kAfter,     // trigger.end + gap <= body.start
};

struct Requirement {
  ValueRef value;
  Relation relation = Relation::kEquals;
  temporal::Interval gap{0.0, temporal::kInfinity};  // kBefore / kAfter only
};

// One way to satisfy a rule: all of its requirements.
struct RuleAlternative {
  std::vector<Requirement> requirements;
};

// A token of `trigger` needs one of the alternatives.
struct SynchronizationRule {
  ValueRef trigger;
  std::vector<RuleAlternative> alternatives;
};

// Every token of `before` ends at least min_gap before every token of `after` starts.
struct Ordering {
  ValueRef before;
  ValueRef after;
  double min_gap = 0.0;
};

// Extra cost when tokens of the two values run at the same time in the expected schedule.
struct OverlapCost {
  ValueRef first;
  ValueRef second;
  double cost = 0.0;
};

// Tokens of the two values (of two exclusive variables) never run at the same time: one ends before the
// other starts, in the order the planner chooses (a separation flaw).
struct Exclusion {
  ValueRef first;
  ValueRef second;
};

struct Domain {
  std::vector<StateVariable> state_variables;
  std::vector<SynchronizationRule> rules;
  std::vector<ValueRef> goals;  // tokens the plan must contain
  std::vector<Ordering> orderings;
  std::vector<OverlapCost> overlap_costs;
  std::vector<Exclusion> exclusions;
  double horizon = temporal::kInfinity;  // every token lies in [0, horizon]

  const Value& value(ValueRef ref) const { return state_variables[ref.state_variable].values[ref.value]; }
};

}  // namespace tandem::timeline
