// Generic request checks and the obstacle checks shared by the predictor and planner.
#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "atom/geometry.h"
#include "server/convert.h"

namespace atom::server {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

std::string Describe(double v) { return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"); }

// What is wrong with a scalar field's value, or "" if nothing: a float/double must be finite,
// an enum value one the .proto declares (proto3 enums are open: any int32 parses).
std::string ValueProblem(const Message& message, const FieldDescriptor* f, int index) {
  const Reflection* r = message.GetReflection();
  const bool repeated = f->is_repeated();
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT: {
      const double v = f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE
                           ? (repeated ? r->GetRepeatedDouble(message, f, index) : r->GetDouble(message, f))
                           : (repeated ? r->GetRepeatedFloat(message, f, index) : r->GetFloat(message, f));
      return std::isfinite(v) ? "" : absl::StrCat("not finite (", Describe(v), ")");
    }
    case FieldDescriptor::CPPTYPE_ENUM: {
      const int v = repeated ? r->GetRepeatedEnumValue(message, f, index) : r->GetEnumValue(message, f);
      if (f->enum_type()->FindValueByNumber(v) != nullptr) return "";
      std::string names;
      for (int i = 0; i < f->enum_type()->value_count(); ++i) {
        const auto* value = f->enum_type()->value(i);
        absl::StrAppend(&names, i == 0 ? "" : ", ", value->name(), " = ", value->number());
      }
      return absl::StrCat(v, " is not a value of ", f->enum_type()->full_name(), " (", names, ")");
    }
    default:
      return "";
  }
}

// Depth-first search for the first invalid scalar; on success *path holds the field path from
// the innermost field outwards and *problem what is wrong with it.
bool FindInvalidValue(const Message& message, std::vector<std::string>* path, std::string* problem) {
  const Reflection* reflection = message.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  reflection->ListFields(message, &fields);
  for (const FieldDescriptor* f : fields) {
    const std::string& name = f->name();
    const int n = f->is_repeated() ? reflection->FieldSize(message, f) : 1;
    for (int i = 0; i < n; ++i) {
      const std::string element = f->is_repeated() ? absl::StrCat(name, "[", i, "]") : name;
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
        const Message& child =
            f->is_repeated() ? reflection->GetRepeatedMessage(message, f, i) : reflection->GetMessage(message, f);
        if (FindInvalidValue(child, path, problem)) {
          path->push_back(element);
          return true;
        }
      } else if (std::string p = ValueProblem(message, f, i); !p.empty()) {
        path->push_back(element);
        *problem = std::move(p);
        return true;
      }
    }
  }
  return false;
}

// Total turning of a polygon's boundary (radians): 2π for a simple convex CCW polygon, a
// multiple of it for one that winds several times (a pentagram passes the local left-turn test).
double TotalTurning(const Polygon& polygon) {
  const auto& v = polygon.vertices;
  const size_t n = v.size();
  double total = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 e0 = v[(i + 1) % n] - v[i];
    const Vec2 e1 = v[(i + 2) % n] - v[(i + 1) % n];
    total += std::atan2(e0.x() * e1.y() - e0.y() * e1.x(), e0.dot(e1));
  }
  return total;
}

}  // namespace

absl::Status CheckFieldValues(const Message& message) {
  std::vector<std::string> path;
  std::string problem;
  if (!FindInvalidValue(message, &path, &problem)) return absl::OkStatus();
  std::string field;
  for (auto it = path.rbegin(); it != path.rend(); ++it) absl::StrAppend(&field, field.empty() ? "" : ".", *it);
  return absl::InvalidArgumentError(absl::StrCat(field, ": ", problem));
}

absl::Status CheckLabel(std::string_view field, const std::string& label, const ConvertLimits& limits) {
  if (static_cast<int>(label.size()) > limits.max_label_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(std::string(field), ": ", label.size(), " bytes, at most ", limits.max_label_bytes));
  }
  return absl::OkStatus();
}

absl::Status CheckObstacles(const v1::Obstacles& proto, std::string_view field_view) {
  const std::string field(field_view);
  std::int64_t corners = 4 * static_cast<std::int64_t>(proto.segments_size());
  for (const v1::Polygon& p : proto.polygons()) corners += p.vertices_size();
  if (corners > kMaxObstacleCorners) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": ", corners, " corners (polygon vertices + 4 per segment), at most ", kMaxObstacleCorners));
  }
  for (int i = 0; i < proto.polygons_size(); ++i) {
    const v1::Polygon& p = proto.polygons(i);
    const std::string f = absl::StrCat(field, ".polygons[", i, "]");
    if (p.vertices_size() < 3 || p.vertices_size() > kMaxPolygonVertices) {
      return absl::InvalidArgumentError(
          absl::StrCat(f, ".vertices: ", p.vertices_size(), " vertices, need 3..", kMaxPolygonVertices));
    }
    const Polygon polygon = convert::PolygonFromProto(p);
    for (size_t k = 0; k < polygon.vertices.size(); ++k) {
      if (!polygon.vertices[k].allFinite()) {
        return absl::InvalidArgumentError(absl::StrCat(f, ".vertices[", k, "]: not finite"));
      }
    }
    if (!IsConvexCcw(polygon) || std::abs(TotalTurning(polygon) - 2.0 * M_PI) > 1e-6) {
      return absl::InvalidArgumentError(absl::StrCat(f, ": not a convex polygon with counter-clockwise vertices"));
    }
  }
  for (int i = 0; i < proto.segments_size(); ++i) {
    const v1::Segment& s = proto.segments(i);
    if (!convert::Vec2FromProto(s.a()).allFinite() || !convert::Vec2FromProto(s.b()).allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".segments[", i, "]: not finite"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<ObstacleMap> ObstaclesFromProto(const v1::Obstacles& proto, std::string_view field) {
  if (absl::Status s = CheckObstacles(proto, field); !s.ok()) return s;
  return convert::ObstaclesFromProto(proto);
}

}  // namespace atom::server
