// Discrete-time agent dynamics for the game, with exact Jacobians of the discrete map.
//
// Each agent i has state x_i ∈ R^{n_i} (position first: x_i[0:2] = p_i) and control
// u_i ∈ R^2; the step is x_i' = f_i(x_i, u_i) over dt, and A_i = ∂f_i/∂x_i, B_i = ∂f_i/∂u_i
// are the Jacobians of that same map, so an LQ step linearised here is consistent with the
// roll-out (ilqgames rolls out RK4 but linearises B without the ½dt² term; we do not).
//
//   single integrator  x = [px, py]          u = [vx, vy]   p' = p + dt·u
//   double integrator  x = [px, py, vx, vy]  u = [ax, ay]   p' = p + dt·v + ½dt²·a,  v' = v + dt·a
//                                                          (exact zero-order hold)
//   unicycle           x = [px, py, φ, s]    u = [ω, a]     p' = p + dt·s·(cos φ, sin φ),
//                                                          φ' = φ + dt·ω, s' = s + dt·a  (explicit Euler)
//
// The joint system stacks the agents: x = [x_0; x_1; ...], u = [u_0; u_1; ...]; agent i's
// block starts at StateOffset(i) / ControlOffset(i).
#pragma once

#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "atom/types.h"

namespace atom {

enum class DynamicsKind : std::uint8_t { kSingleIntegrator = 0, kDoubleIntegrator = 1, kUnicycle = 2 };

std::string_view DynamicsKindName(DynamicsKind kind);
absl::StatusOr<DynamicsKind> ParseDynamicsKind(std::string_view name);

inline constexpr int kControlDim = 2;  // every model has a 2-D control
int StateDim(DynamicsKind kind);

// Velocity of an agent over the step that starts at (x, u): what an observer measures as the
// agent's velocity at the next knot. SI: u; DI: v' = v + dt·a; unicycle: s'·(cos φ', sin φ').
Vec2 NextVelocity(DynamicsKind kind, const double* x, const double* u, double dt);

// Agent state from an observed position and velocity (unicycle: heading = atan2(v), s = |v|;
// heading 0 when at rest).
void StateFromObservation(DynamicsKind kind, const AgentState& obs, double* x);

// A control sequence that continues the observed velocity (the cold-start operating point:
// SI u = v, DI and unicycle zero control).
void ConstantVelocityControl(DynamicsKind kind, const AgentState& obs, double* u);

class JointDynamics {
 public:
  JointDynamics(std::vector<DynamicsKind> kinds, double dt);

  int num_agents() const { return static_cast<int>(kinds_.size()); }
  int state_dim() const { return state_dim_; }
  int control_dim() const { return kControlDim * num_agents(); }
  int StateOffset(int agent) const { return state_offset_[agent]; }
  int ControlOffset(int agent) const { return kControlDim * agent; }
  DynamicsKind kind(int agent) const { return kinds_[agent]; }
  double dt() const { return dt_; }
  // True if every agent's model is linear (SI, DI): A and B are then constant.
  bool linear() const { return linear_; }

  void Step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> x_next) const;
  // A (n×n) and B (n×M); entries outside the agents' diagonal blocks are left at zero, so
  // callers zero the matrices once and reuse them.
  void Linearize(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                 Eigen::Ref<Eigen::MatrixXd> A, Eigen::Ref<Eigen::MatrixXd> B) const;

  Vec2 Position(const Eigen::Ref<const Eigen::VectorXd>& x, int agent) const {
    return x.segment<2>(state_offset_[agent]);
  }
  Vec2 NextVelocity(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                    int agent) const;

 private:
  std::vector<DynamicsKind> kinds_;
  std::vector<int> state_offset_;
  int state_dim_ = 0;
  double dt_;
  bool linear_ = true;
};

}  // namespace atom
