#include "atom/predictors.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "atom/cv_predictor.h"

namespace atom {

const std::vector<std::string>& PredictorKinds() {
  static const std::vector<std::string> kinds = {"atom", "game_static", "cv", "sf"};
  return kinds;
}

absl::StatusOr<std::unique_ptr<Predictor>> MakePredictor(std::string_view kind, const SceneSpec& scene,
                                                         const PredictorConfig& config) {
  if (kind == "atom" || kind == "game_static") {
    AtomPredictorParams params = config.atom;
    params.adapt = kind == "atom";
    absl::StatusOr<std::unique_ptr<AtomPredictor>> p = AtomPredictor::Create(scene, params);
    if (!p.ok()) return p.status();
    return std::unique_ptr<Predictor>(*std::move(p));
  }
  if (kind == "cv") {
    absl::StatusOr<std::unique_ptr<CvPredictor>> p = CvPredictor::Create(scene);
    if (!p.ok()) return p.status();
    return std::unique_ptr<Predictor>(*std::move(p));
  }
  if (kind == "sf") {
    absl::StatusOr<std::unique_ptr<SfPredictor>> p = SfPredictor::Create(scene, config.sf);
    if (!p.ok()) return p.status();
    return std::unique_ptr<Predictor>(*std::move(p));
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown predictor '", std::string(kind), "' (", absl::StrJoin(PredictorKinds(), ", "), ")"));
}

}  // namespace atom
