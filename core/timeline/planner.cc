#include "core/timeline/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <unordered_map>

#include "core/common/stopwatch.h"
#include "core/common/str_cat.h"
#include "core/temporal/controllability.h"

namespace tandem::timeline {
namespace {

using Clock = std::chrono::steady_clock;

// Estimates closer than this (s) count as equal when comparing plans.
constexpr double kEpsilon = 1e-6;
// Most open nodes a best-first fringe holds; past it the worst quarter is dropped (their bounds still
// count for the reported lower bound). A stored ancestor is shared by every open node below it.
constexpr size_t kMaxFringe = 4000;
// The networks that open nodes keep alive (their stored ancestors'), at most: a network is n^2 distances,
// so a model of a thousand tasks keeps 32 MB per ancestor, and a long search would otherwise grow without
// end.
constexpr size_t kMaxRetainedBytes = size_t{512} << 20;
// The most resolvers a node's rebuild replays: a stored ancestor is taken every this many levels. A replay
// costs about what evaluating a child does, a copy about n^2 distances.
constexpr size_t kMaxReplay = 8;

enum class FlawKind { kPlanning, kScheduling, kSeparation };
struct Flaw {
  FlawKind kind;
  int token;
  int other = -1;  // a separation's second token
};
struct Resolver {
  Flaw flaw;
  int choice;  // alternative of the rule, position in the sequence, or 0: token first, 1: other first
};

// Which open token's rule to apply first, by rule: forced rules (one alternative) before choices, and
// among choices the strongest preference first, the ratio of the second cheapest alternative's duration
// on the exclusive timelines to the cheapest's (a fail-first order: the choice whose other option costs
// the most, where the bound rises fastest when the preferred option turns out wrong; on two workers it is
// the ratio order of knapsack branch and bound). Ties: the largest duration first (most constraining).
struct RulePriority {
  double preference = 0.0;
  double largest = 0.0;
};

std::vector<RulePriority> RulePriorities(const Domain& domain) {
  std::vector<RulePriority> priorities(domain.rules.size());
  for (size_t r = 0; r < domain.rules.size(); ++r) {
    const auto& alternatives = domain.rules[r].alternatives;
    std::vector<double> costs;
    for (const auto& alternative : alternatives) {
      double cost = 0.0;
      for (const auto& requirement : alternative.requirements) {
        const double duration = domain.value(requirement.value).expected_duration;
        priorities[r].largest = std::max(priorities[r].largest, duration);
        if (domain.state_variables[requirement.value.state_variable].exclusive) cost += duration;
      }
      costs.push_back(cost);
    }
    if (alternatives.size() <= 1) {
      priorities[r].preference = std::numeric_limits<double>::infinity();
      continue;
    }
    std::partial_sort(costs.begin(), costs.begin() + 2, costs.end());
    constexpr double kTiny = 1e-9;
    priorities[r].preference = (costs[1] + kTiny) / (costs[0] + kTiny);
  }
  return priorities;
}

// Where tokens of different timelines are ordered (precedences), when a token may start depends on whom
// its predecessors went to and where they were placed: such a domain is planned as list scheduling does,
// each token placed in its sequence as soon as its rule has chosen its timeline, and the rules taken in
// the order in which their tokens can start. Without orderings the choices of timeline come first (the
// bound then rises with every choice, and placing tokens adds no branching until all are chosen).
// Two placed tokens that may not overlap are ordered before anything else is decided: their order changes
// every later choice's schedule.
std::optional<Flaw> SelectFlaw(const PartialPlan& plan, const std::vector<RulePriority>& priorities, bool coupled) {
  if (const auto pair = plan.UnseparatedPair()) return Flaw{FlawKind::kSeparation, pair->first, pair->second};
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
  const bool schedules_first = coupled && scheduling_level != std::numeric_limits<int>::max();
  if (planning_level <= scheduling_level && !schedules_first) {
    const RulePriority* chosen = nullptr;
    double chosen_start = 0.0;
    for (int t = 0; t < static_cast<int>(tokens.size()); ++t) {
      if (tokens[t].expanded || index.level[tokens[t].value.state_variable] != planning_level) continue;
      const RulePriority& priority = priorities[index.rule_of[tokens[t].value.state_variable][tokens[t].value.value]];
      const double start = coupled ? plan.ExpectedTimes()[tokens[t].start] : 0.0;
      const bool better = !chosen || start < chosen_start - kEpsilon ||
                          (start < chosen_start + kEpsilon &&
                           (priority.preference > chosen->preference * (1.0 + kEpsilon) ||
                            (priority.preference >= chosen->preference * (1.0 - kEpsilon) &&
                             priority.largest > chosen->largest + kEpsilon)));
      if (better) {
        best = Flaw{FlawKind::kPlanning, t};
        chosen = &priority;
        chosen_start = start;
      }
    }
    return best;
  }
  // Scheduling: the unplaced token that can start earliest, longer ones first among equals (list
  // scheduling order, so that appending is the natural first resolver).
  double best_start = std::numeric_limits<double>::infinity();
  double best_duration = -1.0;
  for (int t = 0; t < static_cast<int>(tokens.size()); ++t) {
    if (tokens[t].sequenced || index.level[tokens[t].value.state_variable] != scheduling_level) continue;
    const double start = plan.network().Earliest(tokens[t].start);
    const double duration = index.domain.value(tokens[t].value).expected_duration;
    if (!best || start < best_start - kEpsilon || (start < best_start + kEpsilon && duration > best_duration + kEpsilon)) {
      best = Flaw{FlawKind::kScheduling, t};
      best_start = start;
      best_duration = duration;
    }
  }
  return best;
}

// The resolvers of a flaw in their natural order: alternatives as the rule lists them; positions from the
// end of the sequence backwards (appending first); for a separation, the token expected to start first
// goes first.
std::vector<Resolver> Resolvers(const PartialPlan& plan, const Flaw& flaw) {
  std::vector<Resolver> resolvers;
  const Token& token = plan.tokens()[flaw.token];
  if (flaw.kind == FlawKind::kSeparation) {
    const auto& times = plan.ExpectedTimes();
    const bool other_first = times[plan.tokens()[flaw.other].start] < times[token.start] - kEpsilon;
    resolvers.push_back({flaw, other_first ? 1 : 0});
    resolvers.push_back({flaw, other_first ? 0 : 1});
  } else if (flaw.kind == FlawKind::kPlanning) {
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
  const Flaw& flaw = resolver.flaw;
  switch (flaw.kind) {
    case FlawKind::kPlanning:
      return plan.Expand(flaw.token, resolver.choice);
    case FlawKind::kScheduling:
      return plan.Sequence(flaw.token, resolver.choice);
    case FlawKind::kSeparation:
      return resolver.choice == 0 ? plan.Separate(flaw.token, flaw.other) : plan.Separate(flaw.other, flaw.token);
  }
  return absl::InternalError("unknown flaw kind");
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

// The resolvers that lead from a stored plan to another, shared by the nodes below that plan.
using Path = std::vector<Resolver>;

// An open node: its parent plan, as a stored ancestor (`base`) and the resolvers from it to the parent
// (`path`), both shared by its siblings, and the resolver that makes it. Storing every parent would copy
// a network per expansion, megabytes at hundreds of tasks; replaying a short path costs far less.
struct Node {
  std::shared_ptr<const PartialPlan> base;
  std::shared_ptr<const Path> path;
  Resolver resolver;
  Estimate estimate;
  int depth = 0;
  std::uint64_t order = 0;  // generation order, for stable ties
  // In a coupled domain (see SelectFlaw), what orders the choices as list scheduling would: the end of the
  // last token placed so far on any timeline, then the sum of the ends of all placed tokens, which grows
  // by the new token's end and by every delay its place causes to others (for a choice of timeline, with
  // its new tokens appended to their sequences). Not a bound: a token may also go before others.
  // Otherwise the estimate's makespan, and 0.
  double lookahead = 0.0;
  double finish = 0.0;
};

class Search {
 public:
  Search(const DomainIndex& index, const PlannerOptions& options, const Termination& termination)
      : options_(options),
        termination_(termination),
        checks_dynamic_controllability_(HasDeadlines(index.domain)),
        priorities_(RulePriorities(index.domain)),
        coupled_(!index.domain.orderings.empty()),
        at_most_two_timelines_(index.exclusive_variables.size() <= 2),
        random_(options.seed),
        start_(Clock::now()) {}

  // What went wrong inside the search itself (OK unless a bug surfaced).
  const absl::Status& internal_error() const { return internal_error_; }

  PlanResult Run(PartialPlan root) {
    // Refinements the network refuses are dropped by the search: their explanations would cost a
    // shortest-path search each and nobody reads them.
    root.set_explains_conflicts(false);
    const Estimate root_estimate = root.Evaluate();
    result_.lower_bound = root_estimate.makespan;
    if (options_.hint && PseudoControllable(root)) {
      // The root is still open: its bound is all that is known below the warm start.
      held_bound_ = root_estimate.makespan;
      FollowHint(root);
      // The warm start alone may be good enough: the root bound proves it within the gap. A search that
      // stops at its first plan (a baseline that does not optimize) takes it as that plan: repaired, not
      // improved on.
      if (result_.best && (options_.first_solution_only || WithinStopGap())) {
        Finish(/*stopped=*/false);
        return std::move(result_);
      }
    }
    Cursor cursor;
    if (PseudoControllable(root)) {
      cursor.base = std::make_shared<const PartialPlan>(root);
      cursor.path = std::make_shared<const Path>();
      cursor.plan = std::make_unique<PartialPlan>(std::move(root));
      held_bound_ = root_estimate.makespan;
    }
    const bool stopped = Loop(cursor);
    Finish(stopped);
    return std::move(result_);
  }

 private:
  // The plan being expanded, owned by the loop alone: `base` refined along `path`, which is what its
  // children keep.
  struct Cursor {
    std::unique_ptr<PartialPlan> plan;
    std::shared_ptr<const PartialPlan> base;
    std::shared_ptr<const Path> path;
    int depth = 0;
  };

  // Expands plans until the search is stopped (true: a budget, a cap or a cancellation) or ends (the
  // fringe is empty, the gap closed, or the first plan is all that was asked for).
  bool Loop(Cursor& cursor) {
    while (true) {
      if (ShouldStop()) return true;
      // Expand the cursor's plan: a complete plan is recorded, otherwise its children go to the fringe.
      std::optional<Node> next;
      bool expanded = false;
      if (cursor.plan) {
        const std::optional<Flaw> flaw = SelectFlaw(*cursor.plan, priorities_, coupled_);
        if (!flaw) {
          Record(*cursor.plan);
          dive_done_ = true;
          held_bound_ = kNoBound;
          if (options_.first_solution_only || WithinStopGap()) return false;
        } else {
          ++result_.nodes_expanded;
          next = Expand(*cursor.plan, cursor.base, cursor.path, *flaw, cursor.depth);
          expanded = true;
        }
      }
      // The child chosen to expand next is off the fringe: its bound still counts until it is expanded.
      held_bound_ = next ? next->estimate.makespan : kNoBound;
      if (result_.best && (result_.nodes_expanded & 31) == 0 && WithinStopGap()) return false;
      // Until a plan is found, dive into the best child; afterwards the strategy picks from the fringe.
      if (!next) next = Pop();
      // Nothing open: the search is done, unless an expansion was cut short and left children unmade.
      if (!next) return interrupted_;
      held_bound_ = next->estimate.makespan;
      if (Pruned(next->estimate)) {
        held_bound_ = kNoBound;
        cursor.plan.reset();
        continue;
      }
      if (!MoveTo(*std::move(next), expanded, cursor)) return false;
    }
  }

  // Makes `next` the cursor's plan: a child of the plan just expanded is refined in place, any other node
  // is rebuilt from its base. False when a refinement the search made before fails now (a bug). A plan
  // that is not dynamically controllable is dropped: the cursor is left empty.
  bool MoveTo(Node next, bool expanded, Cursor& cursor) {
    const bool child_of_current = expanded && cursor.plan && next.base == cursor.base && next.path == cursor.path;
    if (!child_of_current) {
      cursor.plan = std::make_unique<PartialPlan>(*next.base);
      for (const Resolver& step : *next.path) {
        if (!Replay(*cursor.plan, step)) break;
      }
      if (!internal_error_.ok()) return false;
    }
    if (!Replay(*cursor.plan, next.resolver)) return false;
    auto path = std::make_shared<Path>(*next.path);
    path->push_back(next.resolver);
    cursor.base = std::move(next.base);
    cursor.path = std::move(path);
    // A stored ancestor every few levels bounds what a rebuild replays.
    if (cursor.path->size() >= kMaxReplay) {
      cursor.base = std::make_shared<const PartialPlan>(*cursor.plan);
      cursor.path = std::make_shared<const Path>();
    }
    if (checks_dynamic_controllability_ && !DynamicallyControllable(*cursor.plan)) {
      held_bound_ = kNoBound;
      cursor.plan.reset();
      return true;
    }
    cursor.depth = next.depth;
    return true;
  }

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

  // A node that cannot lead to a smaller makespan than the best plan's: the search stops once no other
  // node is left (the best is then proven within the stop gap), so expanding it could only find plans of
  // equal or larger makespan, which never replace the best. It also covers every node that a plan found
  // dominates, since each of them has at least the best plan's makespan.
  bool Pruned(const Estimate& estimate) const {
    return result_.best && estimate.makespan >= result_.best_estimate.makespan - kEpsilon;
  }

  // Whether an expansion continues into its best child at once (a plunge, as branch and bound does in
  // MIP solvers) rather than returning to the fringe: always for OPTIMIZED, whose focal choice by synergy
  // would otherwise prefer shallow nodes (they have counted less synergy) and never complete a plan; for
  // the other best-first strategy only until the search's own first plan (a warm start's does not count).
  bool Plunges() const { return options_.strategy == Strategy::kOptimized || !dive_done_; }
  bool Stack() const {
    return options_.strategy == Strategy::kDepthFirst || options_.strategy == Strategy::kHrBalancing ||
           options_.strategy == Strategy::kFeasible;
  }

  // Applies a resolver that applied when its node was generated; a failure is a bug (the refinement is not
  // deterministic) and ends the search with an internal error.
  bool Replay(PartialPlan& plan, const Resolver& resolver) {
    if (absl::Status applied = Apply(plan, resolver); !applied.ok()) {
      internal_error_ = absl::InternalError(
          StrCat("a resolver that applied when generated failed when replayed: ", applied.message()));
      return false;
    }
    return true;
  }

  // Generates the children; returns the one to expand next when diving, the rest go to the fringe. Each
  // child is evaluated in place: the resolver is applied to `plan` and rolled back after. The children
  // keep `plan` as `base` refined along `path`.
  std::optional<Node> Expand(PartialPlan& plan, const std::shared_ptr<const PartialPlan>& base,
                             const std::shared_ptr<const Path>& path, const Flaw& flaw, int depth) {
    std::vector<Node> children;
    for (const Resolver& resolver : Resolvers(plan, flaw)) {
      // A child of a large model costs milliseconds (a thousand-task network's rows): the budget is
      // looked at before each, and the parent's bound stays open for the children not made.
      const bool expired = termination_.Expired();
      if (!expired && termination_.Cancelled()) cancelled_ = true;
      if (expired || cancelled_) {
        interrupted_ = true;
        least_dropped_ = std::min(least_dropped_, held_bound_);
        break;
      }
      const PlanCheckpoint checkpoint = plan.Checkpoint();
      if (Apply(plan, resolver).ok()) {
        ++result_.nodes_generated;
        if (PseudoControllable(plan)) {
          const Estimate estimate = plan.Evaluate();
          if (!Pruned(estimate)) {
            Node child{base, path, resolver, estimate, depth + 1, order_++, estimate.makespan, 0.0};
            if (coupled_) {
              const auto [placed_end, finish] = flaw.kind == FlawKind::kPlanning ? AppendedSchedule(plan, checkpoint)
                                                                                 : PlacedSchedule(plan);
              child.lookahead = placed_end;
              child.finish = finish;
            }
            children.push_back(std::move(child));
          }
        }
      }
      plan.Rollback(checkpoint);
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
    if (Plunges()) {
      dive = std::move(children.front());
      first = 1;
    }
    for (size_t i = first; i < children.size(); ++i) PushToFringe(std::move(children[i]));
    TrimFringe();
    return dive;
  }

  // The expected end of the last placed token of an exclusive timeline, and the sum of all their ends.
  static std::pair<double, double> PlacedSchedule(const PartialPlan& plan) {
    const auto& times = plan.ExpectedTimes();
    const Domain& domain = plan.index().domain;
    double last = 0.0;
    double sum = 0.0;
    for (const Token& placed : plan.tokens()) {
      if (placed.sequenced && domain.state_variables[placed.value.state_variable].exclusive) {
        last = std::max(last, times[placed.end]);
        sum += times[placed.end];
      }
    }
    return {last, sum};
  }

  // PlacedSchedule with every unsequenced token added since `checkpoint` appended to its sequence (both
  // infinite if none was or one cannot be); the plan is returned to the state it had before.
  static std::pair<double, double> AppendedSchedule(PartialPlan& plan, const PlanCheckpoint& checkpoint) {
    const PlanCheckpoint before = plan.Checkpoint();
    std::pair<double, double> schedule{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    bool any = false;
    bool appended = true;
    for (size_t t = checkpoint.tokens; t < plan.tokens().size() && appended; ++t) {
      const Token& token = plan.tokens()[t];
      if (token.sequenced) continue;
      const int length = static_cast<int>(plan.sequence(token.value.state_variable).size());
      appended = plan.Sequence(static_cast<int>(t), length).ok();
      any = true;
    }
    if (appended && any) schedule = PlacedSchedule(plan);
    plan.Rollback(before);
    return schedule;
  }

  // Preferred children first.
  void OrderChildren(std::vector<Node>& children) {
    auto by_estimate = [](const Node& a, const Node& b) {
      if (std::abs(a.estimate.makespan - b.estimate.makespan) > kEpsilon) return a.estimate.makespan < b.estimate.makespan;
      if (std::abs(a.estimate.synergy - b.estimate.synergy) > kEpsilon) return a.estimate.synergy < b.estimate.synergy;
      // Equal bounds (e.g. a task given to any worker below the busiest): the most even loads first, so
      // that ties do not pile work on the worker listed first.
      if (std::abs(a.estimate.imbalance - b.estimate.imbalance) > kEpsilon) return a.estimate.imbalance < b.estimate.imbalance;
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
      case Strategy::kOptimized: {
        // Two timelines have a bound that tells their choices apart (the fractional and the counting
        // bound of PartialPlan), so the least bound goes first there.
        if (!coupled_ && at_most_two_timelines_) {
          std::stable_sort(children.begin(), children.end(), by_estimate);
          break;
        }
        // As the focal list does: children within focal_factor of the least bound count as equally
        // promising, and among them the least synergy, then the most even loads, go first (a bound that
        // differs by a fraction of a task between workers would otherwise give every task to one worker).
        // In a coupled domain the choices of timeline are compared by when their task would end there.
        double least = std::numeric_limits<double>::infinity();
        for (const Node& child : children) least = std::min(least, child.lookahead);
        const double focal = least * options_.focal_factor + kEpsilon;
        std::stable_sort(children.begin(), children.end(), [&](const Node& a, const Node& b) {
          if (coupled_ && std::abs(a.lookahead - b.lookahead) > kEpsilon) return a.lookahead < b.lookahead;
          if (coupled_ && std::abs(a.finish - b.finish) > kEpsilon) return a.finish < b.finish;
          const bool a_focal = a.lookahead <= focal;
          const bool b_focal = b.lookahead <= focal;
          if (a_focal != b_focal) return a_focal;
          if (!a_focal) return by_estimate(a, b);
          if (std::abs(a.estimate.synergy - b.estimate.synergy) > kEpsilon) return a.estimate.synergy < b.estimate.synergy;
          if (std::abs(a.estimate.imbalance - b.estimate.imbalance) > kEpsilon) return a.estimate.imbalance < b.estimate.imbalance;
          return by_estimate(a, b);
        });
        break;
      }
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
    if (flaw.kind == FlawKind::kSeparation) {
      const auto& starts = options_.hint->start_of_value;
      auto start = starts.find(name);
      auto other_start = starts.find(domain.value(plan.tokens()[flaw.other].value).name);
      if (start == starts.end() || other_start == starts.end()) return std::nullopt;
      return start->second <= other_start->second ? 0 : 1;
    }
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
      const std::optional<Flaw> flaw = SelectFlaw(plan, priorities_, coupled_);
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
    const PartialPlan* parent = node.base.get();
    if (++open_children_of_[parent] == 1) retained_bytes_ += parent->network().MatrixBytes();
    fringe_.push_back(std::move(node));
  }

  // The node at `index`, off the fringe (the last node takes its place).
  Node TakeFromFringe(size_t index) {
    Node node = std::move(fringe_[index]);
    if (index + 1 != fringe_.size()) fringe_[index] = std::move(fringe_.back());
    fringe_.pop_back();
    const PartialPlan* parent = node.base.get();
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
      // Open nodes that can no longer beat the best are dropped now rather than scanned at every pop.
      for (size_t i = fringe_.size(); i-- > 0;) {
        if (Pruned(fringe_[i].estimate)) TakeFromFringe(i);
      }
    }
  }

  void Finish(bool stopped) {
    result_.planning_time_s = SecondsSince(start_);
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
  const std::vector<RulePriority> priorities_;
  const bool coupled_;
  const bool at_most_two_timelines_;
  std::mt19937_64 random_;
  Clock::time_point start_;
  PlanResult result_;
  std::vector<Node> fringe_;
  // Per stored ancestor, how many open nodes keep it, and the bytes those ancestors hold.
  std::unordered_map<const PartialPlan*, int> open_children_of_;
  size_t retained_bytes_ = 0;

  std::uint64_t order_ = 0;
  double least_dropped_ = kNoBound;
  // The bound of the node taken off the fringe and not yet expanded (kNoBound if none).
  double held_bound_ = kNoBound;
  bool dive_done_ = false;
  bool cancelled_ = false;
  bool interrupted_ = false;  // an expansion stopped by the termination before it made every child
  absl::Status internal_error_;
};

}  // namespace

absl::StatusOr<PlanResult> Solve(const Domain& domain, const PlannerOptions& options, const Termination& termination) {
  auto index = std::make_shared<const DomainIndex>(domain);
  auto root = PartialPlan::Initial(index);
  if (!root.ok()) return root.status();
  Search search(*index, options, termination);
  PlanResult result = search.Run(*std::move(root));
  if (!search.internal_error().ok()) return search.internal_error();
  return result;
}

}  // namespace tandem::timeline
