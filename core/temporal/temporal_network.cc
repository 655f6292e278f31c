#include "core/temporal/temporal_network.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <functional>
#include <queue>
#include <utility>

#include "core/common/str_cat.h"

namespace tandem::temporal {
namespace {

constexpr int kInitialCapacity = 16;

// "t_to - t_from <= w" for the upper-bound edge of `constraint`, "t_to - t_from >= lb" for its lower-bound
// edge: always in the constraint's own direction, so that the message reads like the model.
std::string DescribeEdge(const TemporalNetwork& network, const DistanceEdge& edge, const Constraint& constraint) {
  const bool upper = edge.from == constraint.from && edge.to == constraint.to &&
                     (constraint.from != constraint.to || edge.weight == constraint.bounds.ub);
  std::string text = upper ? StrCat(network.Label(edge.to), " - ", network.Label(edge.from), " <= ", edge.weight)
                           : StrCat(network.Label(edge.from), " - ", network.Label(edge.to), " >= ", -edge.weight);
  if (edge.constraint == kProposedConstraint) return text + " (the new constraint)";
  return StrCat(text, " (constraint #", edge.constraint, constraint.contingent ? ", contingent" : "", ")");
}

}  // namespace

TemporalNetwork::TemporalNetwork(std::string_view origin_name) {
  Repack(*this, kInitialCapacity);
  AddPoint(origin_name);
}

TemporalNetwork::TemporalNetwork(const TemporalNetwork& other) { *this = other; }

TemporalNetwork& TemporalNetwork::operator=(const TemporalNetwork& other) {
  if (this == &other) return *this;
  Repack(other, std::max(other.num_points_, 1));
  num_points_ = other.num_points_;
  names_ = other.names_;
  name_ends_ = other.name_ends_;
  constraints_ = other.constraints_;
  contingent_links_ = other.contingent_links_;
  contingent_link_ending_at_ = other.contingent_link_ending_at_;
  trail_rows_ = other.trail_rows_;
  trail_values_ = other.trail_values_;
  open_checkpoints_ = other.open_checkpoints_;
  explains_conflicts_ = other.explains_conflicts_;
  rows_.clear();
  return *this;
}

TimePoint TemporalNetwork::AddPoint(std::string_view name) {
  if (static_cast<std::size_t>(num_points_) == stride_) Repack(*this, 2 * num_points_);
  const TimePoint point = num_points_++;
  for (TimePoint other = 0; other < point; ++other) {
    distance_[Index(point, other)] = kInfinity;
    distance_[Index(other, point)] = kInfinity;
  }
  distance_[Index(point, point)] = 0.0;
  names_.append(name);
  name_ends_.push_back(static_cast<std::uint32_t>(names_.size()));
  contingent_link_ending_at_.push_back(-1);
  return point;
}

void TemporalNetwork::Reserve(int points) {
  if (static_cast<std::size_t>(points) > stride_) Repack(*this, points);
}

void TemporalNetwork::Repack(const TemporalNetwork& source, int capacity) {
  // Rows padded to a multiple of 4 entries for RelaxRows().
  const std::size_t new_stride = (static_cast<std::size_t>(capacity) + 3) / 4 * 4;
  std::vector<double> resized(new_stride * new_stride, kInfinity);
  for (std::size_t row = 0; row < static_cast<std::size_t>(source.num_points_); ++row) {
    std::copy_n(source.distance_.begin() + static_cast<std::ptrdiff_t>(row * source.stride_), source.num_points_,
                resized.begin() + static_cast<std::ptrdiff_t>(row * new_stride));
  }
  distance_ = std::move(resized);
  stride_ = new_stride;
}

std::string_view TemporalNetwork::name(TimePoint point) const {
  const std::uint32_t begin = point == 0 ? 0 : name_ends_[point - 1];
  return std::string_view(names_).substr(begin, name_ends_[point] - begin);
}

std::string TemporalNetwork::Label(TimePoint point) const {
  std::string_view label = name(point);
  return label.empty() ? StrCat("t", point) : std::string(label);
}

absl::Status TemporalNetwork::CheckConstraint(TimePoint from, TimePoint to, double lb, double ub) const {
  for (TimePoint point : {from, to}) {
    if (point < 0 || point >= num_points_) {
      return absl::InvalidArgumentError(
          StrCat("time point ", point, " does not exist (the network has ", num_points_, " points)"));
    }
  }
  const std::string what = StrCat(Label(to), " - ", Label(from), " in [", lb, ", ", ub, "]");
  if (std::isnan(lb) || std::isnan(ub) || lb == kInfinity || ub == -kInfinity) {
    return absl::InvalidArgumentError(StrCat(what, ": bounds must be numbers, lb < +inf and ub > -inf"));
  }
  if (lb > ub) return absl::InvalidArgumentError(StrCat(what, ": lb > ub"));
  return absl::OkStatus();
}

absl::Status TemporalNetwork::AddConstraint(TimePoint from, TimePoint to, double lb, double ub) {
  if (auto status = CheckConstraint(from, to, lb, ub); !status.ok()) return status;
  if (!Admits(from, to, lb, ub)) return Inconsistent(from, to, lb, ub, /*contingent=*/false);
  // Admits() compared [lb, ub] with the matrix before either edge; the second edge stays consistent
  // after the first because the first only lowers UpperBound(from, to) to ub >= lb.
  const bool upper_changed = Tighten(from, to, ub);
  const bool lower_changed = Tighten(to, from, -lb);
  if (upper_changed || lower_changed) constraints_.push_back({from, to, {lb, ub}, false});
  return absl::OkStatus();
}

absl::Status TemporalNetwork::AddContingentLink(TimePoint from, TimePoint to, double lb, double ub) {
  if (auto status = CheckConstraint(from, to, lb, ub); !status.ok()) return status;
  const std::string what = StrCat("contingent link ", Label(to), " - ", Label(from), " in [", lb, ", ", ub, "]");
  if (!(lb >= 0.0 && ub < kInfinity)) {
    return absl::InvalidArgumentError(StrCat(what, ": bounds must satisfy 0 <= lb <= ub < inf"));
  }
  if (from == to || to == kOrigin) {
    return absl::InvalidArgumentError(StrCat(what, ": must join two different points and not end at the origin"));
  }
  if (ConstraintId other = contingent_link_ending_at_[to]; other >= 0) {
    return absl::InvalidArgumentError(StrCat(what, ": ", Label(to), " already ends contingent link #", other));
  }
  if (!Admits(from, to, lb, ub)) return Inconsistent(from, to, lb, ub, /*contingent=*/true);
  Tighten(from, to, ub);
  Tighten(to, from, -lb);
  const auto id = static_cast<ConstraintId>(constraints_.size());
  constraints_.push_back({from, to, {lb, ub}, true});
  contingent_links_.push_back(id);
  contingent_link_ending_at_[to] = id;
  return absl::OkStatus();
}

bool TemporalNetwork::Admits(TimePoint from, TimePoint to, double lb, double ub) const {
  return lb <= UpperBound(from, to) + kTimeTolerance && -ub <= UpperBound(to, from) + kTimeTolerance;
}

bool TemporalNetwork::Tighten(TimePoint from, TimePoint to, double weight) {
  if (!(weight < UpperBound(from, to))) return false;
  // Only a path i -> from -> to -> j can get shorter, and then i -> to gets shorter too: collect those
  // rows first, so the update touches nothing else. Row `to` goes last because the others read it.
  rows_.clear();
  bool row_to_improves = false;
  for (TimePoint i = 0; i < num_points_; ++i) {
    const double through = UpperBound(i, from) + weight;
    if (!(through < UpperBound(i, to))) continue;
    if (i == to) {
      row_to_improves = true;  // only through a cycle within the tolerance
    } else {
      rows_.push_back({i, through});
    }
  }
  if (row_to_improves) rows_.push_back({to, UpperBound(to, from) + weight});
  RelaxRows(to, /*record=*/open_checkpoints_ > 0);
  rows_.clear();
  return true;
}

void TemporalNetwork::RelaxRows(TimePoint to, bool record) {
  // Every column of the collected rows, in blocks of 4 that the compiler turns into vector min: cheaper
  // than picking the improved columns. Columns that do not improve keep their value (the minimum), and so
  // do the padding columns past num_points_, which nobody reads. Recording saves each row whole before
  // (a memcpy): a precedence typically changes a third of the entries of the rows it touches, so saving
  // entries one by one would cost more in time and not much less in memory.
  const double* onward = distance_.data() + static_cast<std::size_t>(to) * stride_;
  const std::size_t end = (static_cast<std::size_t>(num_points_) + 3) / 4 * 4;
  for (const Improved& row : rows_) {
    double* entries = distance_.data() + static_cast<std::size_t>(row.point) * stride_;
    if (record) {
      trail_rows_.push_back({static_cast<std::uint32_t>(row.point), static_cast<std::uint32_t>(num_points_)});
      trail_values_.insert(trail_values_.end(), entries, entries + num_points_);
    }
    const double through = row.distance;
    for (std::size_t j = 0; j < end; j += 4) {
      const double c0 = through + onward[j], c1 = through + onward[j + 1];
      const double c2 = through + onward[j + 2], c3 = through + onward[j + 3];
      const double e0 = entries[j], e1 = entries[j + 1], e2 = entries[j + 2], e3 = entries[j + 3];
      entries[j] = c0 < e0 ? c0 : e0;
      entries[j + 1] = c1 < e1 ? c1 : e1;
      entries[j + 2] = c2 < e2 ? c2 : e2;
      entries[j + 3] = c3 < e3 ? c3 : e3;
    }
    // The diagonal stays 0: a cycle within the tolerance must not turn into a negative self-distance.
    entries[row.point] = 0.0;
  }
}

NetworkCheckpoint TemporalNetwork::Checkpoint() {
  return {trail_rows_.size(), trail_values_.size(), num_points_, static_cast<int>(constraints_.size()),
          open_checkpoints_++};
}

void TemporalNetwork::Rollback(const NetworkCheckpoint& checkpoint) {
  assert(checkpoint.depth < open_checkpoints_ && checkpoint.trail_rows <= trail_rows_.size());
  std::size_t offset = trail_values_.size();
  for (std::size_t k = trail_rows_.size(); k-- > checkpoint.trail_rows;) {
    const TrailRow& saved = trail_rows_[k];
    offset -= saved.length;
    std::copy_n(trail_values_.begin() + static_cast<std::ptrdiff_t>(offset), saved.length,
                distance_.begin() + static_cast<std::ptrdiff_t>(saved.row * stride_));
  }
  trail_rows_.resize(checkpoint.trail_rows);
  trail_values_.resize(checkpoint.trail_values);
  while (!contingent_links_.empty() && contingent_links_.back() >= checkpoint.num_constraints) {
    const TimePoint end = constraints_[contingent_links_.back()].to;
    if (end < checkpoint.num_points) contingent_link_ending_at_[end] = -1;
    contingent_links_.pop_back();
  }
  constraints_.resize(checkpoint.num_constraints);
  // Rows and columns of removed points need no restoring: AddPoint() initializes them again.
  num_points_ = checkpoint.num_points;
  name_ends_.resize(checkpoint.num_points);
  names_.resize(name_ends_.back());
  contingent_link_ending_at_.resize(checkpoint.num_points);
  Commit(checkpoint);
}

void TemporalNetwork::Commit(const NetworkCheckpoint& checkpoint) {
  assert(checkpoint.depth < open_checkpoints_);
  open_checkpoints_ = checkpoint.depth;
  if (open_checkpoints_ == 0) {
    trail_rows_.clear();
    trail_values_.clear();
  }
}

std::vector<DistanceEdge> TemporalNetwork::ShortestPath(TimePoint from, TimePoint to) const {
  // Dijkstra on the stored constraints with the edge weights reduced by the potential UpperBound(., to):
  // w + UpperBound(y, to) - UpperBound(x, to) >= 0, and the reduced length of a path from `from` to `to`
  // is its length minus UpperBound(from, to), so the shortest reduced path is a shortest path.
  std::vector<std::vector<DistanceEdge>> out(num_points_);
  for (ConstraintId id = 0; id < static_cast<ConstraintId>(constraints_.size()); ++id) {
    const Constraint& c = constraints_[id];
    if (c.bounds.ub < kInfinity) out[c.from].push_back({c.from, c.to, c.bounds.ub, id});
    if (c.bounds.lb > -kInfinity) out[c.to].push_back({c.to, c.from, -c.bounds.lb, id});
  }
  std::vector<double> reduced(num_points_, kInfinity);
  std::vector<DistanceEdge> reached_by(num_points_);
  using Entry = std::pair<double, TimePoint>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  reduced[from] = 0.0;
  queue.push({0.0, from});
  while (!queue.empty()) {
    auto [length, x] = queue.top();
    queue.pop();
    if (x == to) break;
    if (length > reduced[x]) continue;
    for (const DistanceEdge& edge : out[x]) {
      if (UpperBound(edge.to, to) == kInfinity) continue;  // cannot lead to `to`
      const double step = std::max(0.0, edge.weight + UpperBound(edge.to, to) - UpperBound(x, to));
      if (length + step < reduced[edge.to]) {
        reduced[edge.to] = length + step;
        reached_by[edge.to] = edge;
        queue.push({length + step, edge.to});
      }
    }
  }
  std::vector<DistanceEdge> path;
  if (reduced[to] == kInfinity) return path;  // unreachable: the matrix says otherwise, so never
  for (TimePoint x = to; x != from; x = reached_by[x].from) path.push_back(reached_by[x]);
  std::reverse(path.begin(), path.end());
  return path;
}

NegativeCycle TemporalNetwork::ExplainConflict(TimePoint from, TimePoint to, double lb, double ub) const {
  NegativeCycle cycle;
  if (Admits(from, to, lb, ub)) return cycle;
  // The violated edge of the new constraint, then the network's shortest path back to its start.
  const DistanceEdge violated = -ub > UpperBound(to, from) + kTimeTolerance
                                    ? DistanceEdge{from, to, ub, kProposedConstraint}
                                    : DistanceEdge{to, from, -lb, kProposedConstraint};
  cycle.edges.push_back(violated);
  if (violated.to != violated.from) {
    for (const DistanceEdge& edge : ShortestPath(violated.to, violated.from)) cycle.edges.push_back(edge);
  }
  for (const DistanceEdge& edge : cycle.edges) cycle.weight += edge.weight;
  return cycle;
}

absl::Status TemporalNetwork::Inconsistent(TimePoint from, TimePoint to, double lb, double ub,
                                           bool contingent) const {
  if (!explains_conflicts_) {
    return absl::FailedPreconditionError("the network refuses the constraint (explanations are off)");
  }
  const NegativeCycle cycle = ExplainConflict(from, to, lb, ub);
  const Constraint proposed{from, to, {lb, ub}, contingent};
  std::string points;
  std::string edges;
  for (const DistanceEdge& edge : cycle.edges) {
    points += StrCat(Label(edge.from), " -> ");
    const Constraint& constraint = edge.constraint == kProposedConstraint ? proposed : constraints_[edge.constraint];
    edges += StrCat(edges.empty() ? "" : "; ", DescribeEdge(*this, edge, constraint));
  }
  points += Label(cycle.edges.front().from);
  return absl::FailedPreconditionError(
      StrCat(contingent ? "contingent link " : "", Label(to), " - ", Label(from), " in [", lb, ", ", ub,
             "] is inconsistent with the network (allowed: [", Distance(from, to).lb, ", ", Distance(from, to).ub,
             "]): it closes a negative cycle of weight ", cycle.weight, ": ", points, ", i.e. ", edges));
}

}  // namespace tandem::temporal
