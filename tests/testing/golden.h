// Test helpers: paths to ../shared and JSON → Eigen conversion for the golden oracles.
#pragma once

#include <fstream>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace atom::testing {

inline std::string SharedPath(const std::string& relative) { return std::string(ATOM_SHARED_DIR) + "/" + relative; }
inline std::string SourcePath(const std::string& relative) { return std::string(ATOM_SOURCE_DIR) + "/" + relative; }

inline nlohmann::json LoadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  return nlohmann::json::parse(in);
}
inline nlohmann::json LoadGolden(const std::string& file) { return LoadJson(SharedPath("golden/" + file)); }

// A JSON number, list of numbers, or list of lists of numbers as a dense matrix.
inline Eigen::MatrixXd ToMatrix(const nlohmann::json& j) {
  if (j.is_number()) return Eigen::MatrixXd::Constant(1, 1, j.get<double>());
  if (j.empty()) return Eigen::MatrixXd(0, 0);
  if (!j[0].is_array()) {
    Eigen::MatrixXd m(j.size(), 1);
    for (size_t i = 0; i < j.size(); ++i) m(i, 0) = j[i].get<double>();
    return m;
  }
  Eigen::MatrixXd m(j.size(), j[0].size());
  for (size_t r = 0; r < j.size(); ++r)
    for (size_t c = 0; c < j[r].size(); ++c) m(r, c) = j[r][c].get<double>();
  return m;
}
inline Eigen::VectorXd ToVector(const nlohmann::json& j) {
  Eigen::MatrixXd m = ToMatrix(j);
  return Eigen::Map<Eigen::VectorXd>(m.data(), m.size());
}

// max |a - b| / max(1, |b|), elementwise: a relative error that is absolute near zero.
inline double MaxRelError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e300;
  return ((a - b).array().abs() / b.array().abs().max(1.0)).maxCoeff();
}

}  // namespace atom::testing
