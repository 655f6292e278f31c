#include "core/timeline/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <unordered_map>

#include "core/common/str_cat.h"
#include "core/temporal/controllability.h"

namespace tandem::timeline {
namespace {

using Clock = std::chrono::steady_clock;

// Estimates closer than this (s) count as equal when comparing plans.
constexpr double kEpsilon = 1e-6;
// Most open nodes a best-first fringe holds; past it the worst quarter is dropped (their bounds still
// count for the reported lower bound). Each parent plan is shared by its children in the fringe.
constexpr size_t kMaxFringe = 4000;
// The networks that open nodes keep alive (their parents'), at most: a node's network is n^2 distances, so
// a model of a thousand tasks keeps 32 MB per parent, and a long search would otherwise grow without end.
constexpr size_t kMaxRetainedBytes = size_t{512} << 20;

enum class FlawKind { kPlanning, kScheduling };
struct Flaw {
  FlawKind kind;
  int token;
};
struct Resolver {
  Flaw flaw;
  int choice;  // alternative of the rule, or position in the sequence
};

// The largest expected duration an open token's alternatives put on an exclusive timeline.
double LargestChoice(const PartialPlan& plan, const Token& token) {
  const DomainIndex& index = plan.index();
  const int rule = index.rule_of[token.value.state_variable][token.value.value];
  double largest = 0.0;
  for (const auto& alternative : index.domain.rules[rule].alternatives) {
    for (const auto& requirement : alternative.requirements) {
      largest = std::max(largest, index.domain.value(requirement.value).expected_duration);
    }
  }
  return largest;
}

std::optional<Flaw> SelectFlaw(const PartialPlan& plan) {
  const DomainIndex& index = plan.index();
  const auto& tokens = plan.tokens();
  int planning_level = std::numeric_limits<int>::max();
  int scheduling_level = std::numeric_limits<int>::max();
  for (const Token& token : tokens) {
    const int level = index.level[token.value.state_variable];
    if (!token.expanded) planning_level = std::min(planning_level, level);
    if (!token.sequenced) scheduling_level = std::min(scheduling_level, level);
  }
  if (planning_level == std::numeric_limits<int>::max() && scheduling_level == std::numeric_limits<int>::max()) {
    return std::nullopt;
  }
  std::optional<Flaw> best;
  double best_key = -1.0;
  if (planning_level <= scheduling_level) {
    for (int t = 0; t < static_cast<int>(tokens.size()); ++t) {
      if (tokens[t].expanded || index.level[tokens[t].value.state_variable] != planning_level) continue;
      const double key = LargestChoice(plan, tokens[t]);
      if (!best || key > best_key + kEpsilon) {
        best = Flaw{FlawKind::kPlanning, t};
        best_key = key;
      }
    }
    return best;
  }
  // Scheduling: the unplaced token that can start earliest, longer ones first among equals (list
  // scheduling order, so that appending is the natural first resolver).
  double best_start = std::numeric_limits<double>::infinity();
  for (int t = 0; t < static_cast<int>(tokens.size()); ++t) {
    if (tokens[t].sequenced || index.level[tokens[t].value.state_variable] != scheduling_level) continue;
    const double start = plan.network().Earliest(tokens[t].start);
    const double duration = index.domain.value(tokens[t].value).expected_duration;
    if (!best || start < best_start - kEpsilon || (start < best_start + kEpsilon && duration > best_key + kEpsilon)) {
      best = Flaw{FlawKind::kScheduling, t};
      best_start = start;
      best_key = duration;
    }
  }
  return best;
}

// The resolvers of a flaw in their natural order: alternatives as the rule lists them; positions from the
// end of the sequence backwards (appending first).
std::vector<Resolver> Resolvers(const PartialPlan& plan, const Flaw& flaw) {
  std::vector<Resolver> resolvers;
  const Token& token = plan.tokens()[flaw.token];
  if (flaw.kind == FlawKind::kPlanning) {
    const int rule = plan.index().rule_of[token.value.state_variable][token.value.value];
    const int alternatives = static_cast<int>(plan.index().domain.rules[rule].alternatives.size());
    for (int a = 0; a < alternatives; ++a) resolvers.push_back({flaw, a});
  } else {
    const int length = static_cast<int>(plan.sequence(token.value.state_variable).size());
    for (int position = length; position >= 0; --position) resolvers.push_back({flaw, position});
  }
  return resolvers;
}

absl::Status Apply(PartialPlan& plan, const Resolver& resolver) {
  return resolver.flaw.kind == FlawKind::kPlanning ? plan.Expand(resolver.flaw.token, resolver.choice)
                                                   : plan.Sequence(resolver.flaw.token, resolver.choice);
}

bool WeaklyDominates(const Estimate& a, const Estimate& b) {
  return a.makespan <= b.makespan + kEpsilon && a.synergy <= b.synergy + kEpsilon;
}

// Whether the domain bounds any time from above besides the contingent durations: a horizon or a
// maximum gap of a requirement.
bool HasDeadlines(const Domain& domain) {
  if (std::isfinite(domain.horizon)) return true;
  for (const SynchronizationRule& rule : domain.rules) {
    for (const RuleAlternative& alternative : rule.alternatives) {
      for (const Requirement& requirement : alternative.requirements) {
        if (std::isfinite(requirement.gap.ub)) return true;
      }
    }
  }
  return false;
}

// An open node: its parent plan (shared by its siblings) and the resolver that makes it.
struct Node {
  std::shared_ptr<const PartialPlan> parent;
  Resolver resolver;
  Estimate estimate;
  int depth = 0;
  std::uint64_t order = 0;  // generation order, for stable ties
};

class Search {
 public:
  Search(const Domain& domain, const PlannerOptions& options, const Termination& termination)
      : options_(options),
        termination_(termination),
        checks_dynamic_controllability_(HasDeadlines(domain)),
        random_(options.seed),
        start_(Clock::now()) {}

  // What went wrong inside the search itself (OK unless a bug surfaced).
  const absl::Status& internal_error() const { return internal_error_; }

  PlanResult Run(PartialPlan root) {
    const Estimate root_estimate = root.Evaluate();
    result_.lower_bound = root_estimate.makespan;
    std::shared_ptr<PartialPlan> current;
    if (options_.hint && PseudoControllable(root)) {
      // The root is still open: its bound is all that is known below the warm start.
      held_bound_ = root_estimate.makespan;
      FollowHint(root);
      // The warm start alone may be good enough: the root bound proves it within the gap.
      if (result_.best && WithinStopGap()) {
        Finish(/*stopped=*/false);
        return std::move(result_);
      }
    }
    if (PseudoControllable(root)) {
      current = std::make_shared<PartialPlan>(std::move(root));
      held_bound_ = root_estimate.makespan;
    }
    int depth = 0;
    bool stopped = false;
    while (true) {
      if (ShouldStop()) {
        stopped = true;
        break;
      }
      // Expand `current`: a complete plan is recorded, otherwise its children go to the fringe.
      std::optional<Node> next;
      if (current) {
        const std::optional<Flaw> flaw = SelectFlaw(*current);
        if (!flaw) {
          Record(*current);
          dive_done_ = true;
          held_bound_ = kNoBound;
          if (options_.first_solution_only || WithinStopGap()) break;
        } else {
          ++result_.nodes_expanded;
          next = Expand(current, *flaw, depth);
        }
      }
      current.reset();
      // The child chosen to expand next is off the fringe: its bound still counts until it is expanded.
      held_bound_ = next ? next->estimate.makespan : kNoBound;
      if (result_.best && (result_.nodes_expanded & 31) == 0 && WithinStopGap()) break;
      // Until a plan is found, dive into the best child; afterwards the strategy picks from the fringe.
      if (!next) next = Pop();
      if (!next) break;
      held_bound_ = next->estimate.makespan;
      if (Pruned(next->estimate)) {
        held_bound_ = kNoBound;
        continue;
      }
      auto plan = std::make_shared<PartialPlan>(*next->parent);
      if (absl::Status applied = Apply(*plan, next->resolver); !applied.ok()) {
        // It was applied to the same parent when it was generated: the refinement is not deterministic.
        internal_error_ = absl::InternalError(
            StrCat("a resolver that applied when generated failed when replayed: ", applied.message()));
        break;
      }
      if (checks_dynamic_controllability_ && !DynamicallyControllable(*plan)) {
        held_bound_ = kNoBound;
        continue;
      }
      current = std::move(plan);
      depth = next->depth;
    }
    Finish(stopped);
    return std::move(result_);
  }

 private:
  bool ShouldStop() {
    if (cancelled_ || termination_.Expired()) return true;
    if ((result_.nodes_expanded & 63) == 0 && termination_.Cancelled()) return (cancelled_ = true);
    return termination_.ReachedCap(result_.nodes_expanded);
  }

  // The least makespan estimate of any open node (dropped ones and the one held for expansion included).
  double OpenBound() const {
    double bound = std::min(least_dropped_, held_bound_);
    for (const Node& node : fringe_) bound = std::min(bound, node.estimate.makespan);
    return bound;
  }

  bool WithinStopGap() const {
    if (!result_.best) return false;
    const double best = result_.best_estimate.makespan;
    const double bound = std::max(result_.lower_bound, std::min(best, OpenBound()));
    return best <= bound * (1.0 + std::max(0.0, options_.stop_gap)) + kEpsilon;
  }

  bool Pruned(const Estimate& estimate) const {
    for (const Estimate& found : result_.pareto_front) {
      if (WeaklyDominates(found, estimate)) return true;
    }
    return false;
  }

  // The greedy dive lasts until the search's own first plan (a warm start's incumbent does not end it).
  bool Diving() const { return !dive_done_ || Stack(); }
  bool Stack() const {
    return options_.strategy == Strategy::kDepthFirst || options_.strategy == Strategy::kHrBalancing ||
           options_.strategy == Strategy::kFeasible;
  }

  // Generates the children; returns the one to expand next when diving, the rest go to the fringe.
  std::optional<Node> Expand(const std::shared_ptr<const PartialPlan>& plan, const Flaw& flaw, int depth) {
    std::vector<Node> children;
    for (const Resolver& resolver : Resolvers(*plan, flaw)) {
      // A child of a large model costs a copy of its network (tens of ms at 1000 tasks): the budget is
      // looked at before each, and the parent's bound stays open for the children not made.
      if (termination_.Expired() || termination_.Cancelled()) {
        cancelled_ = cancelled_ || termination_.Cancelled();
        least_dropped_ = std::min(least_dropped_, held_bound_);
        break;
      }
      PartialPlan child = *plan;
      if (!Apply(child, resolver).ok()) continue;
      ++result_.nodes_generated;
      if (!PseudoControllable(child)) continue;
      const Estimate estimate = child.Evaluate();
      if (Pruned(estimate)) continue;
      children.push_back({plan, resolver, estimate, depth + 1, order_++});
    }
    if (children.empty()) return std::nullopt;
    OrderChildren(children);
    if (Stack()) {
      // A stack: the preferred child on top, expanded next.
      for (auto it = children.rbegin(); it != children.rend(); ++it) PushToFringe(std::move(*it));
      return TakeFromFringe(fringe_.size() - 1);
    }
    std::optional<Node> dive;
    size_t first = 0;
    if (Diving()) {
      dive = std::move(children.front());
      first = 1;
    }
    for (size_t i = first; i < children.size(); ++i) PushToFringe(std::move(children[i]));
    TrimFringe();
    return dive;
  }

  // Preferred children first.
  void OrderChildren(std::vector<Node>& children) {
    auto by_estimate = [](const Node& a, const Node& b) {
      if (std::abs(a.estimate.makespan - b.estimate.makespan) > kEpsilon) return a.estimate.makespan < b.estimate.makespan;
      if (std::abs(a.estimate.synergy - b.estimate.synergy) > kEpsilon) return a.estimate.synergy < b.estimate.synergy;
      return a.order < b.order;
    };
    switch (options_.strategy) {
      case Strategy::kDepthFirst:
        break;  // natural order
      case Strategy::kFeasible:
        std::shuffle(children.begin(), children.end(), random_);
        break;
      case Strategy::kHrBalancing:
        std::stable_sort(children.begin(), children.end(), [&](const Node& a, const Node& b) {
          if (std::abs(a.estimate.imbalance - b.estimate.imbalance) > kEpsilon) {
            return a.estimate.imbalance < b.estimate.imbalance;
          }
          return by_estimate(a, b);
        });
        break;
      case Strategy::kOptimized:
      case Strategy::kWeightedAStar:
        std::stable_sort(children.begin(), children.end(), by_estimate);
        break;
    }
  }

  // The resolver of `flaw` that follows the hint; the only one where there is no choice; nullopt where the
  // hint says nothing about a choice.
  std::optional<int> HintedChoice(const PartialPlan& plan, const Flaw& flaw) const {
    const Domain& domain = plan.index().domain;
    const Token& token = plan.tokens()[flaw.token];
    const std::string& name = domain.value(token.value).name;
    if (flaw.kind == FlawKind::kPlanning) {
      const int rule = plan.index().rule_of[token.value.state_variable][token.value.value];
      const auto& alternatives = domain.rules[rule].alternatives;
      auto timeline = options_.hint->timeline_of_value.find(name);
      // A rule without a choice needs no hint (e.g. a target requiring all its tasks).
      if (timeline == options_.hint->timeline_of_value.end()) {
        return alternatives.size() == 1 ? std::optional<int>(0) : std::nullopt;
      }
      for (int a = 0; a < static_cast<int>(alternatives.size()); ++a) {
        for (const Requirement& requirement : alternatives[a].requirements) {
          if (domain.state_variables[requirement.value.state_variable].name == timeline->second) return a;
        }
      }
      return std::nullopt;
    }
    const auto& ranks = options_.hint->rank_of_value;
    auto rank = ranks.find(name);
    if (rank == ranks.end()) return std::nullopt;
    int position = 0;  // after every placed token the hint puts earlier
    for (int placed : plan.sequence(token.value.state_variable)) {
      auto other = ranks.find(domain.value(plan.tokens()[placed].value).name);
      if (other != ranks.end() && other->second < rank->second) ++position;
    }
    return position;
  }

  // A warm start: refines `root` along the hint alone (no siblings kept) and records the plan it reaches,
  // the incumbent the search then improves on. Stops where the hint says nothing or no longer applies.
  void FollowHint(const PartialPlan& root) {
    PartialPlan plan = root;
    while (!ShouldStop()) {
      const std::optional<Flaw> flaw = SelectFlaw(plan);
      if (!flaw) {
        Record(plan);
        return;
      }
      ++result_.nodes_expanded;
      const std::optional<int> choice = HintedChoice(plan, *flaw);
      if (!choice) return;
      if (!Apply(plan, {*flaw, *choice}).ok() || !PseudoControllable(plan)) return;
      if (checks_dynamic_controllability_ && !DynamicallyControllable(plan)) return;
    }
  }

  double AStarKey(const Estimate& e) const {
    return e.load_so_far + options_.astar_weight * std::max(0.0, e.makespan - e.load_so_far);
  }

  std::optional<Node> Pop() {
    if (fringe_.empty()) return std::nullopt;
    if (Stack()) return TakeFromFringe(fringe_.size() - 1);
    size_t chosen = 0;
    if (options_.strategy == Strategy::kWeightedAStar) {
      for (size_t i = 1; i < fringe_.size(); ++i) {
        const double a = AStarKey(fringe_[i].estimate);
        const double b = AStarKey(fringe_[chosen].estimate);
        if (a < b - kEpsilon || (a < b + kEpsilon && fringe_[i].depth > fringe_[chosen].depth)) chosen = i;
      }
    } else {
      // Focal list: makespan within focal_factor of the least; among those the least synergy.
      double least = std::numeric_limits<double>::infinity();
      for (const Node& node : fringe_) least = std::min(least, node.estimate.makespan);
      const double focal = least * options_.focal_factor + kEpsilon;
      bool found = false;
      for (size_t i = 0; i < fringe_.size(); ++i) {
        const Estimate& e = fringe_[i].estimate;
        if (e.makespan > focal) continue;
        const Estimate& c = fringe_[chosen].estimate;
        const bool better = !found || e.synergy < c.synergy - kEpsilon ||
                            (e.synergy < c.synergy + kEpsilon &&
                             (e.makespan < c.makespan - kEpsilon ||
                              (e.makespan < c.makespan + kEpsilon && fringe_[i].depth > fringe_[chosen].depth)));
        if (better) {
          chosen = i;
          found = true;
        }
      }
    }
    Node node = TakeFromFringe(chosen);
    return node;
  }

  void PushToFringe(Node node) {
    const PartialPlan* parent = node.parent.get();
    if (++open_children_of_[parent] == 1) retained_bytes_ += parent->network().MatrixBytes();
    fringe_.push_back(std::move(node));
  }

  // The node at `index`, off the fringe (the last node takes its place).
  Node TakeFromFringe(size_t index) {
    Node node = std::move(fringe_[index]);
    if (index + 1 != fringe_.size()) fringe_[index] = std::move(fringe_.back());
    fringe_.pop_back();
    const PartialPlan* parent = node.parent.get();
    if (auto it = open_children_of_.find(parent); --it->second == 0) {
      open_children_of_.erase(it);
      retained_bytes_ -= parent->network().MatrixBytes();
    }
    return node;
  }

  // Drops the worst open nodes (their bounds kept in least_dropped_) when the fringe holds too many or
  // keeps too much memory alive, down to three quarters of either cap.
  void TrimFringe() {
    if (fringe_.size() <= kMaxFringe && retained_bytes_ <= kMaxRetainedBytes) return;
    std::sort(fringe_.begin(), fringe_.end(),
              [](const Node& a, const Node& b) { return a.estimate.makespan < b.estimate.makespan; });
    while (!fringe_.empty() && (fringe_.size() > kMaxFringe * 3 / 4 || retained_bytes_ > kMaxRetainedBytes * 3 / 4)) {
      least_dropped_ = std::min(least_dropped_, fringe_.back().estimate.makespan);
      TakeFromFringe(fringe_.size() - 1);
    }
  }

  // Prunes a plan whose network squeezes a contingent link: refinements only add constraints, so no
  // completion gives the environment back the durations it may choose. Keeps the first such conflict.
  bool PseudoControllable(const PartialPlan& plan) {
    if (temporal::FindSqueezedContingentLinks(plan.network()).empty()) return true;
    if (result_.controllability_conflict.empty()) {
      result_.controllability_conflict = std::string(temporal::CheckPseudoControllability(plan.network()).message());
    }
    return false;
  }

  // Whether a strategy exists that meets every constraint whatever the contingent durations (Morris 2014);
  // adding constraints never makes a network controllable again, so a failing plan is pruned whole.
  bool DynamicallyControllable(const PartialPlan& plan) {
    if (!temporal::FindDynamicControllabilityConflict(plan.network()).has_value()) return true;
    if (result_.controllability_conflict.empty()) {
      result_.controllability_conflict = std::string(temporal::CheckDynamicControllability(plan.network()).message());
    }
    return false;
  }

  void Record(const PartialPlan& plan) {
    if (!DynamicallyControllable(plan)) return;
    const Estimate estimate = plan.Evaluate();
    auto& front = result_.pareto_front;
    for (const Estimate& found : front) {
      if (WeaklyDominates(found, estimate)) return;
    }
    front.erase(std::remove_if(front.begin(), front.end(), [&](const Estimate& e) { return WeaklyDominates(estimate, e); }),
                front.end());
    front.push_back(estimate);
    const bool better = !result_.best || estimate.makespan < result_.best_estimate.makespan - kEpsilon ||
                        (estimate.makespan < result_.best_estimate.makespan + kEpsilon &&
                         estimate.synergy < result_.best_estimate.synergy - kEpsilon);
    if (better) {
      result_.best = plan;
      result_.best_estimate = estimate;
    }
  }

  void Finish(bool stopped) {
    result_.planning_time_s = std::chrono::duration<double>(Clock::now() - start_).count();
    std::sort(result_.pareto_front.begin(), result_.pareto_front.end(),
              [](const Estimate& a, const Estimate& b) { return a.makespan < b.makespan; });
    const double open_bound = OpenBound();
    if (result_.best) {
      const double best = result_.best_estimate.makespan;
      // Exhausted: no open node left anywhere, the one held for expansion included.
      const bool exhausted = fringe_.empty() && held_bound_ == kNoBound && !stopped && least_dropped_ == kNoBound &&
                             !options_.first_solution_only;
      result_.lower_bound = exhausted ? best : std::max(result_.lower_bound, std::min(best, open_bound));
      const bool proven = result_.lower_bound >= best - kEpsilon;
      result_.status = proven ? PlannerStatus::kExactSolution : PlannerStatus::kApproximateSolution;
    } else {
      result_.status = cancelled_ ? PlannerStatus::kCancelled
                       : stopped  ? PlannerStatus::kTimeout
                                  : PlannerStatus::kInfeasible;
    }
  }

  static constexpr double kNoBound = std::numeric_limits<double>::infinity();

  const PlannerOptions& options_;
  const Termination& termination_;
  // Partial plans are checked for dynamic controllability too (not only complete ones) where the domain
  // has deadlines, the constraints that make a consistent, unsqueezed network uncontrollable in practice.
  const bool checks_dynamic_controllability_;
  std::mt19937_64 random_;
  Clock::time_point start_;
  PlanResult result_;
  std::vector<Node> fringe_;
  // Per parent network, how many of its children are open, and the bytes those parents hold.
  std::unordered_map<const PartialPlan*, int> open_children_of_;
  size_t retained_bytes_ = 0;

  std::uint64_t order_ = 0;
  double least_dropped_ = kNoBound;
  // The bound of the node taken off the fringe and not yet expanded (kNoBound if none).
  double held_bound_ = kNoBound;
  bool dive_done_ = false;
  bool cancelled_ = false;
  absl::Status internal_error_;
};

}  // namespace

absl::StatusOr<PlanResult> Solve(const Domain& domain, const PlannerOptions& options, const Termination& termination) {
  auto index = std::make_shared<const DomainIndex>(domain);
  auto root = PartialPlan::Initial(index);
  if (!root.ok()) return root.status();
  Search search(domain, options, termination);
  PlanResult result = search.Run(*std::move(root));
  if (!search.internal_error().ok()) return search.internal_error();
  return result;
}

}  // namespace tandem::timeline
