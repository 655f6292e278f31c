#pragma once
// Controllability of a TemporalNetwork read as an STNU: its contingent links are durations the
// environment chooses (a human's task, the end of a robot's task), everything else is ours to schedule.
//
// - Pseudo-controllability: propagation has not squeezed any contingent link, i.e. the network alone
//   still allows every duration in [l, u]. O(links), from the matrix; the timeline planner prunes every
//   child plan that fails it.
// - Dynamic controllability (DC): a strategy exists that schedules our points, reacting to contingent
//   events as they are observed, so that every constraint holds whatever the durations in [l, u]. The
//   timeline planner records only plans that pass it (and, where its domain has deadlines, prunes the
//   partial plans that fail it). Morris's O(n^3) algorithm (P. Morris, "Dynamic controllability and
//   dispatchability relationships", CPAIOR 2014). DC implies pseudo-controllability, which implies
//   consistency.

#include <optional>
#include <vector>

#include "absl/status/status.h"
#include "core/temporal/temporal_network.h"

namespace tandem::temporal {

// The contingent links whose propagated interval Distance(from, to) is narrower than their [l, u] (by more
// than kTimeTolerance), in the order added. Empty means pseudo-controllable. Allocates nothing then.
std::vector<ConstraintId> FindSqueezedContingentLinks(const TemporalNetwork& network);

// OK, or FAILED_PRECONDITION naming every squeezed contingent link with its [l, u] and what is left of it.
absl::Status CheckPseudoControllability(const TemporalNetwork& network);

// The kind of an edge of the STNU's labelled distance graph (Morris & Muscettola 2005).
enum class StnuEdgeKind {
  // t_to - t_from <= weight, from a constraint that is not contingent.
  kRequirement,
  // from = A, to = C of contingent link A => C [l, u], weight l: C may come as early as A + l.
  kLowerCase,
  // from = C, to = A of contingent link A => C [l, u], weight -u: C may come as late as A + u.
  kUpperCase,
};

// One edge of a controllability conflict. `constraint` is the requirement or contingent link it comes from.
struct StnuEdge {
  StnuEdgeKind kind = StnuEdgeKind::kRequirement;
  TimePoint from = kOrigin;
  TimePoint to = kOrigin;
  double weight = 0.0;
  ConstraintId constraint = 0;
};

// Why a network is not dynamically controllable: a semi-reducible negative cycle, i.e. a cycle of the
// labelled distance graph of negative weight that the DC reductions turn into a negative loop. edges[k].to
// == edges[k + 1].from and edges.back().to == edges.front().from. Its contingent links are the durations
// that cannot all be absorbed; its requirements are the constraints to relax (or to turn into waits).
struct ControllabilityConflict {
  std::vector<StnuEdge> edges;
  double weight = 0.0;
};

// nullopt if `network` is dynamically controllable, else a semi-reducible negative cycle proving that it
// is not. Contingent links of width at most kTimeTolerance count as fixed durations (requirements).
// O(N^3 log N) for N = points + contingent links as implemented (binary heap; the paper's O(N^3) needs
// O(1) decrease-key).
std::optional<ControllabilityConflict> FindDynamicControllabilityConflict(const TemporalNetwork& network);

// OK, or FAILED_PRECONDITION naming the contingent links and constraints of the conflict.
absl::Status CheckDynamicControllability(const TemporalNetwork& network);

}  // namespace tandem::temporal
