#include "atom/dynamics.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace atom {

std::string_view DynamicsKindName(DynamicsKind kind) {
  switch (kind) {
    case DynamicsKind::kSingleIntegrator:
      return "single_integrator";
    case DynamicsKind::kDoubleIntegrator:
      return "double_integrator";
    case DynamicsKind::kUnicycle:
      return "unicycle";
  }
  return "unknown";
}

absl::StatusOr<DynamicsKind> ParseDynamicsKind(std::string_view name) {
  for (DynamicsKind k : {DynamicsKind::kSingleIntegrator, DynamicsKind::kDoubleIntegrator, DynamicsKind::kUnicycle}) {
    if (name == DynamicsKindName(k)) return k;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown dynamics '", std::string(name), "' (single_integrator, double_integrator, unicycle)"));
}

int StateDim(DynamicsKind kind) { return kind == DynamicsKind::kSingleIntegrator ? 2 : 4; }

Vec2 NextVelocity(DynamicsKind kind, const double* x, const double* u, double dt) {
  switch (kind) {
    case DynamicsKind::kSingleIntegrator:
      return Vec2(u[0], u[1]);
    case DynamicsKind::kDoubleIntegrator:
      return Vec2(x[2] + dt * u[0], x[3] + dt * u[1]);
    case DynamicsKind::kUnicycle: {
      const double phi = x[2] + dt * u[0];
      const double s = x[3] + dt * u[1];
      return s * Vec2(std::cos(phi), std::sin(phi));
    }
  }
  return Vec2::Zero();
}

void StateFromObservation(DynamicsKind kind, const AgentState& obs, double* x) {
  x[0] = obs.position.x();
  x[1] = obs.position.y();
  switch (kind) {
    case DynamicsKind::kSingleIntegrator:
      return;
    case DynamicsKind::kDoubleIntegrator:
      x[2] = obs.velocity.x();
      x[3] = obs.velocity.y();
      return;
    case DynamicsKind::kUnicycle: {
      const double s = obs.velocity.norm();
      x[2] = s > 0.0 ? std::atan2(obs.velocity.y(), obs.velocity.x()) : 0.0;
      x[3] = s;
      return;
    }
  }
}

void ConstantVelocityControl(DynamicsKind kind, const AgentState& obs, double* u) {
  if (kind == DynamicsKind::kSingleIntegrator) {
    u[0] = obs.velocity.x();
    u[1] = obs.velocity.y();
  } else {
    u[0] = 0.0;
    u[1] = 0.0;
  }
}

JointDynamics::JointDynamics(std::vector<DynamicsKind> kinds, double dt) : kinds_(std::move(kinds)), dt_(dt) {
  state_offset_.reserve(kinds_.size());
  for (DynamicsKind k : kinds_) {
    state_offset_.push_back(state_dim_);
    state_dim_ += StateDim(k);
    linear_ = linear_ && k != DynamicsKind::kUnicycle;
  }
}

void JointDynamics::Step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::VectorXd> x_next) const {
  const double dt = dt_;
  for (int i = 0; i < num_agents(); ++i) {
    const double* xi = x.data() + state_offset_[i];
    const double* ui = u.data() + ControlOffset(i);
    double* yi = x_next.data() + state_offset_[i];
    switch (kinds_[i]) {
      case DynamicsKind::kSingleIntegrator:
        yi[0] = xi[0] + dt * ui[0];
        yi[1] = xi[1] + dt * ui[1];
        break;
      case DynamicsKind::kDoubleIntegrator:
        yi[0] = xi[0] + dt * xi[2] + 0.5 * dt * dt * ui[0];
        yi[1] = xi[1] + dt * xi[3] + 0.5 * dt * dt * ui[1];
        yi[2] = xi[2] + dt * ui[0];
        yi[3] = xi[3] + dt * ui[1];
        break;
      case DynamicsKind::kUnicycle: {
        const double c = std::cos(xi[2]), s = std::sin(xi[2]);
        yi[0] = xi[0] + dt * xi[3] * c;
        yi[1] = xi[1] + dt * xi[3] * s;
        yi[2] = xi[2] + dt * ui[0];
        yi[3] = xi[3] + dt * ui[1];
        break;
      }
    }
  }
}

void JointDynamics::Linearize(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                              Eigen::Ref<Eigen::MatrixXd> A, Eigen::Ref<Eigen::MatrixXd> B) const {
  const double dt = dt_;
  for (int i = 0; i < num_agents(); ++i) {
    const int o = state_offset_[i];
    const int c = ControlOffset(i);
    switch (kinds_[i]) {
      case DynamicsKind::kSingleIntegrator:
        A.block<2, 2>(o, o).setIdentity();
        B.block<2, 2>(o, c) = dt * Eigen::Matrix2d::Identity();
        break;
      case DynamicsKind::kDoubleIntegrator:
        A.block<4, 4>(o, o).setIdentity();
        A(o, o + 2) = dt;
        A(o + 1, o + 3) = dt;
        B.block<4, 2>(o, c).setZero();
        B(o, c) = 0.5 * dt * dt;
        B(o + 1, c + 1) = 0.5 * dt * dt;
        B(o + 2, c) = dt;
        B(o + 3, c + 1) = dt;
        break;
      case DynamicsKind::kUnicycle: {
        const double phi = x[o + 2], s = x[o + 3];
        const double cp = std::cos(phi), sp = std::sin(phi);
        A.block<4, 4>(o, o).setIdentity();
        A(o, o + 2) = -dt * s * sp;
        A(o, o + 3) = dt * cp;
        A(o + 1, o + 2) = dt * s * cp;
        A(o + 1, o + 3) = dt * sp;
        B.block<4, 2>(o, c).setZero();
        B(o + 2, c) = dt;
        B(o + 3, c + 1) = dt;
        break;
      }
    }
  }
}

Vec2 JointDynamics::NextVelocity(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                                 int agent) const {
  return atom::NextVelocity(kinds_[agent], x.data() + state_offset_[agent], u.data() + ControlOffset(agent), dt_);
}

}  // namespace atom
