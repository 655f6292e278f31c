#pragma once
// A simple temporal network (STN) of time points with distance constraints t_j - t_i in [lb, ub], some of
// them contingent links (durations that the environment, not the planner, chooses). It keeps the
// all-pairs shortest-path matrix of its distance graph up to date after every addition, so that the
// timeline planner's queries (earliest/latest times, may-overlap, entailed precedence) are O(1) reads.
//
// Costs, n = num_points(): AddPoint O(n) amortized; AddConstraint O(n) to find the rows the new edge
// improves plus O(n) per such row (only those rows are touched; never a full recomputation); a copy is a
// memcpy of the matrix; Checkpoint() O(1), Rollback() a memcpy per row changed since. A refused addition
// also builds its explanation unless set_explains_conflicts(false): Admits() answers without one.
//
// The timeline planner evaluates a node's children in place (Checkpoint, refine, evaluate, Rollback) and
// keeps in each fringe node a stored ancestor and the few resolvers from it, replaying them on a copy when
// the node is popped. The trail undoes in LIFO order only, which suits evaluating children in turn, not a
// best-first fringe.
//
// Times are in seconds. Point 0 is the origin (time 0 of the plan); points are created unconstrained, so
// bound them from the origin (e.g. [0, horizon]) when they must lie within the plan.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"

namespace tandem::temporal {

// An absent bound (lb = -kInfinity, ub = kInfinity), and the distance between unrelated points.
inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

// A cycle of the distance graph counts as negative only below -kTimeTolerance (1 ns), so that durations
// such as 1.1 + 2.1 = 3.2 that differ from their sum by a rounding error do not make a network
// inconsistent; entailment and controllability queries use the same tolerance.
inline constexpr double kTimeTolerance = 1e-9;

// Index of a time point in its network; points are numbered 0, 1, ... in creation order.
using TimePoint = int;
inline constexpr TimePoint kOrigin = 0;

// Index of a constraint in TemporalNetwork::constraints().
using ConstraintId = int;
// Stands for the constraint being added (not part of the network) in a NegativeCycle.
inline constexpr ConstraintId kProposedConstraint = -1;

// A closed interval of times or durations; lb may be -inf and ub +inf.
struct Interval {
  double lb = -kInfinity;
  double ub = kInfinity;
};

// t_to - t_from in bounds. A contingent link is a duration chosen by the environment (a human's task, the
// end of a robot's task) within bounds, 0 <= lb <= ub < inf.
struct Constraint {
  TimePoint from = kOrigin;
  TimePoint to = kOrigin;
  Interval bounds;
  bool contingent = false;
};

// An edge of the distance graph, t_to - t_from <= weight. It is the upper bound of `constraint` when it
// runs from the constraint's `from` to its `to`, the lower bound (weight -lb) when it runs backwards.
struct DistanceEdge {
  TimePoint from = kOrigin;
  TimePoint to = kOrigin;
  double weight = 0.0;
  ConstraintId constraint = kProposedConstraint;
};

// A cycle of negative total weight: edges[k].to == edges[k + 1].from and edges.back().to ==
// edges.front().from. No schedule satisfies all its constraints.
struct NegativeCycle {
  std::vector<DistanceEdge> edges;
  double weight = 0.0;
};

// The state to return to with TemporalNetwork::Rollback(). Only valid for the network that made it.
struct NetworkCheckpoint {
  std::size_t trail_rows = 0;
  std::size_t trail_values = 0;
  int num_points = 0;
  int num_constraints = 0;
  int depth = 0;  // checkpoints open before this one
};

// An STN with contingent links, kept consistent: an addition that would make it inconsistent is refused
// and leaves it unchanged. Copyable; a copy is independent of the original (open checkpoints included).
//
// Query arguments are not checked (hot path): points must be in [0, num_points()). Additions check theirs
// and return INVALID_ARGUMENT naming the bad value.
class TemporalNetwork {
 public:
  // A network holding only the origin, whose label is `origin_name`.
  explicit TemporalNetwork(std::string_view origin_name = "origin");
  // A copy holds the points there are, not the capacity reserved (a search copies networks often and
  // rarely adds points to the copy); moves keep everything.
  TemporalNetwork(const TemporalNetwork& other);
  TemporalNetwork& operator=(const TemporalNetwork& other);
  TemporalNetwork(TemporalNetwork&&) noexcept = default;
  TemporalNetwork& operator=(TemporalNetwork&&) noexcept = default;

  // Adds an unconstrained time point; `name` labels it in messages (e.g. "end(PickPlace_A1)").
  TimePoint AddPoint(std::string_view name = {});
  // Sizes the matrix for `points` points so that no AddPoint() reallocates it (a copy drops the room).
  void Reserve(int points);

  // Adds t_to - t_from in [lb, ub]. FAILED_PRECONDITION if the network would become inconsistent; the
  // message lists the negative cycle the constraint would close (points and constraints on it), and the
  // network is unchanged. A constraint the network already entails is not stored.
  absl::Status AddConstraint(TimePoint from, TimePoint to, double lb, double ub);
  // Adds the contingent link t_to - t_from in [lb, ub], 0 <= lb <= ub < inf: the network propagates it
  // like a constraint, and the controllability checks (controllability.h) require that every duration in
  // [lb, ub] remains possible. `to` may end only one contingent link and may not be the origin.
  absl::Status AddContingentLink(TimePoint from, TimePoint to, double lb, double ub);

  // Whether adding t_to - t_from in [lb, ub] would keep the network consistent, i.e. whether [lb, ub]
  // meets Distance(from, to). O(1).
  bool Admits(TimePoint from, TimePoint to, double lb, double ub) const;
  // The negative cycle that adding t_to - t_from in [lb, ub] would close; its first edge is the new
  // constraint's (constraint kProposedConstraint), the rest a shortest path of the network. Empty when
  // Admits(from, to, lb, ub). O(E log n) for E stored constraints: for explanations, not for search.
  NegativeCycle ExplainConflict(TimePoint from, TimePoint to, double lb, double ub) const;

  // The number of points, the origin included.
  int num_points() const { return num_points_; }
  // What the distance matrix holds in memory (it dominates a network's size).
  std::size_t MatrixBytes() const { return distance_.capacity() * sizeof(double); }
  // The label given at creation; empty if none was given.
  std::string_view name(TimePoint point) const;
  // The name, or "t<index>" for an unnamed point: what messages show.
  std::string Label(TimePoint point) const;

  // The bounds on t_to - t_from that every schedule satisfies and each of which some schedule reaches.
  Interval Distance(TimePoint from, TimePoint to) const { return {-UpperBound(to, from), UpperBound(from, to)}; }
  // The largest t_to - t_from of any schedule (+inf if unbounded): one read of the matrix.
  double UpperBound(TimePoint from, TimePoint to) const { return distance_[Index(from, to)]; }
  // Earliest and latest time of `point` (from the origin), possibly -inf / +inf.
  double Earliest(TimePoint point) const { return -UpperBound(point, kOrigin); }
  double Latest(TimePoint point) const { return UpperBound(kOrigin, point); }
  // Every schedule has t_before <= t_after.
  bool IsPrecedenceEntailed(TimePoint before, TimePoint after) const {
    return UpperBound(after, before) <= kTimeTolerance;
  }
  // Some schedule has t_before <= t_after, i.e. AddConstraint(before, after, 0, inf) would succeed.
  bool IsPrecedencePossible(TimePoint before, TimePoint after) const {
    return UpperBound(before, after) >= -kTimeTolerance;
  }

  // Every stored constraint and contingent link, in the order added.
  const std::vector<Constraint>& constraints() const { return constraints_; }
  // The ids of the contingent links among constraints(), in the order added.
  std::span<const ConstraintId> contingent_links() const { return contingent_links_; }

  // Whether a refused addition's status explains the negative cycle (the default) or only says that the
  // network refused it: a search that tries many refinements and drops the refused ones needs no
  // explanation and should not pay for one (a shortest-path search and the labels of every point on it).
  void set_explains_conflicts(bool explains) { explains_conflicts_ = explains; }
  // Whether a checkpoint is open, i.e. changes are being recorded for Rollback().
  bool recording() const { return open_checkpoints_ > 0; }

  // Starts recording changes so that Rollback() can undo everything added from now on. Checkpoints nest.
  NetworkCheckpoint Checkpoint();
  // Restores the network to `checkpoint` exactly (points, constraints and matrix) and closes it and every
  // checkpoint taken after it. `checkpoint` must be open.
  void Rollback(const NetworkCheckpoint& checkpoint);
  // Keeps the changes made since `checkpoint` and closes it and every later one; once no checkpoint is
  // open, the network stops recording and empties its trail.
  void Commit(const NetworkCheckpoint& checkpoint);

 private:
  // A row of the matrix saved before an update, to restore on Rollback(): its first `length` entries
  // are in trail_values_, after those of the rows saved before it.
  struct TrailRow {
    std::uint32_t row;
    std::uint32_t length;
  };
  // A row the new edge improves, with the length of the path from it through the new edge.
  struct Improved {
    int point;
    double distance;
  };

  std::size_t Index(TimePoint from, TimePoint to) const {
    return static_cast<std::size_t>(from) * stride_ + static_cast<std::size_t>(to);
  }
  absl::Status CheckConstraint(TimePoint from, TimePoint to, double lb, double ub) const;
  // Adds the edge t_to - t_from <= weight to the matrix; true if any entry changed.
  bool Tighten(TimePoint from, TimePoint to, double weight);
  // Updates the collected rows_ with the paths through the new edge into `to`; saves them first if `record`.
  void RelaxRows(TimePoint to, bool record);
  absl::Status Inconsistent(TimePoint from, TimePoint to, double lb, double ub, bool contingent) const;
  // A shortest path from `from` to `to` over the stored constraints, whose length is UpperBound(from, to).
  std::vector<DistanceEdge> ShortestPath(TimePoint from, TimePoint to) const;
  // Makes this network's matrix the first source.num_points() rows and columns of `source`'s, in rows of
  // room for `capacity` points (>= source.num_points()); `source` may be this network (growing it).
  void Repack(const TemporalNetwork& source, int capacity);

  int num_points_ = 0;
  std::size_t stride_ = 0;  // row length of distance_: the capacity in points
  // distance_[from * stride_ + to] = the largest t_to - t_from, the shortest path from -> to.
  std::vector<double> distance_;
  std::string names_;                    // all labels, concatenated, so that a copy is one memcpy
  std::vector<std::uint32_t> name_ends_;  // end of each point's label in names_
  std::vector<Constraint> constraints_;
  std::vector<ConstraintId> contingent_links_;
  std::vector<ConstraintId> contingent_link_ending_at_;  // per point; -1 if none
  std::vector<TrailRow> trail_rows_;
  std::vector<double> trail_values_;
  int open_checkpoints_ = 0;
  bool explains_conflicts_ = true;
  // Scratch for Tighten(), empty between calls (so copies stay cheap).
  std::vector<Improved> rows_;
};

}  // namespace tandem::temporal
