// Robot planners that consume predictions, and the sampling MPC of the AToM paper (Pred2Nav
// as adapted by the authors, docs/authors-code.md §1.7 and §3).
//
// Time and knots. A PlanningProblem is posed at time t with step dt. Knot k is time t + k·dt.
// humans[j].path[k] is human j's predicted position at knot k (knot 0 = now, the observed
// position, as in atom::Prediction); a path shorter than the rollout holds its last point (the
// human is taken to wait there). A rollout r_0..r_K (K = rollout_steps) has r_0 = the robot's
// position now, and is compared with the humans knot by knot (r_k against h_{j,k}).
//
// Candidates (SamplingMpcPlanner). Index c = 0 is "stop"; c = 1 + s·H + h is heading h of
// speed s, with H = num_headings; with turn_after = J > 0, c = 1 + S·H + s·H + h is the same
// heading and speed for J knots and then straight at the goal (S = number of speeds), v_s = speed_fractions[s]·v_max
// (v_max = the problem's speed cap) and heading angle ψ_h = ψ_0 + 2π·h/H; ψ_0 = the direction to the goal (HeadingFrame
// kGoal, so h = 0 is "straight at the goal") or 0 = world +x (kWorld, the authors' set).
// Rollout, straight and at constant velocity, stopping once it has covered the distance to
// the goal D_0 = ‖g − r_0‖ (so a rollout never plans to overshoot the goal):
//   r_k = r_0 + min(k·v_s·dt, D_0)·e(ψ_h),   k = 0..K
// (turning candidates: that for k ≤ J, then r_k = r_{k−1} + min(v_s·dt, ‖g − r_{k−1}‖)·(g − r_{k−1})/‖·‖).
// The command is (r_1 − r_0)/dt: its norm is ≤ v_s ≤ v_max (up to rounding, ~1e-16 relative).
//
// Hard checks (a candidate failing any of them is discarded):
//   walls   SweptClearance(map, r_{k−1}, r_k) ≥ min(R + wall_hard_margin, c_0) for k = 1..K,
//           R = robot radius, c_0 = the clearance of r_0 itself (so a robot that already
//           touches a wall may still move away from it, never deeper).
//   humans  the synchronised closest approach over each step, both moving linearly between
//           knots: min_{τ∈[0,1]} ‖(r_{k−1} − h_{j,k−1}) + τ·((r_k − r_{k−1}) − (h_{j,k} − h_{j,k−1}))‖
//           ≥ min(ρ_j, ‖r_0 − h_{j,0}‖), ρ_j = max(collision_distance, R + radius_j), k = 1..K.
//           (Synchronised, not the segment–segment distance of the two paths: the latter would
//           forbid crossing the spot a human has already left, i.e. passing behind them.)
//           With check_current_positions, also ‖r_1 − h_{j,0}‖ ≥ the same limit (the human
//           may not move at all: the authors' doorway safety layer, docs/authors-code.md §1.2).
// If every candidate (stop included) fails, the plan is kInfeasible and the command is zero.
//
// Costs of a feasible candidate (sums over k = 1..K_g; knot 0 is common to all candidates;
// K_g = the first knot within goal_tolerance of the goal, or K — the episode ends there):
//   goal    w_g·[Σ_k (D(r_k) − (D_0 − s_k)) / (2·s_k)]²,  s_k = min(k·v_max·dt, D_0), D_0 = D(r_0)
//           (the authors' normalised extra distance: each term ∈ [0, 1], 0 on the ideal
//           straight full-speed path, 1 when moving straight away; a term with s_k = 0 is 0;
//           the numerator, ≥ 0 by the triangle inequality, is clamped at 0 against rounding).
//           D(r) = ‖g − r‖, or with route_around_obstacles the shortest-path length around the
//           walls (atom/navigation.h): with straight rollouts, hard wall checks and a straight-
//           line goal, a robot below a doorway finds every move worse than stopping (measured:
//           the robot stalled 30 s below the door in every conservative `doorway` round).
//   social  w_s·Σ_j [Σ_k G(r_k − h_{j,k}; u_{j,k})]², with the asymmetric Gaussian of Kirby
//           (2010) oriented by the predicted velocity u_{j,k} = (h_{j,k} − h_{j,k−1})/dt:
//             G(d; u) = exp(−a²/(2σ_a²) − l²/(2σ_side²)),  a = d·û, l = û × d,
//             σ_a = σ_front if a > 0 (robot ahead of the human) else σ_rear;
//           for ‖u‖ < static_speed: G = exp(−‖d‖²/(2σ_static²)).
//   wall    w_w·Σ_k (max(0, m − (dist(r_k) − R)) / m)²,  m = wall_margin, dist = distance to
//           the nearest obstacle (NearestObstacle); 0 without obstacles.
// The chosen candidate minimises goal + social + wall; ties go to the lower index (stop
// first, then speeds in the given order, headings in increasing h). Deterministic: no
// randomness, no threads, a fixed evaluation order.
//
// Reported plan: the chosen rollout r_0..r_K. The authors publish a 5-step greedy chain
// (re-plan from each planned point against the same prediction); only its first step is ever
// executed and it equals this rollout's first step, so it is not computed.
//
// Obstacles are pruned by bounding box before the exact tests above; verdicts and costs are
// those of SweptClearance / NearestObstacle on the whole map.
//
// Allocation: PlanStepInto allocates nothing once it has seen a problem with the same numbers
// of humans and obstacles (the workspaces and the plan's trajectory are reused); PlanStep allocates the
// returned trajectory. FillPlanningProblem reuses the problem's buffers likewise.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "atom/navigation.h"
#include "atom/predictor.h"
#include "atom/types.h"

namespace atom {

// One predicted agent the robot must avoid.
struct PredictedHuman {
  Path2 path;           // path[k] = position at t + k·dt, knot 0 = now; at least one knot
  double radius = 0.0;  // metres, >= 0
  int agent = -1;       // index in the scene, for reporting (-1 if unknown)
};

// Everything a planner is told at one control step.
struct PlanningProblem {
  AgentState robot;
  Vec2 goal = Vec2::Zero();
  double robot_radius = 0.0;  // metres, >= 0
  double max_speed = 0.0;     // m/s, >= 0: the command's norm never exceeds it
  ObstacleMap obstacles;      // polygons convex and counter-clockwise
  double dt = 1.0;            // seconds per knot of the humans' paths and of the rollouts
  std::vector<PredictedHuman> humans;
};

// InvalidArgument naming the field: non-finite numbers, negative radius/speed, dt <= 0, an
// empty human path, a polygon that is not convex CCW with >= 3 vertices.
absl::Status ValidatePlanningProblem(const PlanningProblem& problem);

// Builds the problem for agent robot_index of a scene from a prediction: goal, radius,
// obstacles and dt from the scene, robot from `robot` (its observed state), and every other
// agent of the scene as a predicted human (prediction.trajectories[j], scene.radii[j]). The
// robot's own entry of the prediction (the human-predicted robot path) is not used.
// InvalidArgument on a bad scene, index, prediction shape or speed cap. Reuses *problem's
// buffers (no allocation when called again with the same sizes).
absl::Status FillPlanningProblem(const SceneSpec& scene, const Prediction& prediction, int robot_index,
                                 const AgentState& robot, double max_speed, PlanningProblem* problem);
absl::StatusOr<PlanningProblem> MakePlanningProblem(const SceneSpec& scene, const Prediction& prediction,
                                                    int robot_index, const AgentState& robot, double max_speed);

enum class PlanStatus : std::uint8_t {
  kOk = 0,          // a feasible candidate was chosen
  kInfeasible = 1,  // every candidate failed the hard checks: the command is zero (stop)
};
std::string_view PlanStatusName(PlanStatus status);

// Weighted cost terms (see the banner).
struct PlanCost {
  double goal = 0.0;
  double social = 0.0;
  double wall = 0.0;
  double total() const { return goal + social + wall; }

  bool operator==(const PlanCost&) const = default;
};

struct Plan {
  Vec2 velocity = Vec2::Zero();  // command for the next dt (world frame, m/s)
  Path2 trajectory;              // planned positions, knot 0 = the robot's position now
  int heading_index = -1;        // into the heading set; -1 for stop (and when infeasible)
  int speed_index = -1;          // into speed_fractions; -1 for stop (and when infeasible)
  double heading = 0.0;          // rad, world frame, of the chosen heading (0 for stop)
  double speed = 0.0;            // m/s, ‖velocity‖
  PlanCost cost;                 // of the chosen candidate; of stopping when infeasible
  PlanStatus status = PlanStatus::kOk;
  int num_candidates = 0;
  int num_feasible = 0;

  bool infeasible() const { return status == PlanStatus::kInfeasible; }

  bool operator==(const Plan&) const = default;
};

// The planner interface. A planner may keep workspaces between calls but no memory of past
// problems: the same problem gives the same plan whatever came before.
class Planner {
 public:
  virtual ~Planner() = default;
  virtual std::string_view Kind() const = 0;
  // InvalidArgument if the problem fails ValidatePlanningProblem (or the planner's own
  // checks). An infeasible problem is not an error: it is an OK status with a kInfeasible plan.
  virtual absl::StatusOr<Plan> PlanStep(const PlanningProblem& problem) = 0;
  // The same, written into *plan so that its buffers are reused. The default moves
  // PlanStep's result; planners with an allocation-free path override it.
  virtual absl::Status PlanStepInto(const PlanningProblem& problem, Plan* plan);
};

enum class HeadingFrame : std::uint8_t {
  kGoal = 0,   // heading 0 points at the goal (the straight path is always a candidate)
  kWorld = 1,  // heading 0 is world +x (the authors' linspace(0, 2π, H, endpoint=False))
};

// Defaults: the authors' exchange/corridor planner (docs/authors-code.md §1.7) plus what it lacks. Deviations:
// - speed_fractions: the authors use v_pref only; slower speeds and stop let the robot follow
//   a slow human (corridor H2 walks at 0.35 m/s) or wait at a door instead of being forced
//   into a detour or a collision. 4 speeds × 49 headings + stop = 197 candidates.
// - heading_frame kGoal: with 49 world headings the exchange robot's goal direction (π) is not
//   a candidate (it falls between 24 and 25), which makes it zigzag.
// - rollouts stop at the goal distance, and the hard checks (the authors have none in the MPC).
// - the wall cost is a clearance hinge, not the authors' per-scenario x/y boxes.
// A scenario's own tuning (the paper's doorway values) is carried by the scenario (scenario.proto
// PlannerPreset; env::BuiltinPlannerParams), not by this library.
struct SamplingMpcParams {
  int num_headings = 49;  // H, evenly spread over 360°; 99 for doorway (the paper)
  HeadingFrame heading_frame = HeadingFrame::kGoal;
  std::vector<double> speed_fractions = {1.0, 0.75, 0.5, 0.25};  // of max_speed, each in (0, 1]
  int rollout_steps = 6;                                         // K knots after r_0 (the authors' 6 costed steps)
  // Also roll out every heading × speed for only this many knots, then straight at the goal
  // (0: straight rollouts only). A straight rollout cannot go round a human standing in a 2 m
  // corridor and come back (measured: the robot stopped behind a waiting human for 17 s).
  int turn_after = 2;

  double goal_weight = 1.8;
  double social_weight = 4.0;
  double wall_weight = 1.0;  // the authors: 1.0 corridor, 4.0 doorway

  double sigma_front = 1.0;    // m, along the human's velocity, in front of them
  double sigma_rear = 0.33;    // m, behind them
  double sigma_side = 0.66;    // m, across
  double sigma_static = 1.0;   // m, isotropic, for a human slower than static_speed
  double static_speed = 0.01;  // m/s

  bool route_around_obstacles = true;  // goal progress measured along the shortest path around walls
  double wall_margin = 0.3;            // m of clearance (beyond the robot radius) where the wall cost starts
  double wall_hard_margin = 0.0;       // m added to the robot radius in the hard wall check
  // m, centre distance kept from a predicted human: the collision distance of docs/design.md (0.5)
  // plus a 0.1 m buffer for prediction error (at 0.5 exactly, a prediction 2 mm off already
  // counted as a collision in `corridor`).
  double collision_distance = 0.6;
  // Also keep r_1 clear of each human's knot 0: a human may stop at any moment (a scripted one
  // does, at the end of its script), so the next point keeps the collision distance from where
  // the human is now (the authors' doorway safety layer, docs/authors-code.md §1.2; here in every scenario).
  bool check_current_positions = true;
  // Knots after the first one within goal_tolerance of the goal cost nothing: the episode ends
  // there (without this a robot 0.6 m short of its goal preferred standing still to arriving
  // 1.4 m from a waiting human: the remaining knots at the goal kept paying social cost).
  double goal_tolerance = 0.3;  // 0: cost every knot
};

// InvalidArgument naming the field: num_headings ∉ [1, 3600], rollout_steps ∉ [1, 200], an
// empty speed_fractions (> 32 entries) or a fraction ∉ (0, 1], a negative or non-finite
// weight, margin or distance, a non-positive sigma, a negative static_speed.
absl::Status ValidateSamplingMpcParams(const SamplingMpcParams& params);

enum class Rejection : std::uint8_t {
  kNone = 0,   // feasible
  kWall = 1,   // a step's swept clearance is below the wall limit
  kHuman = 2,  // a step comes within the collision limit of a predicted human
};

// One evaluated candidate of the last PlanStep (for diagnostics and tests).
struct CandidateResult {
  int heading_index = -1;  // -1 for stop
  int speed_index = -1;    // -1 for stop
  bool turns = false;      // the heading for turn_after knots, then straight at the goal
  Vec2 velocity = Vec2::Zero();
  Rejection rejection = Rejection::kNone;
  int rejected_at_step = 0;  // k of the failing step (1..K); 0 if feasible
  int rejected_by = -1;      // index into problem.humans for kHuman, else -1
  PlanCost cost;             // +inf in every term for a rejected candidate

  bool feasible() const { return rejection == Rejection::kNone; }
};

class SamplingMpcPlanner final : public Planner {
 public:
  // InvalidArgument if params fail ValidateSamplingMpcParams.
  static absl::StatusOr<std::unique_ptr<SamplingMpcPlanner>> Create(const SamplingMpcParams& params);

  std::string_view Kind() const override { return "sampling_mpc"; }
  const SamplingMpcParams& params() const { return params_; }
  int num_candidates() const { return static_cast<int>(candidates_.size()); }

  absl::StatusOr<Plan> PlanStep(const PlanningProblem& problem) override;
  absl::Status PlanStepInto(const PlanningProblem& problem, Plan* plan) override;

  // Every candidate of the last successful PlanStep, index c as in the banner (0 = stop).
  const std::vector<CandidateResult>& candidates() const { return candidates_; }

 private:
  explicit SamplingMpcPlanner(const SamplingMpcParams& params);

  // The phases of PlanStepInto. The humans at the rollout's knots (holding each path's last
  // point), their headings and clearance limits:
  void PrepareHumans(const PlanningProblem& problem);
  // The obstacles' bounding boxes and the wall clearance limit at r_0:
  void PrepareObstacles(const PlanningProblem& problem);
  // The route around the walls, rebuilt only when the goal, the walls or the radius change:
  void PrepareRoute(const PlanningProblem& problem);
  // Every candidate rolled out, checked and costed in the frame e0; the cheapest feasible into
  // *plan (or the stop, kInfeasible, if none is feasible):
  void ScoreCandidates(const PlanningProblem& problem, const Vec2& e0, Plan* plan);

  // Fills rollout_: r_k = r_0 + min(k·speed·dt, D_0)·dir, for turn_after knots if `turns`,
  // then at the same speed straight to the goal.
  void Rollout(const PlanningProblem& problem, const Vec2& dir, double speed, bool turns = false);
  // Hard checks of rollout_; kNone if it passes (else *step, *human say where it failed).
  Rejection Check(const PlanningProblem& problem, int* step, int* human) const;
  PlanCost Cost(const PlanningProblem& problem) const;
  // Whether the swept segment [a, b] comes closer than wall_limit_ to an obstacle.
  bool WallHit(const ObstacleMap& map, const Vec2& a, const Vec2& b) const;
  // The distance from p to the nearest obstacle if it is below cutoff, else some value >= cutoff.
  double WallDistance(const ObstacleMap& map, const Vec2& p, double cutoff) const;

  SamplingMpcParams params_;
  std::vector<double> cos_offsets_;  // cos(2π·h/H)
  std::vector<double> sin_offsets_;
  std::vector<CandidateResult> candidates_;

  // Per-step state (workspaces, sized on demand and then reused).
  double goal_distance_ = 0.0;   // ‖g − r_0‖ (where rollouts stop)
  double route_distance_ = 0.0;  // D_0 = D(r_0)
  // The route field of the last (goal, obstacles, radius); rebuilt when they change.
  std::unique_ptr<ShortestPathField> route_;
  Vec2 route_goal_ = Vec2::Zero();
  ObstacleMap route_obstacles_;
  double route_clearance_ = -1.0;
  double wall_limit_ = 0.0;          // min(R + wall_hard_margin, c_0)
  Path2 rollout_;                    // K + 1 knots
  std::vector<Vec2> human_pos_;      // [j·(K+1) + k] = h_{j,k}
  std::vector<Vec2> human_dir_;      // unit û_{j,k}; zero when static (and for k = 0)
  std::vector<double> human_limit_;  // min(ρ_j, ‖r_0 − h_{j,0}‖)
  std::vector<Vec2> obstacle_lo_;    // bounding boxes: polygons, then segments
  std::vector<Vec2> obstacle_hi_;
};

}  // namespace atom
