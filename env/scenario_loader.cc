#include "env/scenario_loader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <tuple>
#include <utility>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "atom/geometry.h"
#include "atom/v1/scenario.pb.h"
#include "env/builtin_scenarios.h"

namespace atom::env {
namespace {

namespace pb = ::atom::v1;

// Debian's absl has its own string_view type; std::string_view does not convert implicitly.
absl::string_view Sv(std::string_view s) { return absl::string_view(s.data(), s.size()); }
using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::TextFormat;

// Collects TextFormat's first error with its (0-based) position.
class FirstErrorCollector : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, google::protobuf::io::ColumnNumber column, const std::string& message) override {
    if (!has_error_) {
      has_error_ = true;
      line_ = line;
      column_ = column;
      message_ = message;
    }
  }
  void AddWarning(int, google::protobuf::io::ColumnNumber, const std::string&) override {}

  bool has_error() const { return has_error_; }
  std::string Format(std::string_view source) const {
    return absl::StrCat(Sv(source), ":", line_ + 1, ":", column_ + 1, ": ", message_);
  }

 private:
  bool has_error_ = false;
  int line_ = 0;
  int column_ = 0;
  std::string message_;
};

// Finds "line:column" (1-based) of a proto-style field path in the parse tree, falling back
// to the deepest enclosing field that appears in the text.
std::string LocateField(const TextFormat::ParseInfoTree* root, std::string_view path) {
  if (root == nullptr || path.empty()) return "";
  const Descriptor* descriptor = pb::Scenario::descriptor();
  const TextFormat::ParseInfoTree* tree = root;
  std::string best;
  for (absl::string_view part : absl::StrSplit(Sv(path), '.')) {
    int index = -1;
    absl::string_view name = part;
    if (const size_t bracket = part.find('['); bracket != absl::string_view::npos) {
      name = part.substr(0, bracket);
      absl::string_view digits = part.substr(bracket + 1);
      digits = digits.substr(0, digits.find(']'));
      if (!absl::SimpleAtoi(digits, &index)) index = 0;
    }
    if (descriptor == nullptr || tree == nullptr) break;
    const FieldDescriptor* field = descriptor->FindFieldByName(std::string(name));
    if (field == nullptr) break;
    const int i = field->is_repeated() ? std::max(index, 0) : -1;
    const TextFormat::ParseLocation loc = tree->GetLocation(field, i);
    if (loc.line < 0) break;
    best = absl::StrCat(loc.line + 1, ":", loc.column + 1);
    if (field->type() != FieldDescriptor::TYPE_MESSAGE) break;
    tree = tree->GetTreeForNested(field, i);
    descriptor = field->message_type();
  }
  return best;
}

Vec2 ToVec2(const pb::Vec2& v) { return Vec2(v.x(), v.y()); }
Box ToBox(const pb::Box& b) { return Box{ToVec2(b.min()), ToVec2(b.max())}; }

// The size limits of scenario.h (and kMaxAgents) on the raw message, before any conversion:
// the conversion expands the schedule round × agent and the validator compares agents
// pairwise, so both must only ever see bounded counts. Same messages as FindScenarioError.
// (Everything else the conversion and the validator do is linear in the message's size.)
std::optional<FieldError> CheckSizes(const pb::Scenario& p) {
  if (p.agents_size() > kMaxAgents) {
    return FieldError{"agents", absl::StrCat(p.agents_size(), " agents; at most ", kMaxAgents, " are supported")};
  }
  if (p.rounds_size() > kMaxRounds) {
    return FieldError{"rounds", absl::StrCat(p.rounds_size(), " rounds; at most ", kMaxRounds, " are supported")};
  }
  if (p.walls_size() > kMaxWalls) {
    return FieldError{"walls", absl::StrCat(p.walls_size(), " walls; at most ", kMaxWalls, " are supported")};
  }
  if (p.robot_safety().keep_out_size() > kMaxKeepOutBoxes) {
    return FieldError{"robot_safety.keep_out", absl::StrCat(p.robot_safety().keep_out_size(), " boxes; at most ",
                                                            kMaxKeepOutBoxes, " are supported")};
  }
  return std::nullopt;
}

// Conversion problems the plain validator cannot see (they vanish in the conversion). The
// conversion stops at the first one (Convert's result is then incomplete and unused).
class Converter {
 public:
  std::optional<FieldError> error;

  void Fail(std::string field, std::string reason) {
    if (!error) error = FieldError{std::move(field), std::move(reason)};
  }

  ScriptedPathParams Path(const pb::ScriptedPath& p) {
    ScriptedPathParams out;
    if (p.has_v()) out.v = p.v();
    if (p.has_detour()) out.detour = p.detour();
    if (p.has_sigma()) out.sigma = p.sigma();
    if (p.has_n_base_points()) out.n_base_points = static_cast<int>(std::min<uint32_t>(p.n_base_points(), 1u << 30));
    if (p.has_side()) out.side = p.side() == pb::DETOUR_SIDE_RIGHT ? DetourSide::kRight : DetourSide::kLeft;
    if (p.has_wait_steps()) out.wait_steps = static_cast<int>(std::min<uint32_t>(p.wait_steps(), 1u << 30));
    return out;
  }

  std::optional<BehaviorModel> Model(const pb::HumanBehavior& h, const std::string& field) {
    switch (h.model_case()) {
      case pb::HumanBehavior::kScriptedPath: {
        if (!h.scripted_path().has_v()) Fail(field + ".scripted_path.v", "required (metres per step)");
        return Path(h.scripted_path());
      }
      case pb::HumanBehavior::kDoorway: {
        const pb::Doorway& d = h.doorway();
        DoorwayParams out;
        switch (d.style()) {
          case pb::DOORWAY_STYLE_CONSERVATIVE:
            out.style = DoorwayStyle::kConservative;
            break;
          case pb::DOORWAY_STYLE_COOPERATIVE:
            out.style = DoorwayStyle::kCooperative;
            break;
          case pb::DOORWAY_STYLE_AGGRESSIVE:
            out.style = DoorwayStyle::kAggressive;
            break;
          default:
            Fail(field + ".doorway.style",
                 "required: DOORWAY_STYLE_CONSERVATIVE, DOORWAY_STYLE_COOPERATIVE or DOORWAY_STYLE_AGGRESSIVE");
        }
        if (!d.has_path() || !d.path().has_v()) Fail(field + ".doorway.path.v", "required (metres per step)");
        out.path = Path(d.path());
        if (!d.has_door()) Fail(field + ".doorway.door", "required (the door opening as a box)");
        out.door = ToBox(d.door());
        if (d.has_wait_distance()) out.wait_distance = d.wait_distance();
        if (d.has_max_wait_steps())
          out.max_wait_steps = static_cast<int>(std::min<uint32_t>(d.max_wait_steps(), 1u << 30));
        return out;
      }
      case pb::HumanBehavior::kSocialForce: {
        const pb::SocialForce& s = h.social_force();
        SocialForceBehaviorParams out;
        if (!s.has_preferred_speed()) Fail(field + ".social_force.preferred_speed", "required (m/s)");
        if (s.has_preferred_speed()) out.preferred_speed = s.preferred_speed();
        if (s.has_v0()) out.v0 = s.v0();
        if (s.has_sigma()) out.sigma = s.sigma();
        if (s.has_lookahead_time()) out.lookahead_time = s.lookahead_time();
        if (s.has_tau()) out.tau = s.tau();
        if (s.has_field_of_view_deg()) out.field_of_view_deg = s.field_of_view_deg();
        if (s.has_out_of_view_factor()) out.out_of_view_factor = s.out_of_view_factor();
        if (s.has_max_speed_multiplier()) out.max_speed_multiplier = s.max_speed_multiplier();
        if (s.has_obstacle_u0()) out.obstacle_u0 = s.obstacle_u0();
        if (s.has_obstacle_r()) out.obstacle_r = s.obstacle_r();
        if (s.has_arrival_radius()) out.arrival_radius = s.arrival_radius();
        return out;
      }
      case pb::HumanBehavior::MODEL_NOT_SET:
        break;
    }
    return std::nullopt;
  }

  // The round's entry merged over the agent's default (see Agent.default_behavior).
  static pb::HumanBehavior Merge(const pb::HumanBehavior& base, const pb::HumanBehavior& over) {
    if (over.model_case() != pb::HumanBehavior::MODEL_NOT_SET && over.model_case() != base.model_case()) {
      pb::HumanBehavior out = over;
      if (!over.has_noise_std() && base.has_noise_std()) out.set_noise_std(base.noise_std());
      return out;
    }
    pb::HumanBehavior out = base;
    out.MergeFrom(over);
    if (over.has_doorway() && over.doorway().has_door()) *out.mutable_doorway()->mutable_door() = over.doorway().door();
    return out;
  }

  ScenarioSpec Convert(const pb::Scenario& p) {
    ScenarioSpec s;
    ConvertWorld(p, &s);
    if (!ConvertWalls(p, &s) || !ConvertAgents(p, &s) || !ConvertRounds(p, &s)) return s;
    ConvertRules(p, &s);
    s.planner = Planner(p.planner());
    return s;
  }

  // Name, time step, physics and bounds.
  void ConvertWorld(const pb::Scenario& p, ScenarioSpec* s) {
    s->name = p.name();
    s->description = p.description();
    s->dt = p.dt();
    s->physics_substeps = static_cast<int>(std::min<uint32_t>(p.physics_substeps(), 1u << 30));
    s->bounds.min = ToVec2(p.bounds().min());
    s->bounds.max = ToVec2(p.bounds().max());
    s->bounds.solid = p.bounds().solid();
  }

  // False at the first wall that fails.
  bool ConvertWalls(const pb::Scenario& p, ScenarioSpec* s) {
    for (int w = 0; w < p.walls_size(); ++w) {
      const pb::Wall& wall = p.walls(w);
      const std::string f = absl::StrCat("walls[", w, "]");
      WallSpec out;
      out.name = wall.name();
      switch (wall.shape_case()) {
        case pb::Wall::kBox: {
          const Box box = ToBox(wall.box());
          if (!(box.min.x() < box.max.x() && box.min.y() < box.max.y())) {
            Fail(f + ".box", absl::StrCat("min (", box.min.x(), ", ", box.min.y(), ") must be < max (", box.max.x(),
                                          ", ", box.max.y(), ") in x and y"));
          }
          out.shape = Rectangle(box.min.x(), box.min.y(), box.max.x(), box.max.y());
          break;
        }
        case pb::Wall::kPolygon: {
          Polygon poly;
          for (const pb::Vec2& v : wall.polygon().vertices()) poly.vertices.push_back(ToVec2(v));
          out.shape = std::move(poly);
          break;
        }
        case pb::Wall::kSegment:
          out.shape = Segment{ToVec2(wall.segment().a()), ToVec2(wall.segment().b())};
          break;
        case pb::Wall::SHAPE_NOT_SET:
          Fail(f, "no shape (set box, polygon or segment)");
          out.shape = Segment{};
          break;
      }
      if (error) return false;
      s->walls.push_back(std::move(out));
    }
    return true;
  }

  // False at the first agent that fails.
  bool ConvertAgents(const pb::Scenario& p, ScenarioSpec* s) {
    for (int i = 0; i < p.agents_size(); ++i) {
      const pb::Agent& a = p.agents(i);
      const std::string f = absl::StrCat("agents[", i, "]");
      for (int j = 0; j < i && !error; ++j) {
        // Before rounds resolve names: a duplicate would make them ambiguous.
        if (!a.name().empty() && p.agents(j).name() == a.name()) {
          Fail(f + ".name", absl::StrCat("duplicate agent name '", a.name(), "'"));
        }
      }
      AgentSpec out;
      out.name = a.name();
      if (a.kind() == pb::AGENT_KIND_ROBOT) {
        out.kind = AgentKind::kRobot;
        if (a.has_default_behavior()) Fail(f + ".default_behavior", "the robot is driven by actions, not a behaviour");
      } else if (a.kind() == pb::AGENT_KIND_HUMAN) {
        out.kind = AgentKind::kHuman;
      } else {
        Fail(f + ".kind", "required: AGENT_KIND_ROBOT or AGENT_KIND_HUMAN");
      }
      out.start = ToVec2(a.start());
      out.goal = ToVec2(a.goal());
      if (a.has_radius()) out.radius = a.radius();
      out.max_speed = a.max_speed();
      out.initial_velocity = ToVec2(a.initial_velocity());
      if (a.has_belief_prior())
        out.belief_prior = BehaviourParams{a.belief_prior().v_max(), a.belief_prior().preferred_distance()};
      if (error) return false;
      s->agents.push_back(std::move(out));
    }
    return true;
  }

  // Each round's entries resolved to their agents, merged over the agents' defaults; false at
  // the first entry that fails.
  bool ConvertRounds(const pb::Scenario& p, ScenarioSpec* s) {
    for (int r = 0; r < p.rounds_size(); ++r) {
      const pb::Round& round = p.rounds(r);
      const std::string f = absl::StrCat("rounds[", r, "]");
      RoundSpec out;
      out.label = round.label();
      out.max_steps =
          static_cast<int>(std::min<uint32_t>(round.has_max_steps() ? round.max_steps() : p.max_steps(), 1u << 30));
      std::vector<int> entry_of(p.agents_size(), -1);
      for (int k = 0; k < round.humans_size(); ++k) {
        const std::string name = round.humans(k).agent();
        const std::string hf = absl::StrCat(f, ".humans[", k, "]");
        int agent = -1;
        for (int i = 0; i < p.agents_size(); ++i) {
          if (p.agents(i).name() == name) agent = i;
        }
        if (name.empty()) {
          Fail(hf + ".agent", "required: the name of a human agent");
        } else if (agent < 0) {
          Fail(hf + ".agent", absl::StrCat("no agent named '", name, "'"));
        } else if (p.agents(agent).kind() != pb::AGENT_KIND_HUMAN) {
          Fail(hf + ".agent", absl::StrCat("'", name, "' is not a human; only humans have behaviours"));
        } else if (entry_of[agent] >= 0) {
          Fail(hf + ".agent", absl::StrCat("a second entry for '", name, "' in this round"));
        } else {
          entry_of[agent] = k;
        }
        if (error) return false;
      }
      for (int i = 0; i < p.agents_size(); ++i) {
        if (p.agents(i).kind() != pb::AGENT_KIND_HUMAN) continue;
        const int k = entry_of[i];
        if (k < 0 && !p.agents(i).has_default_behavior()) continue;  // reported by the validator
        const pb::HumanBehavior merged =
            k >= 0 ? Merge(p.agents(i).default_behavior(), round.humans(k)) : p.agents(i).default_behavior();
        const std::string hf =
            k >= 0 ? absl::StrCat(f, ".humans[", k, "]") : absl::StrCat("agents[", i, "].default_behavior");
        std::optional<BehaviorModel> model = Model(merged, hf);
        if (!model) Fail(hf, "no behaviour model (set scripted_path, doorway or social_force)");
        if (error) return false;
        HumanBehaviorSpec h;
        h.agent = i;
        h.model = std::move(*model);
        h.noise_std = merged.has_noise_std() ? merged.noise_std() : 0.0;
        h.source_index = k;
        out.humans.push_back(std::move(h));
      }
      s->rounds.push_back(std::move(out));
    }
    return true;
  }

  // Episode ends, rewards and the robot's safety layer.
  void ConvertRules(const pb::Scenario& p, ScenarioSpec* s) {
    s->end_when_scripts_done = p.has_end_when_scripts_done() ? p.end_when_scripts_done() : true;
    if (p.has_goal_tolerance()) s->goal_tolerance = p.goal_tolerance();
    if (p.has_collision_distance()) s->collision_distance = p.collision_distance();
    s->collision_terminates = p.collision_terminates();
    if (p.reward().has_progress()) s->reward.progress = p.reward().progress();
    if (p.reward().has_time()) s->reward.time = p.reward().time();
    if (p.reward().has_collision()) s->reward.collision = p.reward().collision();
    if (p.reward().has_goal()) s->reward.goal = p.reward().goal();
    s->robot_safety.human_stop_distance = p.robot_safety().human_stop_distance();
    for (const pb::Box& b : p.robot_safety().keep_out()) s->robot_safety.keep_out.push_back(ToBox(b));
  }

  // The library defaults with the preset's fields applied, each checked at its field.
  SamplingMpcParams Planner(const pb::PlannerPreset& p) {
    SamplingMpcParams out;
    const auto count = [&](bool has, uint32_t value, uint32_t lo, uint32_t hi, const char* name, int* field) {
      if (!has) return;
      if (value < lo || value > hi) Fail(absl::StrCat("planner.", name), absl::StrCat(value, ", need ", lo, "..", hi));
      *field = static_cast<int>(std::min(value, hi));
    };
    count(p.has_num_headings(), p.num_headings(), 1, 3600, "num_headings", &out.num_headings);
    count(p.has_rollout_steps(), p.rollout_steps(), 1, 200, "rollout_steps", &out.rollout_steps);
    count(p.has_turn_after(), p.turn_after(), 0, 200, "turn_after", &out.turn_after);
    const auto length = [&](bool has, double value, bool positive, const char* name, double* field) {
      if (!has) return;
      if (!std::isfinite(value) || value < 0.0 || (positive && value == 0.0)) {
        Fail(absl::StrCat("planner.", name), absl::StrCat(value, ", need finite and ", positive ? "> 0" : ">= 0"));
      }
      *field = value;
    };
    length(p.has_goal_weight(), p.goal_weight(), false, "goal_weight", &out.goal_weight);
    length(p.has_social_weight(), p.social_weight(), false, "social_weight", &out.social_weight);
    length(p.has_wall_weight(), p.wall_weight(), false, "wall_weight", &out.wall_weight);
    length(p.has_wall_margin(), p.wall_margin(), true, "wall_margin", &out.wall_margin);
    length(p.has_wall_hard_margin(), p.wall_hard_margin(), false, "wall_hard_margin", &out.wall_hard_margin);
    length(p.has_collision_distance(), p.collision_distance(), false, "collision_distance", &out.collision_distance);
    if (!error) {
      if (absl::Status s = ValidateSamplingMpcParams(out); !s.ok()) Fail("planner", std::string(s.message()));
    }
    return out;
  }
};

// The first problem of the message (nullopt: *spec is the valid scenario).
std::optional<FieldError> ConvertAndValidate(const pb::Scenario& proto, std::string_view source, ScenarioSpec* spec) {
  if (std::optional<FieldError> error = CheckSizes(proto)) return error;
  Converter converter;
  *spec = converter.Convert(proto);
  spec->source = std::string(source);
  if (converter.error) return converter.error;
  return FindScenarioError(*spec);
}

absl::Status FieldErrorStatus(std::string_view source, const FieldError& error, const TextFormat::ParseInfoTree* tree) {
  const std::string where = LocateField(tree, error.field);
  std::string prefix = where.empty() ? absl::StrCat(Sv(source), ": ") : absl::StrCat(Sv(source), ":", where, ": ");
  if (!error.field.empty()) absl::StrAppend(&prefix, error.field, ": ");
  return absl::InvalidArgumentError(absl::StrCat(prefix, error.reason));
}

// Parses text into *proto, recording the fields' positions into *tree if it is not null.
absl::Status ParseText(const std::string& text, std::string_view source, pb::Scenario* proto,
                       TextFormat::ParseInfoTree* tree) {
  TextFormat::Parser parser;
  FirstErrorCollector errors;
  parser.RecordErrorsTo(&errors);
  if (tree != nullptr) parser.WriteLocationsTo(tree);
  if (!parser.ParseFromString(text, proto)) {
    if (errors.has_error()) return absl::InvalidArgumentError(errors.Format(source));
    return absl::InvalidArgumentError(absl::StrCat(Sv(source), ": cannot parse the text-format scenario"));
  }
  return absl::OkStatus();
}

}  // namespace

namespace {

// The built-in set: the embedded files, then those registered by the binary, and two caches
// computed on first use (a registration clears them).
struct Registry {
  std::mutex mu;
  std::vector<internal::EmbeddedFile> files;
  std::vector<std::string> names;  // listing order; empty = not computed yet
  std::map<std::string, absl::StatusOr<SamplingMpcParams>, std::less<>> planners;
};

Registry& GetRegistry() {
  static Registry* const registry = [] {
    auto* r = new Registry;
    r->files.assign(internal::kEmbeddedScenarios, internal::kEmbeddedScenarios + internal::kNumEmbeddedScenarios);
    return r;
  }();
  return *registry;
}

std::string_view FileText(const internal::EmbeddedFile& f) {
  return std::string_view(reinterpret_cast<const char*>(f.data), f.size);
}

// Ascending list_order, the files without one after those with one, ties by name. A file that
// does not parse sorts last (LoadScenario reports its error).
std::vector<std::string> ListingOrder(const std::vector<internal::EmbeddedFile>& files) {
  struct Key {
    bool unordered;
    uint32_t order;
    std::string name;
    bool operator<(const Key& o) const {
      return std::tie(unordered, order, name) < std::tie(o.unordered, o.order, o.name);
    }
  };
  std::vector<Key> keys;
  for (const internal::EmbeddedFile& f : files) {
    pb::Scenario proto;
    TextFormat::Parser parser;
    parser.AllowPartialMessage(true);
    const bool parsed = parser.ParseFromString(std::string(FileText(f)), &proto);
    keys.push_back({!parsed || !proto.has_list_order(), parsed ? proto.list_order() : 0, f.name});
  }
  std::sort(keys.begin(), keys.end());
  std::vector<std::string> names;
  for (Key& k : keys) names.push_back(std::move(k.name));
  return names;
}

}  // namespace

namespace internal {

bool RegisterEmbeddedScenarios(const EmbeddedFile* files, std::size_t count) {
  Registry& r = GetRegistry();
  std::lock_guard<std::mutex> lock(r.mu);
  for (std::size_t i = 0; i < count; ++i) {
    for (const EmbeddedFile& f : r.files) {
      if (std::string_view(f.name) == files[i].name) {
        std::fprintf(stderr, "atom_env: scenario '%s' is embedded twice\n", f.name);
        std::abort();
      }
    }
    r.files.push_back(files[i]);
  }
  r.names.clear();
  r.planners.clear();
  return true;
}

}  // namespace internal

std::vector<std::string> BuiltinScenarioNames() {
  Registry& r = GetRegistry();
  std::lock_guard<std::mutex> lock(r.mu);
  if (r.names.empty()) r.names = ListingOrder(r.files);
  return r.names;
}

absl::StatusOr<std::string_view> BuiltinScenarioText(std::string_view name) {
  {
    Registry& r = GetRegistry();
    std::lock_guard<std::mutex> lock(r.mu);
    for (const internal::EmbeddedFile& f : r.files) {
      if (name == f.name) return FileText(f);
    }
  }
  return absl::NotFoundError(absl::StrCat("no built-in scenario '", Sv(name),
                                          "' (built-in: ", absl::StrJoin(BuiltinScenarioNames(), ", "), ")"));
}

absl::StatusOr<SamplingMpcParams> BuiltinPlannerParams(std::string_view name) {
  Registry& r = GetRegistry();
  {
    std::lock_guard<std::mutex> lock(r.mu);
    if (auto it = r.planners.find(name); it != r.planners.end()) return it->second;
  }
  absl::StatusOr<std::string_view> text = BuiltinScenarioText(name);
  if (!text.ok()) return text.status();
  absl::StatusOr<ScenarioSpec> spec = ParseScenarioText(*text, absl::StrCat("builtin:", Sv(name)));
  absl::StatusOr<SamplingMpcParams> params =
      spec.ok() ? absl::StatusOr<SamplingMpcParams>(spec->planner) : absl::StatusOr<SamplingMpcParams>(spec.status());
  std::lock_guard<std::mutex> lock(r.mu);
  r.planners.emplace(std::string(name), params);
  return params;
}

absl::StatusOr<ScenarioSpec> ParseScenarioText(std::string_view text_view, std::string_view source) {
  const std::string text(text_view);
  pb::Scenario proto;
  // Recording positions costs two to three times the parse itself, so the text is parsed
  // without them; only a semantic error parses it again, with them, to name its line and
  // column. A size-limit error is reported without a position: the text is as large as the
  // limits allow, and refusing it must stay cheap.
  if (absl::Status s = ParseText(text, source, &proto, nullptr); !s.ok()) return s;
  if (std::optional<FieldError> error = CheckSizes(proto)) return FieldErrorStatus(source, *error, nullptr);
  ScenarioSpec spec;
  const std::optional<FieldError> error = ConvertAndValidate(proto, source, &spec);
  if (!error) return spec;
  pb::Scenario again;
  TextFormat::ParseInfoTree tree;
  if (!ParseText(text, source, &again, &tree).ok()) return FieldErrorStatus(source, *error, nullptr);
  return FieldErrorStatus(source, *error, &tree);
}

absl::StatusOr<ScenarioSpec> ScenarioFromProto(const pb::Scenario& proto, std::string_view source) {
  ScenarioSpec spec;
  const std::optional<FieldError> error = ConvertAndValidate(proto, source, &spec);
  if (error) return FieldErrorStatus(source, *error, nullptr);
  return spec;
}

absl::StatusOr<ScenarioSpec> LoadScenarioFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open the scenario file"));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return absl::DataLossError(absl::StrCat(path, ": read error"));
  return ParseScenarioText(text.str(), path);
}

absl::StatusOr<ScenarioSpec> LoadScenario(std::string_view name_or_path) {
  if (absl::StatusOr<std::string_view> text = BuiltinScenarioText(name_or_path); text.ok()) {
    return ParseScenarioText(*text, absl::StrCat("builtin:", Sv(name_or_path)));
  }
  const std::string path(name_or_path);
  std::ifstream probe(path);
  if (!probe) {
    return absl::NotFoundError(absl::StrCat("'", Sv(name_or_path), "' is neither a built-in scenario (",
                                            absl::StrJoin(BuiltinScenarioNames(), ", "), ") nor a readable file"));
  }
  return LoadScenarioFile(path);
}

}  // namespace atom::env
