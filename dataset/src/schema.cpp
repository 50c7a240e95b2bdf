#include "omnidp/dataset/schema.hpp"

#include <stdexcept>

namespace omnidp::dataset::schema {

const Dataset& dataset(std::string_view path) {
  for (const Dataset& d : datasets())
    if (path == d.path) return d;
  throw std::out_of_range(std::string(path) + " is not a dataset of the episode format");
}

std::string_view rows_symbol(Rows rows) {
  switch (rows) {
    case Rows::kFrames:
      return "M";
    case Rows::kProprio:
      return "N";
    case Rows::kCommand:
      return "K";
    case Rows::kTeleop:
      return "J";
    case Rows::kSim:
      return "S";
    case Rows::kFixed:
      break;
  }
  return "";
}

std::vector<uint64_t> row_shape(const Dataset& d, int points_per_frame, int objects) {
  std::vector<uint64_t> dims;
  for (int v : d.row_dims)
    if (v == kPoints)
      dims.push_back(static_cast<uint64_t>(points_per_frame));
    else if (v == kObjects)
      dims.push_back(static_cast<uint64_t>(objects));
    else if (v > 0)
      dims.push_back(static_cast<uint64_t>(v));
  return dims;
}

std::string shape_text(const Dataset& d) {
  std::string s = "[";
  if (d.rows != Rows::kFixed) s += rows_symbol(d.rows);
  for (int v : d.row_dims) {
    if (v == 0) continue;
    if (s.size() > 1) s += ", ";
    s += v == kPoints ? "P" : v == kObjects ? "O" : std::to_string(v);
  }
  return s + "]";
}

std::string_view dtype_name(DType t) {
  switch (t) {
    case DType::kInt8:
      return "int8";
    case DType::kUInt8:
      return "uint8";
    case DType::kInt32:
      return "int32";
    case DType::kInt64:
      return "int64";
    case DType::kFloat32:
      return "float32";
    case DType::kFloat64:
      return "float64";
    case DType::kString:
      return "string";
  }
  return "?";
}

const char* stream_group(Rows rows) {
  switch (rows) {
    case Rows::kProprio:
      return path::kProprio;
    case Rows::kCommand:
      return path::kCommand;
    case Rows::kTeleop:
      return path::kTeleop;
    case Rows::kSim:
      return path::kSim;
    case Rows::kFrames:
    case Rows::kFixed:
      break;
  }
  return nullptr;
}

}  // namespace omnidp::dataset::schema
