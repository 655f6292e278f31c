#include "core/timeline/partial_plan.h"

#include <algorithm>
#include <cmath>
#include <deque>

#include "core/common/str_cat.h"

namespace tandem::timeline {
namespace {

using temporal::kInfinity;
using temporal::kOrigin;

// Two intervals of the expected schedule overlap by more than this (s) before they count as concurrent.
constexpr double kOverlapTolerance = 1e-6;

// The weights w (w >= 0, sum 1) that make sum_i w_i * fixed_i + sum_choices min_option w_sv * duration
// largest: a lower bound on the makespan for every w, since each completion's makespan is at least the
// w-weighted mean of its loads. Mirror ascent on the simplex from equal weights, keeping the best seen.
std::vector<double> LoadWeights(const Domain& d, const std::vector<int>& exclusive) {
  std::vector<double> weights(d.state_variables.size(), 0.0);
  if (exclusive.empty()) return weights;
  for (int sv : exclusive) weights[sv] = 1.0 / static_cast<double>(exclusive.size());
  if (exclusive.size() <= 2) return weights;  // two timelines have an exact bound of their own
  std::vector<double> fixed(d.state_variables.size(), 0.0);
  std::vector<std::vector<std::pair<int, double>>> choices;
  for (const SynchronizationRule& rule : d.rules) {
    std::vector<std::pair<int, double>> options;
    for (const RuleAlternative& alternative : rule.alternatives) {
      for (const Requirement& requirement : alternative.requirements) {
        if (d.state_variables[requirement.value.state_variable].exclusive) {
          options.emplace_back(requirement.value.state_variable, d.value(requirement.value).expected_duration);
        }
      }
    }
    if (rule.alternatives.size() == 1) {
      for (const auto& [sv, duration] : options) fixed[sv] += duration;
    } else if (!options.empty()) {
      choices.push_back(std::move(options));
    }
  }
  std::vector<double> best = weights;
  double best_value = -1.0;
  std::vector<double> gradient(d.state_variables.size());
  for (int iteration = 0; iteration < 300; ++iteration) {
    double value = 0.0;
    for (int sv : exclusive) {
      gradient[sv] = fixed[sv];
      value += weights[sv] * fixed[sv];
    }
    for (const auto& options : choices) {
      const auto chosen = std::min_element(options.begin(), options.end(), [&](const auto& a, const auto& b) {
        return weights[a.first] * a.second < weights[b.first] * b.second;
      });
      gradient[chosen->first] += chosen->second;
      value += weights[chosen->first] * chosen->second;
    }
    if (value > best_value) {
      best_value = value;
      best = weights;
    }
    if (!(value > 0.0)) break;
    // Timelines loaded above the weighted mean gain weight, the others lose it.
    const double step = 0.2 / std::sqrt(static_cast<double>(iteration) + 1.0);
    double total = 0.0;
    for (int sv : exclusive) {
      weights[sv] *= std::exp(step * (gradient[sv] - value) / value);
      total += weights[sv];
    }
    for (int sv : exclusive) weights[sv] /= total;
  }
  return best;
}

// What open tokens will add to the exclusive variables' loads: a single-alternative rule adds its bodies
// (followed down), a choice its (variable, duration) options, one level deep, which is where the choice of
// worker lives.
struct OpenWork {
  std::vector<double> fixed;                                 // per variable: the load it has for sure
  std::vector<std::vector<std::pair<int, double>>> choices;  // per open choice: (variable, duration) options
  std::vector<ValueRef> forced;  // the open tokens of exclusive variables that `fixed` counts
  // Every token a completion adds to an exclusive variable is in `forced` or one of `choices`: no choice
  // leads to further rules.
  bool complete = true;
};

OpenWork OpenWorkOf(const DomainIndex& index, const std::vector<Token>& tokens, const std::vector<double>& load) {
  const Domain& d = index.domain;
  OpenWork work{load, {}, {}, true};
  std::vector<ValueRef> open;
  for (const Token& token : tokens) {
    if (!token.expanded) open.push_back(token.value);
  }
  for (size_t i = 0; i < open.size(); ++i) {
    const int rule = index.rule_of[open[i].state_variable][open[i].value];
    if (rule < 0) continue;
    const auto& alternatives = d.rules[rule].alternatives;
    if (alternatives.size() == 1) {
      for (const auto& requirement : alternatives[0].requirements) {
        if (d.state_variables[requirement.value.state_variable].exclusive) {
          work.fixed[requirement.value.state_variable] += d.value(requirement.value).expected_duration;
          work.forced.push_back(requirement.value);
        }
        if (index.rule_of[requirement.value.state_variable][requirement.value.value] >= 0) {
          open.push_back(requirement.value);
        }
      }
      continue;
    }
    std::vector<std::pair<int, double>> options;
    for (const auto& alternative : alternatives) {
      for (const auto& requirement : alternative.requirements) {
        if (d.state_variables[requirement.value.state_variable].exclusive) {
          options.emplace_back(requirement.value.state_variable, d.value(requirement.value).expected_duration);
        }
        if (index.rule_of[requirement.value.state_variable][requirement.value.value] >= 0) work.complete = false;
      }
    }
    if (!options.empty()) work.choices.push_back(std::move(options));
  }
  return work;
}

// The time timeline b must stand idle while a works, because of exclusions: each task certain to be on a
// can run beside b's tasks it is not excluded from and beside every open choice that may go to b, and
// for no longer than those take; the rest of it runs while b is idle. 0 when the open work is not known
// in full (a choice leading to further rules could add tasks to b).
double IdleForcedOn(int b, int a, const DomainIndex& index, const std::vector<Token>& tokens, const OpenWork& work) {
  if (!work.complete || index.domain.exclusions.empty()) return 0.0;
  const Domain& d = index.domain;
  std::vector<ValueRef> on_a;
  std::vector<double> on_b(d.state_variables[b].values.size(), 0.0);  // per value of b: its certain duration
  double certain_b = 0.0;
  const auto add = [&](ValueRef value) {
    if (value.state_variable == a) on_a.push_back(value);
    if (value.state_variable != b) return;
    on_b[value.value] += d.value(value).expected_duration;
    certain_b += d.value(value).expected_duration;
  };
  for (const Token& token : tokens) add(token.value);
  for (const ValueRef& value : work.forced) add(value);
  double open_b = 0.0;  // the most the open choices can put on b
  for (const auto& options : work.choices) {
    double longest = 0.0;
    for (const auto& [sv, duration] : options) {
      if (sv == b) longest = std::max(longest, duration);
    }
    open_b += longest;
  }
  double idle = 0.0;
  for (const ValueRef& value : on_a) {
    double beside = certain_b + open_b;
    for (const ValueRef& excluded : index.exclusions_of[value.state_variable][value.value]) {
      if (excluded.state_variable == b) beside -= on_b[excluded.value];
    }
    idle += std::max(0.0, d.value(value).expected_duration - beside);
  }
  return idle;
}

// Two timelines a and b: the fractional min-max of their loads (bisection on the makespan with a greedy
// fill by duration ratio), and a bound by counting; each timeline's load includes the time exclusions
// force it to stand idle.
double TwoTimelineBound(int a, int b, const OpenWork& work, double idle_a, double idle_b) {
  double base[2] = {work.fixed[a] + idle_a, work.fixed[b] + idle_b};
  std::vector<std::pair<double, double>> shared;
  for (const auto& options : work.choices) {
    double da = kInfinity;
    double db = kInfinity;
    for (const auto& [sv, duration] : options) (sv == a ? da : db) = std::min(sv == a ? da : db, duration);
    if (std::isfinite(da) && std::isfinite(db)) {
      shared.emplace_back(da, db);
    } else {
      base[std::isfinite(da) ? 0 : 1] += std::isfinite(da) ? da : db;
    }
  }
  std::sort(shared.begin(), shared.end(),
            [](const auto& x, const auto& y) { return x.first * y.second < y.first * x.second; });
  auto feasible = [&](double c) {
    double load_a = base[0];
    double load_b = base[1];
    if (load_a > c || load_b > c) return false;
    for (const auto& [da, db] : shared) {
      const double share = da > 0.0 ? std::clamp((c - load_a) / da, 0.0, 1.0) : 1.0;
      load_a += share * da;
      load_b += (1.0 - share) * db;
    }
    return load_b <= c + 1e-9;
  };
  double low = std::max(base[0], base[1]);
  double high = low;
  for (const auto& [da, db] : shared) high += std::min(da, db);
  for (int iteration = 0; iteration < 60 && high - low > 1e-7; ++iteration) {
    const double middle = 0.5 * (low + high);
    (feasible(middle) ? high : low) = middle;
  }
  // The fractional bound splits one choice between the timelines, which is far from the truth when the
  // choices are alike (then the split is worth most of a task). Counting fixes that: if timeline b takes
  // k of the n choices, its load is at least its k shortest ones and a's at least a's n - k shortest.
  std::vector<double> on_a;
  std::vector<double> on_b;
  for (const auto& [da, db] : shared) {
    on_a.push_back(da);
    on_b.push_back(db);
  }
  std::sort(on_a.begin(), on_a.end());
  std::sort(on_b.begin(), on_b.end());
  const size_t n = shared.size();
  std::vector<double> shortest_a(n + 1, 0.0);  // shortest_a[m]: the m shortest on a, summed
  for (size_t m = 0; m < n; ++m) shortest_a[m + 1] = shortest_a[m] + on_a[m];
  double by_count = kInfinity;
  double load_b = base[1];
  for (size_t k = 0; k <= n; ++k) {
    by_count = std::min(by_count, std::max(load_b, base[0] + shortest_a[n - k]));
    if (k < n) load_b += on_b[k];
  }
  return std::max(high, by_count);
}

// More timelines: the weighted mean load (DomainIndex::load_weights), each open choice at its cheapest
// weighted option.
double MeanLoadBound(const DomainIndex& index, const OpenWork& work) {
  const std::vector<double>& weights = index.load_weights;
  double mean = 0.0;
  for (int sv : index.exclusive_variables) mean += weights[sv] * work.fixed[sv];
  for (const auto& options : work.choices) {
    double cheapest = kInfinity;
    for (const auto& [sv, duration] : options) cheapest = std::min(cheapest, weights[sv] * duration);
    mean += cheapest;
  }
  return mean;
}

}  // namespace

DomainIndex::DomainIndex(const Domain& d) : domain(d) {
  const int variables = static_cast<int>(d.state_variables.size());
  rule_of.resize(variables);
  orderings_of.resize(variables);
  exclusions_of.resize(variables);
  overlap_cost.resize(variables);
  for (int sv = 0; sv < variables; ++sv) {
    const size_t values = d.state_variables[sv].values.size();
    rule_of[sv].assign(values, -1);
    orderings_of[sv].resize(values);
    exclusions_of[sv].resize(values);
    overlap_cost[sv].resize(values);
    if (d.state_variables[sv].exclusive) exclusive_variables.push_back(sv);
  }
  for (size_t r = 0; r < d.rules.size(); ++r) {
    rule_of[d.rules[r].trigger.state_variable][d.rules[r].trigger.value] = static_cast<int>(r);
  }
  for (const Ordering& ordering : d.orderings) {
    orderings_of[ordering.after.state_variable][ordering.after.value].push_back({ordering.before, ordering.min_gap, true});
    orderings_of[ordering.before.state_variable][ordering.before.value].push_back({ordering.after, ordering.min_gap, false});
  }
  // Each excluded value once, however often a caller's model repeats the pair: the makespan bound subtracts
  // what a value may not run beside, and a repeat would subtract it twice.
  const auto exclude = [&](ValueRef value, ValueRef excluded) {
    std::vector<ValueRef>& of = exclusions_of[value.state_variable][value.value];
    if (std::find(of.begin(), of.end(), excluded) == of.end()) of.push_back(excluded);
  };
  for (const Exclusion& exclusion : d.exclusions) {
    exclude(exclusion.first, exclusion.second);
    exclude(exclusion.second, exclusion.first);
  }
  for (const OverlapCost& cost : d.overlap_costs) {
    overlap_cost[cost.first.state_variable][cost.first.value].push_back({cost.second, cost.cost});
  }
  // Hierarchy: breadth-first from the goals' variables along trigger -> body edges; a variable reached
  // at several depths takes the deepest, so that every body sits below every trigger that requires it.
  level.assign(variables, -1);
  std::deque<int> queue;
  for (const ValueRef& goal : d.goals) {
    if (level[goal.state_variable] < 0) {
      level[goal.state_variable] = 0;
      queue.push_back(goal.state_variable);
    }
  }
  for (int guard = 0; !queue.empty() && guard < variables * variables + 1; ++guard) {
    const int sv = queue.front();
    queue.pop_front();
    for (const SynchronizationRule& rule : d.rules) {
      if (rule.trigger.state_variable != sv) continue;
      for (const auto& alternative : rule.alternatives) {
        for (const auto& requirement : alternative.requirements) {
          const int body = requirement.value.state_variable;
          if (level[body] < level[sv] + 1 && body != sv) {
            level[body] = level[sv] + 1;
            queue.push_back(body);
          }
        }
      }
    }
  }
  for (int& l : level) l = std::max(l, 0);
  load_weights = LoadWeights(d, exclusive_variables);
}

PartialPlan::PartialPlan(std::shared_ptr<const DomainIndex> index) : index_(std::move(index)) {
  const Domain& d = index_->domain;
  sequences_.resize(d.state_variables.size());
  int offset = 0;
  for (const auto& sv : d.state_variables) {
    value_offset_.push_back(offset);
    offset += static_cast<int>(sv.values.size());
  }
  tokens_of_value_.resize(static_cast<size_t>(offset));
  tokens_per_variable_.assign(d.state_variables.size(), 0);
}

absl::StatusOr<PartialPlan> PartialPlan::Initial(std::shared_ptr<const DomainIndex> index) {
  PartialPlan plan(std::move(index));
  for (const ValueRef& goal : plan.index_->domain.goals) {
    if (auto token = plan.AddToken(goal, nullptr); !token.ok()) return token.status();
  }
  plan.UpdateExpectedTimes();
  return plan;
}

absl::StatusOr<int> PartialPlan::AddToken(ValueRef ref, const Token* shared) {
  const Domain& d = index_->domain;
  const Value& value = d.value(ref);
  const StateVariable& variable = d.state_variables[ref.state_variable];
  if (variable.capacity > 0 && tokens_per_variable_[ref.state_variable] >= variable.capacity) {
    return absl::FailedPreconditionError(StrCat(variable.name, " holds at most ", variable.capacity, " tokens"));
  }
  Token token;
  token.value = ref;
  if (shared) {
    token.start = shared->start;
    token.end = shared->end;
  } else {
    token.start = network_.AddPoint(StrCat("start(", value.name, "@", variable.name, ")"));
    token.end = network_.AddPoint(StrCat("end(", value.name, "@", variable.name, ")"));
    if (auto s = network_.AddConstraint(kOrigin, token.start, 0.0, d.horizon); !s.ok()) return s;
    if (auto s = network_.AddConstraint(kOrigin, token.end, 0.0, d.horizon); !s.ok()) return s;
  }
  // The world chooses the end of a partially controllable or uncontrollable token: a contingent link.
  const bool contingent = value.controllability == Controllability::kPartiallyControllable ||
                          value.controllability == Controllability::kUncontrollable;
  const absl::Status duration =
      contingent ? network_.AddContingentLink(token.start, token.end, value.duration.lb, value.duration.ub)
                 : network_.AddConstraint(token.start, token.end, value.duration.lb, value.duration.ub);
  if (!duration.ok()) return duration;
  if (value.earliest_start > 0.0) {
    if (auto s = network_.AddConstraint(kOrigin, token.start, value.earliest_start, kInfinity); !s.ok()) return s;
  }
  for (const auto& edge : index_->orderings_of[ref.state_variable][ref.value]) {
    for (int other : tokens_of_value_[value_offset_[edge.other.state_variable] + edge.other.value]) {
      const Token& o = tokens_[other];
      const absl::Status s = edge.this_after ? network_.AddConstraint(o.end, token.start, edge.min_gap, kInfinity)
                                             : network_.AddConstraint(token.end, o.start, edge.min_gap, kInfinity);
      if (!s.ok()) return s;
    }
  }
  token.expanded = index_->rule_of[ref.state_variable][ref.value] < 0;
  token.sequenced = !variable.exclusive;
  const int id = static_cast<int>(tokens_.size());
  tokens_.push_back(token);
  tokens_of_value_[value_offset_[ref.state_variable] + ref.value].push_back(id);
  ++tokens_per_variable_[ref.state_variable];
  return id;
}

absl::Status PartialPlan::Expand(int token_index, int alternative) {
  const Token trigger = tokens_[token_index];  // a copy: tokens_ grows below
  const int rule = index_->rule_of[trigger.value.state_variable][trigger.value.value];
  if (rule < 0 || trigger.expanded) return absl::InternalError("expanding a token without an open rule");
  const std::vector<Requirement>& requirements = index_->domain.rules[rule].alternatives[alternative].requirements;
  // Room for the new tokens' points at once: a target of a thousand tasks would otherwise grow the
  // network's matrix several times over.
  network_.Reserve(network_.num_points() + 2 * static_cast<int>(requirements.size()));
  for (const Requirement& requirement : requirements) {
    const bool equals = requirement.relation == Relation::kEquals;
    auto body_index = AddToken(requirement.value, equals ? &trigger : nullptr);
    if (!body_index.ok()) return body_index.status();
    const Token body = tokens_[*body_index];
    absl::Status status;
    switch (requirement.relation) {
      case Relation::kEquals:
        break;
      case Relation::kDuring:
        status = network_.AddConstraint(trigger.start, body.start, 0.0, kInfinity);
        if (status.ok()) status = network_.AddConstraint(body.end, trigger.end, 0.0, kInfinity);
        break;
      case Relation::kContains:
        status = network_.AddConstraint(body.start, trigger.start, 0.0, kInfinity);
        if (status.ok()) status = network_.AddConstraint(trigger.end, body.end, 0.0, kInfinity);
        break;
      case Relation::kBefore:
        status = network_.AddConstraint(body.end, trigger.start, requirement.gap.lb, requirement.gap.ub);
        break;
      case Relation::kAfter:
        status = network_.AddConstraint(trigger.end, body.start, requirement.gap.lb, requirement.gap.ub);
        break;
    }
    if (!status.ok()) return status;
  }
  tokens_[token_index].expanded = true;
  Note({token_index, -1});
  UpdateExpectedTimes();
  return absl::OkStatus();
}

absl::Status PartialPlan::Sequence(int token_index, int position) {
  Token& token = tokens_[token_index];
  std::vector<int>& sequence = sequences_[token.value.state_variable];
  if (token.sequenced || position < 0 || position > static_cast<int>(sequence.size())) {
    return absl::InternalError("sequencing a placed token or at a position out of range");
  }
  if (position > 0) {
    if (auto s = network_.AddConstraint(tokens_[sequence[position - 1]].end, token.start, 0.0, kInfinity); !s.ok()) {
      return s;
    }
  }
  if (position < static_cast<int>(sequence.size())) {
    if (auto s = network_.AddConstraint(token.end, tokens_[sequence[position]].start, 0.0, kInfinity); !s.ok()) {
      return s;
    }
  }
  sequence.insert(sequence.begin() + position, token_index);
  tokens_[token_index].sequenced = true;
  Note({token_index, position});
  UpdateExpectedTimes();
  return absl::OkStatus();
}

std::optional<std::pair<int, int>> PartialPlan::UnseparatedPair() const {
  const auto ordered = [&](const Token& first, const Token& second) {
    return network_.Distance(first.end, second.start).lb >= -kOverlapTolerance;
  };
  for (int t = 0; t < static_cast<int>(tokens_.size()); ++t) {
    const Token& token = tokens_[t];
    if (!token.sequenced) continue;
    for (const ValueRef& excluded : index_->exclusions_of[token.value.state_variable][token.value.value]) {
      for (int other : tokens_of_value_[value_offset_[excluded.state_variable] + excluded.value]) {
        const Token& second = tokens_[other];
        if (other > t && second.sequenced && !ordered(token, second) && !ordered(second, token)) {
          return std::pair<int, int>{t, other};
        }
      }
    }
  }
  return std::nullopt;
}

absl::Status PartialPlan::Separate(int before, int after) {
  if (auto s = network_.AddConstraint(tokens_[before].end, tokens_[after].start, 0.0, kInfinity); !s.ok()) return s;
  UpdateExpectedTimes();
  return absl::OkStatus();
}

PlanCheckpoint PartialPlan::Checkpoint() {
  return {network_.Checkpoint(), tokens_.size(), changes_.size(), expected_edges_.size(), expected_trail_.size()};
}

void PartialPlan::Rollback(const PlanCheckpoint& checkpoint) {
  for (std::size_t k = changes_.size(); k-- > checkpoint.changes;) {
    const Change& change = changes_[k];
    Token& token = tokens_[change.token];
    if (change.position < 0) {
      token.expanded = false;
    } else {
      std::vector<int>& sequence = sequences_[token.value.state_variable];
      sequence.erase(sequence.begin() + change.position);
      token.sequenced = false;
    }
  }
  changes_.resize(checkpoint.changes);
  while (tokens_.size() > checkpoint.tokens) {
    const Token& token = tokens_.back();
    // A token added since the checkpoint is never sequenced or expanded by a change from before it, so
    // only its own bookkeeping goes (sequence entries of new tokens were undone above).
    tokens_of_value_[value_offset_[token.value.state_variable] + token.value.value].pop_back();
    --tokens_per_variable_[token.value.state_variable];
    tokens_.pop_back();
  }
  for (std::size_t k = expected_trail_.size(); k-- > checkpoint.expected_trail;) {
    expected_time_[expected_trail_[k].first] = expected_trail_[k].second;
  }
  expected_trail_.resize(checkpoint.expected_trail);
  while (expected_edges_.size() > checkpoint.expected_edges) {
    first_expected_edge_[expected_edges_.back().from] = expected_edges_.back().next;
    expected_edges_.pop_back();
  }
  network_.Rollback(checkpoint.network);
  expected_time_.resize(static_cast<std::size_t>(network_.num_points()));
  first_expected_edge_.resize(static_cast<std::size_t>(network_.num_points()));
  expected_constraints_ = std::min(expected_constraints_, network_.constraints().size());
  expected_tokens_ = std::min(expected_tokens_, tokens_.size());
  if (!network_.recording()) {
    changes_.clear();
    expected_trail_.clear();
  }
}

void PartialPlan::AddExpectedEdge(temporal::TimePoint from, temporal::TimePoint to, double weight) {
  expected_edges_.push_back({from, to, weight, first_expected_edge_[from]});
  first_expected_edge_[from] = static_cast<int>(expected_edges_.size()) - 1;
  // Raise what the edge pushes later, breadth first. A consistent network has no positive cycle of lower
  // bounds; one made by expected durations above a cycle's slack would never settle, so the work is
  // capped at what Bellman-Ford would do (a pass over every edge per point).
  const bool record = network_.recording();
  auto raise = [&](temporal::TimePoint point, double time) {
    if (record) expected_trail_.push_back({point, expected_time_[point]});
    expected_time_[point] = time;
    expected_queue_.push_back(point);
  };
  if (!(expected_time_[from] + weight > expected_time_[to] + 1e-12)) return;
  raise(to, expected_time_[from] + weight);
  const std::size_t cap = expected_time_.size() * (expected_edges_.size() + 1);
  for (std::size_t head = 0, steps = 0; head < expected_queue_.size() && steps < cap; ++head) {
    const temporal::TimePoint point = expected_queue_[head];
    for (int e = first_expected_edge_[point]; e >= 0; e = expected_edges_[e].next, ++steps) {
      const ExpectedEdge& edge = expected_edges_[e];
      if (expected_time_[point] + edge.weight > expected_time_[edge.to] + 1e-12) {
        raise(edge.to, expected_time_[point] + edge.weight);
      }
    }
  }
  expected_queue_.clear();
}

void PartialPlan::UpdateExpectedTimes() {
  const auto points = static_cast<std::size_t>(network_.num_points());
  if (expected_time_.size() < points) {
    expected_time_.resize(points, 0.0);
    first_expected_edge_.resize(points, -1);
  }
  const auto& constraints = network_.constraints();
  for (; expected_constraints_ < constraints.size(); ++expected_constraints_) {
    const temporal::Constraint& c = constraints[expected_constraints_];
    if (std::isfinite(c.bounds.lb)) AddExpectedEdge(c.from, c.to, c.bounds.lb);
  }
  for (; expected_tokens_ < tokens_.size(); ++expected_tokens_) {
    const Token& token = tokens_[expected_tokens_];
    AddExpectedEdge(token.start, token.end, index_->domain.value(token.value).expected_duration);
  }
}

double PartialPlan::MakespanBound(const std::vector<double>& load) const {
  const OpenWork work = OpenWorkOf(*index_, tokens_, load);
  const auto& exclusive = index_->exclusive_variables;
  double bound = 0.0;
  for (int sv : exclusive) bound = std::max(bound, work.fixed[sv]);
  if (exclusive.size() == 2) {
    const int a = exclusive[0];
    const int b = exclusive[1];
    return std::max(bound, TwoTimelineBound(a, b, work, IdleForcedOn(a, b, *index_, tokens_, work),
                                            IdleForcedOn(b, a, *index_, tokens_, work)));
  }
  return exclusive.empty() ? bound : std::max(bound, MeanLoadBound(*index_, work));
}

Estimate PartialPlan::Evaluate() const {
  const Domain& d = index_->domain;
  std::vector<double> load(d.state_variables.size(), 0.0);
  for (const Token& token : tokens_) {
    if (d.state_variables[token.value.state_variable].exclusive) {
      load[token.value.state_variable] += d.value(token.value).expected_duration;
    }
  }
  Estimate estimate;
  double lowest = kInfinity;
  for (int sv : index_->exclusive_variables) {
    estimate.load_so_far = std::max(estimate.load_so_far, load[sv]);
    lowest = std::min(lowest, load[sv]);
  }
  estimate.imbalance = index_->exclusive_variables.empty() ? 0.0 : estimate.load_so_far - lowest;

  const std::vector<double>& time = expected_time_;
  double latest_end = 0.0;
  for (const Token& token : tokens_) latest_end = std::max(latest_end, time[token.end]);
  estimate.makespan = std::max(latest_end, MakespanBound(load));

  // Synergy: overlap costs between sequenced tokens of different exclusive timelines that run at the same
  // time in the expected schedule (eq. 10's cost term; its projection is left at 0 so that the estimate
  // stays a lower bound the search can prune with).
  for (const Token& token : tokens_) {
    if (!token.sequenced) continue;
    for (const auto& [other_value, cost] : index_->overlap_cost[token.value.state_variable][token.value.value]) {
      for (int other : tokens_of_value_[value_offset_[other_value.state_variable] + other_value.value]) {
        const Token& o = tokens_[other];
        if (!o.sequenced || o.value.state_variable == token.value.state_variable) continue;
        const bool overlap = time[token.start] < time[o.end] - kOverlapTolerance &&
                             time[o.start] < time[token.end] - kOverlapTolerance;
        if (overlap) estimate.synergy += cost;
      }
    }
  }
  return estimate;
}

}  // namespace tandem::timeline
