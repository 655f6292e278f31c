#pragma once
// A partial plan of the timeline planner: the tokens placed so far, the order of the tokens on each
// exclusive timeline, and the temporal network of all their time points. Refining it (applying a rule's
// alternative, placing a token in its timeline's sequence) adds tokens and constraints; a refinement the
// network rejects leaves the plan unusable, so callers refine a copy.

#include <cstddef>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/temporal/temporal_network.h"
#include "core/timeline/domain.h"

namespace tandem::timeline {

struct Token {
  ValueRef value;
  temporal::TimePoint start = temporal::kOrigin;
  temporal::TimePoint end = temporal::kOrigin;
  bool expanded = false;  // its rule has been applied (or it has none)
  bool sequenced = false; // placed in its timeline's sequence (always true on non-exclusive variables)
};

// Indices derived once per domain and shared by every plan of a search.
struct DomainIndex {
  explicit DomainIndex(const Domain& domain);
  const Domain& domain;
  // rule_of[sv][value]: index into domain.rules, or -1.
  std::vector<std::vector<int>> rule_of;
  // Hierarchy level of each state variable: 0 for goal variables, +1 per rule from trigger to body.
  std::vector<int> level;
  // overlap_cost[first sv][first value] -> list of (second value ref, cost).
  std::vector<std::vector<std::vector<std::pair<ValueRef, double>>>> overlap_cost;
  // orderings touching each value: (other value, min gap, this value is the `after` one).
  struct OrderingEdge {
    ValueRef other;
    double min_gap;
    bool this_after;
  };
  std::vector<std::vector<std::vector<OrderingEdge>>> orderings_of;
  // exclusions_of[sv][value]: the values its tokens may not overlap (both directions of each exclusion).
  std::vector<std::vector<std::vector<ValueRef>>> exclusions_of;
  std::vector<int> exclusive_variables;
  // Weights of the exclusive timelines (summing to 1) for the makespan bound of three or more: the
  // makespan is at least any weighted mean of the loads, and these weights make that mean largest on the
  // whole domain (the LP relaxation's dual, found by subgradient ascent); kept for every partial plan.
  std::vector<double> load_weights;  // per state variable; 0 for non-exclusive ones
};

// Objective values of a plan, each a cost so far plus a projection of what is still open.
struct Estimate {
  double makespan = 0.0;  // f_d: a lower bound on the expected makespan of any completion
  double synergy = 0.0;   // f_s: overlap costs of sequenced tokens in the expected schedule
  double imbalance = 0.0; // spread of the exclusive timelines' loads (HR balancing)
  double load_so_far = 0.0;  // the largest load already placed on one exclusive timeline
};

// The state to return to with PartialPlan::Rollback(); only valid for the plan that made it.
struct PlanCheckpoint {
  temporal::NetworkCheckpoint network;
  std::size_t tokens = 0;
  std::size_t changes = 0;
  std::size_t expected_edges = 0;
  std::size_t expected_trail = 0;
};

class PartialPlan {
 public:
  // The plan holding the domain's goal tokens, unexpanded.
  static absl::StatusOr<PartialPlan> Initial(std::shared_ptr<const DomainIndex> index);

  const std::vector<Token>& tokens() const { return tokens_; }
  const temporal::TemporalNetwork& network() const { return network_; }
  // The sequence of an exclusive variable's placed tokens, in time order.
  const std::vector<int>& sequence(int state_variable) const { return sequences_[state_variable]; }
  const DomainIndex& index() const { return *index_; }

  // Applies alternative `alternative` of the rule of unexpanded token `token`: adds its body tokens and
  // relations. FAILED_PRECONDITION when the network becomes inconsistent.
  absl::Status Expand(int token, int alternative);
  // Places unsequenced token `token` of an exclusive variable at `position` of its sequence (0 = first).
  absl::Status Sequence(int token, int position);
  // Two sequenced tokens of excluded values whose times may still overlap, neither ordered before the
  // other by the network (the lowest first token index first); nullopt when every such pair is ordered.
  std::optional<std::pair<int, int>> UnseparatedPair() const;
  // Orders token `before` to end no later than token `after` starts, as their exclusion asks.
  absl::Status Separate(int before, int after);

  // Whether a refused refinement's status explains the conflict (TemporalNetwork::set_explains_conflicts).
  void set_explains_conflicts(bool explains) { network_.set_explains_conflicts(explains); }

  // Records every refinement from now on so that Rollback() undoes it exactly; checkpoints nest (LIFO).
  PlanCheckpoint Checkpoint();
  // Restores the plan to `checkpoint` (tokens, sequences, network) and closes it and every later one.
  void Rollback(const PlanCheckpoint& checkpoint);

  // Expected earliest start of every time point: the longest path from the origin where each token takes
  // its expected duration (and every other constraint its lower bound). Kept up to date by every
  // refinement (only the times a new edge raises are touched), so reading it costs nothing.
  const std::vector<double>& ExpectedTimes() const { return expected_time_; }
  Estimate Evaluate() const;

 private:
  explicit PartialPlan(std::shared_ptr<const DomainIndex> index);
  // Adds a token of `value`; with `shared`, it takes that token's time points (an equals relation).
  absl::StatusOr<int> AddToken(ValueRef value, const Token* shared);
  double MakespanBound(const std::vector<double>& load) const;
  // Brings ExpectedTimes() up to the network's points, constraints and the plan's tokens.
  void UpdateExpectedTimes();
  void AddExpectedEdge(temporal::TimePoint from, temporal::TimePoint to, double weight);

  // A flag set on an existing token since the oldest open checkpoint: its rule applied (position < 0) or
  // its place in its sequence (position >= 0). Tokens added since are undone by truncation instead.
  struct Change {
    int token;
    int position;
  };
  void Note(Change change) {
    if (network_.recording()) changes_.push_back(change);
  }

  std::shared_ptr<const DomainIndex> index_;
  std::vector<Token> tokens_;
  std::vector<Change> changes_;
  std::vector<std::vector<int>> sequences_;
  std::vector<std::vector<int>> tokens_of_value_;  // flattened: per (sv, value) index
  std::vector<int> value_offset_;                  // start of each sv's values in tokens_of_value_
  std::vector<int> tokens_per_variable_;
  temporal::TemporalNetwork network_;

  // The graph of ExpectedTimes(): an edge t_to >= t_from + weight per finite lower bound of a stored
  // constraint and per token (its expected duration), as singly linked lists per point in one array so
  // that a copy is a memcpy and a rollback pops edges off the end.
  struct ExpectedEdge {
    temporal::TimePoint from;
    temporal::TimePoint to;
    double weight;
    int next;  // the next edge out of `from`, -1 at the end
  };
  std::vector<ExpectedEdge> expected_edges_;
  std::vector<int> first_expected_edge_;  // per point, -1 if none
  std::vector<double> expected_time_;
  std::size_t expected_constraints_ = 0;  // constraints() already in the graph
  std::size_t expected_tokens_ = 0;       // tokens already in the graph
  // Times raised since the oldest open checkpoint: (point, time before).
  std::vector<std::pair<temporal::TimePoint, double>> expected_trail_;
  std::vector<temporal::TimePoint> expected_queue_;  // scratch, empty between calls
};

}  // namespace tandem::timeline
